// What a histogram bin covers (spec §9.3): bin b holds the scalars whose order-preserving
// key has b as its top 16 bits (8- and 16-bit types: the whole key, one value per bin).
import { VOXEL_TYPES } from './format.js';

function fromKey(type, key) {
  const bits = BigInt(8 * type.size);
  const top = 1n << (bits - 1n);
  const mask = (1n << bits) - 1n;
  let v;
  if (!type.float) v = type.signed ? key ^ top : key;
  else v = key & top ? key & ~top & mask : ~key & mask; // undo "set the sign bit" / "invert all bits"
  const buf = new DataView(new ArrayBuffer(8));
  buf.setBigUint64(0, v & mask, true);
  switch (type.id) {
    case 0: return buf.getUint8(0);
    case 1: return buf.getInt8(0);
    case 2: return buf.getUint16(0, true);
    case 3: return buf.getInt16(0, true);
    case 4: return buf.getUint32(0, true);
    case 5: return buf.getInt32(0, true);
    case 6: return buf.getBigUint64(0, true);
    case 7: return buf.getBigInt64(0, true);
    case 8: return buf.getFloat32(0, true);
    default: return buf.getFloat64(0, true);
  }
}

// [lowest, highest] value of bin `bin` for a voxel type (an entry of VOXEL_TYPES or its
// name): Numbers, BigInts for 64-bit integers; float bins may reach into NaN.
export function binValueRange(type, bin) {
  const t = typeof type === 'string' ? VOXEL_TYPES.find((x) => x.name === type) : type;
  const bits = 8 * t.size;
  const shift = BigInt(bits <= 16 ? 0 : bits - 16);
  const first = BigInt(bin) << shift;
  const last = first | ((1n << shift) - 1n);
  return [fromKey(t, first), fromKey(t, last)];
}
