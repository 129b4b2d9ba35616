// Byte sources: the one seam through which the reader gets bytes (an HTTP server that
// honours Range, a file, memory, or anything with `read(offset, length)` and `size`).
// `read` resolves to a Uint8Array of exactly `length` bytes, fewer only at the end of
// the source; `size()` resolves to the source's total length.
import { IoError } from './errors.js';

export function memorySource(bytes, name = 'memory') {
  const data = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes);
  return {
    name,
    size: async () => data.length,
    read: async (offset, length) => data.subarray(Math.min(offset, data.length), Math.min(offset + length, data.length)),
  };
}

const CONTENT_RANGE = /^bytes (\d+)-(\d+)\/(\d+|\*)$/;

// Reads a URL with one `Range: bytes=a-b` request per read. The server must answer 206
// with Content-Range (cross-origin: exposed with Access-Control-Expose-Headers), which
// also gives the file's size; a server that ignores Range (200) is an I/O error, since
// reading a whole remote file to get a few bricks is never what the caller asked for.
// `stats.requests` and `stats.bytes` count what was fetched.
export function fetchSource(url, { fetch: fetchFn = globalThis.fetch, headers = {}, name = String(url) } = {}) {
  if (typeof fetchFn !== 'function') throw new IoError(`${name}: no fetch function (pass { fetch })`);
  let total = null;
  const stats = { requests: 0, bytes: 0 };
  async function read(offset, length) {
    if (length <= 0) return new Uint8Array(0);
    const last = offset + length - 1;
    let res;
    stats.requests++;
    try {
      res = await fetchFn(url, { headers: { ...headers, Range: `bytes=${offset}-${last}` } });
    } catch (e) {
      throw new IoError(`${name}: request for bytes ${offset}..${last} failed: ${e.message}`, { cause: e });
    }
    if (res.status === 416) {
      const m = /\/(\d+)$/.exec(res.headers.get('content-range') ?? '');
      if (m) total = Number(m[1]);
      if (total !== null && offset >= total) return new Uint8Array(0);
      throw new IoError(`${name}: HTTP 416 for bytes ${offset}..${last}`);
    }
    if (res.status === 200) {
      throw new IoError(`${name}: the server ignored the Range header (HTTP 200 with the whole file, not 206)`);
    }
    if (res.status !== 206) throw new IoError(`${name}: HTTP ${res.status} ${res.statusText} for bytes ${offset}..${last}`);
    const m = CONTENT_RANGE.exec(res.headers.get('content-range') ?? '');
    if (!m) {
      throw new IoError(`${name}: a 206 answer without a readable Content-Range (cross-origin servers must expose it)`);
    }
    if (m[3] === '*') throw new IoError(`${name}: the server does not say the file's size (Content-Range */*)`);
    total = Number(m[3]);
    const first = Number(m[1]);
    const end = Number(m[2]);
    const want = Math.min(last, total - 1);
    if (first !== offset || end !== want) {
      throw new IoError(`${name}: asked for bytes ${offset}..${last}, the server sent ${first}..${end}`);
    }
    let body;
    try {
      body = new Uint8Array(await res.arrayBuffer());
    } catch (e) {
      throw new IoError(`${name}: reading the body of bytes ${offset}..${last} failed: ${e.message}`, { cause: e });
    }
    stats.bytes += body.length;
    if (body.length !== end - first + 1) {
      throw new IoError(`${name}: short read: ${body.length} bytes of ${end - first + 1} at offset ${offset}`);
    }
    return body;
  }
  return {
    name,
    stats,
    read,
    size: async () => {
      if (total === null) await read(0, 1);
      return total;
    },
  };
}

// Turns what BrickFile.open accepts into a source.
export function toSource(src, options = {}) {
  if (typeof src === 'string' || src instanceof URL) return fetchSource(src, options);
  if (src instanceof Uint8Array || src instanceof ArrayBuffer) return memorySource(src, options.name);
  if (src && typeof src.read === 'function') {
    if (typeof src.size === 'function' && typeof src.name === 'string') return src; // already a source
    const size = src.size;
    return {
      name: src.name ?? options.name ?? 'source',
      read: (offset, length) => src.read(offset, length),
      size: async () => (typeof size === 'function' ? size.call(src) : size),
      stats: src.stats,
      close: typeof src.close === 'function' ? () => src.close() : undefined,
    };
  }
  throw new TypeError('BrickFile.open wants a URL, bytes, or a source with read(offset, length) and size');
}
