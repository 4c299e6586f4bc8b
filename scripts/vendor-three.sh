#!/usr/bin/env bash
# Regenerates the live view's vendored three.js (crates/mesh-worker/web/three.bundle.js) from the
# npm registry: three.js and its OrbitControls add-on bundled by esbuild into ONE self-contained,
# minified ES module that keeps three.js's licence header. The versions are pinned in
# crates/mesh-worker/web/vendor/package.json and its package-lock.json; `npm ci` installs exactly
# those. Needs node and npm (only here: the bundle is committed, and mesh-worker embeds it with
# include_bytes!, so neither building nor running the view needs npm).
#
#   bash scripts/vendor-three.sh          # rewrite the bundle and its licence file
#   bash scripts/vendor-three.sh --check  # fail if the committed bundle differs from a fresh one
set -euo pipefail
cd "$(dirname "$0")/../crates/mesh-worker/web"
command -v npm >/dev/null || { echo "vendor-three: npm is missing; apt-get install -y npm" >&2; exit 1; }
(cd vendor && npm ci --no-audit --no-fund --loglevel=error)
version=$(node -p 'require("./vendor/node_modules/three/package.json").version')
out=three.bundle.js
[ "${1-}" = "--check" ] && out=$(mktemp --suffix=.js)
vendor/node_modules/.bin/esbuild vendor/entry.js --bundle --format=esm --minify \
    --legal-comments=inline --log-level=warning \
    --banner:js="/* three.js ${version} with OrbitControls, from the npm registry, bundled by scripts/vendor-three.sh (esbuild); licence: three.LICENSE */" \
    --outfile="$out"
if [ "${1-}" = "--check" ]; then
    cmp -s "$out" three.bundle.js || { echo "vendor-three: three.bundle.js is not what the pinned packages bundle to; run bash scripts/vendor-three.sh" >&2; rm -f "$out"; exit 1; }
    rm -f "$out"
    echo "vendor-three: three.bundle.js matches three ${version}"
    exit 0
fi
cp vendor/node_modules/three/LICENSE three.LICENSE
echo "vendor-three: $(wc -c < three.bundle.js) bytes of three ${version} in crates/mesh-worker/web/three.bundle.js"
