// The read side of the payload pipeline (spec §8): stored bytes (checksum already
// verified) → codec → unshuffle → dequantise → the raw bytes of the stored box.
import { CorruptError, UnsupportedError } from '../errors.js';
import { CODEC_ZFP, FILTER_SHUFFLE } from '../format.js';
import { codecOutputBytes, quantizeBits } from '../index_decode.js';
import { product } from '../geometry.js';
import { decodeBzip2 } from './bzip2.js';
import { decodeLz4 } from './lz4.js';
import { decodeZstd } from './zstd.js';
import { dequantize } from './quantize.js';
import { unshuffle } from './shuffle.js';

async function decompress(codec, stored, expected) {
  switch (codec) {
    case 0:
      if (stored.length !== expected) throw new CorruptError(`none: decoded ${stored.length} bytes, expected ${expected}`);
      return stored;
    case 1:
      return decodeLz4('lz4', stored, expected);
    case 2:
      return decodeLz4('lz4hc', stored, expected);
    case 3:
      return decodeZstd(stored, expected);
    case 4:
      return decodeBzip2(stored, expected);
    default:
      throw new CorruptError(`unknown codec id ${codec}`);
  }
}

// No zfp decoder is published on npm (checked: none as a package, nor as a WebAssembly
// build), so zfp bricks are checked as far as the format goes (§8.5: the stream length
// table adds up) and then refused as unsupported.
function refuseZfp(components, stored) {
  if (stored.length < 4 * components) throw new CorruptError('zfp: stored bytes shorter than the stream length table');
  const v = new DataView(stored.buffer, stored.byteOffset, stored.byteLength);
  let total = 4 * components;
  for (let c = 0; c < components; c++) total += v.getUint32(4 * c, true);
  if (total !== stored.length) {
    throw new CorruptError(`zfp: stream lengths add up to ${total} bytes, stored ${stored.length}`);
  }
  throw new UnsupportedError('zfp (codec 5, lossy) bricks cannot be decoded here: no zfp decoder is available for JavaScript');
}

// `shape`: { type, components, dims (stored box) }. Returns the raw bytes.
export async function decodePayload(shape, codec, filters, stored) {
  if (codec === CODEC_ZFP) {
    if (filters !== 0) throw new CorruptError('zfp brick with filter bits set');
    refuseZfp(shape.components, stored);
  }
  const bits = quantizeBits(filters);
  const elem = bits ? bits / 8 : shape.type.size;
  const expected = codecOutputBytes(shape.type, shape.components, shape.dims, filters);
  let bytes = await decompress(codec, stored, expected);
  if (filters & FILTER_SHUFFLE) bytes = unshuffle(bytes, elem);
  if (bits) bytes = dequantize(shape.type, shape.components, product(shape.dims), bits, bytes);
  return bytes;
}
