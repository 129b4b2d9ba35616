// Transfer functions exactly as brick-view builds them (spec/RENDERING.md §3,
// tools/viewer/transfer_function.cpp): piecewise-linear RGBA over control points
// in the normalized (0..1 over the value range) or physical (stored × slope +
// intercept) domain, tabulated at 4096 entries in double and rounded to float32
// per entry, plus the range query empty-space skipping asks (the largest opacity
// any value in [lo, hi] can get). The presets come from brick-view itself
// (`brick-view --print-tf all` wrote tf_presets.js; a test keeps them equal).
import { PRESETS } from './tf_presets.js';

export const TF_ENTRIES = 4096;
export const PRESET_NAMES = Object.freeze(Object.keys(PRESETS));

// A spec { domain: 'normalized' | 'physical', points: [[x, r, g, b, a], ...] } from a
// preset name, or from the JSON or text forms brick-view reads from a file.
export function parseTfSpec(text) {
  if (Object.hasOwn(PRESETS, text)) return finish(structuredClone(PRESETS[text]), `preset ${text}`);
  const where = 'transfer function';
  const t = text.trim();
  if (t.startsWith('{')) {
    let j;
    try {
      j = JSON.parse(t);
    } catch (e) {
      throw new Error(`${where}: ${e.message}`);
    }
    if (!Array.isArray(j.points)) throw new Error(`${where}: no "points" array`);
    for (const q of j.points) {
      if (!Array.isArray(q) || q.length !== 5) throw new Error(`${where}: each point is [x, r, g, b, a]`);
    }
    return finish({ domain: parseDomain(j.domain ?? 'normalized', where), points: j.points.map((q) => q.map(Number)) }, where);
  }
  if (!/[\s\d]/.test(t)) {
    throw new Error(`unknown transfer function preset '${text}' (presets: ${PRESET_NAMES.join(', ')})`);
  }
  const spec = { domain: 'normalized', points: [] };
  t.split(/\r?\n|;/).forEach((raw, n) => {
    const line = raw.replace(/#.*/, '').trim();
    if (!line) return;
    const words = line.split(/\s+/);
    if (words[0] === 'domain') {
      spec.domain = parseDomain(words[1], `${where}:${n + 1}`);
      return;
    }
    const v = words.slice(0, 5).map(Number);
    if (words.length < 5 || v.some((x) => Number.isNaN(x))) throw new Error(`${where}:${n + 1}: expected 'x r g b a'`);
    spec.points.push(v);
  });
  return finish(spec, where);
}

function parseDomain(s, where) {
  if (s === 'normalized' || s === 'normalised') return 'normalized';
  if (s === 'physical' || s === 'value') return 'physical';
  throw new Error(`${where}: domain must be 'normalized' or 'physical', not '${s}'`);
}

function finish(spec, where) {
  if (spec.points.length === 0) throw new Error(`${where}: no control points`);
  for (const q of spec.points) {
    if (!Number.isFinite(q[0])) throw new Error(`${where}: a control point's position is not finite`);
    // brick-view keeps colours as float: round them the same way.
    for (let c = 1; c < 5; c++) {
      if (!(q[c] >= 0 && q[c] <= 1)) throw new Error(`${where}: colours and opacities must lie in 0..1`);
      q[c] = Math.fround(q[c]);
    }
  }
  spec.points.sort((a, b) => a[0] - b[0]); // stable, like std::stable_sort
  return spec;
}

// The tabulated function over stored values [lo, hi] (physical = stored × slope + intercept).
export class TransferFunction {
  constructor(spec, lo, hi, slope = 1, intercept = 0) {
    if (!Number.isFinite(lo) || !Number.isFinite(hi) || !(hi >= lo)) {
      throw new Error('the value range for the transfer function is not finite (set range=LO,HI)');
    }
    if (!(slope !== 0) || !Number.isFinite(slope) || !Number.isFinite(intercept)) {
      throw new Error('the rescale slope/intercept are not usable');
    }
    this.lo = lo;
    this.hi = hi > lo ? hi : lo + 1;
    this.scale = (TF_ENTRIES - 1) / (this.hi - this.lo);
    if (!Number.isFinite(this.scale)) this.scale = 0; // lo + 1 == lo: one colour for all
    const pts = spec.points;
    // RGBA per entry, float32 like brick-view's table: the texture the shader reads.
    this.table = new Float32Array(TF_ENTRIES * 4);
    for (let i = 0; i < TF_ENTRIES; i++) {
      const stored = this.lo + ((this.hi - this.lo) * i) / (TF_ENTRIES - 1);
      const x = spec.domain === 'normalized' ? (stored - this.lo) / (this.hi - this.lo) : stored * slope + intercept;
      let c;
      if (x <= pts[0][0]) {
        c = pts[0].slice(1);
      } else if (x >= pts[pts.length - 1][0]) {
        c = pts[pts.length - 1].slice(1);
      } else {
        let j = 1;
        while (!(x < pts[j][0])) j++; // upper_bound
        const a = pts[j - 1];
        const b = pts[j];
        const w = b[0] > a[0] ? (x - a[0]) / (b[0] - a[0]) : 1;
        c = [0, 1, 2, 3].map((ch) => a[ch + 1] + (b[ch + 1] - a[ch + 1]) * w);
      }
      for (let ch = 0; ch < 4; ch++) this.table[i * 4 + ch] = c[ch];
    }
    // Sparse table of opacity maxima: O(1) range queries.
    this.sparse = [];
    const levels = 32 - Math.clz32(TF_ENTRIES);
    this.sparse.push(Float32Array.from({ length: TF_ENTRIES }, (_, i) => this.table[i * 4 + 3]));
    for (let j = 1; j < levels; j++) {
      const prev = this.sparse[j - 1];
      const cur = new Float32Array(TF_ENTRIES);
      for (let i = 0; i + (1 << j) <= TF_ENTRIES; i++) cur[i] = Math.max(prev[i], prev[i + (1 << (j - 1))]);
      this.sparse.push(cur);
    }
  }

  // The table position of stored value v, in [0, 4095] (±Inf clamp; NaN → 0).
  position(v) {
    const f = (v - this.lo) * this.scale;
    return f > 0 ? (f < TF_ENTRIES - 1 ? f : TF_ENTRIES - 1) : 0;
  }

  // RGBA at stored value v (float32 arithmetic between entries, as brick-view; NaN transparent).
  lookup(v) {
    if (Number.isNaN(v)) return [0, 0, 0, 0];
    const f = this.position(Math.fround(v));
    const i = Math.trunc(f);
    const j = i + 1 < TF_ENTRIES ? i + 1 : i;
    const w = Math.fround(f - i);
    const t = this.table;
    return [0, 1, 2, 3].map((c) => Math.fround(t[i * 4 + c] + Math.fround(Math.fround(t[j * 4 + c] - t[i * 4 + c]) * w)));
  }

  // The largest opacity any (float-rounded) value in [lo, hi] can get; 0: a brick so bounded is empty.
  maxAlpha(lo, hi) {
    if (!(lo <= hi)) return 0; // a NaN range: only NaNs, nothing shows
    const a = Math.floor(this.position(Math.fround(lo)));
    const b = Math.ceil(this.position(Math.fround(hi)));
    const j = 31 - Math.clz32(b - a + 1);
    return Math.max(this.sparse[j][a], this.sparse[j][b - (1 << j) + 1]);
  }
}
