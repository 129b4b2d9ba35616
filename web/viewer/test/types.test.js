// Every voxel type the format has, in the browser against brick-view --reference
// (spec/RENDERING.md §2: the GPU gets u8/i8/u16/i16 exactly, everything wider as
// float32 table units; README "Precision on the GPU, per voxel type"): small volumes
// from `brick-convert synth:...` and, for the extremes, raw files written here —
// uint64/int64 over their whole range (far beyond 2^53, with float32 rounding ties
// that double rounding would get wrong), float32 with NaN and ±Inf voxels, float64
// beyond FLT_MAX, and a two-component file rendered by its second component.
// Each view must converge to PSNR ≥ 35 dB against brick-view with the same camera
// and transfer function, with nothing logged by the page; a table of type, PSNR,
// frames and bytes fetched is printed at the end. 128×128 and 48³ keep SwiftShader
// on two cores quick.
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { after, before, test } from 'node:test';
import { launch } from './browser.js';
import { comparePng, run, scratchDir, startServe, tools } from './helpers.js';
import { reference, renderInBrowser } from './view_case.js';

const SIZE = 128;
const N = 48; // voxels per axis
const OPTS = ['--brick', '16', '--ghost', '2', '--quiet']; // 27 bricks at level 0: paging happens

// A smooth field in [0, 1] with structure along every axis: a ball denser towards
// its centre, rippled along z, over a faint linear ramp.
function field(i, j, k) {
  const c = (v) => ((v + 0.5) / N) * 2 - 1;
  const x = c(i);
  const y = c(j);
  const z = c(k);
  const r = Math.sqrt(x * x + y * y + z * z);
  const ball = Math.max(0, 1 - r) * (0.75 + 0.25 * Math.sin(9 * z));
  return Math.min(1, Math.max(0, 0.9 * ball + 0.1 * (x + 1) / 2));
}

function eachVoxel(components, fn) {
  for (let k = 0; k < N; k++) {
    for (let j = 0; j < N; j++) {
      for (let i = 0; i < N; i++) {
        for (let c = 0; c < components; c++) fn((i + N * (j + N * k)) * components + c, field(i, j, k), i, j, k, c);
      }
    }
  }
}

const U64_MAX = (1n << 64n) - 1n;
// t in [0, 1] over the whole of [0, 2^64 − 1], low bits that double cannot hold set.
const u64Of = (t, index) => {
  const v = (BigInt(Math.floor(t * 2 ** 53)) << 11n) | BigInt((index * 2654435761) % 2048);
  return v > U64_MAX ? U64_MAX : v;
};
// Values Number() rounds onto a float32 tie that the integer is not on (+1 above it):
// static_cast<float> rounds up, fround(Number()) to even (down). README, voxel_upload.js.
const TIES = [(1n << 60n) + (1n << 36n) + 1n, (1n << 62n) + (1n << 38n) + 1n, (1n << 63n) + (1n << 39n) + 1n];

const f64Huge = (t) => (t > 0.45 ? (t - 0.45) * 1e300 : t < 0.15 ? -1e300 * (0.15 - t) : t);

// The raw volumes: [name, type, components, fill(array, index, t, i, j, k, c)].
const RAW = {
  // Whole range, 0 and 2^64 − 1 included; TIES in a corner.
  u64: ['u64', 1, BigUint64Array, (a, n, t, i, j, k) => {
    a[n] = i === 0 && j === 0 && k < TIES.length ? TIES[k] : t >= 1 - 1e-9 || (i === N - 1 && j === N - 1) ? U64_MAX : u64Of(t, n);
  }],
  // INT64_MIN .. INT64_MAX: the same values shifted by −2^63 (two's complement).
  i64: ['i64', 1, BigInt64Array, (a, n, t, i, j, k) => {
    const u = i === N - 1 && j === N - 1 ? (k % 2 ? U64_MAX : 0n) : u64Of(t, n);
    a[n] = BigInt.asIntN(64, u - (1n << 63n));
  }],
  // In [−100, 100], a NaN slab through the middle, a +Inf block and a −Inf block.
  'f32-special': ['f32', 1, Float32Array, (a, n, t, i, j, k) => {
    let v = 200 * t - 100;
    if (i >= 22 && i < 25) v = NaN;
    else if (i >= 30 && i < 36 && j >= 30 && j < 36 && k >= 8 && k < 14) v = Infinity;
    else if (i >= 10 && i < 16 && j >= 12 && j < 18 && k >= 30 && k < 36) v = -Infinity;
    a[n] = v;
  }],
  // Up to ±1e300 (beyond FLT_MAX: ±Inf in float32) around ordinary values.
  'f64-huge': ['f64', 1, Float64Array, (a, n, t) => {
    a[n] = f64Huge(t);
  }],
  // The same with −DBL_MAX and DBL_MAX in two voxels: hi − lo overflows, one colour for all (spec §3).
  'f64-dblmax': ['f64', 1, Float64Array, (a, n, t, i, j, k) => {
    a[n] = i === 0 && j === 0 && k < 2 ? (k ? 1 : -1) * Number.MAX_VALUE : f64Huge(t);
  }],
  // Two components: the field and its mirror along x; the viewer renders component 1.
  'u16x2': ['u16', 2, Uint16Array, (a, n, t, i, j, k, c) => {
    a[n] = Math.round(65535 * (c === 0 ? t : field(N - 1 - i, j, k)));
  }],
};

// name: [input, view parameters]. Unsigned synth volumes span their type's whole range.
const GREY_TOP = JSON.stringify({ domain: 'normalized', points: [[0, 0, 0, 0, 0], [0.3, 0.2, 0.4, 1, 0.05], [1, 1, 0.9, 0.6, 0.6]] });
const OPAQUE_LOW = JSON.stringify({ domain: 'normalized', points: [[0, 0.25, 0.5, 1, 0.1], [1, 1, 0, 0, 1]] });
const CASES = [
  ['u8', 'synth:sphere:48x48x48:u8', { tf: 'fire' }],
  ['i8', 'synth:ct:48x48x48:i8', { tf: 'ct-bone' }], // stored HU / 16, rescale slope 16
  ['u16', 'synth:mandelbulb:48x48x48:u16', { tf: 'fire', shading: 1 }],
  ['i16', 'synth:ct:48x48x48:i16', { tf: 'ct-soft' }],
  ['u32', 'synth:sphere:48x48x48:u32', { tf: 'mri' }], // up to 2^32 − 1: rounded to float32
  ['i32', 'synth:mandelbulb:48x48x48:i32', { tf: 'grey' }],
  ['u64', 'raw', { tf: GREY_TOP }],
  ['i64', 'raw', { tf: 'fire', mode: 'mip' }],
  ['f32', 'synth:noise:48x48x48:f32', { tf: GREY_TOP }],
  ['f32-special', 'raw', { tf: 'fire' }],
  ['f32-special', 'raw', { tf: 'fire', mode: 'mip' }],
  ['f64', 'synth:mandelbulb:48x48x48:f64', { tf: 'mri', shading: 1 }],
  ['f64-huge', 'raw', { tf: GREY_TOP }],
  ['f64-huge', 'raw', { tf: GREY_TOP, range: '-1,1' }], // the ordinary values spread, ±Inf the ends
  ['f64-dblmax', 'raw', { tf: OPAQUE_LOW }],
  ['u16x2', 'raw', { tf: 'fire', component: 1 }],
];

let ctx;
const rows = [];
const cleanups = [];
const suite = { after: (fn) => cleanups.unshift(fn) }; // what t.after does, for the whole file
after(async () => {
  console.log(['', '| volume | type | mode | PSNR vs brick-view --reference | frames | bytes fetched |', '| --- | --- | --- | --- | --- | --- |',
    ...rows.map((r) => `| ${r.name} | ${r.type} | ${r.mode} | ${r.psnr.toFixed(1)} dB | ${r.frames} | ${r.bytes} |`)].join('\n'));
  for (const fn of cleanups) await fn();
});
before(async () => {
  ctx = { dir: scratchDir(suite, 'types') };
  const inputs = new Map(CASES.map(([name, input]) => [name, input]));
  for (const [name, input] of inputs) {
    const out = join(ctx.dir, `${name}.brick`);
    if (input !== 'raw') {
      run(tools.convert, [input, '-o', out, ...OPTS]);
      continue;
    }
    const [type, components, ArrayType, fill] = RAW[name];
    const a = new ArrayType(N * N * N * components);
    eachVoxel(components, (n, t, i, j, k, c) => fill(a, n, t, i, j, k, c));
    const raw = join(ctx.dir, `${name}.raw`);
    writeFileSync(raw, new Uint8Array(a.buffer));
    run(tools.convert, [raw, '-o', out, '--dims', `${N},${N},${N}`, '--type', type, '--components', String(components), ...OPTS]);
  }
  ctx.served = await startServe(suite, [...inputs.keys()].map((n) => join(ctx.dir, `${n}.brick`)));
  ctx.browser = (await launch(suite)).browser;
});

for (const [name, , params] of CASES) {
  const mode = `${params.mode ?? 'dvr'}${params.shading ? ' shaded' : ''}${params.range ? ` range ${params.range}` : ''}` +
    `${params.component ? ` component ${params.component}` : ''}`;
  test(`${name} ${mode}: the converged image equals brick-view --reference (PSNR >= 35 dB)`, async (t) => {
    const label = `${name}-${mode.replace(/[ ,]/g, '-')}`;
    const { summary, png, image } = await renderInBrowser(t, ctx, name, params, label, SIZE);
    // Not a blank (or flat) image, which any renderer would match.
    const pixels = image.width * image.height;
    let lit = 0;
    const colours = new Set();
    for (let p = 0; p < pixels; p++) {
      const [r, g, b] = image.rgb.subarray(3 * p, 3 * p + 3);
      if (r || g || b) lit++;
      colours.add((r << 16) | (g << 8) | b);
    }
    assert.ok(lit >= pixels / 10 && colours.size >= 16, `${label}: ${lit} of ${pixels} pixels lit, ${colours.size} colours`);
    const { psnr, max } = comparePng(png, reference(ctx, name, params, label, SIZE));
    const type = ctx.served.datasets.find((d) => d.name === name);
    rows.push({ name, type: type?.type ?? '', mode, psnr, frames: summary.frames, bytes: summary.bytesFetched });
    t.diagnostic(`${label}: PSNR ${psnr.toFixed(2)} dB against brick-view --reference, max channel error ${max}/255`);
    assert.ok(psnr >= 35, `${label}: PSNR ${psnr} dB`);
  });
}
