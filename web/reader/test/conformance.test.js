// The JavaScript reader against the C++ tools on files the tools write: every codec,
// shuffle on and off, every voxel type with 1–4 components, ghosts 0–4, every layout,
// NaN/Inf/extreme values, a 1-voxel and a 1-slice volume, odd brick shapes, the real MRI,
// quantised (lossy) files and sub-brick statistics. For each file: the description,
// levels and every record equal `brick-inspect --json` / `--bricks --json`; every brick,
// with and without ghosts, equals what brick-inspect extracts, byte for byte.
import assert from 'node:assert/strict';
import { existsSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';
import { openBrickFile } from '../src/node.js';
import { EXIT_CODES } from '../src/errors.js';
import {
  bytesOf,
  convert,
  equalBytes,
  extractBrick,
  extractLevel,
  inspect,
  inspectJson,
  scalarJson,
  scratchDir,
  writeRaw,
} from './helpers.js';

const MRI = '/usr/share/mricron/templates/ch2.nii.gz';

// [label, type, components, dims, brick-convert options]
const SPECS = [
  ['u8-none-g0', 'u8', 1, [23, 19, 13], ['--brick', '8', '--ghost', '0', '--codec', 'none', '--layout', 'scanline']],
  ['i8-lz4-c2', 'i8', 2, [17, 11, 9], ['--brick', '8', '--ghost', '1', '--codec', 'lz4', '--layout', 'morton']],
  ['u16-lz4-shuf', 'u16', 1, [21, 18, 11], ['--brick', '8', '--ghost', '2', '--codec', 'lz4', '--shuffle', 'on']],
  ['i16-lz4hc-noshuf', 'i16', 1, [21, 18, 11], ['--brick', '8', '--ghost', '3', '--codec', 'lz4hc:12', '--shuffle', 'off', '--layout', 'random', '--seed', '42']],
  ['u32-lz4hc-shuf-c3', 'u32', 3, [13, 9, 7], ['--brick', '5,4,3', '--ghost', '4', '--codec', 'lz4hc:4', '--shuffle', 'on']],
  ['i32-zstd-shuf', 'i32', 1, [19, 15, 10], ['--brick', '8', '--ghost', '1', '--codec', 'zstd:19', '--shuffle', 'on', '--layout', 'scanline']],
  ['u64-zstd-noshuf-c2', 'u64', 2, [11, 9, 6], ['--brick', '4', '--ghost', '1', '--codec', 'zstd:-5', '--shuffle', 'off']],
  ['i64-bzip2-shuf', 'i64', 1, [12, 10, 9], ['--brick', '6', '--ghost', '2', '--codec', 'bzip2:9', '--shuffle', 'on', '--layout', 'morton']],
  ['f32-bzip2-noshuf-c4', 'f32', 4, [9, 8, 7], ['--brick', '4', '--ghost', '1', '--codec', 'bzip2:1', '--shuffle', 'off']],
  ['f64-zstd-auto', 'f64', 1, [15, 12, 10], ['--brick', '7', '--ghost', '0', '--codec', 'zstd', '--filter', 'max']],
  ['f32-lz4-auto-g2', 'f32', 1, [20, 17, 12], ['--brick', '8', '--ghost', '2', '--codec', 'lz4', '--spacing', '0.5,0.5,3']],
  ['u16-bzip2-c2-random', 'u16', 2, [14, 13, 9], ['--brick', '6', '--ghost', '1', '--codec', 'bzip2', '--layout', 'random', '--seed', '7']],
  ['f64-none-c3', 'f64', 3, [7, 6, 5], ['--brick', '3', '--ghost', '1', '--codec', 'none']],
  ['one-voxel', 'f32', 1, [1, 1, 1], ['--brick', '4', '--ghost', '2', '--codec', 'zstd']],
  ['one-slice', 'i16', 1, [37, 29, 1], ['--brick', '8', '--ghost', '1', '--codec', 'lz4hc']],
  ['sub-brick-stats', 'u16', 1, [24, 20, 16], ['--brick', '8', '--ghost', '1', '--codec', 'zstd', '--sub-brick-stats', '4,2:0']],
  ['quantize8', 'f32', 1, [18, 16, 12], ['--brick', '8', '--ghost', '1', '--codec', 'zstd', '--quantize', '8']],
  ['quantize16-c2', 'f64', 2, [12, 11, 9], ['--brick', '6', '--ghost', '2', '--codec', 'lz4', '--quantize', '16', '--shuffle', 'on']],
];

const LOSSY = new Set(['quantize8', 'quantize16-c2']);

// The stored box of brick p assembled from the level's voxels by the clamp rule (§7).
function clampedBrick(level, dims, vb, inner, ghost, p) {
  const lo = p.map((v, a) => v * inner[a]);
  const ext = p.map((v, a) => Math.min(lo[a] + inner[a], dims[a]) - lo[a] + 2 * ghost);
  const out = new Uint8Array(ext[0] * ext[1] * ext[2] * vb);
  const clamp = (v, n) => Math.min(Math.max(v, 0), n - 1);
  let at = 0;
  for (let z = 0; z < ext[2]; z++) {
    const sz = clamp(lo[2] - ghost + z, dims[2]);
    for (let y = 0; y < ext[1]; y++) {
      const sy = clamp(lo[1] - ghost + y, dims[1]);
      for (let x = 0; x < ext[0]; x++, at += vb) {
        const sx = clamp(lo[0] - ghost + x, dims[0]);
        const src = ((sz * dims[1] + sy) * dims[0] + sx) * vb;
        out.set(level.subarray(src, src + vb), at);
      }
    }
  }
  return out;
}

function crop(bytes, sd, id, ghost, vb) {
  const out = new Uint8Array(id[0] * id[1] * id[2] * vb);
  let at = 0;
  for (let z = 0; z < id[2]; z++) {
    for (let y = 0; y < id[1]; y++, at += id[0] * vb) {
      const src = (((z + ghost) * sd[1] + (y + ghost)) * sd[0] + ghost) * vb;
      out.set(bytes.subarray(src, src + id[0] * vb), at);
    }
  }
  return out;
}

function checkDescription(f, j) {
  const d = f.description;
  assert.equal(`${d.formatVersion.major}.${d.formatVersion.minor}`, j.format_version);
  assert.deepEqual(d.dims, j.dims);
  assert.equal(d.voxelType, j.voxel_type);
  assert.equal(d.components, j.components);
  assert.deepEqual(d.spacing, j.spacing);
  assert.deepEqual(d.origin, j.origin);
  assert.deepEqual(d.brickInner, j.brick_inner);
  assert.equal(d.ghost, j.ghost);
  assert.equal(d.layout, j.layout);
  assert.equal(d.layoutSeed, BigInt(j.layout_seed));
  assert.equal(d.downsample, j.filter);
  assert.equal(j.codec.split(':')[0], d.codec.name);
  assert.equal(d.fileBytes, j.file_bytes);
  assert.equal(d.bricks, j.bricks);
  assert.equal(f.levels.length, j.levels.length);
  for (const [k, lv] of f.levels.entries()) {
    const jl = j.levels[k];
    assert.deepEqual([lv.dims, lv.factors, lv.spacing, lv.origin, lv.brickGrid, lv.brickCount],
      [jl.dims, jl.factors, jl.spacing, jl.origin, jl.brick_grid, jl.bricks], `level ${k}`);
    const recs = f.bricks(k);
    assert.equal(recs.reduce((s, r) => s + r.storedBytes, 0), jl.stored_bytes);
    assert.equal(recs.filter((r) => r.constant).length, jl.constant_bricks);
  }
  assert.deepEqual(Object.fromEntries(f.metadata), j.metadata);
  if (j.lossy === null) {
    assert.equal(f.lossy, null);
  } else {
    assert.equal(f.lossy.method, j.lossy.method === 'quantize' ? 'quantize' : 'zfp');
    assert.equal(f.lossy.maxAbsError, j.lossy.max_abs_error);
    assert.equal(f.lossy.nominalBound, j.lossy.nominal_bound);
    assert.equal(f.lossy.lossyBricks, j.lossy.lossy_bricks);
    assert.deepEqual(f.lossy.levelMaxAbsError, j.lossy.level_max_abs_error);
    if (f.lossy.method === 'quantize') assert.equal(f.lossy.bits, j.lossy.bits);
  }
}

// A record's min/max against brick-inspect's JSON (64-bit integers exact, floats by
// value and sign of zero, NaN/Inf as the strings "nan", "inf", "-inf").
function sameJsonScalar(mine, json) {
  if (typeof mine === 'bigint') return mine === BigInt(json);
  return Object.is(scalarJson(mine), json);
}

function checkRecords(f, list) {
  const C = f.description.components;
  const all = f.levels.flatMap((lv) => f.bricks(lv.level));
  assert.equal(all.length, list.length);
  for (const [i, r] of all.entries()) {
    const e = list[i];
    const where = `record ${i} (level ${e.level} brick ${e.x},${e.y},${e.z})`;
    assert.deepEqual([r.level, r.x, r.y, r.z, r.offset, r.storedBytes, r.codec, r.shuffle, r.quantize, r.constant],
      [e.level, e.x, e.y, e.z, e.offset, e.stored_bytes, e.codec, e.shuffle, e.quantize, e.constant], where);
    assert.equal(r.checksum, BigInt(e.checksum), where);
    const mins = C === 1 ? [e.min] : e.min;
    const maxs = C === 1 ? [e.max] : e.max;
    for (let c = 0; c < C; c++) {
      assert.ok(sameJsonScalar(r.min[c], mins[c]), `${where} min[${c}]: ${r.min[c]} vs ${mins[c]}`);
      assert.ok(sameJsonScalar(r.max[c], maxs[c]), `${where} max[${c}]: ${r.max[c]} vs ${maxs[c]}`);
    }
  }
}

async function checkBricks(t, f, file, dir, { lossy, sampleAll }) {
  const d = f.description;
  const vb = f.voxelType.size * d.components;
  for (const lv of f.levels) {
    const level = extractLevel(file, lv.level, dir);
    const box = await f.readBox(lv.level, { lo: [0, 0, 0], hi: lv.dims });
    assert.ok(equalBytes(bytesOf(box), level), `level ${lv.level}: readBox equals --extract-level`);
    const recs = f.bricks(lv.level);
    const all = await f.readBricks(recs.map((r) => [lv.level, [r.x, r.y, r.z]]));
    const inner = await f.readBricks(recs.map((r) => ({ level: lv.level, x: r.x, y: r.y, z: r.z })), { ghosts: false });
    const sample = sampleAll || recs.length <= 12
      ? recs
      : [0, 1, Math.floor(recs.length / 3), Math.floor(recs.length / 2), recs.length - 2, recs.length - 1].map((i) => recs[i]);
    for (const [i, r] of recs.entries()) {
      const p = [r.x, r.y, r.z];
      const where = `level ${lv.level} brick (${p})`;
      const one = await f.readBrick(lv.level, p);
      assert.ok(one instanceof f.voxelType.Array, `${where}: a ${f.voxelType.Array.name}`);
      assert.ok(equalBytes(bytesOf(one), bytesOf(all[i])), `${where}: readBricks equals readBrick`);
      const sd = f.brickDims(lv.level, p);
      const id = f.brickDims(lv.level, p, { ghosts: false });
      assert.equal(one.length, sd[0] * sd[1] * sd[2] * d.components);
      assert.ok(equalBytes(bytesOf(inner[i]), crop(bytesOf(one), sd, id, d.ghost, vb)), `${where}: ghosts cropped`);
      if (!lossy) {
        // Lossless: every stored box is the level's voxels, clamped at the border.
        const want = clampedBrick(level, lv.dims, vb, d.brickInner, d.ghost, p);
        assert.ok(equalBytes(bytesOf(one), want), `${where}: equals the clamped level voxels`);
      }
    }
    for (const r of sample) {
      const p = [r.x, r.y, r.z];
      const mine = await f.readBrick(lv.level, p);
      assert.ok(equalBytes(bytesOf(mine), extractBrick(file, lv.level, p, dir)), `level ${lv.level} brick (${p}) vs --extract-brick`);
    }
    for (let c = 0; c < d.components; c++) {
      const h = f.histogram(lv.level, c);
      assert.equal(h.counts.reduce((s, n) => s + n, 0) + h.nanCount, lv.dims[0] * lv.dims[1] * lv.dims[2]);
    }
  }
}

for (const [label, type, components, dims, options] of SPECS) {
  test(`conformance: ${label} (${type} x${components}, ${dims.join('x')}, ${options.join(' ')})`, async (t) => {
    const dir = scratchDir(t, label);
    const raw = join(dir, 'in.raw');
    const file = join(dir, `${label}.brick`);
    writeRaw(raw, type, components, dims, { seed: label.length * 31 + components, specials: !LOSSY.has(label) });
    convert([raw, '--dims', dims.join(','), '--type', type, '--components', String(components), '-o', file, ...options]);
    const f = await openBrickFile(file);
    t.after(() => f.close());
    checkDescription(f, inspectJson([file, '--json']));
    checkRecords(f, inspectJson([file, '--bricks', '--json']));
    await checkBricks(t, f, file, dir, { lossy: LOSSY.has(label), sampleAll: LOSSY.has(label) });
    if (label === 'sub-brick-stats') {
      assert.equal(f.subBrickStats.length, 2);
      for (const table of f.subBrickStats) {
        const list = inspectJson([file, '--rebrick', `${table.inner[0]},${table.ghost}`, '--bricks', '--json']);
        for (const e of list) {
          assert.equal(e.exact, true);
          const { min, max } = table.record(e.level, [e.x, e.y, e.z]);
          assert.deepEqual([min[0], max[0]], [e.min, e.max], `small brick ${e.level}:${e.x},${e.y},${e.z}`);
        }
      }
    }
    if (LOSSY.has(label)) assert.ok(f.lossy.lossyBricks > 0 && f.bricks(0).some((r) => r.quantize > 0));
  });
}

test('conformance: the real MRI (Colin27, ch2.nii.gz) with bzip2 and with lz4', async (t) => {
  assert.ok(existsSync(MRI), `${MRI} (Debian mricron-data) is missing: run scripts/setup.sh`);
  const dir = scratchDir(t, 'mri');
  for (const codec of ['bzip2', 'lz4']) {
    const file = join(dir, `ch2-${codec}.brick`);
    convert([MRI, '-o', file, '--codec', codec, '--brick', '32', '--ghost', '1']);
    const f = await openBrickFile(file);
    t.after(() => f.close());
    checkDescription(f, inspectJson([file, '--json']));
    checkRecords(f, inspectJson([file, '--bricks', '--json']));
    await checkBricks(t, f, file, dir, { lossy: false, sampleAll: false });
  }
});

test('conformance: a zfp (lossy) file opens; zfp bricks are refused as unsupported, exact bricks read', async (t) => {
  const dir = scratchDir(t, 'zfp');
  const raw = join(dir, 'in.raw');
  const file = join(dir, 'zfp.brick');
  const dims = [20, 16, 12];
  writeRaw(raw, 'f32', 1, dims, { seed: 5, specials: true });
  convert([raw, '--dims', dims.join(','), '--type', 'f32', '-o', file, '--brick', '8', '--codec', 'zfp:accuracy=0.01']);
  const f = await openBrickFile(file);
  t.after(() => f.close());
  checkDescription(f, inspectJson([file, '--json']));
  checkRecords(f, inspectJson([file, '--bricks', '--json']));
  let zfp = 0;
  let exact = 0;
  for (const lv of f.levels) {
    for (const r of f.bricks(lv.level)) {
      const p = [r.x, r.y, r.z];
      if (r.codec === 'zfp') {
        zfp++;
        await assert.rejects(f.readBrick(lv.level, p), (e) => e.code === 'unsupported' && /zfp/.test(e.message));
      } else {
        exact++;
        assert.ok(equalBytes(bytesOf(await f.readBrick(lv.level, p)), extractBrick(file, lv.level, p, dir)));
      }
    }
  }
  assert.ok(zfp > 0 && exact > 0, `${zfp} zfp and ${exact} exact bricks`);
});

test('conformance: a level or brick that does not exist is an invalid argument, as in brick-inspect', async (t) => {
  const dir = scratchDir(t, 'args');
  const raw = join(dir, 'in.raw');
  const file = join(dir, 'a.brick');
  writeRaw(raw, 'u8', 1, [10, 9, 8]);
  convert([raw, '--dims', '10,9,8', '--type', 'u8', '-o', file, '--brick', '4']);
  const f = await openBrickFile(file);
  t.after(() => f.close());
  for (const [k, p] of [[f.levels.length, [0, 0, 0]], [0, [3, 0, 0]], [0, [0, 0, -1]]]) {
    await assert.rejects(f.readBrick(k, p), (e) => e.code === 'invalid-argument', `${k} ${p}`);
    if (p[2] >= 0) {
      const r = inspect([file, '--extract-brick', `${k},${p}`, '-o', join(dir, 'x.raw'), '--quiet']);
      assert.equal(r.status, EXIT_CODES['invalid-argument'], r.stderr);
    }
  }
  await assert.rejects(f.readBox(0, { lo: [0, 0, 0], hi: [11, 1, 1] }), (e) => e.code === 'invalid-argument');
  assert.throws(() => f.histogram(0, 1), (e) => e.code === 'invalid-argument');
});
