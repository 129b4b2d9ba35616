// Error classes of the reader. They mirror the C++ library's ErrorCode (libbrickfmt
// status.hpp) so that a damaged file gives the same class here as in brick-inspect:
//   corrupt           the bytes contradict spec/FORMAT.md (exit code 4 of the tools)
//   unsupported       valid, but not handled here: an unknown major version, a newer
//                     minor's codec or filter bit, a zfp brick (exit code 5)
//   io                the byte source failed: network, HTTP status, a server that
//                     ignores Range, a short read (exit code 3)
//   invalid-argument  the caller asked for something that does not exist (exit code 2)
//   out-of-memory     a decoder could not allocate its output (exit code 6)

export class BrickError extends Error {
  constructor(code, message, options) {
    super(message, options);
    this.name = 'BrickError';
    this.code = code;
  }
}

// One subclass per code, so callers can test `instanceof CorruptError` or `e.code`.
function errorClass(name, code) {
  const Class = class extends BrickError {
    constructor(message, options) {
      super(code, message, options);
      this.name = name;
    }
  };
  Object.defineProperty(Class, 'name', { value: name });
  return Class;
}

export const CorruptError = errorClass('CorruptError', 'corrupt');
export const UnsupportedError = errorClass('UnsupportedError', 'unsupported');
export const IoError = errorClass('IoError', 'io');
export const InvalidArgumentError = errorClass('InvalidArgumentError', 'invalid-argument');
export const OutOfMemoryError = errorClass('OutOfMemoryError', 'out-of-memory');

// The exit code brick-inspect gives for each class (tools/common/cli_common.cpp).
export const EXIT_CODES = Object.freeze({
  'invalid-argument': 2,
  io: 3,
  corrupt: 4,
  unsupported: 5,
  'out-of-memory': 6,
});

// Adds context in front of an error's message, keeping its class ("ct.brick: ...").
export function withContext(error, prefix) {
  if (error instanceof BrickError) {
    error.message = prefix + error.message;
    return error;
  }
  return error;
}
