// How each voxel type lives in the GPU brick pool, and the conversion of one
// brick's voxels (one component) into that texture format.
//
// The shader works in transfer-function table units u = (v − lo) × scale, where
// v is the voxel as brick-view sees it (its value rounded to float32, spec
// RENDERING.md §2) and [lo, hi] the range the table spans:
//   - 8- and 16-bit integers are stored exactly (R8UI, R8I, R16UI, R16I: 1 or 2
//     bytes per voxel); the shader forms u in float32 from the exact integer.
//   - 32-bit and 64-bit integers, float32 and float64 are R32F textures holding u
//     itself, computed here in double from the voxel rounded to float32 exactly as
//     brick-view rounds it (int32/uint32 and float64: one correct rounding; int64/
//     uint64: correctly rounded from the BigInt, like static_cast<float>), then
//     rounded to float32. Storing u rather than v keeps value ranges that float32
//     arithmetic cannot span (subnormal ranges, ranges near FLT_MAX) usable.
// NaN stays NaN, ±Inf stays ±Inf (u of +Inf is +Inf: the last table entry).

export const TEXTURE_FORMATS = Object.freeze({
  uint8: { internal: 'R8UI', format: 'RED_INTEGER', type: 'UNSIGNED_BYTE', sampler: 'usampler3D', bytes: 1, prescaled: false, Array: Uint8Array },
  int8: { internal: 'R8I', format: 'RED_INTEGER', type: 'BYTE', sampler: 'isampler3D', bytes: 1, prescaled: false, Array: Int8Array },
  uint16: { internal: 'R16UI', format: 'RED_INTEGER', type: 'UNSIGNED_SHORT', sampler: 'usampler3D', bytes: 2, prescaled: false, Array: Uint16Array },
  int16: { internal: 'R16I', format: 'RED_INTEGER', type: 'SHORT', sampler: 'isampler3D', bytes: 2, prescaled: false, Array: Int16Array },
  uint32: { internal: 'R32F', format: 'RED', type: 'FLOAT', sampler: 'sampler3D', bytes: 4, prescaled: true, Array: Float32Array },
  int32: { internal: 'R32F', format: 'RED', type: 'FLOAT', sampler: 'sampler3D', bytes: 4, prescaled: true, Array: Float32Array },
  uint64: { internal: 'R32F', format: 'RED', type: 'FLOAT', sampler: 'sampler3D', bytes: 4, prescaled: true, Array: Float32Array },
  int64: { internal: 'R32F', format: 'RED', type: 'FLOAT', sampler: 'sampler3D', bytes: 4, prescaled: true, Array: Float32Array },
  float32: { internal: 'R32F', format: 'RED', type: 'FLOAT', sampler: 'sampler3D', bytes: 4, prescaled: true, Array: Float32Array },
  float64: { internal: 'R32F', format: 'RED', type: 'FLOAT', sampler: 'sampler3D', bytes: 4, prescaled: true, Array: Float32Array },
});

const f64 = new Float64Array(1);
const u64 = new BigUint64Array(f64.buffer);

// A 64-bit integer rounded to float32 once, to nearest even (static_cast<float>):
// Number() rounds to double first, which can land exactly on a float32 tie that the
// integer itself is not on; such ties are broken by the exact remainder.
export function bigIntToFloat32(b) {
  const d = Number(b);
  const f = Math.fround(d);
  if (f === d || !Number.isFinite(d)) return f;
  f64[0] = d;
  const low = u64[0] & 0x1fffffffn; // the 29 bits float32 drops from double's 52
  if (low !== 0x10000000n) return f; // not a tie in double: fround's rounding is the one
  const exact = BigInt(d);
  if (exact === b) return f; // a true tie: fround's even choice is right
  // d is a tie only because of the first rounding: take the float32 neighbour on b's side.
  const other = 2 * d - f; // exact: the tie's other neighbour
  return b > exact ? Math.max(f, other) : Math.min(f, other);
}

// One component of a brick (typed array of the voxel type, components interleaved)
// as the upload array of its texture format. `lo`, `scale`: the table's mapping.
export function uploadVoxels(typeName, voxels, components, c, lo, scale) {
  const fmt = TEXTURE_FORMATS[typeName];
  const n = voxels.length / components;
  const out = new fmt.Array(n);
  if (!fmt.prescaled) {
    for (let i = 0; i < n; i++) out[i] = voxels[i * components + c];
    return out;
  }
  const big = typeName === 'int64' || typeName === 'uint64';
  for (let i = 0; i < n; i++) {
    const raw = voxels[i * components + c];
    const v = big ? bigIntToFloat32(raw) : Math.fround(raw);
    out[i] = tableUnits(v, lo, scale);
  }
  return out;
}

// u = (v − lo) × scale in double; a degenerate range (scale 0) maps every non-NaN value to 0.
export function tableUnits(v, lo, scale) {
  if (scale === 0) return Number.isNaN(v) ? NaN : 0;
  return (v - lo) * scale;
}
