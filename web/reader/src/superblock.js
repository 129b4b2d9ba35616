// The 64-byte superblock (spec §3) and checks S2–S7, in the spec's order: magic, then
// the major version (bytes 0..11 keep their meaning in every major), then the checksum.
import { CorruptError, UnsupportedError } from './errors.js';
import { FORMAT_MAJOR, INDEX_HEADER_BYTES, SUPERBLOCK_BYTES } from './format.js';
import { xxh3 } from './codecs/checksum.js';

const MAGIC = [0x42, 0x52, 0x49, 0x43, 0x4b, 0x46, 0x4d, 0x54]; // "BRICKFMT"

// `bytes`: at least the first 64 bytes of the file; `fileSize`: its actual size.
export async function decodeSuperblock(bytes, fileSize) {
  if (bytes.length < SUPERBLOCK_BYTES) {
    throw new CorruptError(`file is ${fileSize} bytes, shorter than the 64-byte superblock`);
  }
  for (let i = 0; i < 8; i++) {
    if (bytes[i] !== MAGIC[i]) throw new CorruptError('not a .brick file: bytes 0..7 are not the magic "BRICKFMT"');
  }
  const v = new DataView(bytes.buffer, bytes.byteOffset, SUPERBLOCK_BYTES);
  const sb = {
    versionMajor: v.getUint16(8, true),
    versionMinor: v.getUint16(10, true),
    indexOffset: v.getBigUint64(16, true),
    indexBytes: v.getBigUint64(24, true),
    indexChecksum: v.getBigUint64(32, true),
    payloadOffset: v.getBigUint64(40, true),
    fileBytes: v.getBigUint64(48, true),
  };
  const flags = v.getUint32(12, true);
  const stored = v.getBigUint64(56, true);
  if (sb.versionMajor !== FORMAT_MAJOR) {
    throw new UnsupportedError(
      `format version ${sb.versionMajor}.${sb.versionMinor} is not supported (this reader reads ${FORMAT_MAJOR}.x)`,
    );
  }
  if ((await xxh3(bytes.subarray(0, 56))) !== stored) {
    throw new CorruptError('superblock checksum mismatch (bytes 0..55 do not match the checksum at byte 56)');
  }
  if (flags !== 0) throw new CorruptError('superblock flags (byte 12) has reserved bits set');
  const size = BigInt(fileSize);
  if (sb.fileBytes !== size) {
    throw new CorruptError(`file is ${fileSize} bytes but its superblock says ${sb.fileBytes} (truncated or appended to)`);
  }
  if (
    sb.indexOffset !== BigInt(SUPERBLOCK_BYTES) ||
    sb.indexBytes < BigInt(INDEX_HEADER_BYTES) ||
    sb.indexBytes > size - BigInt(SUPERBLOCK_BYTES) ||
    sb.payloadOffset < sb.indexOffset + sb.indexBytes ||
    sb.payloadOffset > size
  ) {
    throw new CorruptError(
      `superblock offsets are inconsistent: index at ${sb.indexOffset} length ${sb.indexBytes}, ` +
        `payloads at ${sb.payloadOffset}, file ${fileSize} bytes`,
    );
  }
  // Everything is now at most the file size, a Number: convert for the rest of the reader.
  return {
    versionMajor: sb.versionMajor,
    versionMinor: sb.versionMinor,
    indexOffset: Number(sb.indexOffset),
    indexBytes: Number(sb.indexBytes),
    indexChecksum: sb.indexChecksum,
    payloadOffset: Number(sb.payloadOffset),
    fileBytes: fileSize,
  };
}
