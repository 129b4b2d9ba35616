// An open .brick file: its validated index (description, levels, brick records,
// histograms, metadata, extension sections) and brick reads through one byte source.
//
//   const f = await BrickFile.open('https://host/ct.brick');
//   const voxels = await f.readBrick(0, [3, 1, 2]);          // Uint16Array, ghosts included
//   const many = await f.readBricks([[1, [0, 0, 0]], [1, [1, 0, 0]]], { ghosts: false });
import { concatBytes } from './bytes.js';
import { decodePayload } from './codecs/payload.js';
import { xxh3 } from './codecs/checksum.js';
import { CorruptError, InvalidArgumentError, IoError, withContext } from './errors.js';
import { CODEC_NAMES, FILTER_SHUFFLE, FLAG_CONSTANT, SUPERBLOCK_BYTES, readScalar } from './format.js';
import { boxExtent, brickInnerBox, brickStoredDims, product } from './geometry.js';
import { decodeIndex, quantizeBits } from './index_decode.js';
import { decodeSuperblock } from './superblock.js';
import { planRuns, runLimited } from './range_plan.js';
import { toSource } from './sources.js';

const LITTLE_ENDIAN = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;
const DEFAULT_INITIAL_BYTES = 256 * 1024;

function pos3(p) {
  if (Array.isArray(p)) return [p[0], p[1], p[2]];
  if (p && typeof p === 'object') return [p.x, p.y, p.z];
  throw new InvalidArgumentError('a brick position is [x, y, z] or { x, y, z }');
}

// Brick bytes (little-endian) as the voxel type's typed array, on a buffer of its own.
function typedArrayOf(type, bytes) {
  const own = bytes.byteOffset === 0 && bytes.byteLength === bytes.buffer.byteLength ? bytes : bytes.slice();
  if (!LITTLE_ENDIAN && type.size > 1) {
    for (let i = 0; i < own.length; i += type.size) own.subarray(i, i + type.size).reverse();
  }
  return new type.Array(own.buffer, 0, own.length / type.size);
}

export class BrickFile {
  // `src`: a URL (read with fetch and Range), bytes (Uint8Array/ArrayBuffer), or a
  // source { read(offset, length), size, name? }. Options: `fetch`, `headers`, `name`,
  // `initialBytes` (the first request's size; the superblock and index come in that one
  // request when they fit), `concurrency` (requests in flight in readBricks, 4),
  // `maxGap` (merge payload runs this many bytes apart, 0), `maxRunBytes` (64 MiB).
  static async open(src, options = {}) {
    const source = toSource(src, options);
    const name = source.name;
    try {
      const head = await source.read(0, Math.max(SUPERBLOCK_BYTES, options.initialBytes ?? DEFAULT_INITIAL_BYTES));
      const size = await source.size();
      if (size < SUPERBLOCK_BYTES) throw new CorruptError(`${size} bytes is too short for a .brick file`);
      const sb = await decodeSuperblock(head, size);
      const end = sb.indexOffset + sb.indexBytes;
      let indexBytes;
      if (head.length >= end) {
        indexBytes = head.subarray(sb.indexOffset, end);
      } else {
        const rest = await source.read(head.length, end - head.length);
        if (rest.length !== end - head.length) {
          throw new IoError(`${name}: short read of the index (${rest.length} of ${end - head.length} bytes)`);
        }
        indexBytes = concatBytes([head.subarray(sb.indexOffset), rest]);
      }
      const index = await decodeIndex(indexBytes, sb);
      return new BrickFile(source, sb, index, options);
    } catch (e) {
      if (e instanceof IoError) throw e;
      throw withContext(e, `${name}: `);
    }
  }

  constructor(source, superblock, index, options) {
    this.source = source;
    this.name = source.name;
    this.options = options;
    this._sb = superblock;
    this._index = index;
    const d = index.description;
    this.voxelType = d.voxelType;
    this.description = Object.freeze({
      formatVersion: { major: d.versionMajor, minor: d.versionMinor },
      dims: d.dims,
      spacing: d.spacing,
      origin: d.origin,
      voxelType: d.voxelType.name,
      components: d.components,
      brickInner: d.brickInner,
      ghost: d.ghost,
      layout: d.layout,
      layoutSeed: d.layoutSeed,
      downsample: d.downsample,
      codec: d.codec,
      bricks: index.records.count,
      fileBytes: superblock.fileBytes,
      indexBytes: superblock.indexBytes,
      payloadOffset: superblock.payloadOffset,
    });
    this.levels = Object.freeze(index.levels.map((l) => Object.freeze(l)));
    this.metadata = index.metadata; // [key, value] pairs in file order
    this.lossy = index.lossy; // null, or the tag-2 section: method, bits, bounds (format 1.2)
    this.subBrickStats = index.subBrickStats.map((t) => this._subBrickTable(t));
    this._levelRecords = new Map();
  }

  get levelCount() {
    return this.levels.length;
  }

  metadataValue(key) {
    const e = this.metadata.find(([k]) => k === key);
    return e ? e[1] : undefined;
  }

  // The level-k histogram of component c (§4.4): { firstBin, binCount, nanCount, counts }.
  histogram(k, c = 0) {
    this._checkLevel(k);
    if (!(c >= 0 && c < this.description.components)) {
      throw new InvalidArgumentError(`component ${c} does not exist (the file has ${this.description.components})`);
    }
    return this._index.histograms[k][c];
  }

  _checkLevel(k) {
    if (!Number.isInteger(k) || k < 0 || k >= this.levels.length) {
      throw new InvalidArgumentError(`level ${k} does not exist (the file has ${this.levels.length})`);
    }
  }

  _checkPosition(k, p) {
    this._checkLevel(k);
    const g = this.levels[k].brickGrid;
    if (!p.every((v, a) => Number.isInteger(v) && v >= 0 && v < g[a])) {
      throw new InvalidArgumentError(
        `brick (${p.join(',')}) is outside level ${k}'s grid ${g[0]}x${g[1]}x${g[2]}`,
      );
    }
  }

  _slots(bytes, at) {
    const C = this.description.components;
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    const min = [];
    const max = [];
    for (let c = 0; c < C; c++) {
      min.push(readScalar(this.voxelType, view, at + 8 * c));
      max.push(readScalar(this.voxelType, view, at + 8 * (C + c)));
    }
    return { min, max, minBytes: bytes.slice(at, at + 8 * C), maxBytes: bytes.slice(at + 8 * C, at + 16 * C) };
  }

  _record(k, local) {
    const lv = this.levels[k];
    const { table, recordBytes } = this._index.records;
    const i = lv.firstRecord + local;
    const o = i * recordBytes;
    const v = new DataView(table.buffer, table.byteOffset + o, recordBytes);
    const codecId = v.getUint8(24);
    const filters = v.getUint8(26);
    const g = lv.brickGrid;
    return Object.freeze({
      level: k,
      x: local % g[0],
      y: Math.floor(local / g[0]) % g[1],
      z: Math.floor(local / g[0] / g[1]),
      record: i,
      offset: Number(v.getBigUint64(0, true)),
      storedBytes: Number(v.getBigUint64(8, true)),
      checksum: v.getBigUint64(16, true),
      codec: CODEC_NAMES[codecId],
      codecId,
      codecLevel: v.getInt8(25),
      filters,
      shuffle: (filters & FILTER_SHUFFLE) !== 0,
      quantize: quantizeBits(filters),
      constant: (v.getUint8(27) & FLAG_CONSTANT) !== 0,
      ...this._slots(table, o + 32),
    });
  }

  // Every brick record of level k, in scanline order of its brick grid.
  bricks(k) {
    this._checkLevel(k);
    let list = this._levelRecords.get(k);
    if (!list) {
      list = Object.freeze(Array.from({ length: this.levels[k].brickCount }, (_, i) => this._record(k, i)));
      this._levelRecords.set(k, list);
    }
    return list;
  }

  brick(k, p) {
    const q = pos3(p);
    this._checkPosition(k, q);
    const g = this.levels[k].brickGrid;
    return this.bricks(k)[q[0] + g[0] * (q[1] + g[1] * q[2])];
  }

  // The extent of brick p's voxels: the stored box (ghosts) or the inner box.
  brickDims(k, p, { ghosts = true } = {}) {
    const q = pos3(p);
    this._checkPosition(k, q);
    const d = this.description;
    const lv = this.levels[k];
    return ghosts
      ? brickStoredDims(lv.dims, d.brickInner, d.ghost, q)
      : boxExtent(brickInnerBox(lv.dims, d.brickInner, q));
  }

  async _verified(rec, bytes) {
    if ((await xxh3(bytes)) !== rec.checksum) {
      throw new CorruptError(
        `${this.name}: level ${rec.level} brick (${rec.x},${rec.y},${rec.z}): checksum mismatch in the ` +
          `${rec.storedBytes} stored bytes at offset ${rec.offset}`,
      );
    }
    return bytes;
  }

  async _fetch(offset, length) {
    const bytes = await this.source.read(offset, length);
    if (bytes.length !== length) {
      throw new IoError(`${this.name}: short read: ${bytes.length} of ${length} bytes at offset ${offset}`);
    }
    return bytes;
  }

  // The stored bytes of a brick, checksum-verified (empty for a constant brick).
  async readStoredBytes(k, p) {
    const rec = this.brick(k, p);
    if (rec.storedBytes === 0) return new Uint8Array(0);
    return this._verified(rec, await this._fetch(rec.offset, rec.storedBytes));
  }

  async _decode(rec, stored, ghosts) {
    const d = this.description;
    const type = this.voxelType;
    const vb = type.size * d.components;
    const q = [rec.x, rec.y, rec.z];
    const sd = this.brickDims(rec.level, q, { ghosts: true });
    let raw;
    if (rec.constant) {
      const n = product(ghosts ? sd : this.brickDims(rec.level, q, { ghosts: false }));
      raw = new Uint8Array(n * vb);
      for (let c = 0; c < d.components; c++) raw.set(rec.minBytes.subarray(8 * c, 8 * c + type.size), c * type.size);
      for (let have = vb; have < raw.length; have *= 2) raw.copyWithin(have, 0, Math.min(have, raw.length - have));
      return typedArrayOf(type, raw);
    }
    try {
      raw = await decodePayload({ type, components: d.components, dims: sd }, rec.codecId, rec.filters, stored);
    } catch (e) {
      throw withContext(e, `${this.name}: level ${rec.level} brick (${rec.x},${rec.y},${rec.z}): `);
    }
    if (!ghosts && d.ghost > 0) raw = this._crop(raw, sd, this.brickDims(rec.level, q, { ghosts: false }), vb);
    return typedArrayOf(type, raw);
  }

  _crop(raw, sd, id, vb) {
    const g = this.description.ghost;
    const out = new Uint8Array(product(id) * vb);
    const row = id[0] * vb;
    let dst = 0;
    for (let z = 0; z < id[2]; z++) {
      for (let y = 0; y < id[1]; y++) {
        const src = (((z + g) * sd[1] + (y + g)) * sd[0] + g) * vb;
        out.set(raw.subarray(src, src + row), dst);
        dst += row;
      }
    }
    return out;
  }

  // One brick's voxels as the voxel type's typed array (BigInt64Array/BigUint64Array for
  // 64-bit integers), x fastest, components interleaved; with its ghost shell unless
  // `ghosts: false`.
  async readBrick(k, p, { ghosts = true } = {}) {
    const rec = this.brick(k, p);
    const stored = rec.storedBytes === 0 ? null : await this.readStoredBytes(k, p);
    return this._decode(rec, stored, ghosts);
  }

  // Several bricks ([k, [x, y, z]] or { level, x, y, z } each); payloads adjacent on
  // disk come in one request per run. Resolves to their voxels in the order asked.
  async readBricks(list, { ghosts = true } = {}) {
    const recs = list.map((it) => (Array.isArray(it) ? this.brick(it[0], it[1]) : this.brick(it.level, it)));
    const stored = new Map(); // record index -> verified stored bytes
    const wanted = new Map();
    for (const rec of recs) {
      if (rec.storedBytes > 0 && !wanted.has(rec.record)) {
        wanted.set(rec.record, { offset: rec.offset, length: rec.storedBytes, rec });
      }
    }
    const runs = planRuns([...wanted.values()], this.options);
    await runLimited(
      runs.map((run) => async () => {
        const bytes = await this._fetch(run.offset, run.length);
        for (const it of run.items) {
          const at = it.offset - run.offset;
          stored.set(it.rec.record, await this._verified(it.rec, bytes.subarray(at, at + it.length)));
        }
      }),
      this.options.concurrency ?? 4,
    );
    const out = [];
    for (const rec of recs) out.push(await this._decode(rec, stored.get(rec.record) ?? null, ghosts));
    return out;
  }

  // The voxels of box { lo, hi } ([lo, hi) per axis) of level k, without ghosts, as one
  // typed array (x fastest) — what brick-inspect --extract-level writes for a whole level.
  async readBox(k, box) {
    this._checkLevel(k);
    const lv = this.levels[k];
    const { lo, hi } = box;
    for (let a = 0; a < 3; a++) {
      if (!(Number.isInteger(lo[a]) && Number.isInteger(hi[a]) && lo[a] >= 0 && lo[a] < hi[a] && hi[a] <= lv.dims[a])) {
        throw new InvalidArgumentError(`box is empty or reaches outside level ${k}`);
      }
    }
    const d = this.description;
    const bi = d.brickInner;
    const list = [];
    for (let bz = Math.floor(lo[2] / bi[2]); bz <= Math.floor((hi[2] - 1) / bi[2]); bz++) {
      for (let by = Math.floor(lo[1] / bi[1]); by <= Math.floor((hi[1] - 1) / bi[1]); by++) {
        for (let bx = Math.floor(lo[0] / bi[0]); bx <= Math.floor((hi[0] - 1) / bi[0]); bx++) list.push([k, [bx, by, bz]]);
      }
    }
    const bricks = await this.readBricks(list, { ghosts: false });
    const C = d.components;
    const ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    const out = new this.voxelType.Array(product(ext) * C);
    list.forEach(([, q], n) => {
      const inner = brickInnerBox(lv.dims, bi, q);
      const id = boxExtent(inner);
      const part = [0, 1, 2].map((a) => [Math.max(lo[a], inner.lo[a]), Math.min(hi[a], inner.hi[a])]);
      const run = (part[0][1] - part[0][0]) * C;
      for (let z = part[2][0]; z < part[2][1]; z++) {
        for (let y = part[1][0]; y < part[1][1]; y++) {
          const src = (((z - inner.lo[2]) * id[1] + (y - inner.lo[1])) * id[0] + (part[0][0] - inner.lo[0])) * C;
          const dst = (((z - lo[2]) * ext[1] + (y - lo[1])) * ext[0] + (part[0][0] - lo[0])) * C;
          out.set(bricks[n].subarray(src, src + run), dst);
        }
      }
    });
    return out;
  }

  // Sub-brick statistics (§4.6 tag 1): min/max of smaller bricks without decoding.
  _subBrickTable(t) {
    const file = this;
    const rec = 16 * this.description.components;
    return Object.freeze({
      inner: t.inner,
      ghost: t.ghost,
      grid: (k) => {
        file._checkLevel(k);
        return t.tables[k].grid;
      },
      record: (k, p) => {
        file._checkLevel(k);
        const q = pos3(p);
        const g = t.tables[k].grid;
        if (!q.every((v, a) => Number.isInteger(v) && v >= 0 && v < g[a])) {
          throw new InvalidArgumentError(`small brick (${q.join(',')}) is outside level ${k}'s grid`);
        }
        const { min, max } = file._slots(t.tables[k].bytes, (q[0] + g[0] * (q[1] + g[1] * q[2])) * rec);
        return { min, max };
      },
    });
  }

  // Closes a file source (Node); other sources hold nothing open.
  async close() {
    if (typeof this.source.close === 'function') await this.source.close();
  }
}
