// Shared by the tests: the C++ tools (the reference), a scratch directory, raw inputs
// with extreme values, and a JSON reader that keeps 64-bit integers exact.
import { spawn, spawnSync } from 'node:child_process';
import { createServer } from 'node:http';
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../../..');

// The tools under test: from the environment (ctest passes the built targets), else the
// default Release build tree. A missing tool fails the tests; nothing is skipped.
export const tools = {
  convert: process.env.BRICK_CONVERT ?? join(root, 'build/tools/converter/brick-convert'),
  inspect: process.env.BRICK_INSPECT ?? join(root, 'build/tools/inspect/brick-inspect'),
  serve: process.env.BRICK_SERVE ?? join(root, 'build/tools/serve/brick-serve'),
};
for (const [name, path] of Object.entries(tools)) {
  if (!existsSync(path)) throw new Error(`brick-${name} not found at ${path}: build first (scripts/build.sh build)`);
}

export function scratchDir(t, label) {
  const dir = mkdtempSync(join(tmpdir(), `brickjs-${label}-`));
  t.after(() => rmSync(dir, { recursive: true, force: true }));
  return dir;
}

function run(tool, args) {
  const r = spawnSync(tool, args, { encoding: 'buffer', maxBuffer: 1 << 30 });
  if (r.error) throw r.error;
  return { status: r.status, stdout: r.stdout, stderr: r.stderr.toString() };
}

export function convert(args) {
  const r = run(tools.convert, [...args, '--quiet']);
  if (r.status !== 0) throw new Error(`brick-convert ${args.join(' ')} failed (${r.status}): ${r.stderr}`);
}

export function inspect(args) {
  return run(tools.inspect, args);
}

export function inspectJson(args) {
  const r = inspect(args);
  if (r.status !== 0) throw new Error(`brick-inspect ${args.join(' ')} failed (${r.status}): ${r.stderr}`);
  return parseJsonExact(r.stdout.toString());
}

// JSON.parse, but integers of 16+ digits (u64/i64 values, checksums) become BigInts.
export function parseJsonExact(text) {
  const quoted = text.replace(/([:[,]\s*)(-?\d{16,})(?=\s*[,\]}])/g, '$1"#big#$2"');
  return JSON.parse(quoted, (_, v) => (typeof v === 'string' && v.startsWith('#big#') ? BigInt(v.slice(5)) : v));
}

// brick-inspect's JSON form of one min/max scalar (inspect_describe.cpp scalar_json).
export function scalarJson(value) {
  if (typeof value === 'bigint') return value;
  if (Number.isNaN(value)) return 'nan';
  if (value === Infinity) return 'inf';
  if (value === -Infinity) return '-inf';
  return value;
}

export function sameScalar(a, b) {
  if (typeof a === 'bigint' || typeof b === 'bigint') return BigInt(a) === BigInt(b);
  return Object.is(a, b) || (a === b && a !== 0);
}

export function extractBrick(file, k, p, dir) {
  const out = join(dir, `brick-${k}-${p.join('-')}.raw`);
  const r = inspect([file, '--extract-brick', `${k},${p[0]},${p[1]},${p[2]}`, '-o', out, '--quiet']);
  if (r.status !== 0) throw new Error(`--extract-brick ${k},${p} failed (${r.status}): ${r.stderr}`);
  const bytes = readFileSync(out);
  rmSync(out);
  return new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength);
}

export function extractLevel(file, k, dir) {
  const out = join(dir, `level-${k}.raw`);
  const r = inspect([file, '--extract-level', String(k), '-o', out, '--quiet']);
  if (r.status !== 0) throw new Error(`--extract-level ${k} failed (${r.status}): ${r.stderr}`);
  const bytes = readFileSync(out);
  rmSync(out);
  return new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength);
}

export function bytesOf(typed) {
  return new Uint8Array(typed.buffer, typed.byteOffset, typed.byteLength);
}

export function equalBytes(a, b) {
  return a.length === b.length && Buffer.compare(Buffer.from(a.buffer, a.byteOffset, a.length), Buffer.from(b.buffer, b.byteOffset, b.length)) === 0;
}

// A deterministic generator (splitmix64 low bits) so every run converts the same inputs.
export function rng(seed) {
  let s = BigInt(seed);
  return () => {
    s = (s + 0x9e3779b97f4a7c15n) & 0xffffffffffffffffn;
    let z = s;
    z = ((z ^ (z >> 30n)) * 0xbf58476d1ce4e5b9n) & 0xffffffffffffffffn;
    z = ((z ^ (z >> 27n)) * 0x94d049bb133111ebn) & 0xffffffffffffffffn;
    return z ^ (z >> 31n);
  };
}

const SIZES = { u8: 1, i8: 1, u16: 2, i16: 2, u32: 4, i32: 4, u64: 8, i64: 8, f32: 4, f64: 8 };

// Raw little-endian voxels for brick-convert: a smooth field (so codecs and shuffle have
// something to do), noise, a constant slab (constant bricks), and the type's extremes
// — 0/min/max for integers; NaN, ±Inf, −0, subnormals and the largest finite for floats.
export function writeRaw(path, type, components, dims, { seed = 1, specials = true } = {}) {
  const s = SIZES[type];
  const n = dims[0] * dims[1] * dims[2] * components;
  const buf = new DataView(new ArrayBuffer(n * s));
  const next = rng(seed);
  const extremes = {
    u8: [0, 255], i8: [-128, 127], u16: [0, 65535], i16: [-32768, 32767], u32: [0, 4294967295],
    i32: [-2147483648, 2147483647], u64: [0n, 18446744073709551615n], i64: [-9223372036854775808n, 9223372036854775807n],
    f32: [NaN, Infinity, -Infinity, -0, 1.4e-45, 3.4028234663852886e38, -3.4028234663852886e38, 1.17549435e-38],
    f64: [NaN, Infinity, -Infinity, -0, 5e-324, 1.7976931348623157e308, -1.7976931348623157e308, 2.2250738585072014e-308],
  }[type];
  for (let z = 0, i = 0; z < dims[2]; z++) {
    for (let y = 0; y < dims[1]; y++) {
      for (let x = 0; x < dims[0]; x++) {
        for (let c = 0; c < components; c++, i++) {
          const r = Number(next() & 0xffffn) / 65536;
          const smooth = Math.sin(x * 0.3 + c) + Math.cos(y * 0.2) + z * 0.05;
          let v;
          if (z >= dims[2] - Math.floor(dims[2] / 3) && dims[2] > 2) v = 7; // a constant slab at the top
          else if (specials && r < 0.02) v = extremes[Math.floor(r * 50 * extremes.length) % extremes.length];
          else if (type.startsWith('f')) v = smooth * 1000 + r;
          else v = Math.round((smooth + 3) * 20 + r * 4);
          put(buf, type, i * s, v);
        }
      }
    }
  }
  writeFileSync(path, new Uint8Array(buf.buffer));
}

function put(view, type, at, v) {
  switch (type) {
    case 'u8': return view.setUint8(at, Number(v) & 0xff);
    case 'i8': return view.setInt8(at, Number(v));
    case 'u16': return view.setUint16(at, Number(v), true);
    case 'i16': return view.setInt16(at, Number(v), true);
    case 'u32': return view.setUint32(at, Number(v), true);
    case 'i32': return view.setInt32(at, Number(v), true);
    case 'u64': return view.setBigUint64(at, BigInt(v), true);
    case 'i64': return view.setBigInt64(at, BigInt(v), true);
    case 'f32': return view.setFloat32(at, v, true);
    default: return view.setFloat64(at, v, true);
  }
}

// A loopback HTTP server for `dir`, logging every request. mode: 'range' (RFC 9110 single
// ranges), 'ignore-range' (always 200), 'short' (206 with a body cut in half). `onPost`
// receives POSTed bodies (how a page in the browser test reports back).
export async function serve(t, dir, mode = 'range', { onPost } = {}) {
  const log = [];
  const server = createServer((req, res) => {
    if (req.method === 'POST' && onPost) {
      const chunks = [];
      req.on('data', (c) => chunks.push(c));
      req.on('end', () => {
        res.end('ok');
        onPost(req.url, Buffer.concat(chunks).toString());
      });
      return;
    }
    let data;
    try {
      data = readFileSync(join(dir, decodeURIComponent(new URL(req.url, 'http://x').pathname).replace(/^\/+/, '')));
    } catch {
      res.writeHead(404).end('not found');
      return;
    }
    const range = req.headers.range;
    log.push({ url: req.url, range });
    const m = /^bytes=(\d+)-(\d*)$/.exec(range ?? '');
    if (mode === 'ignore-range' || !m) {
      res.writeHead(200, { 'Content-Length': data.length, 'Accept-Ranges': 'none', 'Content-Type': contentType(req.url) }).end(data);
      return;
    }
    const first = Number(m[1]);
    if (first >= data.length) {
      res.writeHead(416, { 'Content-Range': `bytes */${data.length}` }).end();
      return;
    }
    const last = Math.min(m[2] === '' ? data.length - 1 : Number(m[2]), data.length - 1);
    const body = data.subarray(first, last + 1);
    res.writeHead(206, { 'Content-Range': `bytes ${first}-${last}/${data.length}`, 'Content-Length': body.length });
    if (mode === 'short') {
      res.write(body.subarray(0, Math.floor(body.length / 2)));
      res.destroy();
      return;
    }
    res.end(body);
  });
  await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
  t.after(() => new Promise((ok) => {
    server.close(ok);
    server.closeAllConnections(); // a browser keeps its connections alive
  }));
  return { base: `http://127.0.0.1:${server.address().port}/`, log };
}

function contentType(url) {
  if (/\.m?js(\?|$)/.test(url)) return 'text/javascript';
  if (/\.html(\?|$)/.test(url)) return 'text/html';
  if (/\.wasm(\?|$)/.test(url)) return 'application/wasm';
  return 'application/octet-stream';
}

// Starts brick-serve on a free loopback port for `paths`; resolves to its start-up JSON
// (`url`, `datasets`). Stopped when the test ends.
export async function startBrickServe(t, paths) {
  const child = spawn(tools.serve, [...paths, '--port', '0', '--json'], { stdio: ['ignore', 'pipe', 'pipe'] });
  t.after(() => child.kill('SIGTERM'));
  let out = '';
  let err = '';
  child.stderr.on('data', (d) => (err += d));
  return new Promise((ok, fail) => {
    child.stdout.on('data', (d) => {
      out += d;
      const line = out.split('\n')[0];
      if (out.includes('\n')) {
        try {
          ok(JSON.parse(line));
        } catch (e) {
          fail(new Error(`brick-serve printed ${line}: ${e.message}`));
        }
      }
    });
    child.on('exit', (code) => fail(new Error(`brick-serve exited (${code}): ${err}`)));
  });
}
