// One view rendered both ways: the viewer in the browser until it converges, and
// brick-view --reference with the same options, for the browser tests to compare.
// `ctx` holds the scratch directory (dir), brick-serve's index (served) and the
// browser; `size` is the square viewport.
import assert from 'node:assert/strict';
import { mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { openPage, readImage, settle } from './browser.js';
import { run, tools } from './helpers.js';
import { writePng } from './png.js';

export function viewerUrl(ctx, name, params, size) {
  const d = ctx.served.datasets.find((x) => x.name === name);
  assert.ok(d?.viewer, `brick-serve --web prints a viewer URL for ${name}`);
  return `${d.viewer}&${new URLSearchParams({ size: `${size}x${size}`, ...params })}`;
}

// brick-view's options for the same view.
export function viewArgs(ctx, params, size) {
  const a = ['--size', `${size}x${size}`];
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

// Renders a view in the browser until it converges; returns its summary, image and its PNG's path.
// Fails on a view that does not converge and on anything the page logged.
export async function renderInBrowser(t, ctx, name, params, label, size) {
  const { page, problems } = await openPage(ctx.browser, viewerUrl(ctx, name, params, size), { width: size, height: size });
  try {
    const r = await settle(page, problems);
    assert.equal(r.state, 'converged', `${label}: ${r.error ?? r.state}`);
    const png = join(ctx.dir, `${label}.png`);
    const image = await readImage(page);
    writePng(png, image);
    if (process.env.BRICK_VIEWER_SHOTS) {
      mkdirSync(process.env.BRICK_VIEWER_SHOTS, { recursive: true });
      await page.screenshot({ path: join(process.env.BRICK_VIEWER_SHOTS, `${label}.png`) });
    }
    assert.deepEqual(problems, [], `${label}: the page logged problems`);
    const s = r.summary;
    t.diagnostic(`${label}: converged in ${s.frames} frames, ${(s.bytesFetched / 2 ** 20).toFixed(2)} MiB fetched, ` +
      `${s.bricksUploaded} bricks uploaded, ${s.evicted} evicted, render ms per frame ${s.renderMs.map((m) => m.toFixed(0)).join(' ')}`);
    return { summary: s, png, image };
  } finally {
    await page.close();
  }
}

// brick-view --reference of the same view (of `${name}.brick` in ctx.dir); returns the PNG's path.
export function reference(ctx, name, params, label, size) {
  const out = join(ctx.dir, `${label}-ref.png`);
  run(tools.view, [join(ctx.dir, `${name}.brick`), '-o', out, '--reference', '--quiet', ...viewArgs(ctx, params, size)]);
  return out;
}
