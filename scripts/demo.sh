#!/usr/bin/env bash
# README command 1: installs and builds, renders the built-in default scene offscreen to
# out/default-scene.png, and opens the viewer when a display is available.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out
build/bin/nmkit demo -o out/default-scene.png
echo "default scene rendered offscreen: $(pwd)/out/default-scene.png"
if [ -n "${DISPLAY:-}" ] && build/bin/nmkit view --help >/dev/null 2>&1; then
  echo "opening the viewer: drag to orbit, wheel to zoom, 1-9 effects, s split screen, h help, q / Esc quit"
  build/bin/nmkit view
fi
