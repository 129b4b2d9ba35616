#!/usr/bin/env bash
# The tools as a new user runs them. Usage: cli_test.sh BRICK_CONVERT BRICK_INSPECT [BRICK_REBRICK [BRICK_VIEW [BRICK_BENCH]]]
set -uo pipefail
convert="$1"
inspect="$2"
rebrick="${3:-}"
view="${4:-}"
bench="${5:-}"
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
no_leftovers() {  # no_leftovers NAME DIR : no hidden temporaries left behind
  if ls -A "$2" | grep -q '^\..*\.tmp-'; then
    echo "FAIL: $1: temporary files left in $2: $(ls -A "$2")"
    failures=$((failures + 1))
  else
    passes=$((passes + 1))
  fi
}

for tool in "$convert" "$inspect"; do
  check "$(basename "$tool") --help" 0 "$tool" --help
  expect_output "--help lists exit codes" "Exit codes"
  check "$(basename "$tool") --version" 0 "$tool" --version
  expect_output "--version" "brickfmt"
done
check "no arguments is a usage error" 2 "$convert"

# A raw file made by the tools themselves (ramp: exactly defined values).
check "synthetic ramp" 0 "$convert" synth:ramp:37x29x23:u16 -o "$work/ramp.brick" --brick 16 -q
check "extract level 0" 0 "$inspect" "$work/ramp.brick" --extract-level 0 -o "$work/ramp.raw"
test "$(stat -c %s "$work/ramp.raw")" -eq $((37 * 29 * 23 * 2)) || { echo "FAIL: raw size"; failures=$((failures + 1)); }

# raw → brick → raw is byte-identical, for several codecs and layouts.
for codec in none lz4 zstd:3 bzip2:1 lz4hc:9; do
  for layout in scanline morton hilbert random; do
    check "raw $codec $layout" 0 "$convert" "$work/ramp.raw" --dims 37,29,23 --type u16 --codec "$codec" --layout "$layout" --brick 8,16,5 --ghost 2 -q -o "$work/r.brick"
    check "verify $codec $layout" 0 "$inspect" "$work/r.brick" --verify -q
    check "extract $codec $layout" 0 "$inspect" "$work/r.brick" --extract-level 0 -o "$work/back.raw" -q
    cmp -s "$work/ramp.raw" "$work/back.raw" || { echo "FAIL: round trip $codec $layout differs"; failures=$((failures + 1)); }
  done
done

# Big-endian raw with a header offset: the same voxels.
{ printf 'HEADER--'; dd if="$work/ramp.raw" conv=swab status=none; } >"$work/be.raw"
check "big-endian raw with offset" 0 "$convert" "$work/be.raw" --dims 37,29,23 --type u16 --endian big --offset 8 -q -o "$work/be.brick"
check "extract big-endian" 0 "$inspect" "$work/be.brick" --extract-level 0 -o "$work/be-back.raw" -q
cmp -s "$work/ramp.raw" "$work/be-back.raw" || { echo "FAIL: big-endian round trip differs"; failures=$((failures + 1)); }

# JSON output.
check "inspect --json" 0 "$inspect" "$work/ramp.brick" --json
for key in format_version dims voxel_type components spacing origin brick_inner ghost codec layout filter stored_bytes levels factors brick_grid; do
  expect_output "json has $key" "\"$key\""
done
expect_output "json voxel_type" '"uint16"'
check "inspect --bricks --json" 0 "$inspect" "$work/ramp.brick" --bricks --json
for key in level x y z offset stored_bytes codec constant min max; do expect_output "bricks json has $key" "\"$key\""; done
check "extract brick with ghosts" 0 "$inspect" "$work/ramp.brick" --extract-brick 0,1,1,1 -o "$work/b.raw"
test "$(stat -c %s "$work/b.raw")" -eq $((18 * 15 * 9 * 2)) || { echo "FAIL: brick size $(stat -c %s "$work/b.raw")"; failures=$((failures + 1)); }
check "extract brick outside the grid" 2 "$inspect" "$work/ramp.brick" --extract-brick 0,9,9,9 -o "$work/b2.raw"
expect_output "outside grid message" "outside"

# Bad input: truncated raw, wrong dims, bad options.
head -c 1000 "$work/ramp.raw" >"$work/short.raw"
check "truncated raw" 4 "$convert" "$work/short.raw" --dims 37,29,23 --type u16 -o "$work/short.brick"
expect_output "truncated raw names sizes" "1000"
test ! -e "$work/short.brick" || { echo "FAIL: output left after error"; failures=$((failures + 1)); }
check "wrong dims" 4 "$convert" "$work/ramp.raw" --dims 64,64,64 --type u16 -o "$work/w.brick"
check "raw without --type" 2 "$convert" "$work/ramp.raw" --dims 37,29,23 -o "$work/w.brick"
check "bad codec" 2 "$convert" "$work/ramp.raw" --dims 37,29,23 --type u16 --codec zstd:99 -o "$work/w.brick"
check "zero brick size" 2 "$convert" "$work/ramp.raw" --dims 37,29,23 --type u16 --brick 0 -o "$work/w.brick"
check "four-element brick size" 2 "$convert" "$work/ramp.raw" --dims 37,29,23 --type u16 --brick 1,2,3,4 -o "$work/w.brick"
check "huge brick index" 2 "$inspect" "$work/ramp.brick" --extract-brick 99999999999999999999,0,0,0 -o "$work/b3.raw"
check "bad memory" 2 "$convert" "$work/ramp.raw" --dims 37,29,23 --type u16 --memory lots -o "$work/w.brick"
check "memory too small" 6 "$convert" synth:ramp:512x512x64:u16 --memory 1MiB -o "$work/w.brick"
expect_output "memory message" "memory"
expect_output "memory message names the flag" "(--memory sets the budget)"
check "missing input" 3 "$convert" "$work/nope.nrrd" -o "$work/w.brick"
# Lossy coding (format 1.2): float only, the bound shown, verify and check-levels clean.
check "zfp on float data" 0 "$convert" synth:sphere:40x36x30:f32 --brick 16 --codec zfp:accuracy=1e-3 -o "$work/zfp.brick" -q
check "inspect a zfp file" 0 "$inspect" "$work/zfp.brick"
expect_output "inspect shows the zfp bound" "lossy     zfp fixed accuracy, tolerance 0.001"
check "inspect --json of a zfp file" 0 "$inspect" "$work/zfp.brick" --json
expect_output "json carries the bound" '"max_abs_error"'
check "verify a zfp file" 0 "$inspect" "$work/zfp.brick" --verify
check "check-levels on a zfp file" 0 "$inspect" "$work/zfp.brick" --check-levels
check "quantize 8 with zstd" 0 "$convert" synth:sphere:40x36x30:f64 --brick 16 --quantize 8 --codec zstd -o "$work/q8.brick" -q
check "inspect a quantised file" 0 "$inspect" "$work/q8.brick"
expect_output "inspect shows the quantisation bound" "lossy     quantized to 8 bits"
check "check-levels on a quantised file" 0 "$inspect" "$work/q8.brick" --check-levels
check "zfp on integer data" 2 "$convert" synth:ramp:8x8x8:u16 --codec zfp:accuracy=1 -o "$work/w.brick"
expect_output "integer zfp error suggests a lossless codec" "use a lossless codec"
check "quantize on integer data" 2 "$convert" synth:ramp:8x8x8:u16 --quantize 16 -o "$work/w.brick"
check "quantize width" 2 "$convert" synth:sphere:8x8x8:f32 --quantize 12 -o "$work/w.brick"
check "zfp without a tolerance" 2 "$convert" synth:sphere:8x8x8:f32 --codec zfp -o "$work/w.brick"
check "convert --help documents lossy options" 0 "$convert" --help
expect_output "help names zfp" "zfp:accuracy=TOL"
expect_output "help names --quantize" "--quantize"

check "unwritable output dir" 3 "$convert" "$work/ramp.raw" --dims 37,29,23 --type u16 -o "$work/no/such/dir/x.brick"
test ! -e "$work/w.brick" || { echo "FAIL: output left after errors"; failures=$((failures + 1)); }
no_leftovers "after errors" "$work"

# Damaged .brick files: each detected with a clear message and exit 4.
cp "$work/ramp.brick" "$work/flip.brick"
size=$(stat -c %s "$work/flip.brick")
printf '\x5a' | dd of="$work/flip.brick" bs=1 seek=$((size - 100)) conv=notrunc status=none
check "bit flip in a brick" 4 "$inspect" "$work/flip.brick" --verify -q
expect_output "names the brick" "level [0-9]* brick"
cp "$work/ramp.brick" "$work/idx.brick"
printf '\x5a' | dd of="$work/idx.brick" bs=1 seek=200 conv=notrunc status=none
check "bit flip in the index" 4 "$inspect" "$work/idx.brick"
expect_output "index checksum" "index checksum"
cp "$work/ramp.brick" "$work/sb.brick"
printf '\x5a' | dd of="$work/sb.brick" bs=1 seek=20 conv=notrunc status=none
check "bit flip in the superblock" 4 "$inspect" "$work/sb.brick"
expect_output "superblock" "superblock"
head -c $((size - 10)) "$work/ramp.brick" >"$work/trunc.brick"
check "truncated brick file" 4 "$inspect" "$work/trunc.brick"
expect_output "truncated" "truncated"
head -c 30 "$work/ramp.brick" >"$work/tiny.brick"
check "tiny file" 4 "$inspect" "$work/tiny.brick"
check "not a brick file" 4 "$inspect" "$work/ramp.raw"
expect_output "magic" "BRICKFMT"

# brick-rebrick: the same bricks and records as a native conversion with the new settings.
if [ -n "$rebrick" ]; then
  check "--help rebrick" 0 "$rebrick" --help
  check "big bricks" 0 "$convert" "$work/ramp.raw" --dims 37,29,23 --type u16 --brick 16 --ghost 1 --sub-brick-stats 8:2 -q -o "$work/big.brick"
  check "rebrick" 0 "$rebrick" "$work/big.brick" --brick 8 --ghost 2 --codec zstd:3 --layout morton -q -o "$work/re.brick"
  check "native small" 0 "$convert" "$work/ramp.raw" --dims 37,29,23 --type u16 --brick 8 --ghost 2 --codec zstd:3 --layout morton --sub-brick-stats none -q -o "$work/nat.brick"
  "$inspect" "$work/re.brick" --bricks --json | grep -E '"(checksum|min|max|level|x|y|z|stored_bytes)"' >"$work/re.txt"
  "$inspect" "$work/nat.brick" --bricks --json | grep -E '"(checksum|min|max|level|x|y|z|stored_bytes)"' >"$work/nat.txt"
  if cmp -s "$work/re.txt" "$work/nat.txt" && [ -s "$work/re.txt" ]; then passes=$((passes + 1)); else echo "FAIL: rebricked records differ from native"; failures=$((failures + 1)); fi
  # The runtime rebricker serves the same brick a native file holds, and exact records from the table.
  check "rebricked extract" 0 "$inspect" "$work/big.brick" --rebrick 8,2 --extract-brick 0,2,1,1 -o "$work/rb.raw"
  check "native extract" 0 "$inspect" "$work/nat.brick" --extract-brick 0,2,1,1 -o "$work/nb.raw"
  cmp -s "$work/rb.raw" "$work/nb.raw" && passes=$((passes + 1)) || { echo "FAIL: rebricked brick differs"; failures=$((failures + 1)); }
  check "rebricked records" 0 "$inspect" "$work/big.brick" --rebrick 8,2 --bricks --json
  expect_output "exact from the table" '"exact": true'
  check "rebricked records, no table" 0 "$inspect" "$work/big.brick" --rebrick 8,0 --bricks --json
  expect_output "conservative without a table" '"exact": false'
  check "rebrick larger than stored" 2 "$inspect" "$work/big.brick" --rebrick 32,9 --bricks
fi

# Privacy: header text that may identify a patient is withheld unless --keep-phi.
{ printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nendian: little\ncontent: John Doe head\nPatientName:=John Doe\n\n'; printf '\x01\x02\x03\x04\x05\x06\x07\x08'; } >"$work/phi.nrrd"
check "convert nrrd with PHI" 0 "$convert" "$work/phi.nrrd" -q -o "$work/phi.brick"
check "inspect PHI-free" 0 "$inspect" "$work/phi.brick" --json
if grep -q "John" "$work/last.out"; then echo "FAIL: patient name copied without --keep-phi"; failures=$((failures + 1)); else passes=$((passes + 1)); fi
expect_output "withheld note" "withheld_metadata"
check "convert with --keep-phi" 0 "$convert" "$work/phi.nrrd" -q --keep-phi -o "$work/phi2.brick"
check "inspect kept PHI" 0 "$inspect" "$work/phi2.brick" --json
expect_output "kept with --keep-phi" "John Doe"
# The file records the count only (spec §12); the sentence is the tool's, on stderr.
check "withheld count" 0 python3 -c "import json,subprocess,sys; m=json.loads(subprocess.check_output([sys.argv[1], sys.argv[2], '--json']))['metadata']; assert m['withheld_metadata'].isdigit() and int(m['withheld_metadata']) >= 2, m; print('ok')" "$inspect" "$work/phi.brick"
check "withheld sentence on stderr" 0 "$convert" "$work/phi.nrrd" -o "$work/phi3.brick"
expect_output "withheld sentence" "withheld [0-9]* source field(s) that may identify a patient (convert with --keep-phi"
check "no count with --keep-phi" 0 python3 -c "import json,subprocess,sys; m=json.loads(subprocess.check_output([sys.argv[1], sys.argv[2], '--json']))['metadata']; assert 'withheld_metadata' not in m, m; print('ok')" "$inspect" "$work/phi2.brick"
# A synthetic source's source_file is its generator specification: kept; nothing withheld.
check "synthetic keeps source_file" 0 python3 -c "import json,subprocess,sys; m=json.loads(subprocess.check_output([sys.argv[1], sys.argv[2], '--json']))['metadata']; assert m['source_file'] == 'synth:ramp:37x29x23:u16' and m['withheld_metadata'] == '0', m; print('ok')" "$inspect" "$work/ramp.brick"

# Real MRI written by other software (Debian's mricron-data), when installed:
# converted, verified, and every coarse level recomputed from level 0.
ch2=/usr/share/mricron/templates/ch2.nii.gz
if [ -r "$ch2" ]; then
  check "convert real MRI" 0 "$convert" "$ch2" -q --brick 32 --codec zstd:3 -o "$work/ch2.brick"
  check "verify real MRI" 0 "$inspect" "$work/ch2.brick" --verify -q
  check "exact mean on real MRI" 0 "$inspect" "$work/ch2.brick" --check-levels
  expect_output "check-levels ok" ": OK:"
  if [ -n "$rebrick" ]; then
    # Real data through the rebricker: same records and bricks as a native conversion.
    check "rebrick real MRI" 0 "$rebrick" "$work/ch2.brick" --brick 16 --ghost 2 -q -o "$work/ch2-16.brick"
    check "native real MRI" 0 "$convert" "$ch2" -q --brick 16 --ghost 2 --codec zstd:3 --sub-brick-stats none -o "$work/ch2-n16.brick"
    "$inspect" "$work/ch2-16.brick" --bricks --json | grep -E '"(checksum|min|max|level|x|y|z)"' >"$work/c1.txt"
    "$inspect" "$work/ch2-n16.brick" --bricks --json | grep -E '"(checksum|min|max|level|x|y|z)"' >"$work/c2.txt"
    if cmp -s "$work/c1.txt" "$work/c2.txt" && [ -s "$work/c1.txt" ]; then passes=$((passes + 1)); else echo "FAIL: rebricked real MRI differs from native"; failures=$((failures + 1)); fi
    check "rebricked real brick" 0 "$inspect" "$work/ch2.brick" --rebrick 16,2 --extract-brick 0,5,6,4 -o "$work/c1.raw"
    check "native real brick" 0 "$inspect" "$work/ch2-n16.brick" --extract-brick 0,5,6,4 -o "$work/c2.raw"
    cmp -s "$work/c1.raw" "$work/c2.raw" && passes=$((passes + 1)) || { echo "FAIL: rebricked real brick differs"; failures=$((failures + 1)); }
  fi
else
  echo "note: $ch2 not installed (Debian package mricron-data); real-MRI checks not run"
fi

# netCDF, HDF5 and image stacks, written by the formats' own tools when installed:
# converted, level 0 identical to what the tools read back; errors exit non-zero
# and leave no output file.
no_output() {  # no_output NAME FILE
  if [ -e "$2" ]; then echo "FAIL: $1: $2 written despite the error"; failures=$((failures + 1)); else passes=$((passes + 1)); fi
}
if command -v ncgen >/dev/null && command -v ncdump >/dev/null; then
  printf 'netcdf t {\ndimensions:\n time = UNLIMITED ; z = 3 ; y = 4 ; x = 5 ;\nvariables:\n float temp(time, z, y, x) ;\n double z(z) ;\n short mask(z, y, x) ;\ndata:\n temp = %s ;\n z = 0, 1, 5 ;\n mask = %s ;\n}\n' \
    "$(seq -s, 0 119)" "$(seq -s, 100 159)" >"$work/t.cdl"
  ncgen -k nc4 -b -o "$work/t.nc" "$work/t.cdl"
  check "netcdf: the only 3-D variable" 0 "$convert" "$work/t.nc" -o "$work/t.brick"
  expect_output "non-uniform z warned" "warning: .*not uniform"
  check "netcdf: extract" 0 "$inspect" "$work/t.brick" --extract-level 0 -o "$work/t.raw" -q
  seq 100 159 | LC_ALL=C awk '{printf "%c%c", $1 % 256, int($1 / 256)}' >"$work/t.want"
  cmp -s "$work/t.raw" "$work/t.want" && passes=$((passes + 1)) || { echo "FAIL: netcdf level 0 differs from ncgen's data"; failures=$((failures + 1)); }
  check "netcdf: 4-D needs --time" 2 "$convert" "$work/t.nc" --variable temp -o "$work/t4.brick"
  expect_output "names the time steps" "2 time steps"
  no_output "netcdf 4-D without --time" "$work/t4.brick"
  check "netcdf: --time 1" 0 "$convert" "$work/t.nc" --variable temp --time 1 -q -o "$work/t4.brick"
  check "netcdf: unknown variable" 2 "$convert" "$work/t.nc" --variable salinity -o "$work/ts.brick"
  expect_output "lists the variables" "no variable 'salinity' (variables: temp"
  no_output "netcdf unknown variable" "$work/ts.brick"
fi
if command -v h5import >/dev/null; then
  seq 1 60 >"$work/h.txt"
  printf 'PATH scan/volume\nINPUT-CLASS TEXTIN\nINPUT-SIZE 32\nRANK 3\nDIMENSION-SIZES 3 4 5\nOUTPUT-CLASS IN\nOUTPUT-SIZE 16\nOUTPUT-ARCHITECTURE STD\nOUTPUT-BYTE-ORDER BE\nCHUNKED-DIMENSION-SIZES 1 4 5\nCOMPRESSION-TYPE GZIP\nCOMPRESSION-PARAM 6\n' >"$work/h.cfg"
  h5import "$work/h.txt" -c "$work/h.cfg" -o "$work/h.h5"
  check "hdf5: big-endian, chunked, deflated" 0 "$convert" "$work/h.h5" -q --spacing 1,1,2 -o "$work/h.brick"
  check "hdf5: extract" 0 "$inspect" "$work/h.brick" --extract-level 0 -o "$work/h.raw" -q
  seq 1 60 | LC_ALL=C awk '{printf "%c%c", $1 % 256, int($1 / 256)}' >"$work/h.want"
  cmp -s "$work/h.raw" "$work/h.want" && passes=$((passes + 1)) || { echo "FAIL: hdf5 level 0 differs from h5import's data"; failures=$((failures + 1)); }
  check "hdf5: unknown dataset" 2 "$convert" "$work/h.h5" --dataset /scan/other -o "$work/h2.brick"
  expect_output "lists the datasets" "/scan/volume (3x4x5 int16 big-endian)"
  no_output "hdf5 unknown dataset" "$work/h2.brick"
fi
if command -v oiiotool >/dev/null; then
  mkdir -p "$work/stack"
  for i in 1 2 10; do oiiotool --pattern "constant:color=0.$i" 6x4 1 -d uint8 -o "$work/stack/s$i.png"; done
  check "image stack: a directory" 0 "$convert" "$work/stack" -q -o "$work/s.brick"
  check "image stack: a quoted glob" 0 "$convert" "$work/stack/s*.png" -q -o "$work/s2.brick"
  check "image stack: unquoted (the shell's order)" 0 "$convert" "$work"/stack/s*.png -q -o "$work/s3.brick"
  check "image stack: extract" 0 "$inspect" "$work/s3.brick" --extract-level 0 -o "$work/s.raw" -q
  # s1 s2 s10 hold 0.1 0.2 0.10 of 255: 26, 51, 26 in natural order.
  test "$(od -v -An -tu1 -w24 "$work/s.raw" | awk '{print $1}' | tr '\n' ' ')" = "26 51 26 " && passes=$((passes + 1)) ||
    { echo "FAIL: image stack slices not in natural order: $(od -v -An -tu1 -w24 "$work/s.raw" | awk '{print $1}')"; failures=$((failures + 1)); }
  oiiotool --pattern constant:color=0.5 6x5 1 -d uint8 -o "$work/stack/s11.png"
  check "image stack: size mismatch" 2 "$convert" "$work/stack" -o "$work/s4.brick"
  expect_output "names the slice" "s11.png' is 6x5"
  no_output "image stack size mismatch" "$work/s4.brick"
fi
# DICOM series written by other software (pydicom's test data, Debian python3-pydicom):
# a real CT series from its directory, PHI withheld; a tree of several series.
dicom=/usr/lib/python3/dist-packages/pydicom/data/test_files/dicomdirtests
if [ -d "$dicom" ]; then
  mkdir -p "$work/ct"
  cp "$dicom"/98892001/CT5N/* "$work/ct/" && echo "not DICOM" >"$work/ct/README"
  check "dicom: a series directory" 0 "$convert" "$work/ct" -o "$work/ct.brick"
  expect_output "dicom: skipped file said" "warning: skipped 1 of 6 files"
  check "dicom: inspect" 0 "$inspect" "$work/ct.brick" --json
  expect_output "dicom: 16x16x5" '"dicom.slices": "5"'
  if grep -q "Doe" "$work/last.out"; then echo "FAIL: DICOM patient name copied without --keep-phi"; failures=$((failures + 1)); else passes=$((passes + 1)); fi
  check "dicom: --rescale" 0 "$convert" "$work/ct" --rescale -q -o "$work/ct-hu.brick"
  check "dicom: inspect rescaled" 0 "$inspect" "$work/ct-hu.brick" --json
  expect_output "dicom: HU in int32" '"voxel_type": "int32"'
  check "dicom: the largest series is no volume" 4 "$convert" "$dicom" -o "$work/dd.brick"
  expect_output "dicom: lists the series" "choose another with --series"
  no_output "dicom refused series" "$work/dd.brick"
  check "dicom: unknown --series" 2 "$convert" "$dicom" --series 99 -o "$work/dd.brick"
  expect_output "dicom: names the choice" "no series '99'"
  no_output "dicom unknown series" "$work/dd.brick"
  check "dicom: --series by UID" 0 "$convert" "$dicom" --series 1.3.6.1.4.1.5962.1.1.0.0.0.1194734704.16302.0.6 -q -o "$work/dd.brick"
else
  echo "note: $dicom not installed (Debian package python3-pydicom); real-DICOM checks not run"
fi

# brick-view: converged ray-guided image = the brute-force reference; outputs; errors.
if [ -n "$view" ]; then
  check "--help view" 0 "$view" --help
  expect_output "view --help lists exit codes" "Exit codes"
  check "--version view" 0 "$view" --version
  check "view: nothing to do" 2 "$view" "$work/ramp.brick"
  check "view: bad size" 2 "$view" "$work/ramp.brick" -o "$work/x.png" --size 12
  check "view: unknown preset" 2 "$view" "$work/ramp.brick" -o "$work/x.png" --tf nosuch
  expect_output "view: names the presets" "presets: grey"
  check "view: missing file" 3 "$view" "$work/nosuch.brick" -o "$work/x.png"
  printf 'not a brick file at all, just text that is long enough to be read as a superblock......\n' >"$work/bad.brick"
  check "view: not a .brick" 4 "$view" "$work/bad.brick" -o "$work/x.png"
  test ! -e "$work/x.png" && passes=$((passes + 1)) || { echo "FAIL: view wrote an image after an error"; failures=$((failures + 1)); }
  check "view: mandelbulb" 0 "$convert" synth:mandelbulb:64x64x64:u8 --brick 16 --ghost 2 -q -o "$work/mb.brick"
  check "view: guided" 0 "$view" "$work/mb.brick" -o "$work/g.png" --size 160x120 --tf fire --shading -q \
    --stats "$work/s.json" --classify "$work/c.png" --progress-frames "$work/frames"
  check "view: reference" 0 "$view" "$work/mb.brick" -o "$work/r.png" --size 160x120 --tf fire --shading -q --reference --compare "$work/g.png"
  expect_output "view: guided equals reference" "PSNR inf dB"
  check "view: compare two files" 0 "$view" --compare "$work/g.png" "$work/r.png" --json
  expect_output "view: compare json" '"psnr_db": "inf"'
  check "view: stats" 0 python3 -c "import json,sys; j=json.load(open('$work/s.json')); o=j['overall']; assert o['converged'] and o['frames']>=2 and 0<o['working_set_bricks']<=o['dataset_bricks'], o; print('ok')"
  for f in g.png c.png frames/view000-frame000.png; do
    test -s "$work/$f" && passes=$((passes + 1)) || { echo "FAIL: view did not write $f"; failures=$((failures + 1)); }
  done
  check "view: rebricked, global, lru, mip" 0 "$view" "$work/mb.brick" -o "$work/m.png" --size 96x64 --mode mip --serve-brick 8 \
    --strategy global --policy lru --pool 1MiB --frames 3 -q
  test -s "$work/m-002.png" && passes=$((passes + 1)) || { echo "FAIL: view --frames did not number its images"; failures=$((failures + 1)); }
  check "view: iso" 0 "$view" "$work/mb.brick" -o "$work/i.png" --size 96x64 --mode iso --iso 60 -q
  check "view: pool smaller than the coarsest level" 6 "$view" "$work/mb.brick" -o "$work/p.png" --pool 1k
  expect_output "view: says the pool is too small" "cannot hold the coarsest level"
  no_leftovers "view outputs" "$work"
fi

# brick-bench: a quick sweep writes its table, CSV, JSON and charts; errors are clear.
if [ -n "$bench" ]; then
  check "--help bench" 0 "$bench" --help
  expect_output "bench --help lists exit codes" "Exit codes"
  expect_output "bench --help says how ghost overhead is measured" "((b+2g)/b)^3"
  check "--version bench" 0 "$bench" --version
  check "bench: no input" 2 "$bench"
  check "bench: bad brick list" 2 "$bench" synth:sphere:32x32x32:u8 --brick 0
  expect_output "bench: names the bad item" "'0' is not a size"
  check "bench: bad codec" 2 "$bench" synth:sphere:32x32x32:u8 --codec nosuch
  check "bench: bad budget" 2 "$bench" synth:sphere:24x24x24:u8 --quick --brick 16 --codec lz4 --lod-bias 0 --rate 1 \
    --size 32x24 --views 1 --zoom-views 1 --steady-frames 1 --size-budget lots -q --work "$work/bw"
  check "bench: missing input" 3 "$bench" "$work/nosuch.nrrd"
  check "bench: quick int" 0 "$bench" synth:mandelbulb:48x48x48:u8 --quick --brick 16,32 --size 96x64 -q --work "$work/bw" \
    --csv "$work/b.csv" --plots "$work/plots"
  expect_output "bench: storage table" "ghost overhead measured"
  expect_output "bench: integer data skips lossy" "Lossy settings skipped"
  expect_output "bench: recommends" "fastest render within the size budget"
  expect_output "bench: served rows" "served as 16"
  test -s "$work/b.csv" && [ "$(wc -l <"$work/b.csv")" -ge 5 ] && passes=$((passes + 1)) || { echo "FAIL: bench csv"; failures=$((failures + 1)); }
  for f in size-vs-brick.png render-vs-brick.png build-vs-brick.png ghost-overhead.png lod-bias-time-vs-psnr.png rate-time-vs-psnr.png; do
    test -s "$work/plots/$f" && passes=$((passes + 1)) || { echo "FAIL: bench did not write $f"; failures=$((failures + 1)); }
  done
  check "bench: quick float json" 0 "$bench" synth:noise:32x32x32:f32 --quick --brick 16 --size 64x48 -q --json --work "$work/bw" \
    --plots "$work/plots2"
  cp "$work/last.out" "$work/bench.json"
  check "bench: json" 0 python3 -c "import json; j=json.load(open('$work/bench.json')); k=[r['kind'] for r in j['rows']]; assert 'lossy' in k and 'lod-bias' in k and 'rate' in k, k; l=[r for r in j['rows'] if r['kind']=='lossy']; assert all(r['data_psnr_db'] is not None for r in l); assert j['recommendation']['fastest_within_size']; print('ok')"
  test -s "$work/plots2/lossy-size-vs-psnr.png" && passes=$((passes + 1)) || { echo "FAIL: bench lossy chart"; failures=$((failures + 1)); }
  test -z "$(ls -A "$work/bw")" && passes=$((passes + 1)) || { echo "FAIL: bench left files in --work: $(ls "$work/bw")"; failures=$((failures + 1)); }
fi

# Interrupted conversion: exit 130, nothing under the target name, no temporaries.
"$convert" synth:mandelbulb:384x384x384:u16 -o "$work/int.brick" -q --threads 1 2>"$work/int.err" &
pid=$!
# A background job starts with SIGINT ignored until the tool installs its handler (slow to come on a
# loaded machine), so one early signal can be lost: repeat it until the tool has gone.
for _ in $(seq 1 120); do
  sleep 0.25
  kill -INT "$pid" 2>/dev/null || break
done
wait "$pid"
rc=$?
if [ "$rc" -ne 130 ]; then echo "FAIL: interrupted convert exit $rc, expected 130"; failures=$((failures + 1)); else passes=$((passes + 1)); fi
test ! -e "$work/int.brick" || { echo "FAIL: partial file after interrupt"; failures=$((failures + 1)); }
grep -q "interrupted" "$work/int.err" || { echo "FAIL: interrupt message: $(cat "$work/int.err")"; failures=$((failures + 1)); }
no_leftovers "after interrupt" "$work"

echo "cli: $passes passed, $failures failed"
[ "$failures" -eq 0 ]
