// @brickfmt/reader: reads .brick files (spec/FORMAT.md, format 1.x) in browsers and Node.
export { BrickFile } from './brick_file.js';
export { fetchSource, memorySource, toSource } from './sources.js';
export {
  BrickError,
  CorruptError,
  EXIT_CODES,
  InvalidArgumentError,
  IoError,
  OutOfMemoryError,
  UnsupportedError,
} from './errors.js';
export { binValueRange } from './histogram.js';
export { planRuns } from './range_plan.js';
export { setBzip2WasmLocation } from './codecs/bzip2.js';
export { FORMAT_MAJOR, FORMAT_MINOR, VOXEL_TYPES, CODEC_NAMES } from './format.js';
export { xxh3 } from './codecs/checksum.js';
