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
check() {  # check NAME EXPECTED_RC COMMAND... ; output in $work/last.out
  local name="$1" want="$2"
  shift 2
  "$@" >"$work/last.out" 2>&1
  local rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL: $name: exit $rc, expected $want"
    sed 's/^/    /' "$work/last.out" | head -20
    failures=$((failures + 1))
  else
    passes=$((passes + 1))
  fi
}
expect_output() {  # expect_output NAME PATTERN
  if ! grep -q -- "$2" "$work/last.out"; then
    echo "FAIL: $1: output lacks '$2'"
    sed 's/^/    /' "$work/last.out" | head -20
    failures=$((failures + 1))
  else
    passes=$((passes + 1))
  fi
}

for tool in "$inspect" "$rebrick" "$view" "$bench"; do
  name="$(basename "$tool")"
  check "$name --help" 0 "$tool" --help
  for option in "--threads" "-q,--quiet" "--json" "--version" "Exit codes: 0 ok"; do
    expect_output "$name --help lists $option" "$option"
  done
done

check "fixture" 0 "$convert" synth:sphere:24x24x24:u8 --brick 8 --ghost 1 -q -o "$work/s.brick"
missing="$work/nosuch.brick"

# A bad option is a usage error even when the file is missing too.
check "inspect: bad --rebrick before the file" 2 "$inspect" "$missing" --rebrick 8x --bricks
expect_output "inspect: says what --rebrick wants" "INNER\[,GHOST\]"
check "inspect: --rebrick alone" 2 "$inspect" "$work/s.brick" --rebrick 4
check "inspect: rebricked brick outside the grid" 2 "$inspect" "$work/s.brick" --rebrick 4 --extract-brick 0,6,0,0 \
  -o "$work/b.raw"
expect_output "inspect: names the small-brick grid" "outside level 0's grid of 6x6x6"
test ! -e "$work/b.raw" && passes=$((passes + 1)) || { echo "FAIL: inspect wrote a brick after an error"; failures=$((failures + 1)); }
check "inspect: rebricked brick inside the grid" 0 "$inspect" "$work/s.brick" --rebrick 4 --extract-brick 0,5,5,5 \
  -o "$work/b.raw" -q
check "rebrick: bad --shuffle before the file" 2 "$rebrick" "$missing" -o "$work/r.brick" --shuffle maybe
expect_output "rebrick: lists the shuffle modes" "auto, on or off"
check "rebrick: bad --memory" 2 "$rebrick" "$work/s.brick" -o "$work/r.brick" --memory 0
expect_output "rebrick: quotes the bad size" "got '0'"
check "view: bad --mode before the file" 2 "$view" "$missing" -o "$work/x.png" --mode surface
expect_output "view: lists the modes" "dvr, mip or iso"
check "view: bad --policy" 2 "$view" "$work/s.brick" -o "$work/x.png" --policy mru
expect_output "view: lists the policies" "frame-aware or lru"
check "view: --size with trailing text" 2 "$view" "$work/s.brick" -o "$work/x.png" --size 64x48px
check "view: --size over 64 Mpixels" 2 "$view" "$work/s.brick" -o "$work/x.png" --size 16384x8192
test ! -e "$work/x.png" && passes=$((passes + 1)) || { echo "FAIL: view wrote an image after a usage error"; failures=$((failures + 1)); }
# brick-bench checks its lossy items and budgets before it builds anything (integer data skips lossy
# settings, but a bad item is still a mistake on the command line).
mkdir "$work/bw"
check "bench: bad --lossy on integer data" 2 "$bench" "$work/s.brick" --quick --lossy zfp:x --work "$work/bw" -q
expect_output "bench: names the lossy item" "'zfp:x'"
check "bench: bad --size-budget" 2 "$bench" "$work/s.brick" --quick --size-budget lots --work "$work/bw" -q
check "bench: --size over 64 Mpixels" 2 "$bench" "$work/s.brick" --quick --size 16384x8192 --work "$work/bw" -q
test -z "$(ls -A "$work/bw")" && passes=$((passes + 1)) || { echo "FAIL: bench built before a usage error"; failures=$((failures + 1)); }

echo "cli_usage: $passes passed, $failures failed"
[ "$failures" -eq 0 ]
