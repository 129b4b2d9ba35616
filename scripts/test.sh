#!/usr/bin/env bash
# Everything CI checks: set up, build (Release), run all tests; then build the
# unit tests with AddressSanitizer + UndefinedBehaviorSanitizer and run them.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
jobs="$(nproc 2>/dev/null || echo 2)"

echo "== Source layout (clang-format)"
"$root/scripts/check_format.sh"

echo "== Release build and tests"
"$root/scripts/build.sh" "$root/build"
ctest --test-dir "$root/build" --output-on-failure -j "$jobs" --timeout 900

echo "== AddressSanitizer + UndefinedBehaviorSanitizer build and tests"
"$root/scripts/build.sh" "$root/build-asan" -DBRICKFMT_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBRICKFMT_BUILD_BENCH=OFF
# The unit tests (the tool-level CLI test ran above, against the Release tools).
ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$root/build-asan" --output-on-failure -j "$jobs" --timeout 1800 -E '^cli_tools$'

