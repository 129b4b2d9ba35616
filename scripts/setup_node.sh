#!/usr/bin/env bash
# Node.js and npm (Debian's packages when the machine has neither), then the npm
# dependencies of the JavaScript reader (web/reader) and of the viewer's browser tests
# (web/viewer: playwright-core, which drives Debian's Chromium — it downloads no browser)
# exactly as locked in their package-lock.json. A set-up step like apt: the tests
# download nothing. Idempotent; scripts/setup.sh runs it.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"

if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  echo "setup: installing nodejs npm"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends nodejs npm
fi
major="$(node -p 'process.versions.node.split(".")[0]')"
if [ "$major" -lt 18 ]; then
  echo "setup: web/reader needs Node.js 18 or later, found $(node --version)" >&2
  exit 1
fi

# npm ci replaces node_modules wholesale; skip it when the installed tree is this lock's.
for pkg in reader viewer; do
  dir="$root/web/$pkg"
  stamp="$dir/node_modules/.brickfmt-package-lock.json"
  if [ -f "$stamp" ] && cmp -s "$stamp" "$dir/package-lock.json"; then
    echo "setup: web/$pkg npm packages present (node $(node --version))"
  else
    echo "setup: npm ci in web/$pkg"
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
    cp "$dir/package-lock.json" "$stamp"
  fi
done
