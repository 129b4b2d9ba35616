// The viewer in a real browser (Debian's headless Chromium, software WebGL through
// SwiftShader) against brick-view's brute-force --reference: the converged image for
// the same camera and transfer function, at 256×256, on the real MRI (Colin27) and the
// CT phantom, for shaded DVR, MIP and isosurfaces; a pool smaller than the working
// set; zooming out and a transfer function that hides most values fetch less; the
// page logs nothing. The page comes from `brick-serve --web`, as a user opens it.
import assert from 'node:assert/strict';
import { existsSync, mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { after, before, test } from 'node:test';
import { launch, openPage, readImage, settle } from './browser.js';
import { comparePng, run, scratchDir, startServe, tools } from './helpers.js';
import { writePng } from './png.js';

const MRI = '/usr/share/mricron/templates/ch2.nii.gz'; // Colin27, Debian's mricron-data
const SIZE = 256;

let ctx;
const cleanups = [];
const suite = { after: (fn) => cleanups.unshift(fn) }; // what t.after does, for the whole file
after(async () => {
  for (const fn of cleanups) await fn();
});
before(async () => {
  ctx = {};
  ctx.dir = scratchDir(suite, 'browser');
  // Ghost 2: shading's central differences stay inside a brick (spec/RENDERING.md §3).
  const opts = ['--brick', '32', '--ghost', '2', '--quiet'];
  run(tools.convert, [MRI, '-o', join(ctx.dir, 'mri.brick'), ...opts]);
  run(tools.convert, ['synth:ct:128x128x128', '-o', join(ctx.dir, 'ct.brick'), ...opts]);
  ctx.served = await startServe(suite, [join(ctx.dir, 'mri.brick'), join(ctx.dir, 'ct.brick')]);
  ctx.browser = (await launch(suite)).browser;
});

function viewerUrl(name, params) {
  const d = ctx.served.datasets.find((x) => x.name === name);
  assert.ok(d.viewer, 'brick-serve --web prints a viewer URL per file');
  return `${d.viewer}&${new URLSearchParams({ size: `${SIZE}x${SIZE}`, ...params })}`;
}

// brick-view's options for the same view.
function viewArgs(params) {
  const a = ['--size', `${SIZE}x${SIZE}`];
  for (const [k, v] of Object.entries(params)) {
    if (k === 'pool') continue; // the viewer's pool; brick-view renders --reference from level 0 whole
    if (k === 'shading') a.push('--shading');
    else if (k === 'tf' && v.startsWith('{')) {
      const file = join(ctx.dir, `tf-${a.length}.json`);
      writeFileSync(file, v);
      a.push('--tf', file);
    } else a.push(`--${k}`, String(v));
  }
  return a;
}

// Renders a view in the browser until it converges; returns its summary, image path and problems.
async function renderInBrowser(t, name, params, label) {
  const { page, problems } = await openPage(ctx.browser, viewerUrl(name, params), { width: SIZE, height: SIZE });
  try {
    const r = await settle(page, problems);
    assert.equal(r.state, 'converged', `${label}: ${r.error ?? r.state}`);
    const png = join(ctx.dir, `${label}.png`);
    writePng(png, await readImage(page));
    if (process.env.BRICK_VIEWER_SHOTS) {
      mkdirSync(process.env.BRICK_VIEWER_SHOTS, { recursive: true });
      await page.screenshot({ path: join(process.env.BRICK_VIEWER_SHOTS, `${label}.png`) });
    }
    assert.deepEqual(problems, [], `${label}: the page logged problems`);
    const s = r.summary;
    t.diagnostic(`${label}: converged in ${s.frames} frames, ${(s.bytesFetched / 2 ** 20).toFixed(2)} MiB fetched, ` +
      `${s.bricksUploaded} bricks uploaded, ${s.evicted} evicted, render ms per frame ${s.renderMs.map((m) => m.toFixed(0)).join(' ')}`);
    return { summary: s, png };
  } finally {
    await page.close();
  }
}

function reference(name, params, label) {
  const out = join(ctx.dir, `${label}-ref.png`);
  run(tools.view, [join(ctx.dir, `${name}.brick`), '-o', out, '--reference', '--quiet', ...viewArgs(params)]);
  return out;
}

const CASES = [
  ['mri', 'dvr-shaded', { tf: 'mri', shading: 1 }],
  ['mri', 'mip', { tf: 'mri', mode: 'mip' }],
  ['mri', 'iso', { tf: 'mri', mode: 'iso', iso: 80 }],
  ['ct', 'dvr-shaded', { tf: 'ct-bone', shading: 1, azimuth: 60, elevation: 10 }],
  ['ct', 'mip', { tf: 'ct-bone', mode: 'mip' }],
  ['ct', 'iso', { tf: 'ct-bone', mode: 'iso', iso: 300 }], // HU
];

for (const [name, mode, params] of CASES) {
  test(`${name} ${mode}: the converged image equals brick-view --reference (PSNR >= 35 dB)`, async (t) => {
    const label = `${name}-${mode}`;
    const { png } = await renderInBrowser(t, name, params, label);
    const { psnr, max } = comparePng(png, reference(name, params, label));
    t.diagnostic(`${label}: PSNR ${psnr.toFixed(2)} dB against brick-view --reference, max channel error ${max}/255`);
    assert.ok(psnr >= 35, `${label}: PSNR ${psnr} dB`);
  });
}

test('a pool smaller than the working set still converges, with evictions, to the same image', async (t) => {
  const params = { tf: 'mri', azimuth: 120 };
  const full = await renderInBrowser(t, 'mri', params, 'mri-pool-full');
  // The MRI's bricks are 36³ bytes with ghosts: a 3 MiB pool holds 67 of them.
  const small = await renderInBrowser(t, 'mri', { ...params, pool: '3MiB' }, 'mri-pool-small');
  assert.ok(small.summary.slots < full.summary.bricksUploaded + 1,
    `the small pool (${small.summary.slots} slots) is smaller than the working set (${full.summary.bricksUploaded + 1} bricks)`);
  assert.ok(small.summary.evicted > 0, 'bricks were evicted');
  const { psnr } = comparePng(small.png, reference('mri', params, 'mri-pool'));
  t.diagnostic(`small pool: ${small.summary.slots} slots, ${small.summary.frames} frames, ${small.summary.evicted} evictions, PSNR ${psnr.toFixed(2)} dB`);
  assert.ok(psnr >= 35, `PSNR ${psnr} dB`);
});

test('zooming out fetches fewer bricks (coarser levels)', async (t) => {
  const near = await renderInBrowser(t, 'mri', { tf: 'mri' }, 'mri-zoom-1');
  const far = await renderInBrowser(t, 'mri', { tf: 'mri', zoom: 0.3 }, 'mri-zoom-0.3');
  t.diagnostic(`zoom 1: ${near.summary.bytesFetched} bytes, levels ${near.summary.residentByLevel}; ` +
    `zoom 0.3: ${far.summary.bytesFetched} bytes, levels ${far.summary.residentByLevel}`);
  assert.ok(far.summary.bytesFetched < near.summary.bytesFetched / 2, 'zoomed out: less than half the bytes');
  assert.equal(far.summary.residentByLevel[0], 0, 'zoomed out: no level-0 brick needed');
});

test('a transfer function that hides most values fetches few bricks', async (t) => {
  // Opaque only in the top 10% of the CT's range (dense bone): the rest is skipped unread.
  const hiding = JSON.stringify({ domain: 'normalized', points: [[0, 0, 0, 0, 0], [0.9, 1, 1, 1, 0], [1, 1, 1, 1, 0.8]] });
  const all = await renderInBrowser(t, 'ct', { tf: 'grey' }, 'ct-tf-grey');
  const few = await renderInBrowser(t, 'ct', { tf: hiding }, 'ct-tf-hiding');
  t.diagnostic(`grey: ${all.summary.bricksUploaded} bricks; top-10% only: ${few.summary.bricksUploaded} bricks`);
  assert.ok(few.summary.bricksUploaded * 3 < all.summary.bricksUploaded, 'a third of the bricks or fewer');
  const { psnr } = comparePng(few.png, reference('ct', { tf: hiding }, 'ct-tf-hiding'));
  assert.ok(psnr >= 35, `PSNR ${psnr} dB`);
});

test('brick-serve --web=DIR serves another directory, without a viewer URL', async (t) => {
  const dir = scratchDir(t, 'webdir');
  writeFileSync(join(dir, 'index.html'), 'hello');
  const idx = await startServe(t, [join(ctx.dir, 'ct.brick')], [`--web=${dir}`]);
  assert.equal(idx.web, idx.url + 'web/');
  assert.equal(idx.datasets[0].viewer, undefined);
  assert.equal(await (await fetch(idx.web)).text(), 'hello');
  assert.ok(existsSync(join(ctx.dir, 'ct.brick')));
});
