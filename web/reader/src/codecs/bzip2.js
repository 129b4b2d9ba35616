// bzip2 (spec §8.2): exactly one bzip2 stream, decoded by libbz2 1.0.8 compiled to
// WebAssembly (the `bzip2.wasm` of npm `bzip2-wasm`). Its Emscripten glue is not used:
// it sets globals in Node and locates the .wasm its own way. The module needs six
// trivial imports, given here, and is instantiated once.
//
// libbz2's one-call API (BZ2_bzBuffToBuffDecompress, the only decoder that build exports)
// stops at the end-of-stream marker without saying whether bytes follow it, which the
// spec forbids (§13.3 B2). So a stream that decodes is decoded a second time without its
// last byte: if that also succeeds, the stream ended before the last byte.
import { CorruptError, OutOfMemoryError } from '../errors.js';

const WASM_PATH = 'bzip2-wasm/bzip2-1.0.8/bzip2.wasm';
const BZ_OK = 0;
const BZ_MEM_ERROR = -3;
const BZ_DATA_ERROR = -4;
const BZ_DATA_ERROR_MAGIC = -5;
const BZ_UNEXPECTED_EOF = -7;
const BZ_OUTBUFF_FULL = -8;
const UINT_MAX = 4294967295;

let wasmLocation = null; // set by setBzip2WasmLocation (browsers without import.meta.resolve)
let modulePromise = null;

// Where the browser finds bzip2.wasm: a URL (or the bytes themselves).
export function setBzip2WasmLocation(location) {
  wasmLocation = location;
  modulePromise = null;
}

async function wasmBytes() {
  if (wasmLocation instanceof Uint8Array || wasmLocation instanceof ArrayBuffer) return wasmLocation;
  if (wasmLocation === null && typeof process !== 'undefined' && process.versions && process.versions.node) {
    const { createRequire } = await import('node:module');
    const { readFile } = await import('node:fs/promises');
    return readFile(createRequire(import.meta.url).resolve(WASM_PATH));
  }
  const url = wasmLocation ?? import.meta.resolve(WASM_PATH);
  const res = await fetch(url);
  if (!res.ok) throw new Error(`cannot load ${url}: HTTP ${res.status}`);
  return new Uint8Array(await res.arrayBuffer());
}

async function instantiate() {
  let memory = null;
  const heap = () => new Uint8Array(memory.buffer);
  const imports = {
    env: {
      exit: (code) => {
        throw new Error(`bzip2.wasm called exit(${code})`);
      },
      emscripten_memcpy_big: (dest, src, n) => {
        heap().copyWithin(dest >>> 0, src >>> 0, (src >>> 0) + (n >>> 0));
      },
      emscripten_resize_heap: (requested) => {
        const need = (requested >>> 0) - memory.buffer.byteLength;
        if (need <= 0) return 1;
        try {
          memory.grow(Math.ceil(need / 65536));
          return 1;
        } catch {
          return 0;
        }
      },
    },
    wasi_snapshot_preview1: {
      // libbz2 writes to stderr only from its internal-error handler; the bytes are dropped.
      fd_write: (fd, iov, iovcnt, pnum) => {
        const v = new DataView(memory.buffer);
        let n = 0;
        for (let i = 0; i < iovcnt; i++) n += v.getUint32((iov >>> 0) + 8 * i + 4, true);
        v.setUint32(pnum >>> 0, n, true);
        return 0;
      },
      fd_close: () => 0,
      fd_seek: () => 70, // ESPIPE: nothing here seeks
    },
  };
  const { instance } = await WebAssembly.instantiate(await wasmBytes(), imports);
  const e = instance.exports;
  memory = e.memory;
  e.emscripten_stack_init();
  e.__wasm_call_ctors();
  return { e, heap, memory };
}

// One BZ2_bzBuffToBuffDecompress call on `length` bytes at `src` into `capacity` bytes.
function callDecompress(m, src, length, capacity) {
  const dest = m.e.malloc(Math.max(1, capacity)) >>> 0;
  const destLen = m.e.malloc(4) >>> 0;
  if (dest === 0 || destLen === 0) {
    if (dest) m.e.free(dest);
    if (destLen) m.e.free(destLen);
    return { rc: BZ_MEM_ERROR };
  }
  new DataView(m.memory.buffer).setUint32(destLen, capacity, true);
  const rc = m.e.BZ2_bzBuffToBuffDecompress(dest, destLen, src, length, 0, 0);
  const produced = new DataView(m.memory.buffer).getUint32(destLen, true);
  const out = rc === BZ_OK ? m.heap().slice(dest, dest + produced) : null;
  m.e.free(dest);
  m.e.free(destLen);
  return { rc, out };
}

function failure(rc, expected) {
  switch (rc) {
    case BZ_OUTBUFF_FULL:
      return new CorruptError(`bzip2: stream decodes to more than the expected ${expected} bytes`);
    case BZ_UNEXPECTED_EOF:
      return new CorruptError(`bzip2: truncated stream (expected ${expected} bytes)`);
    case BZ_DATA_ERROR:
      return new CorruptError('bzip2: BZ_DATA_ERROR (data integrity error)');
    case BZ_DATA_ERROR_MAGIC:
      return new CorruptError('bzip2: BZ_DATA_ERROR_MAGIC (not a bzip2 stream)');
    case BZ_MEM_ERROR:
      return new OutOfMemoryError('bzip2: out of memory while decoding');
    default:
      return new CorruptError(`bzip2: decoding failed (error ${rc})`);
  }
}

export async function decodeBzip2(stored, expected) {
  if (stored.length > UINT_MAX || expected > UINT_MAX) throw new CorruptError('bzip2: block exceeds bzip2\'s 4 GiB limit');
  if (modulePromise === null) modulePromise = instantiate();
  const m = await modulePromise;
  const src = m.e.malloc(Math.max(1, stored.length)) >>> 0;
  if (src === 0) throw new OutOfMemoryError('bzip2: out of memory while decoding');
  try {
    m.heap().set(stored, src);
    const full = callDecompress(m, src, stored.length, expected);
    if (full.rc !== BZ_OK) throw failure(full.rc, expected);
    if (full.out.length !== expected) {
      throw new CorruptError(`bzip2: decoded ${full.out.length} bytes, expected ${expected}`);
    }
    if (stored.length > 1 && callDecompress(m, src, stored.length - 1, expected).rc === BZ_OK) {
      throw new CorruptError('bzip2: bytes after the end of the stream');
    }
    return full.out;
  } finally {
    m.e.free(src);
  }
}
