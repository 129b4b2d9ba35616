#!/usr/bin/env bash
# How the valid golden files were made (run once; the files are committed and never
# remade by the tests). Each format version by the brick-convert that shipped it:
#   1.0  commit ecd446d ("Review fixes: histogram lost -0/+0 counts ...", the last 1.0 writer)
#   1.1  commit bd76fbb ("DICOM: JPEG/JPEG-LS/JPEG 2000 frames ...", the last 1.1 writer)
#   1.2  this tree
#   make_valid.sh CONVERT_1_0 CONVERT_1_1 CONVERT_1_2 [OUT_DIR]
# The tools were built from `git archive <commit>` with -DBRICKFMT_BUILD_TESTS=OFF
# -DBRICKFMT_BUILD_BENCH=OFF; the inputs are tests/golden/inputs/*.raw (make_inputs.py).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
in="$here/../inputs"
c10="$1" c11="$2" c12="$3"
out="${4:-$here}"
conv() {  # conv TOOL OUT INPUT DIMS TYPE [options...]
  local tool="$1" name="$2" input="$3" dims="$4" type="$5"
  shift 5
  "$tool" "$in/$input" --dims "$dims" --type "$type" --threads 1 -q -o "$out/$name" "$@"
}
# 1.0: every lossless codec, each shuffle mode, every layout, five downsampling filters.
conv "$c10" v1.0-u16-lz4-auto.brick u16_23x17x11.raw 23,17,11 u16 --codec lz4 --brick 8 --ghost 1
conv "$c10" v1.0-i16-zstd-shuffle-morton-max.brick i16_19x13x7.raw 19,13,7 i16 --codec zstd:3 --shuffle on --brick 8,8,4 --ghost 2 --layout morton --filter max
conv "$c10" v1.0-f32-bzip2-scanline-median.brick f32_17x11x9.raw 17,11,9 f32 --codec bzip2:9 --shuffle on --brick 8 --ghost 0 --layout scanline --filter median
conv "$c10" v1.0-f64-lz4hc-noshuffle-random-nearest.brick f64_17x11x9.raw 17,11,9 f64 --codec lz4hc:9 --shuffle off --brick 6,5,4 --layout random --seed 7 --filter nearest
conv "$c10" v1.0-rgb8-none-mode.brick rgb8_13x9x5.raw 13,9,5 u8 --components 3 --codec none --brick 4 --filter mode
conv "$c10" v1.0-i64-zstd-min.brick i64_15x9x8.raw 15,9,8 i64 --codec zstd:19 --brick 8 --filter min
# 1.1: the same codecs again, with sub-brick statistics tables (extension section 1).
conv "$c11" v1.1-u16-zstd-subbricks.brick u16_23x17x11.raw 23,17,11 u16 --codec zstd:1 --brick 16 --sub-brick-stats 8,4:2
conv "$c11" v1.1-f32-lz4-shuffle.brick f32_17x11x9.raw 17,11,9 f32 --codec lz4 --shuffle on --brick 8 --sub-brick-stats 4
conv "$c11" v1.1-i64-bzip2.brick i64_15x9x8.raw 15,9,8 i64 --codec bzip2:1 --brick 8 --sub-brick-stats none
conv "$c11" v1.1-rgb8-lz4hc.brick rgb8_13x9x5.raw 13,9,5 u8 --components 3 --codec lz4hc:12 --brick 8,4,4 --layout hilbert
conv "$c11" v1.1-i16-none.brick i16_19x13x7.raw 19,13,7 i16 --codec none --brick 8 --ghost 3 --sub-brick-stats 4:1
# 1.2: lossy coding (zfp; 8- and 16-bit quantisation with shuffle) and a lossless file.
conv "$c12" v1.2-f32-zfp.brick f32_17x11x9.raw 17,11,9 f32 --codec zfp:accuracy=1e-3 --brick 8
conv "$c12" v1.2-f64-quantize16-zstd.brick f64_17x11x9.raw 17,11,9 f64 --quantize 16 --codec zstd:3 --brick 8
conv "$c12" v1.2-f32-quantize8-lz4-shuffle.brick f32_17x11x9.raw 17,11,9 f32 --quantize 8 --codec lz4 --shuffle on --brick 8
conv "$c12" v1.2-u16-lz4-subbricks.brick u16_23x17x11.raw 23,17,11 u16 --brick 16 --sub-brick-stats 4
conv "$c12" v1.2-f32-quantize8-none.brick f32_17x11x9.raw 17,11,9 f32 --quantize 8 --codec none --brick 8  # codec none: the invalid quantised file's base
# The spec's §15 file is written by the library (no converter metadata), see golden_test.cpp.
