#!/usr/bin/env bash
# The main job on a built-in dataset: set up, build, convert a synthetic CT
# volume (256x256x192, int16, anisotropic spacing) into out/demo-ct.brick,
# verify it, print its inspection, and render it with brick-view: the converged
# image, the classification image and the convergence sequence (out/demo-ct-frames/).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh" "$root/build" >/dev/null
mkdir -p "$root/out"
bin="$root/build/tools"
out="$root/out/demo-ct.brick"
"$bin/converter/brick-convert" synth:ct:256x256x192:i16 --spacing 0.7,0.7,1.25 --brick 32 --ghost 2 -o "$out"
"$bin/inspect/brick-inspect" "$out" --verify
"$bin/inspect/brick-inspect" "$out"
rm -rf "$root/out/demo-ct-frames"
"$bin/viewer/brick-view" "$out" -o "$root/out/demo-ct.png" --size 960x540 --tf ct-bone --shading --zoom 1.3 \
  --pool 32MiB --classify "$root/out/demo-ct-classes.png" --progress-frames "$root/out/demo-ct-frames" \
  --stats "$root/out/demo-ct-stats.json"
"$bin/viewer/brick-view" "$out" -o "$root/out/demo-ct-reference.png" --size 960x540 --tf ct-bone --shading --zoom 1.3 \
  --reference --compare "$root/out/demo-ct.png"
echo
echo "demo: the .brick file is at $out; renders in $root/out/demo-ct*.png and $root/out/demo-ct-frames/"
