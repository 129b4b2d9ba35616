// The host side of the GPU brick pool: which brick sits in which atlas slot, and
// the paging decisions between frames (dissertation §2.2.3; libbrickfmt's
// BrickPool::page_in is the CPU twin). Bricks are identified by their global id
// (the level's page-table base + the brick's scanline index).
//
// Policies. `lru`: evict the least recently used. `frame-aware`: evict the least
// recently used among bricks not used in the frame just drawn, else the most
// recently loaded (so a working set larger than the pool still converges instead
// of thrashing). A brick paged in a call is never evicted by that call; pinned
// bricks (the coarsest level) never.
//
// "Used" comes from the GPU's feedback: each ray reports the first and last brick
// it sampled, four per 4×4 tile of rays (small_shaders.js), plus every brick paged
// in the call before (the rays resuming this frame wait for exactly those). A brick
// sampled but not reported counts as unused: evicting it costs a fetch, never
// correctness, since rays resume at their first missing brick.

export class BrickPool {
  constructor(totalBricks, slots, policy = 'frame-aware') {
    if (policy !== 'frame-aware' && policy !== 'lru') throw new Error(`policy must be frame-aware or lru, not '${policy}'`);
    this.policy = policy;
    this.slots = slots;
    this.slotOf = new Int32Array(totalBricks).fill(-1);
    this.brickIn = new Int32Array(slots).fill(-1);
    this.lastUsed = new Uint32Array(totalBricks); // frame of the last use; 0 = never
    this.loadedSeq = new Float64Array(slots);
    this.pinned = new Uint8Array(totalBricks);
    this.free = [];
    for (let s = slots - 1; s >= 0; s--) this.free.push(s);
    this.frame = 1;
    this.seq = 0;
    this.residentCount = 0;
  }

  resident(id) {
    return this.slotOf[id] >= 0;
  }

  markUsed(ids) {
    for (const id of ids) if (id >= 0 && id < this.lastUsed.length) this.lastUsed[id] = this.frame;
  }

  endFrame() {
    this.frame++;
  }

  // Plans the loading of `ids` in the order given (duplicates and resident bricks
  // count once / not at all): { load: [{ id, slot }], evict: [id], requested,
  // alreadyResident, deferred }. Applying it is commit().
  plan(ids) {
    const seen = new Set();
    const want = [];
    let alreadyResident = 0;
    for (const id of ids) {
      if (seen.has(id) || !(id >= 0 && id < this.slotOf.length)) continue;
      seen.add(id);
      if (this.slotOf[id] >= 0) alreadyResident++;
      else want.push(id);
    }
    const victims = this._victims();
    const load = [];
    const evict = [];
    const free = this.free.slice();
    let next = 0;
    let deferred = 0;
    for (const id of want) {
      let slot;
      if (free.length) slot = free.pop();
      else if (next < victims.length) {
        const v = victims[next++];
        evict.push(v);
        slot = this.slotOf[v];
      } else {
        deferred++;
        continue;
      }
      load.push({ id, slot });
    }
    return { load, evict, requested: seen.size, alreadyResident, deferred };
  }

  // Eviction order, victim first, for this call.
  _victims() {
    const v = [];
    for (let s = 0; s < this.slots; s++) {
      const id = this.brickIn[s];
      if (id >= 0 && !this.pinned[id]) v.push(id);
    }
    const lru = (a, b) => this.lastUsed[a] - this.lastUsed[b] || this.loadedSeq[this.slotOf[a]] - this.loadedSeq[this.slotOf[b]];
    if (this.policy === 'lru') return v.sort(lru);
    const now = this.frame;
    const old = v.filter((id) => this.lastUsed[id] !== now).sort(lru);
    const used = v.filter((id) => this.lastUsed[id] === now)
      .sort((a, b) => this.loadedSeq[this.slotOf[b]] - this.loadedSeq[this.slotOf[a]]);
    return old.concat(used);
  }

  // Applies a plan once its bricks are in the atlas; `loaded` are the ids that made it.
  commit(plan, loaded = plan.load) {
    for (const id of plan.evict) {
      const s = this.slotOf[id];
      this.slotOf[id] = -1;
      this.brickIn[s] = -1;
      this.free.push(s);
      this.residentCount--;
    }
    const taken = new Set(loaded.map((l) => l.slot));
    this.free = this.free.filter((s) => !taken.has(s));
    for (const { id, slot } of loaded) {
      this.slotOf[id] = slot;
      this.brickIn[slot] = id;
      this.loadedSeq[slot] = ++this.seq;
      this.lastUsed[id] = this.frame; // the rays that asked resume in it next frame
      this.residentCount++;
    }
  }

  pin(ids) {
    for (const id of ids) this.pinned[id] = 1;
  }
}
