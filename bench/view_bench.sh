#!/usr/bin/env bash
# Ray-guided rendering against brick size (the shape of the dissertation's
# Table 3.1), stored and rebricked bricks (Fig. 3.4's "Rebricked" case), the
# greedy and global request strategies (§3.5.3), and LRU against frame-aware
# pools (§2.2.3), on one input. Writes a Markdown report to stdout.
#
#   bench/view_bench.sh [BUILD_DIR] [INPUT] [SIZE] [VIEWS]
#   INPUT: anything brick-convert reads (default synth:mandelbulb:256x256x256:u8)
#   SIZE:  image size (default 1920x1080); VIEWS: views of a turn (default 4)
#
# Per brick size: per-frame time with the view's bricks resident (median of
# 3 re-renders per view, then the median over the views: "steady ms", what
# Table 3.1 reports), frames and time to convergence from a cold pool, and
# the working set. Page cache warm; all cores.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
input="${2:-synth:mandelbulb:256x256x256:u8}"
size="${3:-1920x1080}"
views="${4:-4}"
tf="${TF:-fire}"
convert="$build/tools/converter/brick-convert"
view="$build/tools/viewer/brick-view"
work="${BENCH_DIR:-$(mktemp -d -p "${TMPDIR:-/tmp}")}"
trap 'rm -rf "$work"' EXIT

summary() {  # summary STATS.json → "steady_ms frames conv_ms ws_bricks ws_MiB dataset_bricks read_MiB"
  python3 - "$1" <<'PY'
import json, statistics, sys
j = json.load(open(sys.argv[1]))
v, o = j["views"], j["overall"]
steady = statistics.median(x["steady_ms"] for x in v)
frames = statistics.median(x["frames"] for x in v)
conv = statistics.median(x["ms"] for x in v)
ws = statistics.median(x["working_set_bricks"] for x in v)
wsb = statistics.median(x["working_set_bytes"] for x in v) / 2**20
print(f"{steady:.0f} {frames:g} {conv:.0f} {ws:g} {wsb:.1f} {o['dataset_bricks']} {o['bytes_read']/2**20:.1f} {int(o['converged'])}")
PY
}
render() {  # render FILE STATS EXTRA... (a turn of $views views)
  local file="$1" stats="$2"
  shift 2
  "$view" "$file" --stats "$stats" --size "$size" --frames "$views" --tf "$tf" --steady-frames 3 -q "$@"
}

echo "## Ray-guided rendering of \`$input\` at $size, $views views of a turn"
echo
echo "\`bench/view_bench.sh $build $input $size $views\` on $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'))," \
     "load before: $(cut -d' ' -f1-3 /proc/loadavg), $(date -u '+%Y-%m-%d %H:%M UTC'). Transfer function \`$tf\`, DVR, ghost 1, lz4, pool 1 GiB."
echo
echo "### Brick size (Table 3.1 shape)"
echo
echo "| inner brick | served by | steady ms/frame | frames to converge | ms to converge | working set bricks | working set MiB | dataset bricks | read MiB |"
echo "|---:|---|---:|---:|---:|---:|---:|---:|---:|"
for b in 16 32 64 128 256; do
  "$convert" "$input" --brick "$b" --ghost 1 -q -o "$work/b$b.brick"
  render "$work/b$b.brick" "$work/s$b.json"
  read -r steady frames conv ws wsb all readm ok < <(summary "$work/s$b.json")
  echo "| $b³ | stored | $steady | $frames | $conv | $ws | $wsb | $all | $readm |"
done
# Served small from stored large bricks: the stored file keeps its own pyramid
# (it ends where a level fits one stored brick), with and without a sub-brick
# statistics table for the served size (without one, a served brick's range is
# its stored brick's: empty space inside stored bricks is no longer skipped).
"$convert" "$input" --brick 128 --ghost 1 --sub-brick-stats 16,32,64 -q -o "$work/big.brick"
for b in 16 32 64; do
  render "$work/big.brick" "$work/r$b.json" --serve-brick "$b" --cache 1GiB
  read -r steady frames conv ws wsb all readm ok < <(summary "$work/r$b.json")
  echo "| $b³ | rebricker from 128³, exact stats | $steady | $frames | $conv | $ws | $wsb | $all | $readm |"
done
"$convert" "$input" --brick 128 --ghost 1 --sub-brick-stats none -q -o "$work/big.brick"
render "$work/big.brick" "$work/r16n.json" --serve-brick 16 --cache 1GiB
read -r steady frames conv ws wsb all readm ok < <(summary "$work/r16n.json")
echo "| 16³ | rebricker from 128³, no stats table | $steady | $frames | $conv | $ws | $wsb | $all | $readm |"
rm -f "$work"/b128.brick "$work"/b256.brick "$work"/big.brick
echo
echo "### Request strategies (§3.5.3), 32³ bricks, missing-brick set of 64 entries"
echo
echo "| strategy | frames to converge | ms to converge | working set bricks | converged |"
echo "|---|---:|---:|---:|---|"
for s in greedy global; do
  rc=0
  render "$work/b32.brick" "$work/st-$s.json" --strategy "$s" --missing-capacity 64 || rc=$?
  read -r steady frames conv ws wsb all readm ok < <(summary "$work/st-$s.json")
  echo "| $s | $frames | $conv | $ws | $([ "$ok" = 1 ] && echo yes || echo "no (exit $rc)") |"
done
# A pool of a third of one view's working set, kept across the turn.
ws_bytes=$(python3 -c "import json; print(int(max(v['working_set_bytes'] for v in json.load(open('$work/s32.json'))['views'])))")
pool=$((ws_bytes / 3))
echo
echo "### Pool policies (§2.2.3), 32³ bricks, pool $((pool / 1048576)) MiB (a third of one view's working set)"
echo
echo "| policy | frames to converge (median per view) | ms to converge | bricks paged (whole turn) | bricks evicted | read MiB | converged |"
echo "|---|---:|---:|---:|---:|---:|---|"
for p in lru frame-aware; do
  render "$work/b32.brick" "$work/p-$p.json" --policy "$p" --pool "$pool" --max-frames 300 || true  # exit 1: did not converge (the table says so)
  read -r steady frames conv ws wsb all readm ok < <(summary "$work/p-$p.json")
  paged=$(python3 -c "import json; o=json.load(open('$work/p-$p.json'))['overall']; print(o['bricks_paged'], o['bricks_evicted'])")
  echo "| $p | $frames | $conv | ${paged% *} | ${paged#* } | $readm | $([ "$ok" = 1 ] && echo yes || echo no) |"
done
echo
echo "Load after: $(cut -d' ' -f1-3 /proc/loadavg)."
