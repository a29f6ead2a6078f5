#!/usr/bin/env bash
# Regenerates demos/*/screenshot.png: each demo renders itself offscreen (OSMesa, 4x MSAA) at 960x540.
# Look at the images before committing them.
set -euo pipefail
cd "$(dirname "$0")/.."
for dir in demos/*/; do
  name=$(basename "$dir")
  [ -f "$dir/main.cpp" ] || continue
  build/bin/demo-"$name" --offscreen --size 960x540 --screenshot "$dir/screenshot.png" ${DEMO_ARGS:-}
done
