#!/usr/bin/env bash
# The bake, pipeline and ATI command-line tests on one Embree ISA (ctest runs it once per ISA: isa-*).
# Embree picks its kernels by CPU; NMKIT_EMBREE_CONFIG=isa=X makes it run X's kernels on a CPU that has
# more, so one machine tests every ISA it supports. Embree's own report of the ISA it runs is printed.
# Exits 77 (ctest: skipped) when this CPU cannot run ISA at all.
# Usage: isa_run.sh ISA NMKIT_TESTS_BINARY NMKIT_BINARY     ISA: sse2 sse4.2 avx avx2 avx512
set -euo pipefail
isa=$1
tests=$2
nmkit=$3
flags=" $(grep -m1 '^flags' /proc/cpuinfo | cut -d: -f2) "
case $isa in
  sse2) need="sse2" ;;
  sse4.2) need="sse4_2" ;;
  avx) need="avx" ;;
  avx2) need="avx2 fma bmi1 bmi2 lzcnt" ;;  # abm is how /proc/cpuinfo names lzcnt
  avx512) need="avx512f avx512dq avx512cd avx512bw avx512vl" ;;  # Embree's AVX512 is Skylake-X's set
  *) echo "isa_run: unknown ISA $isa"; exit 2 ;;
esac
for f in $need; do
  [ "$f" = lzcnt ] && f=abm
  case $flags in *" $f "*) ;; *) echo "isa_run: this CPU has no $f: Embree's $isa kernels cannot run here"; exit 77 ;; esac
done
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
export NMKIT_EMBREE_CONFIG="isa=$isa"
export NMKIT_TEST_SCRATCH="$dir/scratch"
# A 1x1 bake with Embree's verbose report: the kernels really switch (its Config ISA line).
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n' >"$dir/tri.obj"
NMKIT_EMBREE_CONFIG="isa=$isa,verbose=1" "$nmkit" bake "$dir/tri.obj" "$dir/tri.obj" --size 1 -o "$dir/n.png" >"$dir/verbose.log" 2>&1 ||
  { cat "$dir/verbose.log"; echo "isa_run: a 1x1 bake failed on $isa"; exit 1; }
running=$(awk '/^  Config/ { c = 1 } c && /ISA/ { sub(/^ *ISA *: */, ""); print; exit }' "$dir/verbose.log")
echo "isa_run: NMKIT_EMBREE_CONFIG=$NMKIT_EMBREE_CONFIG, Embree runs: $running"
[ -n "$running" ] || { cat "$dir/verbose.log"; echo "isa_run: Embree printed no ISA"; exit 1; }
"$tests" --gtest_filter='Bake*:NormalMapper.*:Calibrate.*:Pipeline.*:RayPackets.*:AtiData.*'
echo "isa_run: $isa passed"
