// Brick boxes (spec §7). Level extents are at most 2^40 and brick sizes at most 4096,
// so every coordinate here is an exact Number.

export function ceilDiv(a, b) {
  return Math.floor(a / b) + (a % b !== 0 ? 1 : 0);
}

// The inner box of brick `pos`: [lo, hi) per axis, cut short at the level's edge.
export function brickInnerBox(levelDims, brickInner, pos) {
  const lo = [0, 0, 0];
  const hi = [0, 0, 0];
  for (let a = 0; a < 3; a++) {
    lo[a] = pos[a] * brickInner[a];
    hi[a] = Math.min(lo[a] + brickInner[a], levelDims[a]);
  }
  return { lo, hi };
}

export function boxExtent(box) {
  return [box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]];
}

// The stored box's extent: the inner extent grown by the ghost width on every side.
export function brickStoredDims(levelDims, brickInner, ghost, pos) {
  const e = boxExtent(brickInnerBox(levelDims, brickInner, pos));
  return [e[0] + 2 * ghost, e[1] + 2 * ghost, e[2] + 2 * ghost];
}

export function product(v) {
  return v[0] * v[1] * v[2];
}
