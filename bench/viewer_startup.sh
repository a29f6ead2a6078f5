#!/usr/bin/env bash
# Start-up time of `nmkit view` to its first frame on the bunny scene (bunny-low-4800.obj with its
# cached 1024x1024 object-space map), in a window under Xvfb. The map is baked once into the cache
# (not timed). Prints each run and the median of RUNS (default 7); target <= 0.5 s. Wall time on a
# shared machine follows its load: the CPU time and the load average are printed beside it. The
# time before the viewer's static initialisation (exec, dynamic loading; measured as wall minus the
# viewer's own count) is printed too: OpenImageIO's ~260 libraries once took ~0.27 s of it.
# Usage: bench/viewer_startup.sh [BUILD_DIR]   (starts its own Xvfb unless DISPLAY is set)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
if [ -z "${DISPLAY:-}" ]; then
  exec xvfb-run -a -s '-screen 0 1280x1024x24' bash "$0" "$build"
fi
nmkit=$build/bin/nmkit
data=${NMKIT_SHARED_DATA:-$root/../shared/data}
cache=${NMKIT_CACHE_DIR:-$build/cache}
low=$data/models/bunny-low-4800.obj
map=$cache/bunny-object-1024.png
mkdir -p "$cache"
if [ ! -f "$map" ]; then
  echo "baking $map once (not timed)"
  "$nmkit" bake "$low" "$data/models/stanford-bunny.obj" --space object --size 1024 -o "$map" >/dev/null
fi

now_ns() { date +%s%N; }
runs=${RUNS:-7}
wall=() internal=() cpu=() before=()
for i in $(seq "$runs"); do
  start=$(now_ns)
  seen= used= stages=
  while IFS= read -r line; do
    case $line in
      "first frame after "*)
        stop=$(now_ns)
        seen=${line#first frame after }
        stages=${seen#*; }
        stages=${stages%)}
        seen=${seen%% s*} ;;
      "cpu "*) used=${line#cpu } ;;
    esac
  done < <(/usr/bin/time -f "cpu %U %S" "$nmkit" view "$low" "$map" --size 1024x768 --frames 1 2>&1)
  [ -n "$seen" ] || { echo "run $i: no first-frame line" >&2; exit 1; }
  ms=$(( (stop - start) / 1000000 ))
  wall+=("$ms")
  internal+=("$seen")
  cpu_ms=$(echo "$used" | awk '{ printf "%d", ($1 + $2) * 1000 }')
  cpu+=("$cpu_ms")
  before_ms=$(awk -v w="$ms" -v s="$seen" 'BEGIN { printf "%d", w - s * 1000 }')
  before+=("$before_ms")
  echo "run $i: ${ms} ms from exec to the first-frame line (${before_ms} ms before static init); viewer's count from static init ${seen} s ($stages); whole process ${cpu_ms} ms CPU"
done
median() { printf '%s\n' "$@" | sort -n | sed -n "$(( ($# + 1) / 2 ))p"; }
echo "viewer start-up to first frame, bunny 4,800 triangles + 1024^2 cached map, 1024x768 window, 4x MSAA:"
echo "median $(median "${wall[@]}") ms wall (target <= 500 ms), of which $(median "${before[@]}") ms before static init; viewer-internal $(median "${internal[@]}") s,"
echo "whole-process CPU (user+sys, includes exit) $(median "${cpu[@]}") ms; load average now: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
