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
