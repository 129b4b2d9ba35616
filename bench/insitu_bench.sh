#!/usr/bin/env bash
# In-situ capture against write-then-convert (issue 17): the heat-equation simulation
# (tests/insitu/heat_sim.c, one thread) writes STEPS dumps of N^3 float32 with fwrite,
#   plain        as it is: the raw dumps only
#   tee          under libbrick_capture.so (one helper thread): the dumps and a .brick per step
#   passthrough0 under libbrick_capture.so, passthrough=0: only the .brick files
#   convert      plain, then brick-convert of every dump (--threads 1, and all cores)
# and reports the simulation's step time (wall and its own thread's CPU), the added time
# per step against plain, the run's whole wall time (the capture's includes waiting at exit
# for the last step), bytes written, and the time saved against write-then-convert.
#   bench/insitu_bench.sh [BUILD_DIR] [N] [STEPS] [ITERS] [CODEC] [RUNS]
# Defaults: build 256 20 10 lz4 3 (medians of RUNS). Writes bench/results/insitu-N.md.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
n="${2:-256}" steps="${3:-20}" iters="${4:-10}" codec="${5:-lz4}" runs="${6:-3}"
heat="$build/tests/insitu/heat_sim"
lib="$build/tools/capture/libbrick_capture.so"
convert="$build/tools/converter/brick-convert"
for f in "$heat" "$lib" "$convert"; do [ -e "$f" ] || { echo "insitu_bench: $f missing: build first" >&2; exit 2; }; done
work="$(mktemp -d "${TMPDIR:-/tmp}/insitu-bench.XXXXXX")"
trap 'rm -rf "$work"' EXIT
out="$root/bench/results/insitu-$n.md"
load_before="$(uptime)"

run() {  # run NAME [env...]: one simulation run in a fresh directory; appends "NAME wall step..." to $work/runs
  local name="$1"
  shift
  rm -rf "$work/d" && mkdir -p "$work/d"
  sync
  local t0 t1
  t0=$(date +%s.%N)
  /usr/bin/time -f "%U %S" -o "$work/cpu.txt" env "$@" "$heat" "$work/d" "$n" "$n" "$n" "$steps" "$iters" fwrite \
    >"$work/steps.txt"
  t1=$(date +%s.%N)
  local bytes
  bytes=$(du -cb "$work/d" | tail -1 | cut -f1)
  python3 - "$name" "$t0" "$t1" "$bytes" "$work/steps.txt" "$work/cpu.txt" >>"$work/runs" <<'PY'
import sys, statistics
name, t0, t1, nbytes, path, cpu_path = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), sys.argv[5], sys.argv[6]
rows = [l.split() for l in open(path)]
step = [float(r[3]) + float(r[5]) for r in rows]
write = [float(r[5]) for r in rows]
cpu = [float(r[7]) for r in rows]
process_cpu = sum(float(x) for x in open(cpu_path).read().split()[-2:])
helper = max(0.0, process_cpu - sum(cpu)) / len(rows)  # every thread but the simulation's, per step
print(name, t1 - t0, statistics.median(step), statistics.median(write), statistics.median(cpu), nbytes, helper)
PY
}

convert_all() {  # convert_all THREADS: brick-convert every dump in $work/d; appends "convert-T seconds bytes"
  local threads="$1" t0 t1 bytes=0
  t0=$(date +%s.%N)
  for raw in "$work/d"/heat_*.raw; do
    "$convert" "$raw" --dims "$n,$n,$n" --type f32 --codec "$codec" --threads "$threads" -q -o "${raw%.raw}.brick"
  done
  t1=$(date +%s.%N)
  bytes=$(cat "$work/d"/*.brick | wc -c)
  echo "convert-$threads $(echo "$t1 - $t0" | bc) $bytes" >>"$work/converts"
  rm -f "$work/d"/*.brick
}

spec="pattern=heat_*.raw;dims=$n,$n,$n;type=f32;codec=$codec"
for r in $(seq "$runs"); do
  run plain
  convert_all 1
  convert_all 0
  run tee LD_PRELOAD="$lib" BRICK_CAPTURE="$spec"
  run passthrough0 LD_PRELOAD="$lib" BRICK_CAPTURE="$spec;passthrough=0"
done
load_after="$(uptime)"

python3 - "$work/runs" "$work/converts" "$n" "$steps" "$iters" "$codec" "$runs" "$load_before" "$load_after" \
  "$(nproc)" "$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '?')" >"$out" <<'PY'
import sys, statistics as st
runs_path, conv_path, n, steps, iters, codec, repeats, before, after, cores, commit = sys.argv[1:]
runs = {}
for line in open(runs_path):
    name, *v = line.split()
    runs.setdefault(name, []).append([float(x) for x in v])
conv = {}
for line in open(conv_path):
    name, secs, nbytes = line.split()
    conv.setdefault(name, []).append((float(secs), int(nbytes)))
med = lambda rows, i: st.median(r[i] for r in rows)
plain = runs["plain"]
p_step, p_wall = med(plain, 1), med(plain, 0)
mib = lambda b: f"{b / 2**20:,.0f} MiB"
print(f"# In-situ capture: {steps} steps of {n}^3 float32, {iters} heat iterations per step, codec {codec}\n")
print(f"`bench/insitu_bench.sh BUILD {n} {steps} {iters} {codec} {repeats}` at {commit}, {cores} cores, medians of {repeats} runs.")
print(f"The simulation is one thread; the capture adds one helper thread (threads=1).\n")
print(f"- load before: `{before.strip()}`\n- load after: `{after.strip()}`\n")
print("| run | step time (s) | added per step | write call (s) | sim thread CPU per step (s) | helper CPU per step (s) | run wall (s) | bytes written |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for name, label in [("plain", "plain (raw dumps only)"), ("tee", "capture, tee (dumps + .brick)"),
                    ("passthrough0", "capture, passthrough=0 (.brick only)")]:
    rows = runs[name]
    s = med(rows, 1)
    added = "" if name == "plain" else f"{100 * (s - p_step) / p_step:+.1f}%"
    helper = "" if name == "plain" else f"{med(rows, 5):.3f}"
    print(f"| {label} | {s:.3f} | {added} | {med(rows, 2):.3f} | {med(rows, 3):.3f} | {helper} | {med(rows, 0):.1f} | {mib(med(rows, 4))} |")
print()
c1, call = st.median(c[0] for c in conv["convert-1"]), st.median(c[0] for c in conv["convert-0"])
bricks = st.median(c[1] for c in conv["convert-1"])
print("| write then convert | seconds | bytes written | capture (tee) saves | capture (passthrough=0) saves |")
print("| --- | --- | --- | --- | --- |")
tee_wall, p0_wall = med(runs["tee"], 0), med(runs["passthrough0"], 0)
for label, c in [("brick-convert --threads 1 after the run", c1), (f"brick-convert, all {cores} cores, after the run", call)]:
    total = p_wall + c
    print(f"| plain run {p_wall:.1f} s + {label} {c:.1f} s | {total:.1f} | {mib(med(plain, 4) + bricks)} | "
          f"{total - tee_wall:.1f} s ({100 * (total - tee_wall) / total:.0f}%) | {total - p0_wall:.1f} s ({100 * (total - p0_wall) / total:.0f}%) |")
print()
print("Step time = wall time of one step's computation plus its write (fwrite + fclose), median over steps;")
print("helper CPU = the process's CPU time less the simulation thread's, per step: the capture keeps up (adds")
print("nothing but its hand-off) while it stays below the step time, with a core of its own;")
print("\"added per step\" is against the plain run. Run wall includes process exit, where the capture waits for")
print("its last step. Bytes written = everything left in the output directory (raw dumps, .brick files, manifest);")
print("write-then-convert also reads every dump back, which the capture never does.")
PY
cat "$out"
