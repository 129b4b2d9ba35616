#!/usr/bin/env bash
# Conversion throughput and peak RSS of brick-convert, per codec and thread
# count, against the machine's own references on the same input in the same
# run: a plain file copy (cp), `lz4 -1` and `zstd -1 -T2`. Page cache warm.
# Prints a Markdown table of medians over RUNS runs.
#
#   bench/convert_bench.sh [BUILD_DIR] [VOLUME] [RUNS]
#   VOLUME: synth:NAME:XxYxZ:TYPE (default synth:ct:1024x1024x512:u16, 1 GiB)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
volume="${2:-synth:ct:1024x1024x512:u16}"
runs="${3:-5}"
convert="$build/tools/converter/brick-convert"
inspect="$build/tools/inspect/brick-inspect"
work="${BENCH_DIR:-$(mktemp -d -p "${TMPDIR:-/tmp}")}"
trap 'rm -rf "$work"' EXIT

IFS=: read -r _ _ dims type <<<"$volume"
dims_csv="${dims//x/,}"
raw="$work/input.raw"
"$convert" "$volume" --codec none -q -o "$work/gen.brick"
"$inspect" "$work/gen.brick" --extract-level 0 -o "$raw" -q
rm -f "$work/gen.brick"
bytes=$(stat -c %s "$raw")
cat "$raw" >/dev/null

median() { sort -n | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
measure() {  # measure NAME OUTPUT COMMAND...  → "name time rss size"
  local name="$1" out="$2"
  shift 2
  local times=() rss=()
  for _ in $(seq "$runs"); do
    rm -f "$out"
    cat "$raw" >/dev/null
    /usr/bin/time -f "%e %M" -o "$work/t" "$@" >/dev/null 2>&1
    read -r t m <"$work/t"
    times+=("$t")
    rss+=("$m")
  done
  local tm rm_
  tm=$(printf '%s\n' "${times[@]}" | median)
  rm_=$(printf '%s\n' "${rss[@]}" | median)
  echo "$name $tm $rm_ $(stat -c %s "$out" 2>/dev/null || echo 0)"
}

results="$work/results"
: >"$results"
measure "cp (copy baseline)" "$work/copy" cp "$raw" "$work/copy" >>"$results"
measure "lz4 -1" "$work/o.lz4" lz4 -1 -f -q "$raw" "$work/o.lz4" >>"$results"
measure "zstd -1 -T2" "$work/o.zst" zstd -1 -T2 -f -q "$raw" -o "$work/o.zst" >>"$results"
for codec in none lz4 zstd:1; do
  for threads in 1 2; do
    measure "brick-convert --codec $codec --threads $threads" "$work/o.brick" \
      "$convert" "$raw" --dims "$dims_csv" --type "$type" --codec "$codec" --threads "$threads" -q -o "$work/o.brick" >>"$results"
  done
done

lz4_t=$(awk '$1=="lz4" {print $(NF-2)}' "$results")
zstd_t=$(awk '$1=="zstd" {print $(NF-2)}' "$results")
echo "Input: $volume as raw ($bytes bytes), medians of $runs runs, $(nproc) cores, $(uname -r)"
echo
echo "| command | seconds | input MB/s | peak RSS MiB | output MiB | ratio |"
echo "| --- | ---: | ---: | ---: | ---: | ---: |"
while read -r line; do
  size=$(awk '{print $NF}' <<<"$line")
  rss=$(awk '{print $(NF-1)}' <<<"$line")
  t=$(awk '{print $(NF-2)}' <<<"$line")
  name=$(awk '{NF-=3; print}' <<<"$line")
  awk -v n="$name" -v t="$t" -v r="$rss" -v s="$size" -v b="$bytes" \
    'BEGIN {printf "| %s | %.2f | %.0f | %.0f | %.0f | %.2f |\n", n, t, b/1e6/t, r/1024, s/1048576, (s>0? b/s : 0)}'
done <"$results"
echo
awk -v l="$lz4_t" -v z="$zstd_t" '
  $0 ~ /--codec lz4 --threads 1/ {printf "brick-convert lz4 (1 thread) / lz4 -1: %.2fx (target <= 1.5x)\n", $(NF-2)/l}
  $0 ~ /--codec zstd:1 --threads 2/ {printf "brick-convert zstd:1 (2 threads) / zstd -1 -T2: %.2fx (target <= 1.3x)\n", $(NF-2)/z}' "$results"
