#!/usr/bin/env bash
# Faults a conversion and a read must survive: a full disk (payloads, spill file,
# index), EIO on reading a brick, short reads, an input truncated while it is
# converted, SIGINT and SIGKILL in the middle of a large conversion. Each must give
# one clear message naming what failed and where, a non-zero exit, no file under
# the target name and nothing left beside it.
#   fault_test.sh BRICK_CONVERT BRICK_INSPECT FAULT_INJECT_SO
# The full disk is real where the test may mount (root: a 4 MiB tmpfs) and made by
# the LD_PRELOAD injector (fault_inject.c) everywhere; EIO, short and slow reads
# only by the injector.
set -uo pipefail
convert="$1"
inspect="$2"
inject="$3"
work="$(mktemp -d)"
mnt="$work/small"
mounted=0
cleanup() {
  [ "$mounted" -eq 1 ] && umount "$mnt" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
failures=0
passes=0
pass() { passes=$((passes + 1)); }
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

# run NAME WANT_RC FRAGMENT TARGET COMMAND...: exit code, one message with FRAGMENT,
# nothing under TARGET, nothing else left in TARGET's directory (except what was there).
run() {
  local name="$1" want="$2" fragment="$3" target="$4"
  shift 4
  local dir before
  dir="$(dirname "$target")"
  before="$(ls -A "$dir" | sort)"
  "$@" >"$work/out.txt" 2>"$work/err.txt"
  local rc=$?
  if [ "$rc" -ne "$want" ]; then
    fail "$name: exit $rc, expected $want"
    sed 's/^/    /' "$work/err.txt" | head -5
  else pass; fi
  if ! grep -q -- "$fragment" "$work/err.txt"; then
    fail "$name: the message lacks '$fragment'"
    sed 's/^/    /' "$work/err.txt" | head -5
  else pass; fi
  # One message: a single line from the tool (no cascade of follow-up errors).
  if [ "$(grep -c . "$work/err.txt")" -ne 1 ]; then
    fail "$name: expected one message, got:"
    sed 's/^/    /' "$work/err.txt" | head -5
  else pass; fi
  if [ -e "$target" ]; then fail "$name: $target exists after the failure"; else pass; fi
  if [ "$(ls -A "$dir" | sort)" != "$before" ]; then
    fail "$name: left files beside the target: $(comm -13 <(echo "$before") <(ls -A "$dir" | sort) | tr '\n' ' ')"
  else pass; fi
  echo "  $name: exit $rc: $(head -c 300 "$work/err.txt")"
}

mkdir -p "$work/out"
# A volume whose payloads do not compress (noise), about 12 MiB stored; with a memory
# budget 2 MiB above its working buffers (30 MiB on one thread) the rest spills.
big=(synth:noise:160x160x160:u16 --codec none --brick 32 -q)
spill_memory=32MiB

echo "== full disk: a real 4 MiB filesystem"
mkdir -p "$mnt"
if [ "$(id -u)" -eq 0 ] && mount -t tmpfs -o size=4m tmpfs "$mnt" 2>/dev/null; then
  mounted=1
  run "tmpfs: disk full in the brick payloads" 3 "No space left on device" "$mnt/out.brick" \
    "$convert" "${big[@]}" -o "$mnt/out.brick"
  grep -q "while writing the stored bytes of level" "$work/err.txt" && pass || fail "tmpfs payloads: the message does not name the brick"
  run "tmpfs: disk full in the spill file" 3 "writing the spill file" "$mnt/out.brick" \
    "$convert" "${big[@]}" --memory "$spill_memory" --threads 1 -o "$mnt/out.brick"
  grep -q "No space left on device" "$work/err.txt" && pass || fail "tmpfs spill: the message lacks the system's reason"
  # Almost full: the first write (superblock and index) does not fit.
  head -c $((4 * 1024 * 1024 - 8192)) /dev/zero >"$mnt/filler"
  run "tmpfs: disk full in the index" 3 "while writing the superblock and index" "$mnt/out.brick" \
    "$convert" synth:noise:64x64x64:u16 --brick 16 -q -o "$mnt/out.brick"
  rm -f "$mnt/filler"
  # SIGKILL on the small filesystem: an unnamed O_TMPFILE output and spill file vanish with the process.
  "$convert" synth:mandelbulb:512x512x384:u16 --threads 1 -q -o "$mnt/killed.brick" 2>/dev/null &
  pid=$!
  sleep 1
  kill -KILL "$pid"
  wait "$pid" 2>/dev/null
  if [ -n "$(ls -A "$mnt")" ]; then fail "tmpfs: SIGKILL left $(ls -A "$mnt")"; else pass; fi
  test "$(df --output=used -k "$mnt" | tail -1)" -le 64 && pass || fail "tmpfs: SIGKILL left space in use: $(df -k "$mnt" | tail -1)"
  umount "$mnt" && mounted=0
else
  echo "  skipped: mounting a tmpfs needs root (uid $(id -u)); the injected full disk below still runs"
fi

echo "== full disk: injected (LD_PRELOAD)"
# A complete conversion first: where its index ends and its payloads begin.
"$convert" "${big[@]}" -o "$work/ok.brick" || fail "reference conversion"
size=$(stat -c %s "$work/ok.brick")
payload=$(od -An -t u8 -j 40 -N 8 "$work/ok.brick" | tr -d ' ')  # superblock: payload_offset
for limit in 100 $((payload + (size - payload) / 2)) $((size - 1)); do
  run "injected: disk full after $limit of $size bytes" 3 "No space left on device" "$work/out/x.brick" \
    env LD_PRELOAD="$inject" BRICKFMT_FAULT_WRITE_LIMIT="$limit" "$convert" "${big[@]}" -o "$work/out/x.brick"
done
# A failed conversion leaves an existing file of the target's name as it was.
cp "$work/ok.brick" "$work/out/old.brick"
env LD_PRELOAD="$inject" BRICKFMT_FAULT_WRITE_LIMIT=5000000 "$convert" "${big[@]}" -o "$work/out/old.brick" 2>/dev/null
rc=$?
test "$rc" -eq 3 && cmp -s "$work/ok.brick" "$work/out/old.brick" && test "$(ls -A "$work/out")" = old.brick && pass ||
  fail "disk full over an existing file: exit $rc, the old file changed or files were left: $(ls -A "$work/out")"
rm -f "$work/out/old.brick"
run "injected: disk full in the spill file" 3 "writing the spill file" "$work/out/x.brick" \
  env LD_PRELOAD="$inject" BRICKFMT_FAULT_WRITE_LIMIT=1000000 "$convert" "${big[@]}" --memory "$spill_memory" --threads 1 \
  -o "$work/out/x.brick"

echo "== reading: EIO on a brick, short reads"
off=$("$inspect" "$work/ok.brick" --bricks --json | python3 -c "
import json, sys
b = [r for r in json.load(sys.stdin) if r['level'] == 0 and r['stored_bytes'] > 0][3]
print(b['offset'] + b['stored_bytes'] // 2, b['x'], b['y'], b['z'])")
read -r eio bx by bz <<<"$off"
run "EIO reading a brick (--verify)" 3 "Input/output error" "$work/out/never.brick" \
  env LD_PRELOAD="$inject" BRICKFMT_FAULT_MATCH=ok.brick BRICKFMT_FAULT_READ_EIO="$eio" "$inspect" "$work/ok.brick" --verify
grep -q "level 0 brick ($bx,$by,$bz)" "$work/err.txt" && pass || fail "EIO: the message does not name level 0 brick ($bx,$by,$bz)"
run "EIO while extracting a level" 3 "Input/output error" "$work/out/level.raw" \
  env LD_PRELOAD="$inject" BRICKFMT_FAULT_MATCH=ok.brick BRICKFMT_FAULT_READ_EIO="$eio" \
  "$inspect" "$work/ok.brick" --extract-level 0 -o "$work/out/level.raw"
# Short reads are legal: every result must be the same as with whole reads.
"$inspect" "$work/ok.brick" --extract-level 0 -o "$work/whole.raw" 2>/dev/null || fail "extract"
env LD_PRELOAD="$inject" BRICKFMT_FAULT_READ_MAX=777 "$inspect" "$work/ok.brick" --verify -q && pass || fail "short reads: verify"
env LD_PRELOAD="$inject" BRICKFMT_FAULT_READ_MAX=777 "$inspect" "$work/ok.brick" --extract-level 0 -o "$work/short.raw" &&
  cmp -s "$work/whole.raw" "$work/short.raw" && pass || fail "short reads: extracted level differs"
"$convert" "$work/whole.raw" --dims 160,160,160 --type u16 --codec lz4 --brick 32 -q -o "$work/whole.brick"
env LD_PRELOAD="$inject" BRICKFMT_FAULT_READ_MAX=777 "$convert" "$work/whole.raw" --dims 160,160,160 --type u16 \
  --codec lz4 --brick 32 -q -o "$work/short.brick" && cmp -s "$work/short.brick" "$work/whole.brick" && pass ||
  fail "short reads of the input: the file differs"

echo "== input truncated while it is converted"
head -c $((512 * 512 * 128 * 2)) /dev/urandom >"$work/in.raw"
# Every read of the input is slowed down (a slow disk); the file is cut once the
# converter has read 8 MiB of it (its /proc/PID/io), well before it has read all 64 MiB.
env LD_PRELOAD="$inject" BRICKFMT_FAULT_MATCH=in.raw BRICKFMT_FAULT_READ_DELAY_US=20000 \
  "$convert" "$work/in.raw" --dims 512,512,128 --type u16 --brick 8 --threads 1 -q -o "$work/out/trunc.brick" \
  2>"$work/trunc.err" &
pid=$!
for _ in $(seq 600); do
  read_so_far=$(sed -n 's/^rchar: //p' "/proc/$pid/io" 2>/dev/null || echo 0)
  [ "${read_so_far:-0}" -gt $((8 << 20)) ] && break
  sleep 0.05
done
truncate -s 1M "$work/in.raw"
wait "$pid"
rc=$?
cp "$work/trunc.err" "$work/err.txt"
test "$rc" -eq 4 && pass || fail "truncated input: exit $rc, expected 4 ($(cat "$work/trunc.err"))"
grep -q "in.raw" "$work/err.txt" && grep -q "ends at byte" "$work/err.txt" && pass ||
  fail "truncated input: the message does not say where the input ended: $(cat "$work/err.txt")"
test ! -e "$work/out/trunc.brick" && test -z "$(ls -A "$work/out")" && pass || fail "truncated input: left $(ls -A "$work/out")"
echo "  truncated input: exit $rc: $(head -c 300 "$work/err.txt")"

echo "== SIGINT and SIGKILL in the middle of a large conversion (512 MiB, spilling beyond 56 MiB)"
for sig in INT KILL; do
  "$convert" synth:noise:512x512x512:u16 --brick 16 --memory 56MiB --threads 1 -q -o "$work/out/sig.brick" \
    2>"$work/sig.err" &
  pid=$!
  # The signal comes once 16 MiB went to the spill file (its /proc/PID/io): mid-conversion.
  for _ in $(seq 1200); do
    written=$(sed -n 's/^wchar: //p' "/proc/$pid/io" 2>/dev/null || echo 0)
    [ "${written:-0}" -gt $((16 << 20)) ] && break
    sleep 0.05
  done
  kill -"$sig" "$pid"
  wait "$pid" 2>/dev/null
  rc=$?
  want=$([ "$sig" = INT ] && echo 130 || echo 137)
  test "$rc" -eq "$want" && pass || fail "SIG$sig: exit $rc, expected $want"
  if [ "$sig" = INT ]; then
    grep -q "interrupted; .*sig.brick was not written" "$work/sig.err" && pass || fail "SIGINT message: $(cat "$work/sig.err")"
  fi
  test -z "$(ls -A "$work/out")" && pass || fail "SIG$sig left $(ls -A "$work/out")"
  echo "  SIG$sig: exit $rc: $(head -c 200 "$work/sig.err")"
done

echo "faults: $passes passed, $failures failed"
[ "$failures" -eq 0 ]
