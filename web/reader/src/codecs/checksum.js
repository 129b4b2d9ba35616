// XXH3-64 (seed 0, default secret) of a byte range: every checksum of the format (§1).
// hash-wasm's WebAssembly build of xxHash; one hasher, reused (init/update/digest run
// synchronously, so concurrent callers cannot interleave).
import { createXXHash3 } from 'hash-wasm';

let hasher = null;

export async function xxh3(bytes) {
  if (hasher === null) hasher = await createXXHash3();
  hasher.init();
  hasher.update(bytes);
  const d = hasher.digest('binary'); // canonical (big-endian) form
  return new DataView(d.buffer, d.byteOffset, 8).getBigUint64(0, false);
}
