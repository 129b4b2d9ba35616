#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, then configures, builds and
# runs tests/install/consumer against it with find_package(brickfmt).
set -euo pipefail
build_dir="$1"
src_dir="$(cd "$(dirname "$0")" && pwd)/consumer"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
cmake -S "$src_dir" -B "$work/build" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/build" >/dev/null
"$work/build/consumer" "$work/out.brick"
test -x "$work/prefix/bin/brick-convert"
test -x "$work/prefix/bin/brick-inspect"
test -x "$work/prefix/bin/brick-rebrick"
# The Python package, where it was built: importable from the prefix with its one PYTHONPATH line.
if ls "$build_dir"/python/brickfmt/_brickfmt*.so >/dev/null 2>&1; then
  site="$(echo "$work"/prefix/lib/python3*/dist-packages)"
  (cd "$work" && PYTHONPATH="$site" /usr/bin/python3 -c "
import numpy as np, brickfmt
assert brickfmt.__file__.startswith('$site'), brickfmt.__file__
f = brickfmt.open('out.brick')
assert f.shape == (5, 10, 20) and f[4, 9, 19] == 999
r = brickfmt.convert('synth:sphere:8x8x8:u8', 'sphere.brick')  # loads the importers module too
assert brickfmt.open('sphere.brick').shape == (8, 8, 8)
")
  echo "install test: python package in $site: ok"
fi
# The in-situ pieces: the C header and Fortran module, and an installed brick-capture that
# finds its interposer and captures a program's write (Python's open/write, through libc).
test -f "$work/prefix/include/brickfmt/stream.h"
test -f "$work/prefix/include/brickfmt/brickfmt_stream.f90"
(cd "$work" && "$work/prefix/bin/brick-capture" --capture 'pattern=x_*.raw;dims=4,4,4;type=u8' -- \
  python3 -c "open('x_1.raw', 'wb').write(bytes(range(64)))")
test -s "$work/x_1.brick"
test -s "$work/x.series.json"
echo "install test: ok"
