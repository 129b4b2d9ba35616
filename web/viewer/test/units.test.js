// The viewer's pure parts in Node: the presets equal brick-view's, the transfer
// function's range query, 64-bit integers rounded to float once, the pool's
// eviction policies, the request set, the URL parameters and the camera.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { makeCamera, rayDirection } from '../src/camera.js';
import { BrickPool } from '../src/brick_pool.js';
import { parseParams, parseSize } from '../src/params.js';
import { UNFINISHED, collectRequests } from '../src/request_set.js';
import { PRESETS } from '../src/tf_presets.js';
import { TransferFunction, parseTfSpec } from '../src/transfer_function.js';
import { levelThresholds, selectLevel } from '../src/volume.js';
import { bigIntToFloat32, tableUnits, uploadVoxels } from '../src/voxel_upload.js';
import { run, tools } from './helpers.js';

test('the presets are brick-view --print-tf all, exactly', () => {
  assert.deepEqual(PRESETS, JSON.parse(run(tools.view, ['--print-tf', 'all'])));
});

test('maxAlpha bounds every lookup in the range, and is 0 only where all are transparent', () => {
  const tf = new TransferFunction(parseTfSpec('ct-bone'), 0, 4095, 1, -1024);
  for (const [lo, hi] of [[0, 100], [0, 1200], [1100, 1300], [1174, 1174], [3000, 4095], [-1e9, 1e9]]) {
    let most = 0;
    for (let v = Math.max(lo, -10); v <= Math.min(hi, 5000); v += 0.5) most = Math.max(most, tf.lookup(v)[3]);
    assert.ok(tf.maxAlpha(lo, hi) >= most, `[${lo}, ${hi}]`);
    if (tf.maxAlpha(lo, hi) === 0) assert.equal(most, 0);
  }
  assert.equal(tf.maxAlpha(0, 1100), 0, 'below 150 HU ct-bone is transparent');
  assert.equal(tf.maxAlpha(NaN, NaN), 0);
  assert.throws(() => parseTfSpec('nope'), /unknown transfer function preset/);
  assert.deepEqual(parseTfSpec('domain physical; 0 0 0 0 0; 10 1 1 1 1').points[1], [10, 1, 1, 1, 1]);
});

function exactFloat32(b) {
  if (b === 0n) return 0;
  const neg = b < 0n;
  const m = neg ? -b : b;
  const bits = m.toString(2).length;
  if (bits <= 24) return neg ? -Number(m) : Number(m);
  const shift = BigInt(bits - 24);
  let q = m >> shift;
  const r = m - (q << shift);
  const half = 1n << (shift - 1n);
  if (r > half || (r === half && q & 1n)) q++;
  return (neg ? -1 : 1) * Number(q) * 2 ** Number(shift);
}

test('64-bit integers round to float32 once (static_cast<float>), not twice through double', () => {
  const cases = [0n, 1n, -1n, 2n ** 63n - 1n, -(2n ** 63n), 2n ** 64n - 1n, 16777217n];
  for (let e = 30n; e < 63n; e++) {
    const tie = (1n << e) + (1n << (e - 24n)); // a float32 tie
    for (const d of [-2n, -1n, 1n, 2n]) cases.push(tie + d, -(tie + d));
  }
  for (const c of cases) assert.equal(bigIntToFloat32(c), exactFloat32(c), String(c));
  // A case double rounding gets wrong: 2^60 + 2^36 + 1 is above the tie 2^60 + 2^36.
  assert.notEqual(Math.fround(Number(2n ** 60n + 2n ** 36n + 1n)), exactFloat32(2n ** 60n + 2n ** 36n + 1n));
});

test('uploads: integers up to 16 bits as they are, wider types in table units', () => {
  assert.deepEqual([...uploadVoxels('uint16', new Uint16Array([1, 2, 3, 4]), 2, 1, 0, 1)], [2, 4]);
  const u = uploadVoxels('float64', new Float64Array([NaN, Infinity, -Infinity, 10]), 1, 0, 5, 2);
  assert.ok(Number.isNaN(u[0]));
  assert.deepEqual([...u.slice(1)], [Infinity, -Infinity, 10]);
  assert.deepEqual([...uploadVoxels('int64', new BigInt64Array([2n ** 40n]), 1, 0, 0, 1)], [2 ** 40]);
  assert.equal(tableUnits(Infinity, 0, 0), 0, 'a degenerate range maps every non-NaN value to entry 0');
});

test('frame-aware eviction spares bricks used in the frame; lru takes the least recently used', () => {
  for (const policy of ['frame-aware', 'lru']) {
    const pool = new BrickPool(10, 3, policy);
    pool.commit(pool.plan([0, 1, 2]));
    pool.pin([0]);
    pool.endFrame();
    pool.markUsed([1]); // brick 1 used in this frame, brick 2 not
    const p = pool.plan([3]);
    assert.deepEqual(p.evict, [2], policy);
    pool.commit(p);
    assert.ok(pool.resident(3) && !pool.resident(2));
  }
  const pool = new BrickPool(10, 2, 'frame-aware');
  pool.commit(pool.plan([0, 1]));
  pool.markUsed([0, 1]);
  const p = pool.plan([2, 3, 4]);
  assert.equal(p.load.length, 2, 'bricks of this call are not evicted by it');
  assert.equal(p.deferred, 1);
  assert.deepEqual(p.evict, [1, 0], 'all used in this frame: the most recently loaded first');
});

test('the request set: first misses first, finest level first, bounded, unfinished rays', () => {
  const levelOf = (id) => (id < 100 ? 0 : 1);
  const fb = { first: Uint32Array.from([0, 151, 6, 151]), other: Uint32Array.from([4, 6, 0, 0]), used: Uint32Array.from([9, 0, 0, 0]) };
  const r = collectRequests(fb, levelOf, 16);
  assert.deepEqual(r.ids, [5, 150, 3]);
  assert.ok(r.missed && !r.unfinished);
  assert.deepEqual(r.used, [8]);
  assert.deepEqual(collectRequests(fb, levelOf, 2).ids, [5, 150]);
  const u = collectRequests({ first: Uint32Array.from([UNFINISHED]), other: new Uint32Array(1), used: new Uint32Array(1) }, levelOf, 4);
  assert.ok(u.unfinished && !u.missed && u.ids.length === 0);
});

test('URL parameters use brick-view names and units, and refuse nonsense', () => {
  const s = parseParams('?url=/ct.brick&size=320x200&lod-bias=1.5&pool=64MiB&mode=iso&iso=300&shading');
  assert.equal(s.width, 320);
  assert.equal(s.lodBias, 1.5);
  assert.equal(s.pool, 64 * 2 ** 20);
  assert.equal(s.shading, true);
  assert.equal(parseSize('1GiB'), 2 ** 30);
  for (const bad of ['?size=0x5', '?mode=x', '?pool=lots', '?rate=0', '?range=5,1']) assert.throws(() => parseParams(bad), bad);
});

test('the camera: brick-view\'s orbit, and the level rule', () => {
  const c = makeCamera({ azimuth: 0, elevation: 0, distance: 0, zoom: 1, fov: 30, width: 100, height: 100 }, [0, 0, 0], [2, 2, 2]);
  assert.ok(Math.abs(c.forward[0]) < 1e-12 && Math.abs(c.forward[1] - 1) < 1e-12 && Math.abs(c.forward[2]) < 1e-12);
  const d = rayDirection(c, 50, 50);
  assert.ok(Math.abs(d[1] - 1) < 1e-12);
  const t = levelThresholds([{ factors: [1, 1, 1], spacing: [1, 1, 1] }, { factors: [2, 2, 1], spacing: [2, 2, 1] },
    { factors: [2, 2, 2], spacing: [4, 4, 2] }]);
  assert.deepEqual(t, [0, 2, 4]);
  assert.equal(selectLevel(t, 1.9), 0);
  assert.equal(selectLevel(t, 2), 1);
  assert.equal(selectLevel(t, 100), 2);
});
