// What the renderer needs to know about an open .brick file, computed as
// brick-view computes it (tools/viewer/volume_setup.cpp, raycaster.cpp,
// libbrickfmt's LevelSelector): the world box, per-level sampling frames, the
// level-of-detail thresholds, the finite value range the transfer function
// spans, and the rescale to physical values.
import { binValueRange } from '../../reader/src/index.js';

const toNumber = (v) => (typeof v === 'bigint' ? Number(v) : v);

// A metadata number as std::stod reads it (leading number, finite), else the fallback.
function metadataNumber(file, key, fallback) {
  const s = file.metadataValue(key);
  if (s === undefined) return fallback;
  const v = Number.parseFloat(s);
  return Number.isFinite(v) ? v : fallback;
}

// Finite min/max of component c over level 0: from the brick records or, where
// those hold ±Inf, from the finite bins of level 0's histogram.
export function finiteRange(file, c) {
  let lo = Infinity;
  let hi = -Infinity;
  let infinite = false;
  for (const r of file.bricks(0)) {
    const a = toNumber(r.min[c]);
    const z = toNumber(r.max[c]);
    if (Number.isNaN(a) || Number.isNaN(z)) continue;
    if (!Number.isFinite(a) || !Number.isFinite(z)) infinite = true;
    if (Number.isFinite(a)) lo = Math.min(lo, a);
    if (Number.isFinite(z)) hi = Math.max(hi, z);
  }
  if (infinite) {
    const h = file.histogram(0, c);
    h.counts.forEach((n, i) => {
      if (n === 0) return;
      const [blo, bhi] = binValueRange(file.voxelType, h.firstBin + i).map(toNumber);
      if (Number.isFinite(blo)) lo = Math.min(lo, blo);
      if (Number.isFinite(bhi)) hi = Math.max(hi, bhi);
    });
  }
  if (!(lo <= hi)) return [0, 1]; // nothing finite: any range will do
  return [lo, hi];
}

// LevelSelector's thresholds: the smallest footprint at which level k is acceptable.
export function levelThresholds(levels) {
  const t = [];
  for (const lv of levels) {
    let v = 0;
    for (let a = 0; a < 3; a++) if (lv.factors[a] > 1) v = Math.max(v, lv.spacing[a]);
    if (t.length) v = Math.max(v, t[t.length - 1]);
    t.push(v);
  }
  return t;
}

// The coarsest acceptable level for a pixel footprint (LevelSelector::select).
export function selectLevel(thresholds, footprint) {
  let k = 0;
  while (k + 1 < thresholds.length && thresholds[k + 1] <= footprint) k++;
  return k;
}

export function describeVolume(file, { component = 0, range = null, rate = 1 } = {}) {
  const d = file.description;
  if (!(Number.isInteger(component) && component >= 0 && component < d.components)) {
    throw new Error(`component ${component}: the file has ${d.components} component(s)`);
  }
  const levels = file.levels;
  const l0 = levels[0];
  const lo = [0, 1, 2].map((a) => l0.origin[a] - 0.5 * l0.spacing[a]);
  const hi = [0, 1, 2].map((a) => l0.origin[a] + (l0.dims[a] - 0.5) * l0.spacing[a]);
  const min0 = Math.min(...l0.spacing);
  const frames = levels.map((lv) => {
    const step = Math.min(...lv.spacing) / rate;
    return { origin: lv.origin, spacing: lv.spacing, dims: lv.dims, grid: lv.brickGrid, step, ratio: Math.fround(step / min0) };
  });
  let slope = 1;
  let intercept = 0;
  if (file.metadataValue('rescale_applied') === undefined) {
    slope = metadataNumber(file, 'rescale_slope', 1);
    intercept = metadataNumber(file, 'rescale_intercept', 0);
    if (slope === 0) slope = 1;
  }
  const [dlo, dhi] = finiteRange(file, component);
  return {
    component,
    type: file.voxelType,
    inner: d.brickInner,
    ghost: d.ghost,
    levels: frames,
    thresholds: levelThresholds(levels),
    boxLo: lo,
    boxHi: hi,
    valueLo: range ? range[0] : dlo,
    valueHi: range ? range[1] : dhi,
    dataLo: dlo,
    dataHi: dhi,
    slope,
    intercept,
  };
}

// The stored isovalue for a physical one (default: the middle of the data's range), as brick-view.
export function storedIso(vol, physical) {
  const p = physical ?? ((vol.dataLo + vol.dataHi) / 2) * vol.slope + vol.intercept;
  return (p - vol.intercept) / vol.slope;
}
