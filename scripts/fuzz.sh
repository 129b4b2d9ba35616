#!/usr/bin/env bash
# Runs one libFuzzer target (fuzz/) with ASan + UBSan for a bounded time.
#   scripts/fuzz.sh --list                 the target names, one per line
#   scripts/fuzz.sh TARGET SECONDS [ARGS]  build (build-fuzz, Clang), make the seed corpus,
#                                          fuzz; exit 0 when nothing was found
#   scripts/fuzz.sh --build                only configure and build build-fuzz and the seeds
# The seeds (build-fuzz/fuzz/seeds/KIND) are .brick files of every codec, filter and
# type the library writes, the golden files (tests/golden) and their parts, and for the
# importer targets the files of each format in fuzz/seeds/KIND; what the
# fuzzer adds goes to build-fuzz/fuzz/corpus/TARGET, findings to
# build-fuzz/fuzz/artifacts/TARGET/. Memory is capped (-rss_limit_mb, -malloc_limit_mb);
# the targets also check the limits of brickfmt/memory_limits.hpp themselves.
# ARGS go to libFuzzer (e.g. -runs=1000000 instead of a time, or a crash file to replay).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BRICKFMT_FUZZ_BUILD:-$root/build-fuzz}"
lines() { sed -n 's/^brickfmt_fuzz_target(\([a-z0-9_]*\) *SEEDS \([a-z0-9_]*\) *MAX_LEN \([0-9]*\).*/\1 \2 \3/p' "$root/fuzz/CMakeLists.txt"; }

if [ "${1:-}" = "--list" ]; then
  lines | cut -d' ' -f1
  exit 0
fi
if [ $# -lt 1 ] || { [ "$1" != "--build" ] && [ $# -lt 2 ]; }; then
  echo "usage: scripts/fuzz.sh --list | --build | TARGET SECONDS [libFuzzer args]" >&2
  exit 2
fi

# The importer targets link the tools' importers: the tree is configured with the tools
# (a tree configured without them, by an older fuzz.sh, is configured again), but only
# the fuzz targets, the seed maker and what they link are built.
if [ ! -f "$build/build.ninja" ] || ! grep -q '^BRICKFMT_BUILD_TOOLS:BOOL=ON$' "$build/CMakeCache.txt"; then
  # -O1 with assertions on: libFuzzer's advice, faster to build than -O2, and every assert
  # on an invariant becomes a check the fuzzers can trip.
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" \
    -DCMAKE_C_FLAGS_DEBUG="-O1 -g" -DBRICKFMT_FUZZ=ON -DBRICKFMT_BUILD_TESTS=OFF -DBRICKFMT_BUILD_BENCH=OFF \
    -DBRICKFMT_BUILD_TOOLS=ON >/dev/null
fi
mapfile -t build_targets < <(lines | awk '{print "fuzz_" $1}')
if ! cmake --build "$build" -j "${BRICKFMT_JOBS:-2}" --target "${build_targets[@]}" fuzz_seeds \
  >"$build/fuzz-build.log" 2>&1; then
  tail -30 "$build/fuzz-build.log" >&2
  exit 1
fi
seeds="$build/fuzz/seeds"
stamp="$seeds/.made"
if [ ! -f "$stamp" ] || [ "$build/fuzz/fuzz_seeds" -nt "$stamp" ] ||
  [ -n "$(find "$root/tests/golden" -newer "$stamp" -name '*.brick' 2>/dev/null | head -1)" ]; then
  rm -rf "$seeds"
  ASAN_OPTIONS=detect_leaks=0 "$build/fuzz/fuzz_seeds" "$seeds" "$root/tests/golden" >/dev/null
  touch "$stamp"
fi
[ "$1" = "--build" ] && exit 0

target="$1"
seconds="$2"
shift 2
line="$(lines | awk -v t="$target" '$1 == t')"
if [ -z "$line" ]; then
  echo "scripts/fuzz.sh: no target '$target' (scripts/fuzz.sh --list)" >&2
  exit 2
fi
read -r _ kind max_len <<<"$line"
# Seeds in the repository (fuzz/seeds/KIND: the importers' files) or made by fuzz_seeds.
seed_dir="$seeds/$kind"
[ -d "$root/fuzz/seeds/$kind" ] && seed_dir="$root/fuzz/seeds/$kind"
corpus="$build/fuzz/corpus/$target"
artifacts="$build/fuzz/artifacts/$target"
mkdir -p "$corpus" "$artifacts"
# Leaks: libFuzzer checks them itself per input (-detect_leaks=1).
status=0
ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1}" UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}" \
  nice -n 19 timeout --kill-after=30 $((seconds + 120)) "$build/fuzz/fuzz_$target" \
  -max_total_time="$seconds" -max_len="$max_len" -rss_limit_mb=2048 -malloc_limit_mb=256 -timeout=60 \
  -print_final_stats=1 -artifact_prefix="$artifacts/" "$@" "$corpus" "$seed_dir" || status=$?
if [ "$status" -ne 0 ]; then
  echo "scripts/fuzz.sh: $target found a problem (exit $status); inputs in $artifacts/" >&2
  ls "$artifacts" >&2 || true
  exit 1
fi
echo "scripts/fuzz.sh: $target: nothing found in ${seconds} s"
