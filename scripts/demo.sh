#!/usr/bin/env bash
# README command 1: installs and builds, then runs the main job on the built-in default scene:
# a procedural high-poly model (nmkit generate) goes through the whole pipeline (simplify -> unwrap ->
# MikkTSpace tangents -> bake normals and occlusion -> glTF) and the result is rendered offscreen next to
# the plain low-poly and the high-poly originals. Opens the viewer when a display is available.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
out=out/default-scene
bash scripts/main-job.sh build/bin/nmkit "$out"
bash scripts/check-main-job.sh "$out"
echo
echo "default scene: $(pwd)/$out/low-poly-baked.png"
echo "  3,000-triangle ring with its baked tangent-space normal and occlusion maps; compare with"
echo "  $out/low-poly-gouraud.png (the same triangles, vertex lighting) and"
echo "  $out/high-poly.png (the 393,216-triangle original)"
nmkit=build/bin/nmkit
if [ -n "${DISPLAY:-}" ] && [ -z "${CI:-}" ] && "$nmkit" view --help >/dev/null 2>&1; then
  echo "opening the viewer: drag to orbit, wheel to zoom, 1-9 effects, s split screen, h help, q / Esc quit"
  "$nmkit" view
fi
