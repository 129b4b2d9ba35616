// The pieces on their own, with the spec's test vectors: XXH3-64, the histogram key and
// bins (§9.3), byte unshuffle (§8.1), dequantisation rounding (§8.6), the zstd frame
// walk (RFC 8878) and the request planner.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { binValueRange, BrickFile, memorySource, planRuns, xxh3 } from '../src/index.js';
import { unshuffle } from '../src/codecs/shuffle.js';
import { dequantize } from '../src/codecs/quantize.js';
import { walkZstdFrame } from '../src/codecs/zstd_frame.js';
import { VOXEL_TYPES } from '../src/format.js';

test('XXH3-64 test vectors of spec §1', async () => {
  assert.equal(await xxh3(new Uint8Array(0)), 0x2d06800538d394c2n);
  assert.equal(await xxh3(new TextEncoder().encode('BRICKFMT')), 0x1922727c4b3ff7f1n);
});

test('histogram bins: the value ranges of the spec §9.3 vectors', () => {
  assert.deepEqual(binValueRange('float32', 0x8000)[0], 0); // +0.0 -> bin 0x8000
  assert.ok(Object.is(binValueRange('float32', 0x7fff)[1], -0)); // -0.0 -> bin 0x7FFF
  assert.equal(binValueRange('float32', 0xbf80)[0], 1); // 1.0 -> bin 0xBF80
  assert.equal(binValueRange('float32', 0x407f)[1], -1); // -1.0 -> bin 0x407F (its top)
  assert.deepEqual(binValueRange('int16', 0x7fff), [-1, -1]);
  assert.deepEqual(binValueRange('int8', 0), [-128, -128]);
  assert.deepEqual(binValueRange('uint8', 200), [200, 200]);
  assert.deepEqual(binValueRange('int64', 0), [-(2n ** 63n), -(2n ** 63n) + 2n ** 48n - 1n]);
  assert.ok(Number.isNaN(binValueRange('float64', 0xffff)[1]));
});

test('unshuffle inverts the spec §8.1 shuffle, trailing bytes verbatim', () => {
  const input = Uint8Array.from({ length: 23 }, (_, i) => i * 7);
  for (const s of [1, 2, 4, 8]) {
    const m = Math.floor(input.length / s);
    const shuffled = new Uint8Array(input.length);
    for (let b = 0; b < s; b++) for (let i = 0; i < m; i++) shuffled[b * m + i] = input[i * s + b];
    shuffled.set(input.subarray(m * s), m * s);
    assert.deepEqual(unshuffle(shuffled, s), input);
  }
});

test('dequantise: product and sum rounded in binary64, then to float32; bad scale is corrupt', () => {
  const f32 = VOXEL_TYPES[8];
  const payload = new Uint8Array(16 + 3);
  const v = new DataView(payload.buffer);
  v.setFloat64(0, 0.1, true);
  v.setFloat64(8, 1 / 3, true);
  payload.set([0, 255, 7], 16);
  const out = new Float32Array(dequantize(f32, 1, 3, 8, payload).buffer);
  assert.deepEqual([...out], [0.1, 0.1 + 255 * (1 / 3), 0.1 + 7 * (1 / 3)].map(Math.fround));
  v.setFloat64(8, -1, true);
  assert.throws(() => dequantize(f32, 1, 3, 8, payload), (e) => e.code === 'corrupt');
  v.setFloat64(8, NaN, true);
  assert.throws(() => dequantize(f32, 1, 3, 8, payload), (e) => e.code === 'corrupt');
});

test('zstd frame walk: header fields, block sizes, checksum, and what is not one frame', () => {
  // Single segment, 1-byte content size 5, one raw last block "hello".
  const raw = Uint8Array.of(0x28, 0xb5, 0x2f, 0xfd, 0x20, 5, (5 << 3) | 1, 0, 0, ...new TextEncoder().encode('hello'));
  assert.deepEqual(walkZstdFrame(raw), { frameBytes: raw.length, contentSize: 5, windowSize: 5, maxOutput: 5 });
  // No content size, window descriptor 0 (1 KiB), an RLE block of 300 then a checksum.
  const rle = Uint8Array.of(0x28, 0xb5, 0x2f, 0xfd, 0x04, 0x00, (300 << 3) | (1 << 1) | 1, (300 << 3) >> 8, 0, 0x41, 1, 2, 3, 4);
  assert.deepEqual(walkZstdFrame(rle), { frameBytes: rle.length, contentSize: null, windowSize: 1024, maxOutput: 300 });
  assert.throws(() => walkZstdFrame(rle.subarray(0, rle.length - 1)), /not exactly one/);
  assert.throws(() => walkZstdFrame(Uint8Array.of(0x50, 0x2a, 0x4d, 0x18, 0, 0, 0, 0)), /not a valid zstd frame/);
  const reserved = raw.slice();
  reserved[4] |= 8;
  assert.throws(() => walkZstdFrame(reserved), /not a valid/);
  const badType = raw.slice();
  badType[6] |= 6; // block type 3 (reserved)
  assert.throws(() => walkZstdFrame(badType), /not exactly one/);
});

test('planRuns: adjacent payloads merge, gaps split unless maxGap allows, maxRunBytes caps', () => {
  const items = [{ offset: 100, length: 10 }, { offset: 0, length: 50 }, { offset: 50, length: 50 }, { offset: 120, length: 5 }];
  assert.deepEqual(planRuns(items).map((r) => [r.offset, r.length, r.items.length]), [[0, 110, 3], [120, 5, 1]]);
  assert.deepEqual(planRuns(items, { maxGap: 10 }).map((r) => [r.offset, r.length]), [[0, 125]]);
  assert.deepEqual(planRuns(items, { maxRunBytes: 60 }).map((r) => [r.offset, r.length]), [[0, 50], [50, 60], [120, 5]]);
});

test('open: sources shorter than a superblock, and things that are not sources', async () => {
  await assert.rejects(BrickFile.open(new Uint8Array(10), { name: 'tiny' }), (e) => e.code === 'corrupt' && /tiny: 10 bytes/.test(e.message));
  await assert.rejects(BrickFile.open(memorySource(new Uint8Array(0))), (e) => e.code === 'corrupt');
  await assert.rejects(BrickFile.open(42), TypeError);
});
