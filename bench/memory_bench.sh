#!/usr/bin/env bash
# Peak resident memory of brick-convert under a --memory budget on an input
# larger than the budget (default 2 GiB of synthetic CT, budget 256MiB).
#   bench/memory_bench.sh [BUILD_DIR] [VOLUME] [BUDGET]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
volume="${2:-synth:ct:1024x1024x1024:u16}"
budget="${3:-256MiB}"
convert="$build/tools/converter/brick-convert"
inspect="$build/tools/inspect/brick-inspect"
work="${BENCH_DIR:-$(mktemp -d -p "${TMPDIR:-/tmp}")}"
trap 'rm -rf "$work"' EXIT
IFS=: read -r _ _ dims type <<<"$volume"
"$convert" "$volume" --codec none -q -o "$work/gen.brick"
"$inspect" "$work/gen.brick" --extract-level 0 -o "$work/input.raw" -q
rm -f "$work/gen.brick"
for codec in lz4 zstd:1; do
  /usr/bin/time -f "%e %M" -o "$work/t" "$convert" "$work/input.raw" --dims "${dims//x/,}" --type "$type" \
    --codec "$codec" --memory "$budget" --json -o "$work/o.brick" >"$work/report.json"
  read -r t m <"$work/t"
  spilled=$(grep -o '"spilled_bytes": [0-9]*' "$work/report.json" | grep -o '[0-9]*$')
  echo "input $(stat -c %s "$work/input.raw") bytes, --codec $codec --memory $budget: ${t} s, peak RSS $((m / 1024)) MiB, spilled $((spilled / 1048576)) MiB"
  "$inspect" "$work/o.brick" --verify -q >/dev/null && echo "  verify: ok"
done
