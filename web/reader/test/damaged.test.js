// Damaged and crafted files: the JavaScript reader must give the same error class as the
// C++ reader on every one — at open (brick-inspect --verify's exit code) and per brick
// (--verify's problem list, and --extract-brick's exit code for each failing brick).
// Crafted payloads are moved to the end of the file with their checksums recomputed, so
// they reach the codecs.
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { after, test } from 'node:test';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { xxh3 } from '../src/index.js';
import { EXIT_CODES } from '../src/errors.js';
import { openBrickFile } from '../src/node.js';
import { bytesOf, convert, equalBytes, extractBrick, inspect, parseJsonExact, scratchDir, writeRaw } from './helpers.js';

// Where the spec puts things (§3, §4): the index at 64, a 128-byte header, 128-byte level
// entries, then records of 32 + 16·C bytes.
function layoutOf(bytes) {
  const v = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const levels = v.getUint32(64 + 4, true);
  const C = bytes[64 + 93];
  const rb = 32 + 16 * C;
  const count = Number(v.getBigUint64(64 + 112, true));
  const recordsAt = 64 + 128 + 128 * levels;
  const records = Array.from({ length: count }, (_, i) => {
    const at = recordsAt + i * rb;
    return {
      at,
      offset: Number(v.getBigUint64(at, true)),
      stored: Number(v.getBigUint64(at + 8, true)),
      codec: bytes[at + 24],
      filters: bytes[at + 26],
      flags: bytes[at + 27],
    };
  });
  const grids = Array.from({ length: levels }, (_, k) => {
    const at = 64 + 128 + 128 * k;
    return { grid: [0, 1, 2].map((a) => Number(v.getBigUint64(at + 96 + 8 * a, true))), first: Number(v.getBigUint64(at + 120, true)) };
  });
  records.forEach((r, i) => {
    let k = 0;
    while (k + 1 < levels && i >= grids[k + 1].first) k++;
    const g = grids[k].grid;
    const local = i - grids[k].first;
    r.key = `${k}:${local % g[0]},${Math.floor(local / g[0]) % g[1]},${Math.floor(local / g[0] / g[1])}`;
  });
  return { v, levels, C, rb, records, indexBytes: Number(v.getBigUint64(24, true)), recordsAt };
}

// Recomputes the index checksum and then the superblock checksum after an edit.
async function reseal(bytes) {
  const v = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const indexBytes = Number(v.getBigUint64(24, true));
  v.setBigUint64(32, await xxh3(bytes.subarray(64, 64 + indexBytes)), true);
  v.setBigUint64(56, await xxh3(bytes.subarray(0, 56)), true);
  return bytes;
}

// Gives record `r` the new stored bytes `payload`, appended at the end of the file.
async function relocate(bytes, r, payload, { codec } = {}) {
  const out = new Uint8Array(bytes.length + payload.length);
  out.set(bytes);
  out.set(payload, bytes.length);
  const v = new DataView(out.buffer);
  v.setBigUint64(r.at, BigInt(bytes.length), true);
  v.setBigUint64(r.at + 8, BigInt(payload.length), true);
  v.setBigUint64(r.at + 16, await xxh3(payload), true);
  if (codec !== undefined) out[r.at + 24] = codec;
  v.setBigUint64(48, BigInt(out.length), true);
  return reseal(out);
}

const stored = (L, pred = () => true) => L.records.filter((r) => !(r.flags & 1) && pred(r));
const payloadOf = (bytes, r) => bytes.slice(r.offset, r.offset + r.stored);

async function jsOutcome(path) {
  let f;
  try {
    f = await openBrickFile(path);
  } catch (e) {
    if (!e.code) throw e;
    return { stage: 'open', code: e.code, message: e.message };
  }
  const failures = [];
  const data = new Map();
  try {
    for (const lv of f.levels) {
      for (const r of f.bricks(lv.level)) {
        const p = [r.x, r.y, r.z];
        try {
          data.set(`${lv.level}:${p}`, await f.readBrick(lv.level, p));
        } catch (e) {
          if (!e.code) throw e;
          failures.push({ level: lv.level, p, code: e.code, message: e.message });
        }
      }
    }
  } finally {
    await f.close();
  }
  return { stage: failures.length ? 'read' : 'ok', failures, data };
}

// Runs both readers on `path` and checks that they agree; returns the JS outcome. The
// bricks named in `decoded` ("level:x,y,z") must also decode to the same voxels.
// `sameLibrary: false` is for corruption inside a zstd block: whether a decoder notices
// it is up to the zstd version (see the flip test), so there both readers need only
// agree on the bricks that both decode.
async function compare(path, dir, decoded = [], { sameLibrary = true } = {}) {
  const js = await jsOutcome(path);
  const cpp = inspect([path, '--verify', '--json', '--quiet', '--threads', '1']);
  if (js.stage === 'open') {
    assert.equal(cpp.status, EXIT_CODES[js.code], `open: JS ${js.code} (${js.message}) vs C++ exit ${cpp.status}: ${cpp.stderr}`);
    assert.equal(cpp.stdout.length, 0, 'C++ failed at open too');
    return js;
  }
  assert.ok(cpp.status === 0 || cpp.status === 4, `C++ opened it too (exit ${cpp.status}: ${cpp.stderr})`);
  const report = parseJsonExact(cpp.stdout.toString());
  if (sameLibrary) {
    assert.equal(report.problems.length, js.failures.length,
      `bricks failing: JS ${JSON.stringify(js.failures)} vs C++ ${JSON.stringify(report.problems)}`);
    for (const fail of js.failures) {
      const r = inspect([path, '--extract-brick', `${fail.level},${fail.p}`, '-o', join(dir, 'x.raw'), '--quiet']);
      assert.equal(r.status, EXIT_CODES[fail.code], `level ${fail.level} brick (${fail.p}): JS ${fail.code} (${fail.message}) vs C++ exit ${r.status}: ${r.stderr}`);
    }
  } else {
    assert.ok(js.failures.every((f) => f.code === 'corrupt'), JSON.stringify(js.failures));
  }
  // Crafted payloads that both readers decode must decode to the same voxels.
  for (const key of decoded) {
    if (!js.data.has(key)) continue;
    const [k, p] = key.split(':');
    const q = p.split(',').map(Number);
    if (!sameLibrary && inspect([path, '--extract-brick', `${k},${p}`, '-o', join(dir, 'x.raw'), '--quiet']).status !== 0) continue;
    assert.ok(equalBytes(bytesOf(js.data.get(key)), extractBrick(path, Number(k), q, dir)), `brick ${key}`);
  }
  return js;
}

// One base file per codec, converted once for all cases.
const baseDir = mkdtempSync(join(tmpdir(), 'brickjs-damaged-base-'));
after(() => rmSync(baseDir, { recursive: true, force: true }));
const bases = new Map();
function base(codec) {
  if (!bases.has(codec)) {
    const dims = [26, 20, 14];
    const raw = join(baseDir, `${codec}.raw`);
    writeRaw(raw, 'u16', 1, dims, { seed: 11, specials: false });
    const file = join(baseDir, `${codec}.brick`);
    convert([raw, '--dims', dims.join(','), '--type', 'u16', '-o', file, '--brick', '8', '--ghost', '1', '--codec', codec]);
    bases.set(codec, new Uint8Array(readFileSync(file)));
  }
  return bases.get(codec).slice();
}

// [name, base file, damage(bytes, layout) -> bytes, expected "stage:class"]
const CASES = [
  ['bad magic', 'zstd', (b) => ((b[0] ^= 0xff), b), 'open:corrupt'],
  ['unknown major version', 'zstd', (b) => ((b[8] = 2), b), 'open:unsupported'],
  ['superblock checksum', 'zstd', (b) => ((b[57] ^= 1), b), 'open:corrupt'],
  ['reserved superblock flags', 'zstd', async (b) => ((b[12] = 1), reseal(b)), 'open:corrupt'],
  ['truncated by one byte', 'zstd', (b) => b.slice(0, b.length - 1), 'open:corrupt'],
  ['truncated payload region', 'zstd', (b, L) => b.slice(0, L.records.find((r) => r.stored).offset + 3), 'open:corrupt'],
  ['one byte appended', 'zstd', (b) => Uint8Array.of(...b, 0), 'open:corrupt'],
  ['index checksum', 'zstd', (b) => ((b[64 + 200] ^= 4), b), 'open:corrupt'],
  ['index header reserved byte', 'zstd', async (b) => ((b[64 + 99] = 1), reseal(b)), 'open:corrupt'],
  ['unknown header codec in a 1.2 file', 'zstd', async (b) => ((b[64 + 97] = 9), reseal(b)), 'open:corrupt'],
  ['unknown header codec in a 1.3 file', 'zstd', async (b) => ((b[64 + 97] = 9), (b[10] = 3), reseal(b)), 'open:unsupported'],
  ['unknown record codec in a 1.3 file', 'zstd', async (b, L) => ((b[stored(L)[0].at + 24] = 6), (b[10] = 3), reseal(b)), 'open:unsupported'],
  ['unknown filter bit in a 1.2 file', 'zstd', async (b, L) => ((b[stored(L)[0].at + 26] |= 8), reseal(b)), 'open:corrupt'],
  ['unknown filter bit in a 1.3 file', 'zstd', async (b, L) => ((b[stored(L)[0].at + 26] |= 8), (b[10] = 3), reseal(b)), 'open:unsupported'],
  ['quantisation bit on an integer file', 'zstd', async (b, L) => ((b[stored(L)[0].at + 26] |= 2), reseal(b)), 'open:corrupt'],
  ['level factor not a power of two', 'zstd', async (b, L) => (L.v.setBigUint64(64 + 128 + 128 + 24, 3n, true), reseal(b)), 'open:corrupt'],
  ['record offset past the end', 'zstd', async (b, L) => (L.v.setBigUint64(stored(L)[0].at, BigInt(b.length + 10), true), reseal(b)), 'open:corrupt'],
  ['record offset below the payload region', 'zstd', async (b, L) => (L.v.setBigUint64(stored(L)[0].at, 100n, true), reseal(b)), 'open:corrupt'],
  ['stored length past the end', 'zstd', async (b, L) => (L.v.setBigUint64(stored(L)[0].at + 8, 1n << 40n, true), reseal(b)), 'open:corrupt'],
  ['wrong stored length of a compressed brick', 'zstd', async (b, L) => { const r = stored(L)[1]; L.v.setBigUint64(r.at + 8, BigInt(r.stored - 1), true); return reseal(b); }, 'read:corrupt'],
  ['wrong stored length of a raw brick', 'none', async (b, L) => { const r = stored(L)[1]; L.v.setBigUint64(r.at + 8, BigInt(r.stored - 2), true); return reseal(b); }, 'open:corrupt'],
  ['constant flag on a stored brick', 'zstd', async (b, L) => ((b[stored(L)[0].at + 27] |= 1), reseal(b)), 'open:corrupt'],
  ['metadata entry count too large', 'zstd', async (b, L) => {
    // The metadata count follows the histograms; find it by walking them (§4.4).
    let at = L.recordsAt + L.records.length * L.rb;
    for (let i = 0; i < L.levels; i++) at += 16 + 8 * L.v.getUint32(at + 4, true);
    L.v.setUint32(at, 0x7fffffff, true);
    return reseal(b);
  }, 'open:corrupt'],
  ['extension section count too large', 'zstd', async (b, L) => (L.v.setUint32(64 + L.indexBytes - 4, 5, true), reseal(b)), 'open:corrupt'],
  ['payload byte flipped', 'zstd', (b, L) => ((b[stored(L)[2].offset + 5] ^= 0x10), b), 'read:corrupt'],
  ['payload byte flipped (bzip2)', 'bzip2', (b, L) => ((b[stored(L)[0].offset + 12] ^= 0x10), b), 'read:corrupt'],
  ['zstd: a second frame after the first', 'zstd', (b, L) => { const r = stored(L)[0]; const p = payloadOf(b, r); return relocate(b, r, Uint8Array.of(...p, ...p)); }, 'read:corrupt'],
  ['zstd: a skippable frame after the frame', 'zstd', (b, L) => { const r = stored(L)[0]; return relocate(b, r, Uint8Array.of(...payloadOf(b, r), 0x50, 0x2a, 0x4d, 0x18, 2, 0, 0, 0, 9, 9)); }, 'read:corrupt'],
  ['zstd: frame cut short', 'zstd', (b, L) => { const r = stored(L)[0]; return relocate(b, r, payloadOf(b, r).slice(0, r.stored - 2)); }, 'read:corrupt'],
  ['zstd: a corrupt block, checksum recomputed', 'zstd', (b, L) => { const r = stored(L)[0]; const p = payloadOf(b, r); p[Math.floor(p.length / 2)] ^= 0xff; return relocate(b, r, p); }, 'read:*'],
  ['bzip2: a trailing byte', 'bzip2', (b, L) => { const r = stored(L)[0]; return relocate(b, r, Uint8Array.of(...payloadOf(b, r), 0)); }, 'read:corrupt'],
  ['bzip2: a second stream', 'bzip2', (b, L) => { const r = stored(L)[0]; const p = payloadOf(b, r); return relocate(b, r, Uint8Array.of(...p, ...p)); }, 'read:corrupt'],
  ['bzip2: stream cut short', 'bzip2', (b, L) => { const r = stored(L)[0]; return relocate(b, r, payloadOf(b, r).slice(0, r.stored - 1)); }, 'read:corrupt'],
  ['bzip2: a corrupt block, checksum recomputed', 'bzip2', (b, L) => { const r = stored(L)[0]; const p = payloadOf(b, r); p[Math.floor(p.length / 2)] ^= 0xff; return relocate(b, r, p); }, 'read:corrupt'],
  ['lz4: block cut short', 'lz4', (b, L) => { const r = stored(L)[0]; return relocate(b, r, payloadOf(b, r).slice(0, r.stored - 1)); }, 'read:corrupt'],
  ['lz4: a trailing byte', 'lz4', (b, L) => { const r = stored(L)[0]; return relocate(b, r, Uint8Array.of(...payloadOf(b, r), 0)); }, 'read:*'],
  ['lz4: a raw brick declared lz4', 'none', (b, L) => { const r = stored(L)[0]; return relocate(b, r, payloadOf(b, r).slice(0, 900), { codec: 1 }); }, 'read:*'],
];

for (const [name, codec, damage, expected] of CASES) {
  test(`damaged: ${name} -> ${expected}`, async (t) => {
    const dir = scratchDir(t, 'damaged');
    const bytes = base(codec);
    const L = layoutOf(bytes);
    const out = await damage(bytes, L);
    const path = join(dir, 'damaged.brick');
    writeFileSync(path, out);
    const js = await compare(path, dir, stored(L).slice(0, 2).map((r) => r.key), { sameLibrary: !name.includes('zstd: a corrupt block') });
    const [stage, cls] = expected.split(':');
    assert.equal(js.stage === 'ok' ? 'read' : js.stage, stage, `stage: ${js.stage}`);
    if (stage === 'open') assert.equal(js.code, cls, js.message);
    if (stage === 'read' && cls !== '*') {
      assert.ok(js.failures.length > 0 && js.failures.every((f) => f.code === cls), JSON.stringify(js.failures));
    }
  });
}

// liblz4 decodes the same in both readers, so a flipped byte gives the same result in both.
// zstd streams without a content checksum do not promise to notice damage, and libzstd
// versions differ: Debian's 1.5.4 (the C++ tools) decodes these five flips to other
// bytes, numcodecs' WebAssembly libzstd rejects them ("Data corruption detected").
test('damaged: flipped bytes inside lz4 and zstd blocks (checksums recomputed)', async (t) => {
  const dir = scratchDir(t, 'flips');
  for (const codec of ['lz4', 'zstd', 'lz4hc']) {
    const bytes = base(codec);
    const r = stored(layoutOf(bytes))[0];
    const outcomes = [];
    for (const where of [0.1, 0.3, 0.5, 0.7, 0.95]) {
      const p = payloadOf(bytes, r);
      p[Math.floor(p.length * where)] ^= 0x5a;
      const path = join(dir, `flip-${codec}.brick`);
      writeFileSync(path, await relocate(bytes, r, p));
      outcomes.push((await compare(path, dir, [r.key], { sameLibrary: codec !== 'zstd' })).stage);
    }
    t.diagnostic(`${codec}: ${outcomes.join(' ')}`);
  }
});

test('damaged: a missing file and a directory are I/O errors in both readers', async (t) => {
  const dir = scratchDir(t, 'io');
  for (const path of [join(dir, 'missing.brick'), dir]) {
    const js = await jsOutcome(path).catch((e) => ({ stage: 'open', code: e.code, message: e.message }));
    assert.equal(js.code, 'io', js.message);
    assert.equal(inspect([path, '--verify', '--quiet']).status, EXIT_CODES.io);
  }
});
