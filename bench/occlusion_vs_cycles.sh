#!/usr/bin/env bash
# nmkit's ambient-occlusion bake against Blender Cycles' AO bake (bench/occlusion_cycles.py) at equal error,
# on the Stanford bunny pair (low-poly with uvs over the 69k-triangle scan), 256² and 1024² maps, both on
# 2 threads. Per point: medians of --runs whole-process timings (/usr/bin/time: wall, user+sys) and of
# the bake alone (nmkit's JSON stages.bake; Cycles' bpy.ops.object.bake call), and the RMSE over interior
# texels (bench/occlusion_compare.py mask) against a high-ray nmkit reference (4096 rays at 256²,
# 2048 at 1024²), for Cycles also against its own high-sample reference (4096 samples at 256²; 1024²
# only with --cycles-ref-1024 N) so bias between the tools and noise can be told apart. Writes
#   docs/bench/occlusion_cycles.csv               tool,size,rays,whole_wall_s,whole_cpu_s,bake_s,rmse,rmse_vs_own_reference
#   docs/bench/occlusion_cycles_equal_error.csv   per Cycles point: the nmkit ray count of the same RMSE
#                                                 (log-log interpolation) with its times, and the speed ratios
#   docs/bench/occlusion_cycles_reference.csv     RMSE between the two tools' references
# and pictures (WORK/pictures/SIZE-{side,diff}.png: the references side by side and their difference).
# References are cached in WORK (default /tmp/occ-cycles; delete it after changing a setting below).
# The mask: texels nmkit's reference baked with a hit (its --miss-map) whose 8 neighbours it baked too, and
# that Cycles baked (alpha 1; margin 0) with their 8 neighbours as well: no island border, gutter or miss
# of either tool counts (bunny: 28424 texels at 256², 532851 at 1024²). Cycles: extrusion 0.004, world AO
# distance 100 (bench/occlusion_cycles.py says why; a bake is unchanged by 0.002 / 0.008 and by 1 / 100).
# Time (2 shared cores, load ~3): references 5 min once (Cycles 4096 samples 256² 161 s, nmkit 2048 rays
# 1024² 117 s, nmkit 4096 rays 256² 23 s), then ~3 min per --runs (default 3: ~14 min cold, ~9 min with
# the references cached); --quick 20 s after its references (~1 min once).
set -euo pipefail
shopt -s inherit_errexit
root=$(cd "$(dirname "$0")/.." && pwd)
runs=3
quick=0
work=/tmp/occ-cycles
out="$root/docs/bench"
nmkit="${NMKIT:-$root/build/bin/nmkit}"
cycles_ref_1024=0
runs_given=0
while (($#)); do
  case "$1" in
    --runs) runs="$2"; runs_given=1; shift 2 ;;
    --quick) quick=1; shift ;;
    --work) work="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --nmkit) nmkit="$2"; shift 2 ;;
    --cycles-ref-1024) cycles_ref_1024="$2"; shift 2 ;;
    *) echo "occlusion_vs_cycles.sh: unknown argument $1 (see the comment at the top)" >&2; exit 2 ;;
  esac
done
models="$root/../shared/data/models"
[[ -d "$models" ]] || models=/work/shared/data/models
low="$models/bunny-low-4800.obj"
high="$models/stanford-bunny.obj"
python="${PYTHON:-$root/.venv/bin/python}"
[[ -x "$python" ]] || python=/work/main/.venv/bin/python
"$python" -c "import numpy" 2>/dev/null || python=python3
"$python" -c "import numpy" 2>/dev/null || { echo "occlusion_vs_cycles.sh: no python with numpy (set PYTHON)" >&2; exit 1; }
[[ -x "$nmkit" ]] || { echo "occlusion_vs_cycles.sh: no nmkit at $nmkit (build it, or --nmkit PATH / NMKIT=...)" >&2; exit 1; }
for tool in blender oiiotool /usr/bin/time; do
  command -v "$tool" >/dev/null || { echo "occlusion_vs_cycles.sh: $tool is missing" >&2; exit 1; }
done
for f in "$low" "$high"; do [[ -f "$f" ]] || { echo "occlusion_vs_cycles.sh: $f is missing" >&2; exit 1; }; done
compare() { "$python" "$root/bench/occlusion_compare.py" "$@"; }

threads=2
sizes="256 1024"
declare -A nmkit_rays=([256]="16 24 32 48 64 96 128 256" [1024]="16 24 32 48 64 96 128")
declare -A cycles_samples=([256]="16 32 64 128 256" [1024]="16 32 64")
declare -A nmkit_ref=([256]=4096 [1024]=2048)
declare -A cycles_ref=([256]=4096 [1024]=$cycles_ref_1024)
if ((quick)); then
  sizes=256
  nmkit_rays[256]="16 64"
  cycles_samples[256]="16 64"
  nmkit_ref[256]=1024
  cycles_ref[256]=1024
  ((runs_given)) || runs=1
  out="$work/quick"
fi
mkdir -p "$work/ref" "$work/maps" "$work/pictures" "$out"

# A bake's command line (into the array cmd) and where its JSON line goes.
# nmkit's timed maps are 16-bit PNGs (steps of 1/65535, and what a user writes: an .exr output would load
# OpenImageIO, ~0.4 s of the process); the references, untimed, are EXRs.
nmkit_command() {  # SIZE RAYS MAP [extra options]
  local size=$1 rays=$2 map=$3
  shift 3
  cmd=("$nmkit" bake "$low" "$high" -o "${map%.*}_n.png" --size "$size" --space object --occlusion "$rays"
       --occlusion-out "$map" --json --threads "$threads" "$@")
  [[ $map == *.png ]] && cmd+=(--16bit)
  return 0
}
cycles_command() {  # SIZE SAMPLES EXR
  cmd=(blender -b --factory-startup --python-exit-code 1 --python "$root/bench/occlusion_cycles.py" --
       --low "$low" --high "$high" --size "$1" --samples "$2" --threads "$threads" --out "$3")
}
run_bake() {  # TOOL SIZE RAYS EXR [extra]: runs it under /usr/bin/time (EXR.time), its output in EXR.log
  local tool=$1 exr=$4
  "${tool}_command" "${@:2}"
  /usr/bin/time -f "%e %U %S" -o "$exr.time" "${cmd[@]}" >"$exr.log" 2>&1 \
    || { echo "occlusion_vs_cycles.sh: $tool failed: ${cmd[*]}; the end of its log $exr.log:" >&2
         tail -20 "$exr.log" >&2; exit 1; }
}
median() { tr ' ' '\n' | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

# One point, --runs times: prints "wall cpu bake" medians; the map of the last run is left in EXR.
measure() {  # TOOL SIZE RAYS EXR
  local tool=$1 size=$2 rays=$3 exr=$4 walls="" cpus="" bakes="" bake wall user sys
  for ((r = 0; r < runs; r++)); do
    run_bake "$tool" "$size" "$rays" "$exr"
    read -r wall user sys <"$exr.time"
    walls+=" $wall"
    cpus+=" $(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')"
    # nmkit: {"...","stages":{...,"bake":S,...}}; Cycles: {"tool": "cycles", ..., "stages": {"bake": S, ...}}
    bake=$(grep -o '"bake": *[0-9.e+-]*' "$exr.log" | head -1 | sed 's/.*: *//')
    [[ -n "$bake" ]] || { echo "occlusion_vs_cycles.sh: no bake time in $exr.log" >&2; exit 1; }
    bakes+=" $bake"
  done
  echo "$(median <<<"${walls# }") $(median <<<"${cpus# }") $(median <<<"${bakes# }" | xargs printf %.4f)"
}

csv="$out/occlusion_cycles.csv"
refcsv="$out/occlusion_cycles_reference.csv"
echo "tool,size,rays,whole_wall_s,whole_cpu_s,bake_s,rmse,rmse_vs_own_reference" >"$csv.tmp"
echo "size,nmkit_rays,cycles_samples,rmse_between,mean_cycles_minus_nmkit,texels_over_0.03,mask_texels" >"$refcsv.tmp"
start=$(date +%s)
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
for size in $sizes; do
  ref="$work/ref/nmkit-$size-${nmkit_ref[$size]}.exr"
  if [[ ! -f "$ref" ]]; then
    echo "nmkit reference $size² ${nmkit_ref[$size]} rays (cached in $work/ref) ..."
    run_bake nmkit "$size" "${nmkit_ref[$size]}" "$ref.tmp.exr" --miss-map "$ref.miss.png"
    mv "$ref.tmp.exr" "$ref"
  fi
  own=""
  if ((${cycles_ref[$size]} > 0)); then
    own="$work/ref/cycles-$size-${cycles_ref[$size]}.exr"
    if [[ ! -f "$own" ]]; then
      echo "Cycles reference $size² ${cycles_ref[$size]} samples (cached in $work/ref) ..."
      run_bake cycles "$size" "${cycles_ref[$size]}" "$own.tmp.exr"
      mv "$own.tmp.exr" "$own"
    fi
  fi
  rows=()
  for rays in ${nmkit_rays[$size]}; do
    exr="$work/maps/nmkit-$size-$rays.png"
    rows+=("nmkit $rays $exr $(measure nmkit "$size" "$rays" "$exr")")
    echo "nmkit $size² $rays rays: ${rows[-1]#* * * }"
  done
  for samples in ${cycles_samples[$size]}; do
    exr="$work/maps/cycles-$size-$samples.exr"
    rows+=("cycles $samples $exr $(measure cycles "$size" "$samples" "$exr")")
    echo "Cycles $size² $samples samples: ${rows[-1]#* * * }"
  done
  # The mask: interior in nmkit's layout and in Cycles' coverage (any Cycles map: coverage does not
  # depend on the sample count).
  mask="$work/mask-$size.npy"
  compare mask --miss "$ref.miss.png" --cycles "${own:-$exr}" --out "$mask"
  for row in "${rows[@]}"; do
    read -r tool rays exr wall cpu bake <<<"$row"
    rmse=$(compare rmse --mask "$mask" "$ref" "$exr")
    own_rmse=$rmse
    if [[ $tool == cycles ]]; then own_rmse=$([[ -n "$own" ]] && compare rmse --mask "$mask" "$own" "$exr" || echo ""); fi
    echo "$tool,$size,$rays,$wall,$cpu,$bake,$rmse,$own_rmse" >>"$csv.tmp"
  done
  # The two tools' references (or Cycles' most sampled map) side by side, and their difference.
  cycles_best="${own:-$exr}"
  stats=$(compare pictures --mask "$mask" --out "$work/pictures/$size" "$ref" "$cycles_best")
  samples_best=$(basename "$cycles_best" .exr); samples_best=${samples_best##*-}
  echo "$size,${nmkit_ref[$size]},$samples_best,$stats" >>"$refcsv.tmp"
  between=${stats%%,*}
  texels=${stats##*,}
  echo "$size²: nmkit ${nmkit_ref[$size]} rays vs Cycles $samples_best samples: RMSE $between over $texels texels" \
       "(pictures: $work/pictures/$size-{side,diff}.png)"
done
mv "$csv.tmp" "$csv"
mv "$refcsv.tmp" "$refcsv"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg); $(($(date +%s) - start)) s"
column -s, -t "$csv"
echo "equal error ($out/occlusion_cycles_equal_error.csv):"
compare equal-error "$csv" "$out/occlusion_cycles_equal_error.csv" | column -t -s $'\t'
