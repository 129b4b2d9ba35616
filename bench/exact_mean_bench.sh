#!/usr/bin/env bash
# The cost of exact float means (spec §10.1, issue 12): brick-convert of two builds — before
# and after — on ordinary float volumes, one thread. Instruction counts from callgrind (the
# whole process, independent of the machine's load) and wall-clock medians of RUNS runs, with
# the load average next to them. Prints a Markdown table.
#
#   bench/exact_mean_bench.sh BASE_BUILD_DIR NEW_BUILD_DIR [RUNS]
#   EXACT_MEAN_VOLUMES="synth:ct:256x256x256:f32 ..." to choose the inputs; NO_CALLGRIND=1 to skip it.
set -euo pipefail
base="$1"
new="$2"
runs="${3:-5}"
volumes="${EXACT_MEAN_VOLUMES:-synth:ct:256x256x256:f32 synth:noise:256x256x256:f32 synth:ct:255x255x255:f32 synth:ct:256x256x256:f64 synth:noise:256x256x256:f64}"
work="$(mktemp -d -p "${TMPDIR:-/tmp}")"
trap 'rm -rf "$work"' EXIT

convert() {  # convert BUILD VOLUME OUTPUT [extra...]: each build with its own library
  local build="$1" volume="$2" out="$3"
  shift 3
  LD_LIBRARY_PATH="$build/libbrickfmt" "$@" "$build/tools/converter/brick-convert" "$volume" -o "$out" --threads 1 --quiet
}
median() { sort -n | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
instructions() {  # instructions BUILD VOLUME
  convert "$1" "$2" "$work/cg.brick" valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" 2>"$work/cg.log"
  grep -o 'Collected : [0-9]*' "$work/cg.log" | awk '{print $3}'
}
seconds() {  # seconds BUILD VOLUME: one timed run
  /usr/bin/time -f "%e" -o "$work/t" bash -c "LD_LIBRARY_PATH='$1/libbrickfmt' '$1/tools/converter/brick-convert' '$2' -o '$work/w.brick' --threads 1 --quiet"
  cat "$work/t"
}

echo "| input | instructions before | after | change | wall s before (median of $runs) | after | load before → after |"
echo "|---|---|---|---|---|---|---|"
for v in $volumes; do
  ib="-" in="-" change="-"
  if [ -z "${NO_CALLGRIND:-}" ]; then
    ib=$(instructions "$base" "$v")
    in=$(instructions "$new" "$v")
    change=$(awk -v a="$ib" -v b="$in" 'BEGIN {printf "%+.2f%%", (b - a) * 100 / a}')
  fi
  tb=() tn=()
  load0=$(cut -d' ' -f1 /proc/loadavg)
  for _ in $(seq "$runs"); do  # interleaved, so that both see the same load
    tb+=("$(seconds "$base" "$v")")
    tn+=("$(seconds "$new" "$v")")
  done
  load1=$(cut -d' ' -f1 /proc/loadavg)
  mb=$(printf '%s\n' "${tb[@]}" | median)
  mn=$(printf '%s\n' "${tn[@]}" | median)
  echo "| $v | $ib | $in | $change | $mb | $mn | $load0 → $load1 |"
done
