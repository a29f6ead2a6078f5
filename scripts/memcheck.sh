#!/usr/bin/env bash
# CI: the bake path under valgrind memcheck (uninitialised reads, invalid accesses, leaks of definite
# loss): small bakes with occlusion, bent normals, displacement, supersampling and every hit rule, ATI's
# command line with its occlusion / bent / displacement / mip flags, and the pipeline. Any report fails.
# Usage: memcheck.sh [BUILD_DIR]   (default build/, built by scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(cd "${1:-build}/bin" && pwd)
ati=$(pwd)/../shared/data/ati
supp=$(pwd)/scripts/valgrind.supp
command -v valgrind >/dev/null || bash scripts/install-deps.sh memcheck
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$bin/nmkit" generate embossed-ring --around 96 --tube 32 -o high.ply >/dev/null
"$bin/nmkit" simplify high.ply -o low-plain.obj --triangles 400 >/dev/null
"$bin/nmkit" unwrap low-plain.obj -o low.obj --size 32 --padding 2 >/dev/null
maps="--size 32 --samples 5 --occlusion 16 --bent 16 --occlusion-out ao.png --bent-out bent.png --displacement-out d.exr"
cases=(
  "nmkit bake low.obj high.ply $maps -o closest.png"
  "nmkit bake low.obj high.ply $maps --hit furthest --space object -o furthest.png"
  "nmkit bake low.obj high.ply $maps --hit front-furthest -o front-furthest.png"
  "nmkit bake low.obj high.ply $maps --hit normal --tie front -o normal.png"
  "nmkit bake low.obj high.ply $maps --front-only --max-distance 0.2 -o front.png"
  "nmkit bake low.obj high.ply $maps --extrusion 0.1 -o extruded.png"
  "nmkit bake low.obj high.ply $maps --cage low.obj --16bit -o cage.png"
  "normalmapper -q1oNy $ati/AddedBumpL.nmf $ati/AddedBumpH.nmf 32 32 ati.tga"
  "normalmapper -qwkbM $ati/AddedBumpL.nmf $ati/AddedBumpH.nmf 16 16 ati-mip.tga"
  "nmkit pipeline high.ply -o asset.gltf --triangles 300 --size 32 --occlusion 8 --bent"
)
run_case() {
  local i=$1; shift
  local log="memcheck-$i.log"
  mkdir -p "case$i"
  if (cd "case$i" && valgrind --error-exitcode=99 --track-origins=yes --suppressions="$supp" --leak-check=full --errors-for-leak-kinds=definite \
        -q "$bin/$1" "${@:2}") >"$log" 2>&1; then
    echo "   ok: $*"
  else
    cat "$log"
    echo "   FAILED: $*"
    return 1
  fi
}
failed=0
for i in "${!cases[@]}"; do
  mkdir -p "case$i" && cp low.obj high.ply "case$i/"
done
pids=()
for i in "${!cases[@]}"; do
  # shellcheck disable=SC2086  # each case is a command line
  run_case "$i" ${cases[$i]} &
  pids+=($!)
  if [ ${#pids[@]} -ge "$(nproc)" ]; then wait "${pids[0]}" || failed=1; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p" || failed=1; done
[ "$failed" -eq 0 ] || { echo "memcheck: valgrind reported errors"; exit 1; }
echo "memcheck: ${#cases[@]} runs clean"
