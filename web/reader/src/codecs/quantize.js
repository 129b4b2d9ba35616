// Dequantisation of a 1.2 quantised brick (spec §8.6): per component an (offset, scale)
// pair in binary64, then one u8/u16 code per scalar; decoded = offset + code × scale,
// each operation rounded in binary64 (JavaScript has no fused multiply-add), then
// rounded to float32 (Float32Array stores round to nearest, ties to even).
import { CorruptError } from '../errors.js';

export function dequantize(type, components, voxels, bits, payload) {
  const expected = 16 * components + voxels * components * (bits / 8);
  if (payload.length !== expected) {
    throw new CorruptError(`quantised brick: ${payload.length} bytes do not match the brick`);
  }
  const v = new DataView(payload.buffer, payload.byteOffset, payload.byteLength);
  const out = new type.Array(voxels * components);
  const codes = 16 * components;
  for (let c = 0; c < components; c++) {
    const offset = v.getFloat64(16 * c, true);
    const scale = v.getFloat64(16 * c + 8, true);
    if (!Number.isFinite(offset) || !Number.isFinite(scale) || scale < 0) {
      throw new CorruptError(`quantised brick: component ${c} has a non-finite or negative scale/offset`);
    }
    if (bits === 8) {
      for (let i = 0; i < voxels; i++) out[i * components + c] = offset + payload[codes + i * components + c] * scale;
    } else {
      for (let i = 0; i < voxels; i++) {
        out[i * components + c] = offset + v.getUint16(codes + 2 * (i * components + c), true) * scale;
      }
    }
  }
  return new Uint8Array(out.buffer);
}
