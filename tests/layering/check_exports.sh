#!/usr/bin/env bash
# What libbrickfmt.so exports (docs/ARCHITECTURE.md, "Symbols"): the public API and the type
# information of its classes, nothing of brickfmt::detail or of the templates the library
# instantiates, and no more than a ceiling — a new export is a decision, so raising the
# ceiling is one too.
#   tests/layering/check_exports.sh path/to/libbrickfmt.so
set -euo pipefail
lib="$1"
# 122 at the time of writing (0.1.0, format 1.2); ~127 with the hardening and Python's box reader; ~161 with in-situ
# output (issue 17: the 21 functions of the C ABI brickfmt/stream.h, 8 of series.hpp, 5 of
# value_text.hpp), so the ceiling moved from 140 to 175.
ceiling=175
symbols="$(nm -D --defined-only -C "$lib" | cut -d' ' -f3-)"
count="$(printf '%s\n' "$symbols" | grep -c . || true)"
failures=0
detail="$(printf '%s\n' "$symbols" | grep -F 'brickfmt::detail::' || true)"
if [ -n "$detail" ]; then
  echo "exports: brickfmt::detail is exported:" >&2
  printf '%s\n' "$detail" | head -20 >&2
  failures=$((failures + 1))
fi
# The C ABI of brickfmt/stream.h is the one export outside the namespace.
foreign="$(printf '%s\n' "$symbols" | grep -vE '^((typeinfo|typeinfo name|vtable) for )?brickfmt::|^brickfmt_stream_[a-z_]+$' || true)"
if [ -n "$foreign" ]; then
  echo "exports: symbols outside the brickfmt namespace (template instantiations?):" >&2
  printf '%s\n' "$foreign" | head -20 >&2
  failures=$((failures + 1))
fi
for needed in 'brickfmt::build_file(' 'brickfmt::Reader::open(' 'brickfmt::make_brick_order(' 'typeinfo for brickfmt::SlabSource' \
  'brickfmt::read_series_manifest(' 'brickfmt_stream_open'; do
  printf '%s\n' "$symbols" | grep -qF "$needed" || { echo "exports: $needed is missing" >&2; failures=$((failures + 1)); }
done
if [ "$count" -gt "$ceiling" ]; then
  echo "exports: $count symbols, above the ceiling of $ceiling (export less, or raise it on purpose)" >&2
  failures=$((failures + 1))
fi
[ "$failures" -eq 0 ] || exit 1
echo "exports: $count symbols (ceiling $ceiling), none of brickfmt::detail or of other namespaces"
