#!/usr/bin/env bash
# The recorded fuzz campaign (bench/results/fuzz.md): every target (or those named)
# runs until it has EXECS executions in total over all its runs, each run at most
# SECONDS, under `nice -n 19` (scripts/fuzz.sh); the corpus grows across runs. Then
# each target's corpus is replayed in a line-coverage build (build-fuzz-cov) and the
# library lines it reaches are counted; the results page is written from the logs.
#   bench/fuzz_campaign.sh [EXECS [SECONDS [TARGET...]]]      (10000000, 3600, all)
#   bench/fuzz_campaign.sh --report                           only rewrite fuzz.md
# Logs: build-fuzz/fuzz/logs/TARGET-N.log; findings: build-fuzz/fuzz/artifacts/TARGET/.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
logs="$root/build-fuzz/fuzz/logs"
cov="$root/build-fuzz-cov"
mkdir -p "$logs"

executions() {  # total executions of a target over its logs
  cat "$logs/$1"-*.log 2>/dev/null | sed -n 's/^stat::number_of_executed_units: *//p' | awk '{s += $1} END {print s + 0}'
}

report() {
  python3 - "$logs" "$cov" "$root/bench/results/fuzz.md" "$@" <<'EOF'
import glob, json, os, re, subprocess, sys
logs, cov, out = sys.argv[1:4]
targets = sys.argv[4:]
rows = []
for t in targets:
    execs = runs = seconds = 0
    cov_n = ft = corp = rss = None
    crashes = []
    for f in sorted(glob.glob(f"{logs}/{t}-*.log")):
        text = open(f, errors="replace").read()
        runs += 1
        m = re.findall(r"^stat::number_of_executed_units: *(\d+)", text, re.M)
        execs += int(m[-1]) if m else 0
        m = re.findall(r"^stat::peak_rss_mb: *(\d+)", text, re.M)
        if m: rss = max(rss or 0, int(m[-1]))
        m = re.findall(r"^#\d+\s+(?:DONE|pulse|NEW|REDUCE|INITED)\s+cov: (\d+) ft: (\d+)(?: corp: (\d+))?", text, re.M)
        if m: cov_n, ft, corp = m[-1]
        m = re.search(r"^Done \d+ runs in (\d+) second", text, re.M)
        if m: seconds += int(m.group(1))
        crashes += re.findall(r"Test unit written to (\S+)", text)
    line = ""
    summary = f"{cov}/coverage/{t}.json"
    if os.path.exists(summary):
        d = json.load(open(summary))["data"][0]["totals"]["lines"]
        line = f"{d['covered']} / {d['count']} ({d['percent']:.1f} %)"
    rows.append((t, runs, execs, seconds, cov_n, ft, corp, rss, line, crashes))
with open(out, "w") as f:
    f.write("# Fuzzing campaign (libFuzzer, ASan + UBSan)\n\n")
    f.write("Made by `bench/fuzz_campaign.sh` (each target run under `nice -n 19` by `scripts/fuzz.sh` with\n"
            "`-rss_limit_mb=2048 -malloc_limit_mb=256`, the targets checking brickfmt/memory_limits.hpp's limits\n"
            "themselves); seeds: the library's own files of every codec, filter and type, and tests/golden.\n"
            "*cov*/*ft* are libFuzzer's coverage counters and features at the end of the last run; *lines* are\n"
            "the lines of libbrickfmt/src that the final corpus reaches in a line-coverage build (`build-fuzz-cov`).\n\n")
    f.write("| target | runs | executions | seconds | cov | ft | corpus | peak RSS MB | lines of libbrickfmt/src | findings |\n")
    f.write("|---|---:|---:|---:|---:|---:|---:|---:|---|---|\n")
    for t, runs, execs, secs, c, ft, corp, rss, line, crashes in rows:
        found = "none" if not crashes else ", ".join(os.path.basename(c) for c in crashes)
        f.write(f"| `{t}` | {runs} | {execs:,} | {secs:,} | {c or '-'} | {ft or '-'} | {corp or '-'} | {rss or '-'} | {line or '-'} | {found} |\n")
print(open(out).read())
EOF
}

line_coverage() {  # replays each target's corpus in the coverage build
  # With the tools configured (the importer targets link brick_importers), but only the fuzz
  # targets and what they link built.
  if [ ! -f "$cov/build.ninja" ] || ! grep -q '^BRICKFMT_BUILD_TOOLS:BOOL=ON$' "$cov/CMakeCache.txt"; then
    CC=clang CXX=clang++ cmake -S "$root" -B "$cov" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBRICKFMT_FUZZ=ON \
      -DBRICKFMT_FUZZ_COVERAGE=ON -DBRICKFMT_BUILD_TESTS=OFF -DBRICKFMT_BUILD_BENCH=OFF -DBRICKFMT_BUILD_TOOLS=ON >/dev/null
  fi
  nice -n 19 cmake --build "$cov" -j 2 --target "${@/#/fuzz_}" >/dev/null || return 1
  mkdir -p "$cov/coverage"
  for t in "$@"; do
    rm -f "$cov/coverage/$t".profraw*
    LLVM_PROFILE_FILE="$cov/coverage/$t.profraw" nice -n 19 "$cov/fuzz/fuzz_$t" -runs=0 \
      "$root/build-fuzz/fuzz/corpus/$t" >/dev/null 2>&1
    llvm-profdata merge -sparse "$cov/coverage/$t.profraw" -o "$cov/coverage/$t.profdata" &&
      llvm-cov export -summary-only -instr-profile "$cov/coverage/$t.profdata" "$cov/fuzz/fuzz_$t" \
        -object "$cov/libbrickfmt/libbrickfmt.so" \
        -ignore-filename-regex='(^/usr/|/fuzz/|/layout/|/include/|/tools/)' >"$cov/coverage/$t.json"
  done
}

if [ "${1:-}" = "--report" ]; then
  shift
  report $("$root/scripts/fuzz.sh" --list)
  exit 0
fi
goal="${1:-10000000}"
seconds="${2:-3600}"
shift 2 2>/dev/null || shift $#
targets=("$@")
[ ${#targets[@]} -eq 0 ] && mapfile -t targets < <("$root/scripts/fuzz.sh" --list)
"$root/scripts/fuzz.sh" --build
# Round robin, one run of at most SECONDS per target and round, so that every target
# progresses however busy the machine is; a target that finds something stops.
status=0
declare -A stopped=()
while :; do
  ran=0
  for t in "${targets[@]}"; do
    done_so_far=$(executions "$t")
    [ "$done_so_far" -ge "$goal" ] || [ -n "${stopped[$t]:-}" ] && continue
    ran=1
    n=$(ls "$logs/$t"-*.log 2>/dev/null | wc -l)
    echo "campaign: $t: $done_so_far of $goal executions; run $n ($(uptime | sed 's/.*load/load/'))"
    "$root/scripts/fuzz.sh" "$t" "$seconds" -runs=$((goal - done_so_far)) >"$logs/$t-$n.log" 2>&1 || {
      echo "campaign: $t found something: $logs/$t-$n.log" >&2
      stopped[$t]=1
      status=1
    }
  done
  [ "$ran" -eq 1 ] || break
done
line_coverage "${targets[@]}" || echo "campaign: no line coverage (the coverage build failed)" >&2
report $("$root/scripts/fuzz.sh" --list)
exit $status
