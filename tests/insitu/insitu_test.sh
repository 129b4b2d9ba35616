#!/usr/bin/env bash
# In-situ output as a user meets it (tests/insitu/CMakeLists.txt registers two tests):
#   insitu_test.sh api     CONVERT INSPECT STREAM_C STREAM_CPP STREAM_F|none
#     the C API from C, C++ and Fortran: every step's file equals brick-convert of its raw dump
#   insitu_test.sh capture CONVERT INSPECT VIEW CAPTURE LIBCAPTURE HEAT HEAT_STATIC|none STREAM_CPP STREAM_F|none
#     an unmodified heat-equation program under the interposer: .brick files equal brick-convert
#     of its dumps for every way it writes; the tee leaves the dumps as they would be; passthrough=0;
#     failing captures leave exit codes and dumps intact and say why; a static program is refused.
set -euo pipefail
what="$1"
shift
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
ok() { echo "ok: $*"; }

# same_as_convert BRICK RAW ARGS...: BRICK is byte for byte brick-convert RAW ARGS.
same_as_convert() {
  local brick="$1" raw="$2"
  shift 2
  "$convert" "$raw" -o "$work/reference.brick" -q "$@"
  if cmp -s "$brick" "$work/reference.brick"; then
    return 0
  fi
  fail "$brick differs from brick-convert $raw $*"
  return 1
}

if [ "$what" = api ]; then
  convert="$1" inspect="$2" stream_c="$3" stream_cpp="$4" stream_f="$5"
  d="$work/c" && mkdir -p "$d"
  "$stream_c" "$d" 45 38 31 3 4 copy "codec=zstd:1;brick=16;ghost=2" >/dev/null
  for s in 0000 0010 0020; do same_as_convert "$d/c_$s.brick" "$d/c_$s.raw" --dims 45,38,31 --type f32 --codec zstd:1 --brick 16 --ghost 2; done
  ok "C: 3 steps in slabs of 4 (copied) equal brick-convert"
  d="$work/cb" && mkdir -p "$d"
  "$stream_c" "$d" 64 33 70 2 7 borrow "layout=random;seed=5;brick=32,16,8;sub-brick-stats=none;threads=3" >/dev/null
  for s in 0000 0010; do same_as_convert "$d/c_$s.brick" "$d/c_$s.raw" --dims 64,33,70 --type f32 --layout random --seed 5 --brick 32,16,8 --sub-brick-stats none; done
  ok "C: borrowed (zero-copy) slabs of 7, 3 threads, equal brick-convert"
  "$inspect" "$d/c.series.json" --verify >/dev/null || fail "the C stream's manifest does not verify"
  d="$work/cpp" && mkdir -p "$d"
  "$stream_cpp" "$d" 31 17 13 3 "ghost=2;layout=scanline;codec=lz4hc:4"
  for s in 0000 0001 0002; do same_as_convert "$d/cpp_$s.brick" "$d/cppraw_$s.raw" --dims 31,17,13 --type u16 --components 2 --ghost 2 --layout scanline --codec lz4hc:4; done
  ok "C++: u16 x2 in byte runs across voxels and slices equal brick-convert"
  if [ "$stream_f" != none ]; then
    d="$work/f" && mkdir -p "$d"
    "$stream_f" "$d" 19 13 11 3 "brick=8;codec=bzip2:9"
    for s in 0000 0001 0002; do same_as_convert "$d/f_$s.brick" "$d/fraw_$s.raw" --dims 19,13,11 --type f64 --spacing 0.5,0.5,2 --codec bzip2:9 --brick 8; done
    steps=$("$inspect" "$d/f.series.json" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["step_count"])')
    [ "$steps" = 3 ] || fail "Fortran: the manifest lists $steps steps"
    ok "Fortran: f64 slices through brickfmt_stream.f90 equal brick-convert"
  else
    echo "skip: no Fortran compiler in this build (scripts/setup.sh installs gfortran)"
  fi
  [ "$failures" = 0 ] && echo "insitu api: all passed" || exit 1
  exit 0
fi

convert="$1" inspect="$2" view="$3" capture="$4" lib="$5" heat="$6" heat_static="$7" stream_cpp="$8" stream_f="$9"
dims=33,29,27
raw_args=(--dims $dims --type f32)
heat_run() {  # heat_run DIR MODE [env...]: the simulation, 4 steps of 5 iterations; prints its exit code
  local dir="$1" mode="$2"
  shift 2
  mkdir -p "$dir"
  set +e
  env "$@" "$heat" "$dir" 33 29 27 4 5 "$mode" >/dev/null 2>"$dir.stderr"
  echo $?
  set -e
}

# What the simulation writes without any capture: the reference dumps.
for mode in fwrite rows write pwrite-shuffled header threads fork; do
  [ "$(heat_run "$work/plain-$mode" $mode)" = 0 ] || fail "heat_sim $mode exits non-zero on its own"
done

# 1. Tee, every way of writing: .brick = brick-convert of the dump, and the dump is untouched
#    (threads: two threads pwrite at once; fork: a child forked mid-file writes a matching
#    file of its own, which is not captured — a forked child's capture is off).
for mode in fwrite rows write pwrite-shuffled header threads fork; do
  d="$work/tee-$mode"
  offset=0
  [ $mode = header ] && offset=64
  rc=$(heat_run "$d" $mode LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=$dims;type=f32;offset=$offset")
  [ "$rc" = 0 ] || fail "$mode: exit code $rc under capture"
  good=1
  for s in 0000 0001 0002 0003; do
    cmp -s "$d/heat_$s.raw" "$work/plain-$mode/heat_$s.raw" || { fail "$mode: the tee changed heat_$s.raw"; good=0; }
    same_as_convert "$d/heat_$s.brick" "$d/heat_$s.raw" "${raw_args[@]}" --offset $offset || good=0
  done
  [ -s "$d.stderr" ] && { fail "$mode: the capture said something: $(cat "$d.stderr")"; good=0; }
  if [ $mode = fork ]; then
    for s in 0000 0001 0002 0003; do
      cmp -s "$d/heat_child_${s#000}.raw" "$work/plain-fork/heat_child_${s#000}.raw" || { fail "fork: the child's dump differs"; good=0; }
    done
    ls "$d"/heat_child_*.brick >/dev/null 2>&1 && { fail "fork: the child's dump was captured"; good=0; }
  fi
  [ $good = 1 ] && ok "tee ($mode): 4 steps equal brick-convert of the dumps; dumps unchanged"
done
"$inspect" "$work/tee-fwrite/heat.series.json" --verify >/dev/null || fail "the captured manifest does not verify"
n=$("$inspect" "$work/tee-fwrite/heat.series.json" --json | python3 -c 'import json,sys; j=json.load(sys.stdin); print(j["step_count"], j["writer"].split()[0], [s["file"] for s in j["steps"]][3])')
[ "$n" = "4 brick-capture heat_0003.brick" ] || fail "the captured manifest says: $n"
"$inspect" "$work/tee-fwrite/heat.series.json" --step 2 --json | grep -q '"source_format": "raw"' || fail "brick-inspect --step 2"
"$view" "$work/tee-fwrite/heat.series.json" -o "$work/frame.png" --size 64x48 -q || fail "brick-view over the series"
for s in 0000 0001 0002 0003; do [ -s "$work/frame-$s.png" ] || fail "brick-view: no frame for step $s"; done
"$view" "$work/tee-fwrite/heat.series.json" --step 3 -o "$work/step3.png" --size 64x48 -q && [ -s "$work/step3.png" ] || fail "brick-view --step 3"
ok "series: brick-inspect verifies the manifest and reads --step 2; brick-view renders a frame per step and --step 3"

# 2. The launcher, with build options, and a C++ program writing through std::ofstream.
d="$work/launcher" && mkdir -p "$d"
"$capture" --capture "pattern=heat_*.raw;dims=$dims;type=f32;codec=zstd:3;brick=16;layout=morton" -- "$heat" "$d" 33 29 27 2 5 >/dev/null
for s in 0000 0001; do same_as_convert "$d/heat_$s.brick" "$d/heat_$s.raw" "${raw_args[@]}" --codec zstd:3 --brick 16 --layout morton; done
d="$work/ofstream" && mkdir -p "$d"
"$capture" --capture "pattern=cppraw_*.raw;dims=31,17,13;type=u16;components=2" -- "$stream_cpp" "$d" 31 17 13 2 ""
for s in 0000 0001; do same_as_convert "$d/cppraw_$s.brick" "$d/cppraw_$s.raw" --dims 31,17,13 --type u16 --components 2; done
if [ "$stream_f" != none ]; then
  d="$work/gfortran" && mkdir -p "$d"
  "$capture" --capture "pattern=fraw_*.raw;dims=19,13,11;type=f64;spacing=0.5,0.5,2" -- "$stream_f" "$d" 19 13 11 2 ""
  for s in 0000 0001; do same_as_convert "$d/fraw_$s.brick" "$d/fraw_$s.raw" --dims 19,13,11 --type f64 --spacing 0.5,0.5,2; done
fi
ok "brick-capture: options pass through; std::ofstream and gfortran stream I/O are captured"

# 3. passthrough=0: no dumps, the same .brick files.
d="$work/nodump"
rc=$(heat_run "$d" fwrite LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=$dims;type=f32;passthrough=0")
[ "$rc" = 0 ] || fail "passthrough=0: exit code $rc"
ls "$d"/*.raw >/dev/null 2>&1 && fail "passthrough=0 wrote raw files"
for s in 0000 0001 0002 0003; do same_as_convert "$d/heat_$s.brick" "$work/plain-fwrite/heat_$s.raw" "${raw_args[@]}"; done
d="$work/nodump-shuffled"
heat_run "$d" pwrite-shuffled LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=$dims;type=f32;passthrough=0" >/dev/null
for s in 0000 0003; do same_as_convert "$d/heat_$s.brick" "$work/plain-pwrite-shuffled/heat_$s.raw" "${raw_args[@]}"; done
ok "passthrough=0: no raw files; .brick files equal brick-convert of the dumps a plain run writes"

# 4. Failing captures: the program's exit code and dumps are what they are without capture.
check_intact() {  # check_intact NAME DIR MODE: exit 0, dumps as the plain run's, no .brick
  local name="$1" d="$2" mode="$3"
  for s in 0000 0001 0002 0003; do
    cmp -s "$d/heat_$s.raw" "$work/plain-$mode/heat_$s.raw" || fail "$name: heat_$s.raw is not what the program wrote"
  done
  ls "$d"/*.brick >/dev/null 2>&1 && fail "$name: a .brick file was left"
  return 0
}
expect_log() {  # expect_log NAME FILE TEXT
  grep -q "$3" "$2" || fail "$1: the log does not say '$3': $(cat "$2")"
}
for pt in 1 0; do
  d="$work/bad-dims-$pt"
  rc=$(heat_run "$d" fwrite LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=33,29;type=f32;passthrough=$pt")
  [ "$rc" = 0 ] || fail "invalid dims: exit code $rc"
  check_intact "invalid dims (passthrough=$pt)" "$d" fwrite
  expect_log "invalid dims" "$d.stderr" "capture off: BRICK_CAPTURE dims="
done
d="$work/bad-dir"
rc=$(heat_run "$d" fwrite LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=$dims;type=f32;passthrough=0;dir=/nonexistent/out;log=$work/bad-dir.log")
[ "$rc" = 0 ] || fail "unwritable target: exit code $rc"
check_intact "unwritable target" "$d" fwrite
expect_log "unwritable target" "$work/bad-dir.log" "not writable"
d="$work/proc-dir"  # found only when the first file is opened: the stream's own checks
rc=$(heat_run "$d" fwrite LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=$dims;type=f32;passthrough=0;series=/proc/self/heat.series.json")
[ "$rc" = 0 ] || fail "target in /proc: exit code $rc"
check_intact "a target where nothing can be created" "$d" fwrite
expect_log "a target where nothing can be created" "$d.stderr" "cannot open the streaming writer"
d="$work/short"
rc=$(heat_run "$d" fwrite LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=33,29,28;type=f32")
[ "$rc" = 0 ] || fail "dims larger than the dump: exit code $rc"
check_intact "dims larger than the dump" "$d" fwrite
expect_log "dims larger than the dump" "$d.stderr" "closed after 103356 contiguous voxel bytes of 107184"
d="$work/reorder"
rc=$(heat_run "$d" pwrite-shuffled LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=$dims;type=f32;reorder=0")
[ "$rc" = 0 ] || fail "reorder=0: exit code $rc"
check_intact "out-of-order writes with reorder=0" "$d" pwrite-shuffled
expect_log "out-of-order writes with reorder=0" "$d.stderr" "ahead of the next contiguous byte"
d="$work/exec"  # the program execs with the file open: its step dies with the old image
rc=$(heat_run "$d" exec LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=$dims;type=f32")
[ "$rc" = 0 ] || fail "exec: exit code $rc"
[ "$(stat -c %s "$d/heat_0000.raw")" = 103356 ] || fail "exec: the dump is not whole"
ls "$d"/*.brick >/dev/null 2>&1 && fail "exec: a .brick file was left"
expect_log "exec" "$d.stderr" "(exec) while writing it"
d="$work/exitcode" && mkdir -p "$d" && chmod 0555 "$d"
set +e
LD_PRELOAD="$lib" BRICK_CAPTURE="pattern=heat_*.raw;dims=$dims;type=f32" "$heat" "$d/missing" 33 29 27 1 1 >/dev/null 2>&1
rc=$?
"$heat" "$d/missing" 33 29 27 1 1 >/dev/null 2>&1
plain_rc=$?
set -e
[ "$rc" = "$plain_rc" ] && [ "$rc" != 0 ] || fail "a failing program's exit code: $rc under capture, $plain_rc without"
ok "failing captures (invalid dims, unwritable or uncreatable target, short dump, reorder=0, exec mid-file): exit codes and dumps intact, reasons logged"

# 5. A statically linked program is reported, not run.
if [ "$heat_static" != none ]; then
  d="$work/static" && mkdir -p "$d"
  set +e
  msg=$("$capture" --capture "pattern=heat_*.raw;dims=$dims;type=f32" -- "$heat_static" "$d" 33 29 27 1 1 2>&1)
  rc=$?
  set -e
  [ "$rc" = 5 ] || fail "static program: brick-capture exit code $rc (want 5)"
  echo "$msg" | grep -q "statically linked" || fail "static program: brick-capture says: $msg"
  ls "$d"/* >/dev/null 2>&1 && fail "static program: it was run"
  "$capture" --check "$heat_static" >/dev/null && fail "brick-capture --check accepts a static program"
  ok "a statically linked program is refused with exit 5 and says why"
fi
"$capture" --check "$heat" | grep -q "dynamically linked" || fail "brick-capture --check on a dynamic program"
msg=$("$capture" --capture "pattern=nothing_*.raw;dims=$dims;type=f32" -- "$heat" "$work/launcher" 33 29 27 1 1 2>&1 >/dev/null)
echo "$msg" | grep -q "opened no file matching nothing_\*.raw" || fail "a program that writes no matching file is not reported: $msg"
set +e
"$capture" --capture "pattern=x;dims=1,2;type=f32" -- "$heat" >/dev/null 2>&1
[ $? = 2 ] || fail "brick-capture with an invalid spec does not exit 2"
set -e

[ "$failures" = 0 ] && echo "insitu capture: all passed" || exit 1
