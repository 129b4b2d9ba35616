#!/usr/bin/env bash
# The layering of docs/ARCHITECTURE.md, checked on the sources: fails (and names the
# file, line and rule) when a #include crosses a wall.
#   tests/layering/check_includes.sh [REPO_ROOT]
# Rules:
#   tools/, bench/        library headers only as public <brickfmt/...>; nothing of libbrickfmt/src or layout/
#   layout/               its own files, brickfmt/layout.hpp (and export.hpp), the C++ standard library
#   include/brickfmt/     other public headers and the C++ standard library only (a C header: the C one's)
#   libbrickfmt/src/ROOM  the rooms ROOM may use (table below); never importer, image, terminal or CLI code
#   tests/unit/           the public API (tests of internals live in tests/internal/ and link brickfmt_internal)
#   CMake                 libbrickfmt/src is on no include path but the library's; tests compile no tool source
set -euo pipefail
root="${1:-$(cd "$(dirname "$0")/../.." && pwd)}"
cd "$root"
failures=0
fail() {
  echo "layering: $1" >&2
  failures=$((failures + 1))
}

# The rooms each room of libbrickfmt/src may include from (besides brickfmt/ public headers).
declare -A may_use=(
  [core]="core"
  [codec]="core codec"
  [io]="core io"
  [format]="core codec io format"
  [builder]="core codec io format builder"
  [cache]="core format cache"
  [render]="core format cache render"
  [stream]="core io stream"
)
# Code the format library must never see: importers' libraries, images, terminals, command lines.
forbidden_in_library='^(gdcm|netcdf|hdf5|H5|OpenImageIO/|png|tiff|jpeg|openjpeg|CLI/|nlohmann/|termios|sys/ioctl|curses|ncurses)'

# "path:line:X" for every #include "X" (quotes) or <X> (angle, prefixed with '<') in $@.
includes() {
  grep -HnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*["<]' "$@" 2>/dev/null |
    sed -E 's/^([^:]+):([0-9]+):[[:space:]]*#[[:space:]]*include[[:space:]]*"([^"]+)".*/\1:\2:\3/;
            s/^([^:]+):([0-9]+):[[:space:]]*#[[:space:]]*include[[:space:]]*<([^>]+)>.*/\1:\2:<\3/'
}
sources_in() { git ls-files -co --exclude-standard -- "$@" | grep -E '\.(c|h|cc|cpp|hpp)$' | while read -r f; do [ -f "$f" ] && echo "$f"; done; }
is_public_header() { [ -f "libbrickfmt/include/$1" ]; }
is_std_header() { [[ "$1" != */* && "$1" != *.* ]]; }
# The C standard headers a public C header (brickfmt/stream.h) may use.
is_c_std_header() { [[ "$1" =~ ^(stddef|stdint|stdbool)\.h$ ]]; }

# 1. tools/ and bench/: the public API of the library, and the tools' own headers.
mapfile -t files < <(sources_in tools bench)
if [ "${#files[@]}" -gt 0 ]; then
  while IFS=: read -r file line inc; do
    name="${inc#<}"
    if [[ "$name" == brickfmt/* ]]; then
      is_public_header "$name" || fail "$file:$line includes $name, which is not a public header"
    elif [[ "$inc" != \<* ]]; then
      if [[ "$name" == *libbrickfmt* || "$name" == *../* ]] || [ -f "libbrickfmt/src/$name" ] || [ -f "layout/$name" ]; then
        fail "$file:$line includes \"$name\": tools and bench use the library through <brickfmt/...> only"
      fi
    fi
  done < <(includes "${files[@]}")
fi

# 2. layout/: depends on nothing but its own header.
mapfile -t files < <(sources_in layout)
while IFS=: read -r file line inc; do
  name="${inc#<}"
  case "$name" in
    brickfmt/layout.hpp | brickfmt/export.hpp) continue ;;
  esac
  if [[ "$inc" == \<* ]]; then
    is_std_header "$name" || fail "$file:$line includes <$name>: layout/ uses the C++ standard library only"
  elif [ ! -f "$(dirname "$file")/$name" ]; then
    fail "$file:$line includes \"$name\": layout/ includes only its own files and brickfmt/layout.hpp"
  fi
done < <(includes "${files[@]}")

# 3. Public headers: other public headers and the standard library.
mapfile -t files < <(sources_in libbrickfmt/include)
while IFS=: read -r file line inc; do
  name="${inc#<}"
  if [[ "$inc" == \<* ]]; then
    [[ "$file" == *.h ]] && is_c_std_header "$name" && continue
    is_std_header "$name" || fail "$file:$line includes <$name>: public headers need only the C++ standard library"
  else
    { [[ "$name" == brickfmt/* ]] && is_public_header "$name"; } ||
      fail "$file:$line includes \"$name\": public headers include only public headers"
  fi
done < <(includes "${files[@]}")

# 4. The library's rooms.
declare -A unknown_room=()
mapfile -t files < <(sources_in libbrickfmt/src)
while IFS=: read -r file line inc; do
  room="${file#libbrickfmt/src/}"
  room="${room%%/*}"
  name="${inc#<}"
  if [ -z "${may_use[$room]+set}" ]; then
    [ -z "${unknown_room[$room]+set}" ] &&
      fail "libbrickfmt/src/$room/ is not a room of docs/ARCHITECTURE.md (add it there and here)"
    unknown_room[$room]=1
    continue
  fi
  if [[ "$inc" == \<* ]]; then
    [[ "$name" =~ $forbidden_in_library ]] &&
      fail "$file:$line includes <$name>: the format library knows no importer, image, terminal or CLI code"
    continue
  fi
  [[ "$name" == brickfmt/* ]] && { is_public_header "$name" || fail "$file:$line includes $name, not a public header"; } && continue
  target="${name%%/*}"
  if [[ "$name" != */* || ! -f "libbrickfmt/src/$name" ]]; then
    fail "$file:$line includes \"$name\": inside the library, name headers as ROOM/file.hpp"
  elif [[ " ${may_use[$room]} " != *" $target "* ]]; then
    fail "$file:$line includes \"$name\": room $room may use ${may_use[$room]} only"
  fi
done < <(includes "${files[@]}")

# 5. Tests of the public API include no internal header.
mapfile -t files < <(sources_in tests/unit tests/support tests/install)
while IFS=: read -r file line inc; do
  name="${inc#<}"
  [[ "$inc" == \<* ]] && continue
  [[ "$name" == *.cpp ]] && fail "$file:$line includes a source file ($name)"
  [ -f "libbrickfmt/src/$name" ] &&
    fail "$file:$line includes the internal \"$name\": such tests belong in tests/internal/ (brickfmt_internal)"
done < <(includes "${files[@]}")

# 6. CMake: internals reach no one by include path, and tests compile no tool source.
while IFS= read -r cm; do
  [ "$cm" = libbrickfmt/CMakeLists.txt ] && continue
  if grep -nE 'libbrickfmt/src' "$cm" | grep -v '^[0-9]*:[[:space:]]*#' | grep -q .; then
    fail "$cm names libbrickfmt/src: link brickfmt (public) or brickfmt_internal (tests of internals)"
  fi
done < <(git ls-files -co --exclude-standard -- 'CMakeLists.txt' '*/CMakeLists.txt')
if grep -nE 'tools/[^ )]*\.(cpp|cc)' tests/CMakeLists.txt | grep -v '^[0-9]*:[[:space:]]*#' | grep -q .; then
  fail "tests/CMakeLists.txt compiles a tool source by path: link the tool's library instead"
fi

if [ "$failures" -gt 0 ]; then
  echo "layering: $failures violation(s); the rules are in docs/ARCHITECTURE.md" >&2
  exit 1
fi
echo "layering: ok"
