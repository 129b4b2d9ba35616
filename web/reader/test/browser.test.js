// The reader in a real browser: Debian's headless Chromium loads a page that imports the
// package through an import map (no bundler), opens .brick files over HTTP Range requests,
// reads every brick (zstd, lz4hc, bzip2, quantised) and POSTs the XXH3 of each back; they
// must equal what the reader computes in Node from the same files. One file comes from
// brick-serve on another port (another origin), as the viewer of issue 15 will read it.
import assert from 'node:assert/strict';
import { spawn, spawnSync } from 'node:child_process';
import { symlinkSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { test } from 'node:test';
import { xxh3 } from '../src/index.js';
import { openBrickFile } from '../src/node.js';
import { bytesOf, convert, scratchDir, serve, startBrickServe, writeRaw } from './helpers.js';

const reader = resolve(dirname(fileURLToPath(import.meta.url)), '..');

function findChromium() {
  for (const name of [process.env.BRICK_CHROMIUM, 'chromium-headless-shell', 'chromium'].filter(Boolean)) {
    if (spawnSync(name, ['--version']).status === 0) return name;
  }
  throw new Error('no headless Chromium (Debian chromium-headless-shell): run scripts/setup.sh');
}

const PAGE = (files) => `<!doctype html>
<script type="importmap">
{ "imports": {
    "hash-wasm": "/reader/node_modules/hash-wasm/dist/index.esm.js",
    "numcodecs/lz4": "/reader/node_modules/numcodecs/dist/lz4.js",
    "numcodecs/zstd": "/reader/node_modules/numcodecs/dist/zstd.js",
    "bzip2-wasm/": "/reader/node_modules/bzip2-wasm/"
} }
</script>
<script type="module">
  const report = (out) => fetch('/result', { method: 'POST', body: JSON.stringify(out) });
  try {
    const { BrickFile, xxh3 } = await import('/reader/src/index.js');
    const out = {};
    for (const [name, url] of ${JSON.stringify(files)}) {
      const f = await BrickFile.open(new URL(url, location.href));
      const opened = f.source.stats.requests;
      const list = f.levels.flatMap((lv) => f.bricks(lv.level).map((r) => [lv.level, [r.x, r.y, r.z]]));
      const bricks = await f.readBricks(list, { ghosts: name.includes('lz4') });
      const sums = [];
      for (const b of bricks) sums.push((await xxh3(new Uint8Array(b.buffer, b.byteOffset, b.byteLength))).toString(16));
      out[name] = { array: bricks[0].constructor.name, opened, requests: f.source.stats.requests, sums };
    }
    await report(out);
  } catch (e) {
    await report({ error: e.name + ': ' + e.message });
  }
</script>`;

test('browser: headless Chromium reads zstd, lz4hc, bzip2 and quantised files over Range', async (t) => {
  const chromium = findChromium();
  const dir = scratchDir(t, 'browser');
  symlinkSync(reader, join(dir, 'reader'));
  const files = {
    'zstd.brick': ['i16', 1, [30, 26, 20], ['--codec', 'zstd', '--brick', '8']],
    'lz4hc.brick': ['u64', 2, [14, 12, 9], ['--codec', 'lz4hc', '--brick', '6', '--shuffle', 'on']],
    'bzip2.brick': ['f32', 3, [12, 10, 8], ['--codec', 'bzip2', '--brick', '5', '--ghost', '2']],
    'quantized.brick': ['f64', 1, [16, 14, 12], ['--codec', 'zstd', '--quantize', '8', '--brick', '8']],
  };
  for (const [name, [type, c, dims, opts]] of Object.entries(files)) {
    writeRaw(join(dir, 'in.raw'), type, c, dims, { seed: 9, specials: !name.startsWith('quant') });
    convert([join(dir, 'in.raw'), '--dims', dims.join(','), '--type', type, '--components', String(c), '-o', join(dir, name), ...opts]);
  }
  // The last one from brick-serve: another origin, so CORS and Content-Range exposure count.
  const served = await startBrickServe(t, [join(dir, 'zstd.brick')]);
  const urls = Object.keys(files).map((n) => [n, n]);
  urls.push(['cross-origin zstd.brick', served.datasets[0].file]);
  writeFileSync(join(dir, 'page.html'), PAGE(urls));
  let resolveResult;
  const result = new Promise((ok) => (resolveResult = ok));
  const { base } = await serve(t, dir, 'range', { onPost: (_, body) => resolveResult(JSON.parse(body)) });
  const browser = spawn(chromium, ['--headless', '--no-sandbox', '--disable-gpu', `--user-data-dir=${join(dir, 'profile')}`,
    `${base}page.html`], { stdio: ['ignore', 'ignore', 'pipe'], detached: true });
  let stderr = '';
  browser.stderr.on('data', (d) => (stderr += d));
  const exited = new Promise((ok) => browser.on('exit', (code) => ok(code)));
  // Chromium's helper processes share its process group: end them all with it.
  t.after(() => {
    try {
      process.kill(-browser.pid, 'SIGKILL');
    } catch {
      // already gone
    }
    browser.stderr.destroy();
  });
  const timeout = new Promise((_, fail) => setTimeout(() => fail(new Error(`no result from Chromium in 90 s: ${stderr.slice(-2000)}`)), 90000).unref());
  const early = exited.then((code) => { throw new Error(`Chromium exited (${code}) before reporting: ${stderr.slice(-2000)}`); });
  const out = await Promise.race([result, timeout, early]);
  assert.equal(out.error, undefined, out.error);
  for (const [name] of urls) {
    const f = await openBrickFile(join(dir, name.replace('cross-origin ', '')));
    const sums = [];
    for (const lv of f.levels) {
      for (const r of f.bricks(lv.level)) {
        sums.push((await xxh3(bytesOf(await f.readBrick(lv.level, [r.x, r.y, r.z], { ghosts: name.includes('lz4') })))).toString(16));
      }
    }
    assert.deepEqual(out[name].sums, sums, `${name}: the browser's bricks equal Node's`);
    assert.equal(out[name].array, f.voxelType.Array.name);
    const oneRequest = 64 + f.description.indexBytes <= 256 * 1024;
    assert.equal(out[name].opened, oneRequest ? 1 : 2, `${name}: requests to open (index ${f.description.indexBytes} bytes)`);
    t.diagnostic(`${name}: ${sums.length} bricks, ${out[name].requests} requests in the browser (${out[name].opened} to open)`);
    await f.close();
  }
});
