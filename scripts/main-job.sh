#!/usr/bin/env bash
# The main job on the built-in default scene, with built binaries: the procedural ring (nmkit generate)
# goes through the whole pipeline (simplify -> unwrap -> MikkTSpace -> bake normals and occlusion -> glTF)
# and is rendered offscreen next to the plain low-poly and the high-poly original.
# Usage: main-job.sh NMKIT OUT_DIR [MAP_SIZE [RENDER_SIZE]]   (defaults 1024 and 1024x768)
# scripts/demo.sh runs it at full size; ctest (main-job-small) runs it small; both check it with
# scripts/check-main-job.sh.
set -euo pipefail
nmkit=$1
out=$2
size=${3:-1024}
render=${4:-1024x768}
mkdir -p "$out"
[ -f "$out/ring-high.ply" ] || "$nmkit" generate embossed-ring -o "$out/ring-high.ply"
"$nmkit" pipeline "$out/ring-high.ply" -o "$out/ring.gltf" --triangles 3000 --size "$size" --occlusion 69
"$nmkit" render "$out/ring.gltf" --effect occlusion --tangent-normal-map "$out/ring_normal.png" \
  --occlusion-map "$out/ring_occlusion.png" --size "$render" -o "$out/low-poly-baked.png"
"$nmkit" render "$out/ring.gltf" --effect gouraud --size "$render" -o "$out/low-poly-gouraud.png"
"$nmkit" render "$out/ring-high.ply" --effect gouraud --size "$render" -o "$out/high-poly.png"
