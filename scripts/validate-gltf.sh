#!/usr/bin/env bash
# Runs the Khronos glTF validator (npm package gltf-validator, pinned in scripts/gltf-validator/) and
# fails on any error it reports.
#   validate-gltf.sh FILE.gltf|FILE.glb ...   the given files
#   validate-gltf.sh --scratch DIR            every .gltf / .glb the test suite wrote under its scratch
#                                             root DIR ($NMKIT_TEST_SCRATCH when set, as the tests do;
#                                             ctest's gltf-validator entry, after the suite), less the
#                                             deliberately broken inputs listed below
# Needs node and npm (scripts/install-deps.sh installs them); installs the validator on first use into
# scripts/gltf-validator/node_modules. Without node, npm or the package it exits 77 (ctest: skipped),
# except under CI=true, where a validator that cannot run is a failure.
set -euo pipefail
here="$(cd "$(dirname "$0")/gltf-validator" && pwd)"

cannot_run() {
  echo "validate-gltf: $1"
  if [ "${CI:-}" = true ]; then
    echo "validate-gltf: CI=true: failing (run scripts/install-deps.sh, and reach the npm registry)"
    exit 1
  fi
  echo "validate-gltf: skipped"
  exit 77
}

command -v node >/dev/null || cannot_run "node is not installed (scripts/install-deps.sh installs nodejs and npm)"
if [ ! -f "$here/node_modules/gltf-validator/package.json" ]; then
  command -v npm >/dev/null || cannot_run "npm is not installed (scripts/install-deps.sh installs nodejs and npm)"
  # One install at a time (two ctest runs may start at once): a lock on the package list.
  exec 9<"$here/package.json"
  flock 9
  if [ ! -f "$here/node_modules/gltf-validator/package.json" ]; then
    (cd "$here" && npm install --no-audit --no-fund --silent) || cannot_run "npm install gltf-validator failed"
  fi
  flock -u 9
fi

files=()
if [ "${1:-}" = --scratch ]; then
  root=${NMKIT_TEST_SCRATCH:-${2:?usage: validate-gltf.sh --scratch DIR}}
  # Test folders (SUITE.TEST) whose glTF files are reader inputs made off-spec on purpose, not nmkit's
  # output; each with why.
  broken=(
    "Gltf.BadFilesNameTheFileAndTheProblem"  # junk, truncated, out-of-range and line-only files
    "Gltf.NodeTransformsApplyToEveryInstance"  # a shear node matrix (not TRS): the reader's general case
    "Gltf.NormalsUseTheInverseTranspose"  # a squash after a rotation (not TRS): the inverse transpose
  )
  [ -d "$root" ] || { echo "validate-gltf: no scratch folder $root: run the test suite first"; exit 1; }
  skip=()
  for b in "${broken[@]}"; do skip+=(-path "$root/$b" -prune -o); done
  while IFS= read -r -d '' f; do files+=("$f"); done < <(find "$root" "${skip[@]}" -type f \( -name '*.gltf' -o -name '*.glb' \) -print0 | sort -z)
  [ ${#files[@]} -gt 0 ] || { echo "validate-gltf: no glTF under $root: run the test suite first"; exit 1; }
  echo "validate-gltf: ${#files[@]} files under $root (skipping the broken inputs of ${broken[*]})"
else
  files=("$@")
fi
exec node "$here/validate.js" "${files[@]}"
