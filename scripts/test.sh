#!/usr/bin/env bash
# Everything CI checks: set up, build (Release), run all tests (the golden files and
# the fault tests among them); then the unit tests with AddressSanitizer +
# UndefinedBehaviorSanitizer + LeakSanitizer, every fuzz target for a bounded time
# (libFuzzer, ASan + UBSan), and the concurrency tests with ThreadSanitizer.
# BRICKFMT_FUZZ_SECONDS sets the seconds per fuzz target (30; 0 skips the phase).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
jobs="$(nproc 2>/dev/null || echo 2)"
phase() { echo "== $* ($(date +%T))"; }

phase "Source layout (clang-format)"
"$root/scripts/check_format.sh"

phase "Release build and tests"
"$root/scripts/build.sh" "$root/build"
ctest --test-dir "$root/build" --output-on-failure -j "$jobs" --timeout 900

phase "AddressSanitizer + UndefinedBehaviorSanitizer + LeakSanitizer build and tests"
"$root/scripts/build.sh" "$root/build-asan" -DBRICKFMT_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBRICKFMT_BUILD_BENCH=OFF
# The unit tests (the tool-level CLI test ran above, against the Release tools). Leaks
# are reported, except inside the third-party libraries that
# tests/unit/sanitizer_suppressions.cpp lists (the test binaries carry that list).
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=print_suppressions=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$root/build-asan" --output-on-failure -j "$jobs" --timeout 1800 -E '^cli_tools$'

fuzz_seconds="${BRICKFMT_FUZZ_SECONDS:-30}"
if [ "$fuzz_seconds" -gt 0 ]; then
  phase "Fuzzing: every target for ${fuzz_seconds} s (libFuzzer, ASan + UBSan, build-fuzz)"
  "$root/scripts/fuzz.sh" --build
  for target in $("$root/scripts/fuzz.sh" --list); do
    case "$target" in
      import_hdf5)
        # Two open findings inside HDF5 1.10.8 itself (fuzz/README.md, "Open findings") that
        # mutation reaches within seconds: CI replays this target's seeds only, until the
        # importer refuses those files; scripts/fuzz.sh and the campaign fuzz it in full.
        echo "fuzz: $target: seeds replayed only (open HDF5 1.10.8 findings, fuzz/README.md)"
        "$root/scripts/fuzz.sh" "$target" "$fuzz_seconds" -runs=0
        ;;
      *) "$root/scripts/fuzz.sh" "$target" "$fuzz_seconds" ;;
    esac
  done
fi

phase "ThreadSanitizer build and the concurrency tests"
"$root/scripts/build.sh" "$root/build-tsan" -DBRICKFMT_TSAN=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DBRICKFMT_BUILD_BENCH=OFF -DBRICKFMT_BUILD_TOOLS=OFF
TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
  ctest --test-dir "$root/build-tsan" --output-on-failure -j "$jobs" --timeout 900
phase "done"
