#!/usr/bin/env bash
# The capture's cost on the simulation's own thread, in instructions (valgrind callgrind,
# one count per thread): independent of the machine's load, unlike the wall times of
# insitu_bench.sh. User-space instructions only: the kernel's work for write() is not
# counted (so passthrough=0, which skips it, looks dearer here than it is).
#   bench/insitu_instructions.sh [BUILD_DIR] [N] [STEPS] [ITERS]     (defaults: build 128 4 3)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
n="${2:-128}" steps="${3:-4}" iters="${4:-3}"
heat="$build/tests/insitu/heat_sim" lib="$build/tools/capture/libbrick_capture.so"
work="$(mktemp -d "${TMPDIR:-/tmp}/insitu-cg.XXXXXX")"
trap 'rm -rf "$work"' EXIT
spec="pattern=heat_*.raw;dims=$n,$n,$n;type=f32"
count() {  # count NAME [env...]: prints "NAME sim_thread_Ir helper_Ir"
  local name="$1"
  shift
  mkdir -p "$work/$name"
  env "$@" valgrind --tool=callgrind --separate-threads=yes --callgrind-out-file="$work/$name.out.%p" \
    "$heat" "$work/$name" "$n" "$n" "$n" "$steps" "$iters" >/dev/null 2>"$work/$name.log"
  local sim helper
  sim=$(grep -h '^summary:' "$work/$name".out.*-01 | awk '{print $2}')
  helper=$( (cat "$work/$name".out.*-0[2-9] 2>/dev/null || true) | awk '/^summary:/ {s += $2} END {print s + 0}')
  echo "$name $sim $helper"
}
{
  count plain
  count tee LD_PRELOAD="$lib" BRICK_CAPTURE="$spec"
  count passthrough0 LD_PRELOAD="$lib" BRICK_CAPTURE="$spec;passthrough=0"
} | python3 -c '
import sys
rows = [l.split() for l in sys.stdin]
base = int(rows[0][1])
print(f"Instructions (callgrind) of heat_sim {sys.argv[1]}^3 float32, {sys.argv[2]} steps of {sys.argv[3]} iterations")
print()
print("| run | simulation thread | added | helper thread(s) |")
print("| --- | --- | --- | --- |")
for name, sim, helper in rows:
    sim, helper = int(sim), int(helper)
    added = "" if name == "plain" else f"{100 * (sim - base) / base:+.2f}%"
    print(f"| {name} | {sim:,} | {added} | {helper:,} |")
' "$n" "$steps" "$iters"
