// lz4 and lz4hc (spec §8.2): one raw LZ4 block, decoded with liblz4's
// LZ4_decompress_safe compiled to WebAssembly (npm `numcodecs`), the same call the C++
// reader makes. numcodecs' codec reads the decoded size from a 4-byte little-endian
// prefix (the numcodecs/Zarr framing), so the block is handed over behind one. Loaded
// on first use, so a page that never meets an lz4 brick never fetches the decoder.
import { CorruptError } from '../errors.js';

const INT_MAX = 2147483647;
let codec = null;

export async function decodeLz4(name, stored, expected) {
  if (stored.length > INT_MAX || expected > INT_MAX) {
    throw new CorruptError(`${name}: block of ${stored.length} -> ${expected} bytes exceeds lz4's 2 GiB limit`);
  }
  if (codec === null) codec = new (await import('numcodecs/lz4')).default();
  const framed = new Uint8Array(4 + stored.length);
  new DataView(framed.buffer).setUint32(0, expected, true);
  framed.set(stored, 4);
  let out;
  try {
    out = await codec.decode(framed);
  } catch (e) {
    // LZ4_decompress_safe returned a negative count: numcodecs fails building the view.
    throw new CorruptError(`${name}: malformed block (LZ4_decompress_safe failed: ${e.message})`);
  }
  if (out.length !== expected) throw new CorruptError(`${name}: decoded ${out.length} bytes, expected ${expected}`);
  return out;
}
