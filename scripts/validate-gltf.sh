#!/usr/bin/env bash
# Runs the Khronos glTF validator (npm package gltf-validator, pinned) on the given .gltf/.glb files.
# Installs it on first use into scripts/gltf-validator/node_modules; needs node and npm.
# Not part of CI: the npm registry may be unreachable there.
set -euo pipefail
here="$(cd "$(dirname "$0")/gltf-validator" && pwd)"
if [ ! -d "$here/node_modules/gltf-validator" ]; then
  (cd "$here" && npm install --no-audit --no-fund --silent)
fi
exec node "$here/validate.js" "$@"
