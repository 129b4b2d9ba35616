// The page: settings from the URL, a file from ?url= or the file picker, the
// frame loop (a frame whenever the view has not converged), the overlay, mouse
// orbit and zoom, and the controls. `window.brickViewer` exposes the state to
// tests and benchmarks: { state, error, viewer, summary, last }.
import { parseParams } from './params.js';
import { PRESET_NAMES } from './transfer_function.js';
import { Viewer } from './viewer.js';
import { formatOverlay } from './overlay.js';
import { attachOrbit } from './orbit.js';

const $ = (id) => document.getElementById(id);
const api = { state: 'idle', error: null, viewer: null, summary: null, last: null };
window.brickViewer = api;

function fail(e) {
  api.state = 'error';
  api.error = String(e?.message ?? e);
  $('overlay').textContent = `error: ${api.error}`;
  $('overlay').classList.add('error');
  console.error(`brick viewer: ${api.error}`);
}

// A picked file as a reader source: slices read on demand, never the whole file.
function fileSource(file) {
  const stats = { requests: 0, bytes: 0 };
  return {
    name: file.name,
    stats,
    size: async () => file.size,
    read: async (offset, length) => {
      stats.requests++;
      const b = new Uint8Array(await file.slice(offset, offset + length).arrayBuffer());
      stats.bytes += b.length;
      return b;
    },
  };
}

let settings;
try {
  settings = parseParams(location.search);
} catch (e) {
  fail(e);
}

function setupControls() {
  const tf = $('tf');
  const names = PRESET_NAMES.includes(settings.tf) ? PRESET_NAMES : [...PRESET_NAMES, settings.tf];
  for (const n of names) tf.add(new Option(n.length > 24 ? 'custom' : n, n, false, n === settings.tf));
  $('mode').value = settings.mode;
  $('shading').checked = settings.shading;
  $('lodBias').value = settings.lodBias;
  $('lodBiasValue').value = settings.lodBias;
  const change = (c) => {
    if (!api.viewer) return;
    try {
      api.viewer.setView(c);
    } catch (e) {
      fail(e);
    }
  };
  tf.onchange = () => change({ tf: tf.value });
  $('mode').onchange = () => change({ mode: $('mode').value });
  $('shading').onchange = () => change({ shading: $('shading').checked });
  $('lodBias').oninput = () => {
    $('lodBiasValue').value = $('lodBias').value;
    change({ lodBias: Number($('lodBias').value) });
  };
  $('file').onchange = () => {
    const f = $('file').files[0];
    if (f) start(fileSource(f));
  };
}

const nextFrame = () => new Promise((ok) => requestAnimationFrame(() => ok()));

let generation = 0;
async function start(src) {
  const mine = ++generation;
  api.state = 'loading';
  $('overlay').classList.remove('error');
  $('overlay').textContent = 'opening…';
  let viewer;
  try {
    viewer = await Viewer.open($('view'), src, settings);
  } catch (e) {
    fail(e);
    return;
  }
  api.viewer = viewer;
  if (!viewer.settings.autorun) {
    api.state = 'ready'; // driven from outside: viewer.setView(), viewer.runToConvergence()
    return;
  }
  attachOrbit($('view'), viewer);
  while (mine === generation) {
    const v = viewer.view;
    if (!v.converged && !v.stalled && v.frames < viewer.settings.maxFrames) {
      api.state = 'running';
      try {
        api.last = await viewer.step();
      } catch (e) {
        fail(e);
        return;
      }
      api.summary = viewer.summary();
      $('overlay').textContent = formatOverlay(viewer, api.last, api.summary);
    } else {
      api.state = v.converged ? 'converged' : v.stalled ? 'stalled' : 'gave-up';
    }
    await nextFrame();
  }
}

if (settings) {
  setupControls();
  if (settings.url) start(new URL(settings.url, location.href).href);
  else $('overlay').textContent = 'pick a .brick file, or open this page with ?url=FILE.brick';
}
