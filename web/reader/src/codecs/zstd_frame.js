// The Zstandard frame header and block layout (RFC 8878 §3.1.1), walked without decoding,
// to check what the spec requires of a brick's stored bytes before they are decoded
// (§8.2, §13.3 B2): exactly one frame (no skippable or concatenated frames) and a
// declared content size, when present, equal to the decoded length. This is what the C++
// reader learns from ZSTD_getFrameContentSize and ZSTD_findFrameCompressedSize.

const MAGIC = 0xfd2fb528;
const BLOCK_MAX = 128 * 1024; // Block_Maximum_Size

// Returns { frameBytes, contentSize (Number, or null when not declared), windowSize,
// maxOutput } or throws a string saying what is malformed.
export function walkZstdFrame(src) {
  if (src.length < 5) throw 'not a valid zstd frame';
  const v = new DataView(src.buffer, src.byteOffset, src.byteLength);
  if (v.getUint32(0, true) !== MAGIC) throw 'not a valid zstd frame';
  const fhd = src[4];
  const fcsFlag = fhd >> 6;
  const singleSegment = (fhd >> 5) & 1;
  const reserved = (fhd >> 3) & 1;
  const checksumFlag = (fhd >> 2) & 1;
  const dictFlag = fhd & 3;
  if (reserved) throw 'not a valid zstd frame';
  const fcsBytes = [singleSegment ? 1 : 0, 2, 4, 8][fcsFlag];
  const dictBytes = [0, 1, 2, 4][dictFlag];
  const headerBytes = 5 + (singleSegment ? 0 : 1) + dictBytes + fcsBytes;
  if (src.length < headerBytes) throw 'not a valid zstd frame';
  let windowSize = null;
  if (!singleSegment) {
    const wd = src[5];
    const windowLog = 10 + (wd >> 3);
    const base = 2 ** windowLog;
    windowSize = base + (base / 8) * (wd & 7);
  }
  let contentSize = null;
  const p = headerBytes - fcsBytes;
  if (fcsBytes === 1) contentSize = src[p];
  if (fcsBytes === 2) contentSize = v.getUint16(p, true) + 256;
  if (fcsBytes === 4) contentSize = v.getUint32(p, true);
  if (fcsBytes === 8) contentSize = Number(v.getBigUint64(p, true));
  if (singleSegment) windowSize = contentSize;
  let pos = headerBytes;
  let maxOutput = 0;
  for (;;) {
    if (src.length - pos < 3) throw 'the stored bytes are not exactly one zstd frame';
    const h = src[pos] | (src[pos + 1] << 8) | (src[pos + 2] << 16);
    const last = h & 1;
    const type = (h >> 1) & 3;
    const size = h >>> 3;
    if (type === 3) throw 'the stored bytes are not exactly one zstd frame';
    const cSize = type === 1 ? 1 : size; // RLE: one byte repeated `size` times
    if (3 + cSize > src.length - pos) throw 'the stored bytes are not exactly one zstd frame';
    maxOutput += type === 2 ? BLOCK_MAX : size;
    pos += 3 + cSize;
    if (last) break;
  }
  if (checksumFlag) {
    if (src.length - pos < 4) throw 'the stored bytes are not exactly one zstd frame';
    pos += 4;
  }
  return { frameBytes: pos, contentSize, windowSize, maxOutput };
}
