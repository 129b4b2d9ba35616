// The format's pinned numbers and ID tables (spec/FORMAT.md §3, §5). IDs never change
// meaning; a value missing from a table is rejected by the index decoder.

export const FORMAT_MAJOR = 1; // the major version this reader knows
export const FORMAT_MINOR = 2; // the newest minor it knows (spec §14)

export const SUPERBLOCK_BYTES = 64;
export const INDEX_HEADER_BYTES = 128;
export const LEVEL_ENTRY_BYTES = 128;
export const MAX_LEVELS = 192;
export const MAX_AXIS_EXTENT = 2n ** 40n;
export const MAX_VOXELS = 2n ** 52n;
export const MAX_BRICK_INNER = 4096;
export const MAX_GHOST = 4;
export const MAX_BRICK_VOXELS = 2 ** 27;
export const MAX_KEY_BYTES = 65536;
export const MAX_VALUE_BYTES = 16777216;

export const FILTER_SHUFFLE = 1; // §5.3 bit 0
export const FILTER_QUANTIZE8 = 2; // bit 1 (1.2)
export const FILTER_QUANTIZE16 = 4; // bit 2 (1.2)
export const KNOWN_FILTERS = FILTER_SHUFFLE | FILTER_QUANTIZE8 | FILTER_QUANTIZE16;
export const FLAG_CONSTANT = 1; // §5.4 bit 0

export const SECTION_SUB_BRICK_STATS = 1; // §4.6 tag 1
export const SECTION_LOSSY = 2; // tag 2 (1.2)

// §5.1. `Array` is the typed array a brick of this type is returned as.
export const VOXEL_TYPES = Object.freeze([
  { id: 0, name: 'uint8', size: 1, float: false, signed: false, Array: Uint8Array },
  { id: 1, name: 'int8', size: 1, float: false, signed: true, Array: Int8Array },
  { id: 2, name: 'uint16', size: 2, float: false, signed: false, Array: Uint16Array },
  { id: 3, name: 'int16', size: 2, float: false, signed: true, Array: Int16Array },
  { id: 4, name: 'uint32', size: 4, float: false, signed: false, Array: Uint32Array },
  { id: 5, name: 'int32', size: 4, float: false, signed: true, Array: Int32Array },
  { id: 6, name: 'uint64', size: 8, float: false, signed: false, Array: BigUint64Array },
  { id: 7, name: 'int64', size: 8, float: false, signed: true, Array: BigInt64Array },
  { id: 8, name: 'float32', size: 4, float: true, signed: true, Array: Float32Array },
  { id: 9, name: 'float64', size: 8, float: true, signed: true, Array: Float64Array },
]);

export const CODEC_NAMES = Object.freeze(['none', 'lz4', 'lz4hc', 'zstd', 'bzip2', 'zfp']); // §5.2
export const CODEC_ZFP = 5;
export const LAYOUT_NAMES = Object.freeze(['scanline', 'morton', 'hilbert', 'random']); // §5.5
export const FILTER_NAMES = Object.freeze(['mean', 'median', 'min', 'max', 'mode', 'nearest']); // §5.6
export const LOSSY_METHODS = Object.freeze({ 1: 'zfp', 2: 'quantize' }); // §4.6 tag 2

// One scalar of `type` from `view` at `offset` (little-endian): a Number, or a BigInt
// for the 64-bit integer types.
export function readScalar(type, view, offset) {
  switch (type.id) {
    case 0: return view.getUint8(offset);
    case 1: return view.getInt8(offset);
    case 2: return view.getUint16(offset, true);
    case 3: return view.getInt16(offset, true);
    case 4: return view.getUint32(offset, true);
    case 5: return view.getInt32(offset, true);
    case 6: return view.getBigUint64(offset, true);
    case 7: return view.getBigInt64(offset, true);
    case 8: return view.getFloat32(offset, true);
    case 9: return view.getFloat64(offset, true);
    default: throw new Error(`voxel type ${type.id}`);
  }
}

// Histogram bins per component (§9.3): 256 for 8-bit types, 65536 for all others.
export function histogramBinCount(type) {
  return type.size === 1 ? 256 : 65536;
}
