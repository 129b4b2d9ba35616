// Frames to convergence, ms per frame and bytes fetched for a rotation and a zoom-in,
// in the browser viewer (headless Chromium, software WebGL: SwiftShader on the CPU —
// no GPU here) and in brick-view on the same views, as a Markdown table.
//
//   node web/viewer/bench/view_bench.mjs FILE.brick [--size 256x256] [--views 8] [--tf mri] [--shading]
//
// Both keep their pool across the views of a sequence (brick-view: one session;
// the viewer: one page). A sequence is brick-view's --frames N (a full turn of azimuth)
// and --frames N --zoom 0.5 --zoom-to 4.
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { basename, join, resolve } from 'node:path';
import { launch, openPage } from '../test/browser.js';
import { startServe, tools } from '../test/helpers.js';

const args = process.argv.slice(2);
const opt = (name, dflt) => (args.includes(name) ? args[args.indexOf(name) + 1] : dflt);
const file = resolve(args.find((a) => a.endsWith('.brick')) ?? '');
const size = opt('--size', '256x256');
const n = Number(opt('--views', '8'));
const tf = opt('--tf', 'grey');
const shading = args.includes('--shading');
const cleanups = [];
const suite = { after: (fn) => cleanups.unshift(fn) };

const sequences = {
  rotation: Array.from({ length: n }, (_, i) => ({ azimuth: 30 + (360 * i) / n, zoom: 1 })),
  'zoom-in': Array.from({ length: n }, (_, i) => ({ azimuth: 30, zoom: 0.5 * (4 / 0.5) ** (i / (n - 1)) })),
};

const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)] ?? 0;

async function browserRun(served, views) {
  const d = served.datasets[0];
  const q = new URLSearchParams({ size, tf, autorun: '0', ...(shading ? { shading: '1' } : {}) });
  const { page, problems } = await openPage(browser, `${d.viewer}&${q}`);
  await page.waitForFunction(() => ['ready', 'error'].includes(window.brickViewer?.state), null, { timeout: 120000 });
  const out = await page.evaluate(async (vs) => {
    const v = window.brickViewer.viewer;
    const res = [];
    for (const view of vs) {
      v.setView(view);
      const s = await v.runToConvergence();
      res.push({ frames: s.frames, converged: s.converged, renderMs: s.renderMs, bytes: s.bytesFetched, ms: s.ms });
    }
    return res;
  }, views);
  await page.close();
  if (problems.length) throw new Error(problems.join('; '));
  return out;
}

function cpuRun(seq) {
  const dir = mkdtempSync(join(tmpdir(), 'viewbench-'));
  try {
    const a = [file, '--stats', join(dir, 's.json'), '--size', size, '--tf', tf, '--frames', String(n), '--quiet', '--threads', '2'];
    if (shading) a.push('--shading');
    if (seq === 'zoom-in') a.push('--zoom', '0.5', '--zoom-to', '4');
    const r = spawnSync(tools.view, a, { encoding: 'utf8' });
    if (r.status !== 0) throw new Error(r.stderr);
    const s = JSON.parse(readFileSync(join(dir, 's.json'), 'utf8'));
    return s.views.map((v) => {
      const frames = s.frames.filter((f) => f.view === v.view);
      return { frames: v.frames, renderMs: frames.map((f) => f.render_ms), bytes: frames.reduce((b, f) => b + f.bytes_read, 0), ms: v.ms };
    });
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
}

let browser;
try {
  const served = await startServe(suite, [file]);
  ({ browser } = await launch(suite));
  const load = readFileSync('/proc/loadavg', 'utf8').split(' ').slice(0, 3).join(' ');
  console.log(`${basename(file)}, ${size}, tf ${tf}${shading ? ', shaded' : ''}, ${n} views per sequence; load average ${load}\n`);
  console.log('| sequence | renderer | frames to convergence (per view) | median ms per frame | total ms | bytes fetched |');
  console.log('| --- | --- | --- | --- | --- | --- |');
  for (const [name, views] of Object.entries(sequences)) {
    for (const [who, res] of [['viewer (SwiftShader)', await browserRun(served, views)], ['brick-view (CPU, 2 threads)', cpuRun(name)]]) {
      const ms = median(res.flatMap((r) => r.renderMs));
      console.log(`| ${name} | ${who} | ${res.map((r) => r.frames).join(' ')} | ${ms.toFixed(0)} | ${res.reduce((t, r) => t + r.ms, 0).toFixed(0)} | ${res.reduce((b, r) => b + r.bytes, 0)} |`);
    }
  }
} finally {
  for (const fn of cleanups) await fn();
}
