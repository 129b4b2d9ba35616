// zstd (spec §8.2): exactly one Zstandard frame, decoded by libzstd compiled to
// WebAssembly (npm `numcodecs`), which also verifies an optional content checksum.
// Loaded on first use (it is 750 kB of JavaScript with the WebAssembly inline).
import { CorruptError, UnsupportedError } from '../errors.js';
import { walkZstdFrame } from './zstd_frame.js';

// numcodecs decodes with libzstd's streaming decoder, which refuses windows above
// ZSTD_WINDOWLOG_LIMIT_DEFAULT (2^27 bytes); the C++ reader's one-shot decoder has no
// such limit. Only bricks above 128 MiB raw can have such a window.
const WINDOW_LIMIT = 2 ** 27;
let codec = null;

export async function decodeZstd(stored, expected) {
  let frame;
  try {
    frame = walkZstdFrame(stored);
  } catch (what) {
    if (typeof what !== 'string') throw what;
    throw new CorruptError(`zstd: ${what}`);
  }
  if (frame.frameBytes !== stored.length) throw new CorruptError('zstd: the stored bytes are not exactly one zstd frame');
  if (frame.contentSize !== null && frame.contentSize !== expected) {
    throw new CorruptError(`zstd: frame declares ${frame.contentSize} bytes, expected ${expected}`);
  }
  if (frame.windowSize > WINDOW_LIMIT) {
    throw new UnsupportedError(
      `zstd: a window of ${frame.windowSize} bytes is above the WebAssembly decoder's limit of ${WINDOW_LIMIT}`,
    );
  }
  if (frame.contentSize === null && frame.maxOutput < expected) {
    throw new CorruptError(`zstd: the frame's blocks cannot decode to the expected ${expected} bytes`);
  }
  if (codec === null) codec = new (await import('numcodecs/zstd')).default();
  let out;
  try {
    out = await codec.decode(stored);
  } catch (e) {
    throw new CorruptError(`zstd: ${e.message}`);
  }
  if (out.length !== expected) throw new CorruptError(`zstd: decoded ${out.length} bytes, expected ${expected}`);
  return out;
}
