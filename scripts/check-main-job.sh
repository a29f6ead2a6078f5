#!/usr/bin/env bash
# Checks what scripts/main-job.sh wrote in OUT_DIR: every output exists, no render is blank, and the
# baked low-poly is measurably closer to the high-poly render than the same triangles with vertex
# lighting. Metric: RMSE over all pixels of the 8-bit RGB renders (ImageMagick compare), required
#   RMSE(baked, high) <= MAX_RATIO * RMSE(gouraud, high)   (MAX_RATIO 0.7; measured 0.53 at 1024^2).
# A render is blank when its pixel standard deviation is under 0.02 (the background alone is 0).
# Usage: check-main-job.sh OUT_DIR [MAX_RATIO]
set -euo pipefail
out=$1
max_ratio=${2:-0.7}
fail() { echo "check-main-job: $*" >&2; exit 1; }
for f in ring-high.ply ring.gltf ring.bin ring_normal.png ring_occlusion.png \
         low-poly-baked.png low-poly-gouraud.png high-poly.png; do
  [ -s "$out/$f" ] || fail "missing or empty output $out/$f"
done
for f in low-poly-baked.png low-poly-gouraud.png high-poly.png ring_normal.png ring_occlusion.png; do
  sd=$(convert "$out/$f" -colorspace gray -format '%[fx:standard_deviation]' info:)
  awk -v s="$sd" 'BEGIN { exit !(s >= 0.02) }' || fail "$out/$f is blank (standard deviation $sd)"
done
rmse() { { compare -metric RMSE "$1" "$2" null: 2>&1 || true; } | sed -n 's/.*(\(.*\)).*/\1/p'; }
baked=$(rmse "$out/low-poly-baked.png" "$out/high-poly.png")
gouraud=$(rmse "$out/low-poly-gouraud.png" "$out/high-poly.png")
[ -n "$baked" ] && [ -n "$gouraud" ] || fail "cannot compare the renders"
ratio=$(awk -v b="$baked" -v g="$gouraud" 'BEGIN { printf "%.3f", b / g }')
echo "check-main-job: RMSE to the high-poly render: baked $baked, Gouraud $gouraud, ratio $ratio (at most $max_ratio)"
awk -v r="$ratio" -v m="$max_ratio" 'BEGIN { exit !(r <= m) }' || fail "the baked low-poly is not closer to the high-poly than Gouraud"
echo "check-main-job: ok"
