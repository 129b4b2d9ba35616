// The ray-guided viewer: a .brick file (through web/reader), the GPU brick pool,
// and the frame loop of the dissertation's Figure 3.2 — march every unfinished ray
// on the GPU, read back the bricks the rays missed, fetch and upload them within
// the pool's budget, repeat until a frame in which no ray misses a brick.
//
//   const v = await Viewer.open(canvas, 'http://127.0.0.1:8080/ct.brick', parseParams(location.search));
//   const result = await v.runToConvergence();   // { converged, frames, ... }
import { BrickFile } from '../../reader/src/index.js';
import { makeCamera, pixelAngle } from './camera.js';
import { BrickPool } from './brick_pool.js';
import { GLRenderer } from './gl/renderer.js';
import { collectRequests } from './request_set.js';
import { TransferFunction, parseTfSpec } from './transfer_function.js';
import { describeVolume, storedIso } from './volume.js';
import { TEXTURE_FORMATS, tableUnits, uploadVoxels } from './voxel_upload.js';

const MODES = { dvr: 0, mip: 1, iso: 2 };
const f32 = new Float32Array(1);
const u32 = new Uint32Array(f32.buffer);
const floatBits = (v) => {
  f32[0] = v;
  return u32[0];
};
const toNumber = (v) => (typeof v === 'bigint' ? Number(v) : v);

export class Viewer {
  static async open(canvas, src, settings, options = {}) {
    const file = await BrickFile.open(src, options.open ?? {});
    const v = new Viewer(canvas, file, settings);
    await v._pinCoarsest();
    return v;
  }

  constructor(canvas, file, settings) {
    this.file = file;
    this.settings = { ...settings };
    const vol = describeVolume(file, { component: settings.component, range: settings.range, rate: settings.rate });
    this.vol = vol;
    this.format = TEXTURE_FORMATS[vol.type.name];
    this.levelBase = [];
    let total = 0;
    for (const lv of file.levels) {
      this.levelBase.push(total);
      total += lv.brickCount;
    }
    this.totalBricks = total;
    const slotDims = vol.inner.map((n) => n + 2 * vol.ghost);
    const slotBytes = slotDims[0] * slotDims[1] * slotDims[2] * this.format.bytes;
    const wanted = Math.floor(settings.pool / slotBytes);
    this.renderer = new GLRenderer(canvas, { vol, format: this.format, slots: wanted, totalBricks: total, levelBase: this.levelBase });
    this.pool = new BrickPool(total, this.renderer.slots, settings.policy);
    this.counters = { bytesFetched: 0, requests: 0, bricksUploaded: 0, bricksEvicted: 0, frames: 0 };
    this.frames = [];
    this.lastLoaded = [];
    this._configure();
    this.setView({});
  }

  levelOf(id) {
    let k = 0;
    while (k + 1 < this.levelBase.length && this.levelBase[k + 1] <= id) k++;
    return k;
  }

  brickOf(id) {
    const k = this.levelOf(id);
    const g = this.file.levels[k].brickGrid;
    const i = id - this.levelBase[k];
    return [k, [i % g[0], Math.floor(i / g[0]) % g[1], Math.floor(i / (g[0] * g[1]))]];
  }

  // Transfer function, mode and isovalue: the table, the shader's value mapping and
  // every brick's page-table entry (its emptiness depends on them).
  _configure() {
    const s = this.settings;
    const vol = this.vol;
    const tf = new TransferFunction(parseTfSpec(s.tf), vol.valueLo, vol.valueHi, vol.slope, vol.intercept);
    if (this.tf && (this.tf.lo !== tf.lo || this.tf.scale !== tf.scale) && this.format.prescaled) {
      throw new Error('a new value range needs the bricks uploaded again: open the viewer anew');
    }
    this.tf = tf;
    this.renderer.setTransferTable(tf.table);
    const isoStored = Math.fround(storedIso(vol, s.iso));
    this.isoStored = isoStored;
    this.uniformsBase = {
      mode: MODES[s.mode],
      greedy: s.strategy === 'greedy',
      shading: s.shading || s.mode === 'iso',
      iso: Math.fround(tableUnits(isoStored, tf.lo, tf.scale)),
      ert: s.ert,
      flatGradient: Math.fround(1e-30 * tf.scale),
      valueLo: this.format.prescaled ? 0 : Math.fround(tf.lo),
      valueScale: this.format.prescaled ? 1 : Math.fround(tf.scale),
      maxSteps: s.maxSteps,
    };
    const c = vol.component;
    const rows = new Array(this.totalBricks);
    for (let k = 0; k < this.file.levels.length; k++) {
      for (const r of this.file.bricks(k)) {
        const id = this.levelBase[k] + r.x + this.file.levels[k].brickGrid[0] * (r.y + this.file.levels[k].brickGrid[1] * r.z);
        // Rounded to float like brick-view's brick ranges (monotone: they still bound the rounded voxels).
        const lo = Math.fround(toNumber(r.min[c]));
        const hi = Math.fround(toNumber(r.max[c]));
        let empty = false;
        if (s.mode === 'dvr') empty = tf.maxAlpha(lo, hi) <= 0;
        else if (s.mode === 'iso') empty = !(lo <= isoStored && isoStored <= hi);
        const slot = this.pool.slotOf[id];
        rows[id] = [id, slot >= 0 ? slot + 1 : 0, floatBits(tableUnits(lo, tf.lo, tf.scale)),
          floatBits(tableUnits(hi, tf.lo, tf.scale)), empty ? 1 : 0];
      }
    }
    this.pageRows = rows;
    this.renderer.writePageEntries(rows, true);
  }

  // Changes settings (camera, tf, mode, iso, shading, lodBias, ...) and starts the view again.
  setView(changes) {
    Object.assign(this.settings, changes);
    if (['tf', 'mode', 'iso', 'shading', 'strategy', 'ert'].some((k) => k in changes)) this._configure();
    const s = this.settings;
    this.renderer.resize(s.width, s.height);
    this.camera = makeCamera(s, this.vol.boxLo, this.vol.boxHi);
    this.perT = pixelAngle(this.camera) * 2 ** s.lodBias;
    const t = this.vol.thresholds;
    this.renderer.setLevelEnds(t.map((_, k) => (k + 1 < t.length ? t[k + 1] / this.perT : Infinity)));
    this.renderer.resetRays();
    this.view = { frames: 0, converged: false, stalled: false, bytesFetched: 0, bricksUploaded: 0, start: performance.now() };
  }

  async _pinCoarsest() {
    const k = this.file.levels.length - 1;
    const ids = this.file.bricks(k).map((_, i) => this.levelBase[k] + i);
    const plan = this.pool.plan(ids);
    if (plan.deferred > 0) {
      throw new Error(`the brick pool (${this.renderer.slots} slots) cannot hold the coarsest level (${ids.length} bricks): give it more memory (pool=)`);
    }
    await this._load(plan);
    this.pool.pin(ids);
  }

  // Fetches, converts and uploads a plan's bricks; updates the page table.
  async _load(plan) {
    const before = this.file.source.stats?.bytes ?? 0;
    const requestsBefore = this.file.source.stats?.requests ?? 0;
    const list = plan.load.map(({ id }) => this.brickOf(id));
    const bricks = list.length ? await this.file.readBricks(list) : [];
    const entry = (id, slot) => {
      const row = this.pageRows[id];
      row[1] = slot;
      return row;
    };
    const changes = [];
    for (const id of plan.evict) changes.push(entry(id, 0));
    const C = this.file.description.components;
    bricks.forEach((voxels, j) => {
      const [k, pos] = list[j];
      const dims = this.file.brickDims(k, pos, { ghosts: true });
      this.renderer.uploadBrick(plan.load[j].slot, dims, uploadVoxels(this.vol.type.name, voxels, C, this.vol.component, this.tf.lo, this.tf.scale));
      changes.push(entry(plan.load[j].id, plan.load[j].slot + 1));
    });
    this.pool.commit(plan);
    this.renderer.writePageEntries(changes);
    const fetched = (this.file.source.stats?.bytes ?? 0) - before;
    this.counters.bytesFetched += fetched;
    this.counters.requests += (this.file.source.stats?.requests ?? 0) - requestsBefore;
    this.counters.bricksUploaded += plan.load.length;
    this.counters.bricksEvicted += plan.evict.length;
    return fetched;
  }

  // One frame: march, feedback, paging. Resolves to the frame's record.
  async step() {
    const s = this.settings;
    const t0 = performance.now();
    const fb = await this.renderer.marchFrame({ ...this.uniformsBase, camera: this.camera, perT: this.perT });
    this.renderer.present();
    const renderMs = performance.now() - t0;
    const req = collectRequests(fb, (id) => this.levelOf(id), s.requests);
    this.pool.markUsed(req.used);
    this.pool.markUsed(this.lastLoaded);
    const rec = {
      view: this.view, frame: this.view.frames, renderMs, pageMs: 0, requested: req.ids.length, firstMissing: req.firstMissing,
      dropped: req.dropped, paged: 0, evicted: 0, deferred: 0, bytesFetched: 0,
    };
    const converged = !req.missed && !req.unfinished;
    this.lastLoaded = [];
    if (!converged && req.ids.length) {
      const t1 = performance.now();
      const plan = this.pool.plan(req.ids);
      rec.bytesFetched = await this._load(plan);
      rec.pageMs = performance.now() - t1;
      rec.paged = plan.load.length;
      rec.evicted = plan.evict.length;
      rec.deferred = plan.deferred;
      this.lastLoaded = plan.load.map((l) => l.id);
    }
    this.pool.endFrame();
    this.view.frames++;
    this.view.bytesFetched += rec.bytesFetched;
    this.view.bricksUploaded += rec.paged;
    this.counters.frames++;
    rec.resident = this.pool.residentCount;
    rec.converged = converged;
    // Rays resume where data first lacked, so each brick paged lets some ray go on;
    // nothing paged (and no ray merely out of steps) means nothing can.
    rec.stalled = !converged && !req.unfinished && rec.paged === 0;
    this.view.converged = converged;
    this.view.stalled = rec.stalled;
    delete rec.view;
    this.frames.push(rec);
    return rec;
  }

  // Frames until the view converges (or stalls, or maxFrames).
  async runToConvergence({ maxFrames = this.settings.maxFrames, onFrame } = {}) {
    while (this.view.frames < maxFrames) {
      const rec = await this.step();
      if (onFrame) await onFrame(rec);
      if (rec.converged || rec.stalled) break;
    }
    return this.summary();
  }

  residentByLevel() {
    const h = new Array(this.file.levels.length).fill(0);
    for (let s = 0; s < this.pool.slots; s++) if (this.pool.brickIn[s] >= 0) h[this.levelOf(this.pool.brickIn[s])]++;
    return h;
  }

  summary() {
    const frames = this.frames.slice(-this.view.frames);
    return {
      converged: this.view.converged,
      stalled: this.view.stalled,
      frames: this.view.frames,
      ms: performance.now() - this.view.start,
      renderMs: frames.map((f) => f.renderMs),
      bytesFetched: this.view.bytesFetched,
      bricksUploaded: this.view.bricksUploaded,
      evicted: frames.reduce((n, f) => n + f.evicted, 0),
      resident: this.pool.residentCount,
      residentByLevel: this.residentByLevel(),
      slots: this.renderer.slots,
      atlasBytes: this.renderer.atlasBytes,
      totalBricks: this.totalBricks,
      counters: { ...this.counters },
    };
  }

  async readImage() {
    return this.renderer.readImage();
  }
}
