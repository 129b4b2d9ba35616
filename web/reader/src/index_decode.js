// The index (spec §4) and the checks a reader must make at open (§13.3 I1 … X3), in the
// order of the reference reader (libbrickfmt/src/format/index_codec.cpp), so that a
// damaged file gives the same error class and message here as in the C++ tools.
import { ByteReader } from './bytes.js';
import { CorruptError, UnsupportedError } from './errors.js';
import {
  CODEC_NAMES,
  CODEC_ZFP,
  FILTER_NAMES,
  FILTER_QUANTIZE16,
  FILTER_QUANTIZE8,
  FLAG_CONSTANT,
  FORMAT_MAJOR,
  FORMAT_MINOR,
  KNOWN_FILTERS,
  LAYOUT_NAMES,
  LEVEL_ENTRY_BYTES,
  LOSSY_METHODS,
  MAX_AXIS_EXTENT,
  MAX_BRICK_INNER,
  MAX_BRICK_VOXELS,
  MAX_GHOST,
  MAX_KEY_BYTES,
  MAX_LEVELS,
  MAX_VALUE_BYTES,
  MAX_VOXELS,
  SECTION_LOSSY,
  SECTION_SUB_BRICK_STATS,
  VOXEL_TYPES,
  histogramBinCount,
} from './format.js';
import { brickStoredDims, ceilDiv, product } from './geometry.js';
import { xxh3 } from './codecs/checksum.js';

const at = (pos) => ` (index byte ${pos})`;
const AXES = ['x', 'y', 'z'];
const utf8 = new TextDecoder('utf-8');

// An ID or bit this reader does not know: a newer minor's feature in a file of a newer
// minor (spec §1: rejected as unsupported), damage in any other file.
function unknownFeature(minor, what) {
  if (minor > FORMAT_MINOR) {
    return new UnsupportedError(
      `${what}: not known to this reader of format ${FORMAT_MAJOR}.${FORMAT_MINOR} ` +
        `(the file is ${FORMAT_MAJOR}.${minor}, written with a newer feature)`,
    );
  }
  return new CorruptError(what);
}

function brickName(level, grid, local) {
  const x = local % grid[0];
  const y = Math.floor(local / grid[0]) % grid[1];
  const z = Math.floor(local / grid[0] / grid[1]);
  return `level ${level} brick (${x},${y},${z})`;
}

// The bytes a brick's codec decodes to (§4.3 `F`): the raw stored box, or for a
// quantised brick its offset/scale table and codes.
export function quantizeBits(filters) {
  if (filters & FILTER_QUANTIZE8) return 8;
  if (filters & FILTER_QUANTIZE16) return 16;
  return 0;
}

export function codecOutputBytes(type, components, storedDims, filters) {
  const voxels = product(storedDims);
  const bits = quantizeBits(filters);
  return bits ? 16 * components + voxels * components * (bits / 8) : voxels * components * type.size;
}

// The loosest worst-case expansion among the codecs (§4.3).
export function maxStoredBytes(raw) {
  return raw + Math.floor(raw / 100) + 1024;
}

function decodeHeader(r, d) {
  const magic = r.take(4);
  if (magic[0] !== 0x42 || magic[1] !== 0x49 || magic[2] !== 0x44 || magic[3] !== 0x58) {
    throw new CorruptError('index does not start with "BIDX"' + at(0));
  }
  const levelCount = r.u32();
  const dims = [r.u64(), r.u64(), r.u64()];
  const spacing = [r.f64(), r.f64(), r.f64()];
  const origin = [r.f64(), r.f64(), r.f64()];
  const brickInner = [r.u32(), r.u32(), r.u32()];
  const type = r.u8();
  const components = r.u8();
  const ghost = r.u8();
  const layout = r.u8();
  const filter = r.u8();
  const codec = r.u8();
  const codecLevel = r.i8();
  const reserved8 = r.u8();
  const recBytes = r.u32();
  const layoutSeed = r.u64();
  const recordCount = r.u64();
  const reserved64 = r.u64();
  if (type >= VOXEL_TYPES.length) throw new CorruptError(`unknown voxel type id ${type}` + at(92));
  if (components < 1 || components > 4) throw new CorruptError(`components must be 1..4, got ${components}` + at(93));
  if (layout > 3) throw new CorruptError(`unknown layout id ${layout}` + at(95));
  if (filter > 5) throw new CorruptError(`unknown downsampling filter id ${filter}` + at(96));
  if (codec >= CODEC_NAMES.length) throw unknownFeature(d.versionMinor, `unknown codec id ${codec}` + at(97));
  if (reserved8 !== 0 || reserved64 !== 0n) throw new CorruptError('reserved index header bytes are not zero');
  if (recBytes !== 32 + 16 * components) {
    throw new CorruptError(
      `brick record size ${recBytes} does not match ${32 + 16 * components} for ${components} components` + at(100),
    );
  }
  for (let a = 0; a < 3; a++) {
    if (dims[a] === 0n || dims[a] > MAX_AXIS_EXTENT) {
      throw new CorruptError(`index header: volume extent along ${AXES[a]} is ${dims[a]}; it must be 1..${MAX_AXIS_EXTENT}`);
    }
    if (!(spacing[a] > 0) || !Number.isFinite(spacing[a])) {
      throw new CorruptError(`index header: spacing along ${AXES[a]} must be positive and finite, got ${spacing[a]}`);
    }
    if (!Number.isFinite(origin[a])) throw new CorruptError(`index header: origin along ${AXES[a]} must be finite`);
  }
  if (dims[0] * dims[1] * dims[2] > MAX_VOXELS) throw new CorruptError('index header: volume has more than 2^52 voxels');
  for (let a = 0; a < 3; a++) {
    if (brickInner[a] === 0 || brickInner[a] > MAX_BRICK_INNER) {
      throw new CorruptError(`index header: brick inner size must be 1..${MAX_BRICK_INNER} per axis, got ${brickInner[a]}`);
    }
  }
  if (ghost > MAX_GHOST) throw new CorruptError(`index header: ghost width must be 0..${MAX_GHOST}, got ${ghost}`);
  const storedVoxels = (brickInner[0] + 2 * ghost) * (brickInner[1] + 2 * ghost) * (brickInner[2] + 2 * ghost);
  if (storedVoxels > MAX_BRICK_VOXELS) {
    throw new CorruptError(
      `index header: a brick with its ghost shell holds ${storedVoxels} voxels; the limit is ${MAX_BRICK_VOXELS}`,
    );
  }
  if (levelCount < 1 || levelCount > MAX_LEVELS) {
    throw new CorruptError(`level count ${levelCount} is outside 1..${MAX_LEVELS}` + at(4));
  }
  Object.assign(d, {
    dims: dims.map(Number),
    spacing,
    origin,
    brickInner,
    voxelType: VOXEL_TYPES[type],
    components,
    ghost,
    layout: LAYOUT_NAMES[layout],
    layoutSeed,
    downsample: FILTER_NAMES[filter],
    codec: { name: CODEC_NAMES[codec], level: codecLevel },
  });
  return { levelCount, recordCount, dims0: dims };
}

function decodeLevels(r, d, levelCount, recordCount, dims0) {
  if (Math.floor(r.remaining() / LEVEL_ENTRY_BYTES) < levelCount) {
    throw new CorruptError('index too short for its level table');
  }
  const levels = [];
  let running = 0n;
  let prevFactors = [1n, 1n, 1n];
  for (let k = 0; k < levelCount; k++) {
    const pos = r.pos;
    const dims = [r.u64(), r.u64(), r.u64()];
    const factors = [r.u64(), r.u64(), r.u64()];
    const spacing = [r.f64(), r.f64(), r.f64()];
    const origin = [r.f64(), r.f64(), r.f64()];
    const grid = [r.u64(), r.u64(), r.u64()];
    const first = r.u64();
    const where = ` in level ${k}` + at(pos);
    for (let a = 0; a < 3; a++) {
      const f = factors[a];
      const prev = prevFactors[a];
      const singleBit = f !== 0n && (f & (f - 1n)) === 0n;
      if (!singleBit || f < prev || f > prev * 2n || f > MAX_AXIS_EXTENT * 2n) {
        throw new CorruptError('downsampling factors are not a valid power-of-two progression' + where);
      }
      if (dims[a] !== (dims0[a] + f - 1n) / f) {
        throw new CorruptError('level dims do not equal ceil(level-0 dims / factors)' + where);
      }
      const inner = BigInt(d.brickInner[a]);
      if (grid[a] !== (dims[a] + inner - 1n) / inner) {
        throw new CorruptError('brick grid does not match the level dims and brick size' + where);
      }
      if (!(spacing[a] > 0) || !Number.isFinite(spacing[a]) || !Number.isFinite(origin[a])) {
        throw new CorruptError('level spacing or origin is not finite and positive' + where);
      }
    }
    if (k > 0 && factors.every((f, a) => f === prevFactors[a])) {
      throw new CorruptError('level repeats the previous one' + where);
    }
    if (first !== running) throw new CorruptError(`first brick record ${first} should be ${running}` + where);
    running += grid[0] * grid[1] * grid[2];
    levels.push({
      level: k,
      dims: dims.map(Number),
      factors: factors.map(Number),
      spacing,
      origin,
      brickGrid: grid.map(Number),
      firstRecord: Number(first),
      brickCount: Number(grid[0] * grid[1] * grid[2]),
    });
    prevFactors = factors;
  }
  if (levels[0].factors.some((f) => f !== 1)) throw new CorruptError('level 0 must have factors 1,1,1');
  if (running !== recordCount) {
    throw new CorruptError(`the levels hold ${running} bricks but the header says ${recordCount}`);
  }
  return levels;
}

function decodeRecords(r, d, levels, sb) {
  const C = d.components;
  const s = d.voxelType.size;
  const rb = 32 + 16 * C;
  const last = levels[levels.length - 1];
  const count = last.firstRecord + last.brickCount;
  if (Math.floor(r.remaining() / rb) < count) {
    throw new CorruptError(`index too short for its ${count} brick records`);
  }
  // Records stay in one buffer; BrickFile decodes a record's fields on demand.
  const table = r.bytes.subarray(r.pos, r.pos + count * rb);
  const view = new DataView(table.buffer, table.byteOffset, table.byteLength);
  const payloadOffset = BigInt(sb.payloadOffset);
  const fileBytes = BigInt(sb.fileBytes);
  let lossy = 0;
  let level = 0;
  for (let i = 0; i < count; i++) {
    while (level + 1 < levels.length && i >= levels[level + 1].firstRecord) level++;
    const lv = levels[level];
    const local = i - lv.firstRecord;
    const o = i * rb;
    const offset = view.getBigUint64(o, true);
    const storedBytes = view.getBigUint64(o + 8, true);
    const codec = view.getUint8(o + 24);
    const filters = view.getUint8(o + 26);
    const flags = view.getUint8(o + 27);
    const reserved = view.getUint32(o + 28, true);
    const name = () => brickName(level, lv.brickGrid, local);
    const bad = (what) => new CorruptError(`${name()}: ${what}`);
    if (codec >= CODEC_NAMES.length) throw unknownFeature(d.versionMinor, `${name()}: unknown codec id ${codec}`);
    if ((filters & ~KNOWN_FILTERS) !== 0 || (flags & ~FLAG_CONSTANT) !== 0) {
      throw unknownFeature(d.versionMinor, `${name()}: unknown filter or flag bits are set`);
    }
    if (reserved !== 0) throw bad('reserved record bits are set');
    const bits = quantizeBits(filters);
    if (codec === CODEC_ZFP || bits) {
      // Format 1.2's lossy payloads: float voxels only; zfp takes no filters; one width.
      if (d.versionMinor < 2) throw bad(`lossy coding (zfp or quantisation) in a file of format 1.${d.versionMinor}`);
      if (!d.voxelType.float) throw bad('lossy coding of a non-float voxel type');
      if (codec === CODEC_ZFP && filters !== 0) throw bad('zfp brick with filter bits set');
      if (filters & FILTER_QUANTIZE8 && filters & FILTER_QUANTIZE16) throw bad('both quantisation widths are set');
      lossy++;
    }
    for (let c = 0; c < 2 * C; c++) {
      for (let j = s; j < 8; j++) {
        if (table[o + 32 + 8 * c + j] !== 0) throw bad('min/max padding bytes are not zero');
      }
    }
    const pos = [local % lv.brickGrid[0], Math.floor(local / lv.brickGrid[0]) % lv.brickGrid[1],
      Math.floor(local / lv.brickGrid[0] / lv.brickGrid[1])];
    const raw = codecOutputBytes(d.voxelType, C, brickStoredDims(lv.dims, d.brickInner, d.ghost, pos), filters);
    if (flags & FLAG_CONSTANT) {
      if (offset !== 0n || storedBytes !== 0n || codec !== 0 || filters !== 0) {
        throw bad('constant brick must have no payload, codec none and no filters');
      }
      for (let j = 0; j < 8 * C; j++) {
        if (table[o + 32 + j] !== table[o + 32 + 8 * C + j]) throw bad('constant brick has min != max');
      }
      continue;
    }
    if (storedBytes === 0n) throw bad('non-constant brick has no stored bytes');
    if (offset < payloadOffset || offset > fileBytes || storedBytes > fileBytes - offset) {
      throw bad(
        `stored bytes [${offset}, +${storedBytes}) lie outside the payload region [${payloadOffset}, ${fileBytes})`,
      );
    }
    const stored = Number(storedBytes);
    if (codec === 0 ? stored !== raw : stored > maxStoredBytes(raw)) {
      throw bad(`stored length ${stored} is impossible for a ${raw}-byte brick`);
    }
  }
  r.pos += count * rb;
  return { table, recordBytes: rb, count, lossyRecords: lossy };
}

function decodeHistograms(r, d, levels) {
  const bins = histogramBinCount(d.voxelType);
  const out = [];
  for (let k = 0; k < levels.length; k++) {
    const perLevel = [];
    for (let c = 0; c < d.components; c++) {
      const pos = r.pos;
      if (r.remaining() < 16) throw new CorruptError('index truncated in histograms' + at(pos));
      const firstBin = r.u32();
      const n = r.u32();
      const nanCount = r.u64();
      if (firstBin > bins || n > bins - firstBin || Math.floor(r.remaining() / 8) < n) {
        throw new CorruptError(`histogram of level ${k} has an impossible bin range` + at(pos));
      }
      const counts = new Float64Array(n);
      for (let i = 0; i < n; i++) counts[i] = Number(r.u64());
      perLevel.push({ firstBin, binCount: bins, nanCount: Number(nanCount), counts });
    }
    out.push(perLevel);
  }
  return out;
}

function getString(r, max) {
  if (r.remaining() < 4) return null;
  const save = r.pos;
  const n = r.u32();
  if (n > max || r.remaining() < n) {
    r.pos = save;
    return null;
  }
  return utf8.decode(r.take(n));
}

function decodeMetadata(r) {
  if (r.remaining() < 4) throw new CorruptError('metadata entry count is impossible' + at(r.pos));
  const entries = r.u32();
  if (entries > Math.floor(r.remaining() / 8)) throw new CorruptError('metadata entry count is impossible' + at(r.pos));
  const out = [];
  for (let i = 0; i < entries; i++) {
    const pos = r.pos;
    const key = getString(r, MAX_KEY_BYTES);
    const value = key === null ? null : getString(r, MAX_VALUE_BYTES);
    if (value === null) throw new CorruptError(`metadata entry ${i} is truncated or too long` + at(pos));
    out.push([key, value]);
  }
  return out;
}

function decodeSubBrickStats(payload, d, levels, atPos) {
  const r = new ByteReader(payload);
  if (r.remaining() < 16) throw new CorruptError('sub-brick statistics section too short' + at(atPos));
  const inner = [r.u32(), r.u32(), r.u32()];
  const ghost = r.u32();
  for (let a = 0; a < 3; a++) {
    if (inner[a] < 1 || inner[a] > d.brickInner[a]) {
      throw new CorruptError('sub-brick size is not 1..the stored brick size' + at(atPos));
    }
  }
  if (ghost > MAX_GHOST) throw new CorruptError('sub-brick ghost width above 4' + at(atPos));
  const C = d.components;
  const rec = 16 * C;
  const s = d.voxelType.size;
  const tables = [];
  for (const lv of levels) {
    const grid = [ceilDiv(lv.dims[0], inner[0]), ceilDiv(lv.dims[1], inner[1]), ceilDiv(lv.dims[2], inner[2])];
    const n = BigInt(grid[0]) * BigInt(grid[1]) * BigInt(grid[2]);
    if (BigInt(Math.floor(r.remaining() / rec)) < n) {
      throw new CorruptError('sub-brick statistics section shorter than its grids' + at(atPos));
    }
    const bytes = r.take(Number(n) * rec);
    for (let i = 0; i < Number(n); i++) {
      for (let c = 0; c < 2 * C; c++) {
        for (let j = s; j < 8; j++) {
          if (bytes[i * rec + 8 * c + j] !== 0) {
            throw new CorruptError('sub-brick min/max padding is not zero' + at(atPos));
          }
        }
      }
    }
    tables.push({ grid, bytes });
  }
  if (r.remaining() !== 0) throw new CorruptError('sub-brick statistics section longer than its grids' + at(atPos));
  return { inner, ghost, tables };
}

function decodeLossy(payload, levels, atPos, already) {
  if (already) throw new CorruptError('a second lossy-coding section' + at(atPos));
  const expected = 32 + 8 * levels.length;
  if (payload.length !== expected) {
    throw new CorruptError(`lossy-coding section is ${payload.length} bytes, expected ${expected}` + at(atPos));
  }
  const r = new ByteReader(payload);
  const method = r.u8();
  const bits = r.u8();
  let nonzero = 0;
  for (let i = 0; i < 6; i++) nonzero |= r.u8();
  const nominalBound = r.f64();
  const maxAbsError = r.f64();
  const lossyBricks = r.u64();
  const levelMaxAbsError = levels.map(() => r.f64());
  if (nonzero !== 0) throw new CorruptError('lossy-coding section reserved bytes are not zero' + at(atPos));
  const okPair = method === 1 ? bits === 0 : method === 2 ? bits === 8 || bits === 16 : false;
  if (!okPair) throw new CorruptError(`lossy-coding section: unknown method ${method} / width ${bits}` + at(atPos));
  const badBound = (v) => !Number.isFinite(v) || v < 0;
  let bad = badBound(nominalBound) || badBound(maxAbsError) || (method === 1 && !(nominalBound > 0));
  for (const e of levelMaxAbsError) bad = bad || badBound(e) || e > maxAbsError;
  if (bad) {
    throw new CorruptError(
      "lossy-coding section: a bound is negative, not finite, or above the file's maximum" + at(atPos),
    );
  }
  return {
    method: LOSSY_METHODS[method],
    bits,
    nominalBound,
    maxAbsError,
    lossyBricks,
    levelMaxAbsError,
  };
}

function decodeSections(r, d, levels, out) {
  if (r.remaining() < 4) throw new CorruptError('extension section count is impossible' + at(r.pos));
  const count = r.u32();
  if (count > Math.floor(r.remaining() / 16)) throw new CorruptError('extension section count is impossible' + at(r.pos));
  for (let i = 0; i < count; i++) {
    const pos = r.pos;
    let tag, reserved, length;
    if (r.remaining() >= 16) {
      tag = r.u32();
      reserved = r.u32();
      length = r.u64();
    }
    if (tag === undefined || length > BigInt(r.remaining())) {
      throw new CorruptError(`extension section ${i} is truncated` + at(pos));
    }
    if (reserved !== 0) throw new CorruptError('extension section reserved field is not zero' + at(pos));
    const payload = r.take(Number(length));
    if (tag === SECTION_SUB_BRICK_STATS) out.subBrickStats.push(decodeSubBrickStats(payload, d, levels, pos));
    if (tag === SECTION_LOSSY) out.lossy = decodeLossy(payload, levels, pos, out.lossy !== null);
  }
}

// Decodes and validates the `index` bytes read at the superblock's index offset.
export async function decodeIndex(bytes, sb) {
  if ((await xxh3(bytes)) !== sb.indexChecksum) {
    throw new CorruptError(
      `index checksum mismatch (bytes ${sb.indexOffset}..${sb.indexOffset + sb.indexBytes} are damaged)`,
    );
  }
  const d = { versionMajor: sb.versionMajor, versionMinor: sb.versionMinor };
  const r = new ByteReader(bytes);
  const { levelCount, recordCount, dims0 } = decodeHeader(r, d);
  const levels = decodeLevels(r, d, levelCount, recordCount, dims0);
  const records = decodeRecords(r, d, levels, sb);
  const histograms = decodeHistograms(r, d, levels);
  const metadata = decodeMetadata(r);
  const out = { subBrickStats: [], lossy: null };
  if (d.versionMinor >= 1) decodeSections(r, d, levels, out);
  if (r.remaining() !== 0) throw new CorruptError(`${r.remaining()} unexpected bytes after the metadata` + at(r.pos));
  const claimed = out.lossy ? out.lossy.lossyBricks : 0n;
  if (BigInt(records.lossyRecords) !== claimed) {
    throw new CorruptError(
      `${records.lossyRecords} lossy brick records, but the lossy-coding section ` +
        (out.lossy ? `counts ${claimed}` : 'is missing'),
    );
  }
  if (out.lossy) out.lossy.lossyBricks = records.lossyRecords; // equal to the u64 just checked
  return { description: d, levels, records, histograms, metadata, ...out };
}
