#!/usr/bin/env bash
# README command 1: installs and builds, then runs the main job on the built-in default scene:
# a procedural high-poly model (nmkit generate) goes through the whole pipeline (simplify -> unwrap ->
# MikkTSpace tangents -> bake normals and occlusion -> glTF) and the result is rendered offscreen next to
# the plain low-poly and the high-poly originals. Opens the viewer when a display is available.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
nmkit=build/bin/nmkit
out=out/default-scene
mkdir -p "$out"
[ -f "$out/ring-high.ply" ] || "$nmkit" generate embossed-ring -o "$out/ring-high.ply"
"$nmkit" pipeline "$out/ring-high.ply" -o "$out/ring.gltf" --triangles 3000 --size 1024 --occlusion 69
"$nmkit" render "$out/ring.gltf" --effect occlusion --tangent-normal-map "$out/ring_normal.png" \
  --occlusion-map "$out/ring_occlusion.png" --size 1024x768 -o "$out/low-poly-baked.png"
"$nmkit" render "$out/ring.gltf" --effect gouraud --size 1024x768 -o "$out/low-poly-gouraud.png"
"$nmkit" render "$out/ring-high.ply" --effect gouraud --size 1024x768 -o "$out/high-poly.png"
echo
echo "default scene: $(pwd)/$out/low-poly-baked.png"
echo "  3,000-triangle ring with its baked tangent-space normal and occlusion maps; compare with"
echo "  $out/low-poly-gouraud.png (the same triangles, vertex lighting) and"
echo "  $out/high-poly.png (the 393,216-triangle original)"
if [ -n "${DISPLAY:-}" ] && "$nmkit" view --help >/dev/null 2>&1; then
  echo "opening the viewer: drag to orbit, wheel to zoom, 1-9 effects, s split screen, h help, q / Esc quit"
  "$nmkit" view
fi
