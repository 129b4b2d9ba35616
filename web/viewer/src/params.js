// The viewer's settings from URL parameters — brick-view's option names and
// defaults, so that one view can be given to both:
//
//   ?url=/ct.brick&azimuth=30&elevation=20&distance=0&zoom=1&fov=30&size=256x256
//   &tf=ct-bone&mode=dvr&shading=1&iso=300&rate=1&lod-bias=0&ert=0.99
//   &pool=256MiB&policy=frame-aware&strategy=greedy&component=0&range=lo,hi
//
// `tf` is a preset name, or the JSON / text form brick-view reads from a file
// (text lines may be separated by ';' in a URL). Sizes take brick-view's units
// (KiB, MiB, GiB, also KB/MB/GB and plain bytes).
import { DEFAULT_CAMERA } from './camera.js';

export const DEFAULTS = Object.freeze({
  url: null,
  ...DEFAULT_CAMERA,
  tf: 'grey',
  mode: 'dvr',
  shading: false,
  iso: null, // physical units; null = the middle of the data's range
  rate: 1,
  lodBias: 0,
  ert: 0.99,
  pool: 256 * 2 ** 20,
  policy: 'frame-aware',
  strategy: 'greedy',
  component: 0,
  range: null,
  maxFrames: 500,
  requests: 16384, // bound of the request set (brick-view's --missing-capacity)
  maxSteps: 65536, // brick visits per ray per frame before it yields to the next frame
  autorun: true, // false: the page opens the file and waits to be driven (benchmarks)
});

export function parseSize(text) {
  const m = /^\s*(\d+(?:\.\d+)?)\s*([KMGT]i?B?|B)?\s*$/i.exec(String(text));
  if (!m) throw new Error(`not a size: '${text}' (e.g. 256MiB)`);
  const units = { '': 1, B: 1, K: 2 ** 10, M: 2 ** 20, G: 2 ** 30, T: 2 ** 40 };
  const u = (m[2] ?? '').toUpperCase();
  const base = u.startsWith('B') || u === '' ? 1 : units[u[0]];
  return Math.floor(Number(m[1]) * base);
}

function number(name, text, lo, hi) {
  const v = Number(text);
  if (!Number.isFinite(v) || !(v >= lo && v <= hi)) throw new Error(`${name} must be a number in [${lo}, ${hi}], got '${text}'`);
  return v;
}

function flag(text) {
  return text === '' || text === '1' || text === 'true' || text === 'on' || text === 'yes';
}

export function parseParams(search) {
  const q = new URLSearchParams(search);
  const s = { ...DEFAULTS };
  const get = (name) => q.get(name);
  if (get('url')) s.url = get('url');
  for (const [name, key, lo, hi] of [['azimuth', 'azimuth', -1e6, 1e6], ['elevation', 'elevation', -90, 90],
    ['distance', 'distance', 0, 1e6], ['zoom', 'zoom', 1e-6, 1e6], ['fov', 'fov', 1e-3, 179.999],
    ['rate', 'rate', 1e-3, 64], ['lod-bias', 'lodBias', -64, 64], ['ert', 'ert', 1e-6, 1],
    ['component', 'component', 0, 65535], ['max-frames', 'maxFrames', 1, 1e6], ['requests', 'requests', 16, 1 << 24],
    ['max-steps', 'maxSteps', 1, 1 << 24]]) {
    if (get(name) !== null) s[key] = number(name, get(name), lo, hi);
  }
  if (!(s.rate > 0)) throw new Error('rate must be positive');
  if (get('size') !== null) {
    const m = /^(\d+)[xX](\d+)$/.exec(get('size'));
    if (!m || +m[1] < 1 || +m[2] < 1 || +m[1] > 8192 || +m[2] > 8192) throw new Error(`size must be WxH (1..8192), got '${get('size')}'`);
    s.width = +m[1];
    s.height = +m[2];
  }
  if (get('tf') !== null) s.tf = get('tf');
  if (get('mode') !== null) {
    if (!['dvr', 'mip', 'iso'].includes(get('mode'))) throw new Error(`mode must be dvr, mip or iso, got '${get('mode')}'`);
    s.mode = get('mode');
  }
  if (get('shading') !== null) s.shading = flag(get('shading'));
  if (get('autorun') !== null) s.autorun = flag(get('autorun'));
  if (get('iso') !== null) s.iso = number('iso', get('iso'), -Number.MAX_VALUE, Number.MAX_VALUE);
  if (get('pool') !== null) s.pool = parseSize(get('pool'));
  if (get('policy') !== null) {
    if (!['frame-aware', 'lru'].includes(get('policy'))) throw new Error(`policy must be frame-aware or lru`);
    s.policy = get('policy');
  }
  if (get('strategy') !== null) {
    if (!['greedy', 'global'].includes(get('strategy'))) throw new Error(`strategy must be greedy or global`);
    s.strategy = get('strategy');
  }
  if (get('range') !== null) {
    const r = get('range').split(',').map(Number);
    if (r.length !== 2 || !r.every(Number.isFinite) || !(r[1] > r[0])) throw new Error('range must be LO,HI with LO < HI');
    s.range = r;
  }
  return s;
}
