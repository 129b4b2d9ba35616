#!/usr/bin/env bash
# Fails when a C/C++ source differs from what clang-format (.clang-format) makes of it.
#   scripts/check_format.sh          check every tracked C/C++ file
#   scripts/check_format.sh --fix    rewrite them in place
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
mapfile -t files < <(git ls-files '*.c' '*.h' '*.cpp' '*.hpp' 2>/dev/null || find . -name '*.[ch]pp' -o -name '*.[ch]')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
if clang-format --dry-run -Werror "${files[@]}" 2>/tmp/brickfmt-format.$$; then
  rm -f /tmp/brickfmt-format.$$
  echo "format: ${#files[@]} files match .clang-format"
else
  grep -E '^[^ ].*(warning|error):' /tmp/brickfmt-format.$$ | cut -d: -f1 | sort -u | sed 's/^/format: differs: /'
  rm -f /tmp/brickfmt-format.$$
  echo "format: run scripts/check_format.sh --fix" >&2
  exit 1
fi
