#!/usr/bin/env bash
# CI: the README's main job, the bunny with occlusion and bent normals, and ATI's command lines, once per
# Embree ISA this CPU supports (NMKIT_EMBREE_CONFIG=isa=X; AVX-512 only where the CPU has it). Fails on a
# crash, a non-zero exit or a failed main-job check. Prints the ISA and the seconds of every run.
# Usage: isa-matrix.sh [BUILD_DIR]   (default build/, built by scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build}/bin
shared=$(pwd)/../shared/data
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin/nmkit" generate embossed-ring -o "$work/ring-high.ply" >/dev/null
ran=()
for isa in sse2 sse4.2 avx avx2 avx512; do
  if ! NMKIT_EMBREE_CONFIG="isa=$isa" "$bin/nmkit" bake --help >/dev/null 2>&1 ||
     ! out=$(NMKIT_EMBREE_CONFIG="isa=$isa,verbose=1" "$bin/nmkit" bake "$shared/ati/CarLow.nmf" "$shared/ati/CarLow.nmf" --size 1 -o "$work/probe.png" 2>&1); then
    echo "== $isa: this CPU cannot run Embree's $isa kernels (skipped)"
    continue
  fi
  echo "== $isa: Embree runs $(echo "$out" | awk '/^  Config/ { c = 1 } c && /ISA/ { sub(/^ *ISA *: */, ""); print; exit }')"
  export NMKIT_EMBREE_CONFIG="isa=$isa"
  d="$work/$isa"
  mkdir -p "$d/scene"
  cp "$work/ring-high.ply" "$d/scene/"
  step() {
    local name=$1; shift
    local start=$SECONDS
    "$@" >"$d/$name.log" 2>&1 || { cat "$d/$name.log"; echo "isa-matrix: $name failed on $isa"; exit 1; }
    echo "   $name: ok ($((SECONDS - start)) s)"
  }
  step main-job bash scripts/main-job.sh "$bin/nmkit" "$d/scene"
  step check-main-job bash scripts/check-main-job.sh "$d/scene"
  step bunny-1024-ao261-bent261 "$bin/nmkit" bake "$shared/models/bunny-low-4800.obj" "$shared/models/stanford-bunny.obj" \
    --size 1024 --occlusion 261 --bent 261 -o "$d/bunny.png" --occlusion-out "$d/bunny-ao.png" --bent-out "$d/bunny-bent.png"
  step bunny-size-1 "$bin/nmkit" bake "$shared/models/bunny-low-4800.obj" "$shared/models/stanford-bunny.obj" --size 1 --occlusion 69 -o "$d/b1.png"
  step bunny-size-2 "$bin/nmkit" bake "$shared/models/bunny-low-4800.obj" "$shared/models/stanford-bunny.obj" --size 2 --occlusion 69 -o "$d/b2.png"
  ati=$shared/ati
  step ati-addedbump "$bin/normalmapper" -q "$ati/AddedBumpL.nmf" "$ati/AddedBumpH.nmf" 1024 1024 "$ati/AddedBump.tga" 1 "$d/added.tga"
  step ati-mip-chain "$bin/normalmapper" -qm "$ati/AddedBumpL.nmf" "$ati/AddedBumpH.nmf" 256 256 "$d/mip.tga"
  step ati-2x1 "$bin/normalmapper" -q "$ati/AddedBumpL.nmf" "$ati/AddedBumpH.nmf" 2 1 "$d/tiny21.tga"
  step ati-2x2-occlusion "$bin/normalmapper" -qo "$ati/AddedBumpL.nmf" "$ati/AddedBumpH.nmf" 2 2 "$d/tiny22.tga"
  step ati-occlusion-bent "$bin/normalmapper" -qwoN "$ati/AddedBumpL.nmf" "$ati/AddedBumpH.nmf" 256 256 "$d/ao.tga"
  ran+=("$isa")
  unset NMKIT_EMBREE_CONFIG
done
[ ${#ran[@]} -gt 0 ] || { echo "isa-matrix: no ISA ran"; exit 1; }
echo "isa-matrix: clean on ${ran[*]}"
