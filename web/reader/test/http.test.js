// Reading over HTTP with Range, as a browser does: a small loopback server in the test
// honours single byte ranges and counts requests. One request opens a file (superblock +
// index), one request reads a brick, and one request reads each run of bricks that are
// adjacent on disk. A server that ignores Range, a missing file and a body cut short are
// I/O errors.
import assert from 'node:assert/strict';
import { join } from 'node:path';
import { test } from 'node:test';
import { BrickFile, IoError } from '../src/index.js';
import { openBrickFile } from '../src/node.js';
import { bytesOf, convert, equalBytes, scratchDir, serve, startBrickServe, writeRaw } from './helpers.js';

// Runs of payloads adjacent on disk among `recs` (what one request each should cover).
function adjacentRuns(recs) {
  const stored = recs.filter((r) => r.storedBytes > 0).sort((a, b) => a.offset - b.offset);
  let runs = 0;
  let end = -1;
  for (const r of stored) {
    if (r.offset !== end) runs++;
    end = r.offset + r.storedBytes;
  }
  return runs;
}

async function makeFile(t, layout) {
  const dir = scratchDir(t, `http-${layout}`);
  const dims = [40, 36, 30];
  // No extreme values: a u16 histogram spanning 0..65535 alone is 512 KiB per level.
  writeRaw(join(dir, 'in.raw'), 'u16', 1, dims, { seed: 3, specials: false });
  convert([join(dir, 'in.raw'), '--dims', dims.join(','), '--type', 'u16', '-o', join(dir, 'v.brick'),
    '--brick', '8', '--ghost', '1', '--codec', 'zstd', '--layout', layout]);
  return dir;
}

test('http: one request opens a file, one reads a brick, constant bricks need none', async (t) => {
  const dir = await makeFile(t, 'hilbert');
  const { base, log } = await serve(t, dir);
  const f = await BrickFile.open(base + 'v.brick');
  assert.ok(64 + f.description.indexBytes <= 262144, `index of ${f.description.indexBytes} bytes`);
  assert.equal(log.length, 1, 'superblock and index in the first request');
  assert.equal(log[0].range, 'bytes=0-262143');
  const local = await openBrickFile(join(dir, 'v.brick'));
  t.after(() => local.close());
  assert.deepEqual(f.description, local.description);
  let stored = 0;
  let constant = 0;
  for (const lv of f.levels) {
    for (const r of f.bricks(lv.level)) {
      const before = log.length;
      const p = [r.x, r.y, r.z];
      const got = await f.readBrick(lv.level, p);
      assert.equal(log.length - before, r.constant ? 0 : 1, `requests for level ${lv.level} brick (${p})`);
      if (!r.constant) assert.equal(log.at(-1).range, `bytes=${r.offset}-${r.offset + r.storedBytes - 1}`);
      assert.ok(equalBytes(bytesOf(got), bytesOf(await local.readBrick(lv.level, p))));
      r.constant ? constant++ : stored++;
    }
  }
  assert.ok(stored > 0 && constant > 0, `${stored} stored and ${constant} constant bricks`);
  t.diagnostic(`requests: 1 to open (index ${f.description.indexBytes} bytes), 1 per stored brick (${stored}), 0 per constant brick (${constant})`);
});

test('http: an index larger than the first request takes exactly one more request', async (t) => {
  const dir = await makeFile(t, 'scanline');
  const { base, log } = await serve(t, dir);
  const f = await BrickFile.open(base + 'v.brick', { initialBytes: 200 });
  assert.equal(log.length, 2);
  assert.equal(log[1].range, `bytes=200-${64 + f.description.indexBytes - 1}`);
});

test('http: readBricks coalesces bricks adjacent on disk into one request per run', async (t) => {
  const dir = await makeFile(t, 'hilbert');
  const { base, log } = await serve(t, dir);
  const f = await BrickFile.open(base + 'v.brick');
  const local = await openBrickFile(join(dir, 'v.brick'));
  t.after(() => local.close());
  // Every brick of the file: the payloads are back to back, so one request.
  const every = f.levels.flatMap((lv) => f.bricks(lv.level));
  let before = log.length;
  const all = await f.readBricks(every.map((r) => [r.level, [r.x, r.y, r.z]]));
  assert.equal(log.length - before, 1, 'the whole payload region in one request');
  for (const [i, r] of every.entries()) {
    assert.ok(equalBytes(bytesOf(all[i]), bytesOf(await local.readBrick(r.level, [r.x, r.y, r.z]))));
  }
  // A box of level 0 (what a renderer pages): as many requests as runs on disk.
  const box = f.bricks(0).filter((r) => r.x <= 2 && r.y >= 1 && r.y <= 3 && r.z <= 1);
  before = log.length;
  const got = await f.readBricks(box.map((r) => ({ level: 0, x: r.x, y: r.y, z: r.z })), { ghosts: false });
  const runs = adjacentRuns(box);
  assert.equal(log.length - before, runs);
  assert.ok(runs < box.filter((r) => !r.constant).length, `${runs} runs for ${box.length} bricks`);
  for (const [i, r] of box.entries()) {
    assert.ok(equalBytes(bytesOf(got[i]), bytesOf(await local.readBrick(0, [r.x, r.y, r.z], { ghosts: false }))));
  }
  // The same brick twice is fetched once; maxGap merges runs with small holes.
  before = log.length;
  await f.readBricks([[0, [0, 0, 0]], [0, [0, 0, 0]]]);
  assert.equal(log.length - before, f.brick(0, [0, 0, 0]).constant ? 0 : 1);
  const gappy = await BrickFile.open(base + 'v.brick', { maxGap: 1 << 20 });
  before = log.length;
  await gappy.readBricks(box.map((r) => [0, [r.x, r.y, r.z]]));
  assert.equal(log.length - before, 1);
  t.diagnostic(`level-0 box of ${box.length} bricks: ${runs} requests (hilbert layout); whole file: 1 request`);
});

test('http: a server that ignores Range, a missing file and a short body are I/O errors', async (t) => {
  const dir = await makeFile(t, 'scanline');
  const refusing = await serve(t, dir, 'ignore-range');
  await assert.rejects(BrickFile.open(refusing.base + 'v.brick'), (e) => e instanceof IoError && e.code === 'io' && /ignored the Range/.test(e.message));
  const ok = await serve(t, dir);
  await assert.rejects(BrickFile.open(ok.base + 'missing.brick'), (e) => e.code === 'io' && /404/.test(e.message));
  const short = await serve(t, dir, 'short');
  await assert.rejects(BrickFile.open(short.base + 'v.brick'), (e) => e.code === 'io');
});

test('http: brick-serve (the project\'s server) serves every brick by range, with CORS for a browser', async (t) => {
  const dir = await makeFile(t, 'hilbert');
  const started = await startBrickServe(t, [join(dir, 'v.brick')]);
  const url = started.datasets[0].file;
  const f = await BrickFile.open(url);
  assert.equal(f.source.stats.requests, 1);
  const local = await openBrickFile(join(dir, 'v.brick'));
  t.after(() => local.close());
  assert.deepEqual(f.description, local.description);
  const every = f.levels.flatMap((lv) => f.bricks(lv.level));
  const all = await f.readBricks(every.map((r) => [r.level, [r.x, r.y, r.z]]));
  assert.equal(f.source.stats.requests, 2, 'the whole payload region in one request');
  for (const [i, r] of every.entries()) {
    assert.ok(equalBytes(bytesOf(all[i]), bytesOf(await local.readBrick(r.level, [r.x, r.y, r.z]))));
  }
  const one = every.find((r) => !r.constant);
  await f.readBrick(one.level, [one.x, one.y, one.z]);
  assert.equal(f.source.stats.requests, 3);
  // What a page on another origin needs to read Content-Range (and so the file size).
  const res = await fetch(url, { headers: { Range: 'bytes=0-63', Origin: 'http://elsewhere.example' } });
  assert.equal(res.status, 206);
  assert.ok(res.headers.get('access-control-allow-origin'));
  assert.match(res.headers.get('access-control-expose-headers') ?? '', /content-range/i);
});
