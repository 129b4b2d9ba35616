// The C++ tools the viewer is checked against (ctest passes the built targets; else
// the default Release build tree), a scratch directory, and brick-serve --web.
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../../..');

export const tools = {
  convert: process.env.BRICK_CONVERT ?? join(root, 'build/tools/converter/brick-convert'),
  view: process.env.BRICK_VIEW ?? join(root, 'build/tools/viewer/brick-view'),
  serve: process.env.BRICK_SERVE ?? join(root, 'build/tools/serve/brick-serve'),
};
for (const [name, path] of Object.entries(tools)) {
  if (!existsSync(path)) throw new Error(`brick-${name} not found at ${path}: build first (scripts/build.sh build)`);
}

export function scratchDir(t, label) {
  const dir = mkdtempSync(join(tmpdir(), `brickviewer-${label}-`));
  t.after(() => rmSync(dir, { recursive: true, force: true }));
  return dir;
}

export function run(tool, args) {
  const r = spawnSync(tool, args, { encoding: 'utf8', maxBuffer: 1 << 26 });
  if (r.error) throw r.error;
  if (r.status !== 0) throw new Error(`${tool} ${args.join(' ')} failed (${r.status}): ${r.stderr}`);
  return r.stdout;
}

// brick-serve over `files`, with `serveArgs` (e.g. ['--web']); resolves to its --json index.
// Stopped (SIGTERM, then its process group SIGKILL) after the test.
export async function startServe(t, files, serveArgs = ['--web']) {
  const child = spawn(tools.serve, [...serveArgs, ...files, '--port', '0', '--json'], { stdio: ['ignore', 'pipe', 'pipe'], detached: true });
  t.after(() => {
    try {
      process.kill(-child.pid, 'SIGKILL');
    } catch {
      // already gone
    }
  });
  let err = '';
  child.stderr.on('data', (d) => (err += d));
  return new Promise((ok, fail) => {
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const nl = out.indexOf('\n');
      if (nl >= 0) ok(JSON.parse(out.slice(0, nl)));
    });
    child.on('exit', (code) => fail(new Error(`brick-serve exited (${code}): ${err}`)));
  });
}

// PSNR of two PNGs by brick-view --compare (spec/RENDERING.md §5).
export function comparePng(a, b) {
  const j = JSON.parse(run(tools.view, ['--compare', a, b, '--json']));
  return { psnr: j.psnr_db === 'inf' ? Infinity : j.psnr_db, max: j.max_channel_error };
}
