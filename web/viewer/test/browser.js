// Debian's Chromium, headless, with software WebGL (SwiftShader through ANGLE: no
// GPU needed), driven through the DevTools protocol by playwright-core (no browser
// download: the system binary). Shared by the tests and the benchmark.
import { spawnSync } from 'node:child_process';
import { chromium } from 'playwright-core';

// The flags: software WebGL; no sandbox as root; nothing that phones home (this
// machine's closed network otherwise floods refused connections). playwright-core
// gives every launch a fresh temporary profile (--user-data-dir).
export const CHROMIUM_FLAGS = [
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--no-first-run',
  '--disable-quic',
  '--disable-default-apps',
  '--disable-extensions',
  ...(process.getuid?.() === 0 ? ['--no-sandbox'] : []),
];

// BRICK_CHROMIUM, else the headless shell (starts fastest), else the full browser.
export function findChromium() {
  const names = [process.env.BRICK_CHROMIUM, '/usr/bin/chromium-headless-shell', '/usr/bin/chromium'].filter(Boolean);
  for (const name of names) {
    if (spawnSync(name, ['--version'], { timeout: 30000 }).status === 0) return name;
  }
  throw new Error(`no Chromium among ${names.join(', ')}: run scripts/setup.sh`);
}

// Launches the browser; `t.after` closes it and, should it hang, kills its process
// group (Chromium's helpers share it; playwright starts it detached).
export async function launch(t) {
  const executablePath = findChromium();
  // A server, not launch(): its process is ours to kill should the protocol hang.
  const server = await chromium.launchServer({ executablePath, headless: true, args: CHROMIUM_FLAGS, timeout: 60000 });
  const pid = server.process()?.pid;
  const browser = await chromium.connect(server.wsEndpoint(), { timeout: 60000 });
  const kill = () => {
    try {
      if (pid) process.kill(-pid, 'SIGKILL');
    } catch {
      // already gone
    }
  };
  if (t) {
    t.after(async () => {
      const timer = setTimeout(kill, 10000);
      await browser.close().catch(() => {});
      await server.close().catch(() => {});
      clearTimeout(timer);
      kill();
    });
  }
  return { browser, executablePath, kill };
}

// A page whose console errors, warnings (WebGL reports its errors as warnings) and
// uncaught exceptions are collected: a test fails on any of them.
export async function openPage(browser, url, { width = 256, height = 256 } = {}) {
  const page = await browser.newPage({ viewport: { width: width + 400, height: height + 110 } });
  const problems = [];
  page.on('console', (m) => {
    if (m.type() === 'error' || m.type() === 'warning') problems.push(`console ${m.type()}: ${m.text()}`);
  });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('crash', () => problems.push('the page crashed'));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  await page.goto(url);
  return { page, problems };
}

// Waits until the viewer's view has converged (or stalled, or failed); returns its
// state, summary and frames. Gives up early when the page reports a problem.
export async function settle(page, problems, timeoutMs = 240000) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const state = await page.evaluate(() => window.brickViewer?.state);
    if (['converged', 'stalled', 'gave-up', 'error'].includes(state)) break;
    if (problems.length) throw new Error(`the page reported problems: ${problems.join('; ')}`);
    if (Date.now() > end) throw new Error(`the viewer did not settle in ${timeoutMs / 1000} s (state ${state})`);
    await new Promise((ok) => setTimeout(ok, 100));
  }
  return page.evaluate(() => ({ state: window.brickViewer.state, error: window.brickViewer.error, summary: window.brickViewer.summary,
    frames: window.brickViewer.viewer?.frames.slice(-window.brickViewer.viewer.view.frames) }));
}

// The viewer's last frame as 8-bit RGB rows from the top.
export async function readImage(page) {
  const { width, height, data } = await page.evaluate(async () => {
    const img = await window.brickViewer.viewer.readImage();
    let s = '';
    for (let i = 0; i < img.rgb.length; i += 8192) s += String.fromCharCode(...img.rgb.subarray(i, i + 8192));
    return { width: img.width, height: img.height, data: btoa(s) };
  });
  return { width, height, rgb: new Uint8Array(Buffer.from(data, 'base64')) };
}
