#!/usr/bin/env bash
# The tools' command lines: every tool offers the common options; a usage error is
# reported as one (exit 2) before any file is opened or anything is built, with
# a message that names the option and its choices. A few seconds.
# Usage: cli_usage_test.sh BRICK_CONVERT BRICK_INSPECT BRICK_REBRICK BRICK_VIEW BRICK_BENCH
set -uo pipefail
convert="$1" inspect="$2" rebrick="$3" view="$4" bench="$5"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
failures=0
passes=0
# expect NAME RC [PATTERN] -- COMMAND...: COMMAND exits with RC and, given PATTERN, prints it.
expect() {
  local name="$1" want="$2" pattern=""
  shift 2
  if [ "$1" != "--" ]; then
    pattern="$1"
    shift
  fi
  shift
  local out rc
  out="$("$@" 2>&1)"
  rc=$?
  local why=""
  [ "$rc" -eq "$want" ] || why="exit $rc, expected $want"
  [ -z "$why" ] && [ -n "$pattern" ] && ! grep -q -- "$pattern" <<<"$out" && why="output lacks '$pattern'"
  if [ -n "$why" ]; then
    echo "FAIL: $name: $why"
    head -20 <<<"$out" | sed 's/^/    /'
    failures=$((failures + 1))
  else
    passes=$((passes + 1))
  fi
}
absent() {  # absent NAME PATH: nothing was written there
  if [ -e "$2" ] && [ -n "$(ls -A "$2" 2>/dev/null || echo file)" ]; then
    echo "FAIL: $1: $2 was written"
    failures=$((failures + 1))
  else
    passes=$((passes + 1))
  fi
}

for tool in "$inspect" "$rebrick" "$view" "$bench"; do
  for option in "--threads" "-q,--quiet" "--json" "--version" "Exit codes: 0 ok"; do
    expect "$(basename "$tool") --help lists $option" 0 "$option" -- "$tool" --help
  done
done

expect "fixture" 0 -- "$convert" synth:sphere:24x24x24:u8 --brick 8 --ghost 1 -q -o "$work/s.brick"
s="$work/s.brick" missing="$work/nosuch.brick"

# A bad option is a usage error even when the file is missing too.
expect "inspect: bad --rebrick before the file" 2 "INNER\[,GHOST\]" -- "$inspect" "$missing" --rebrick 8x --bricks
expect "inspect: --rebrick alone" 2 "goes with" -- "$inspect" "$s" --rebrick 4
expect "inspect: rebricked brick outside the grid" 2 "outside level 0's grid of 6x6x6" -- \
  "$inspect" "$s" --rebrick 4 --extract-brick 0,6,0,0 -o "$work/b.raw"
absent "inspect: no brick after an error" "$work/b.raw"
expect "inspect: rebricked brick inside the grid" 0 -- "$inspect" "$s" --rebrick 4 --extract-brick 0,5,5,5 \
  -o "$work/b.raw" -q
expect "rebrick: bad --shuffle before the file" 2 "auto, on or off" -- \
  "$rebrick" "$missing" -o "$work/r.brick" --shuffle maybe
expect "rebrick: bad --memory" 2 "got '0'" -- "$rebrick" "$s" -o "$work/r.brick" --memory 0
expect "view: bad --mode before the file" 2 "dvr, mip or iso" -- "$view" "$missing" -o "$work/x.png" --mode surface
expect "view: bad --policy" 2 "frame-aware or lru" -- "$view" "$s" -o "$work/x.png" --policy mru
expect "view: --size with trailing text" 2 "--size must be WxH" -- "$view" "$s" -o "$work/x.png" --size 64x48px
expect "view: --size over 64 Mpixels" 2 "64 Mpixels" -- "$view" "$s" -o "$work/x.png" --size 16384x8192
absent "view: no image after a usage error" "$work/x.png"
# A series manifest (spec/SERIES.md) where a .brick file goes: the same usage errors, and
# --step's own (their checksums are not read: nothing here verifies).
series="$work/s.series.json"
printf '{"format": "brickfmt-series", "version": [1, 0], "writer": "cli_usage", "pattern": "s_%%d.brick",
 "volume": {"dims": [24, 24, 24], "type": "uint8", "components": 1, "spacing": [1, 1, 1], "origin": [0, 0, 0]},
 "settings": "brick=8 ghost=1", "steps": [{"step": 0, "time": 0, "file": "s.brick", "bytes": %s,
 "xxh3": "0000000000000000"}, {"step": 3, "time": 1.5, "file": "s.brick", "bytes": %s, "xxh3": "0000000000000000"}]}\n' \
  "$(stat -c %s "$s")" "$(stat -c %s "$s")" >"$series"
expect "inspect: a series' step" 0 '"dims"' -- "$inspect" "$series" --step 3 --json
expect "inspect: bad --rebrick before the series" 2 "INNER\[,GHOST\]" -- "$inspect" "$series" --rebrick 8x --bricks
expect "inspect: --step is a number" 2 "step" -- "$inspect" "$series" --step three
expect "inspect: --step on a single file" 2 "not a series manifest" -- "$inspect" "$s" --step 0
expect "inspect: no such step" 2 "steps 0 .. 3, 2 of them" -- "$inspect" "$series" --step 1
expect "inspect: an extraction needs --step" 2 "one step's file (--step K)" -- \
  "$inspect" "$series" --extract-level 0 -o "$work/l.raw"
absent "inspect: no extraction from a series without --step" "$work/l.raw"
expect "view: bad --mode before the series" 2 "dvr, mip or iso" -- "$view" "$series" -o "$work/v.png" --mode surface
expect "view: --frames over a series" 2 "the frames are its steps" -- "$view" "$series" -o "$work/v.png" --frames 3
expect "view: --step on a single file" 2 "needs a series manifest" -- "$view" "$s" -o "$work/v.png" --step 0
expect "view: no such step" 2 "no such step" -- "$view" "$series" -o "$work/v.png" --step 1
absent "view: no image after a series usage error" "$work/v.png"
# brick-bench checks its lossy items and budgets before it builds anything (integer data skips
# lossy settings, but a bad item is still a mistake on the command line).
mkdir "$work/bw"
expect "bench: bad --lossy on integer data" 2 "'zfp:x'" -- \
  "$bench" "$s" --quick --lossy zfp:x --work "$work/bw" -q
expect "bench: bad --size-budget" 2 "--size-budget" -- "$bench" "$s" --quick --size-budget lots --work "$work/bw" -q
expect "bench: --size over 64 Mpixels" 2 "64 Mpixels" -- "$bench" "$s" --quick --size 16384x8192 --work "$work/bw" -q
absent "bench: nothing built before a usage error" "$work/bw"

echo "cli_usage: $passes passed, $failures failed"
[ "$failures" -eq 0 ]
