#!/usr/bin/env bash
# The main job on a built-in dataset: set up, build, convert a synthetic CT
# volume (256x256x192, int16, anisotropic spacing) into out/demo-ct.brick,
# verify it and print its inspection.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh" "$root/build" >/dev/null
mkdir -p "$root/out"
bin="$root/build/tools"
out="$root/out/demo-ct.brick"
"$bin/converter/brick-convert" synth:ct:256x256x192:i16 --spacing 0.7,0.7,1.25 -o "$out"
"$bin/inspect/brick-inspect" "$out" --verify
"$bin/inspect/brick-inspect" "$out"
echo
echo "demo: the .brick file is at $out"
