// Decode throughput of the JavaScript reader: reads every brick of each file (with ghosts)
// `--repeat` times from a file source and prints raw MB/s per file, with the codecs used.
//   node bench/read_bench.mjs [--repeat N] a.brick [b.brick ...]
import { openBrickFile } from '../src/node.js';

const args = process.argv.slice(2);
let repeat = 3;
const files = [];
for (let i = 0; i < args.length; i++) {
  if (args[i] === '--repeat') repeat = Number(args[++i]);
  else files.push(args[i]);
}
if (files.length === 0 || !(repeat >= 1)) {
  console.error('usage: node bench/read_bench.mjs [--repeat N] FILE.brick...');
  process.exit(2);
}
console.log('| file | codecs | bricks | raw MB | stored MB | best s | raw MB/s |');
console.log('| --- | --- | --- | --- | --- | --- | --- |');
for (const path of files) {
  const f = await openBrickFile(path);
  const list = f.levels.flatMap((lv) => f.bricks(lv.level));
  const codecs = [...new Set(list.map((r) => r.codec + (r.shuffle ? '+shuffle' : '')))].join(', ');
  const stored = list.reduce((s, r) => s + r.storedBytes, 0);
  let best = Infinity;
  let raw = 0;
  for (let n = 0; n < repeat; n++) {
    const t0 = performance.now();
    raw = 0;
    for (const r of list) raw += (await f.readBrick(r.level, [r.x, r.y, r.z])).byteLength;
    best = Math.min(best, (performance.now() - t0) / 1000);
  }
  await f.close();
  const mb = (x) => (x / 1e6).toFixed(2);
  console.log(`| ${path} | ${codecs} | ${list.length} | ${mb(raw)} | ${mb(stored)} | ${best.toFixed(3)} | ${(raw / 1e6 / best).toFixed(1)} |`);
}
