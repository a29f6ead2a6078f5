#!/usr/bin/env bash
# The one way to regenerate the golden images in tests/golden/.
#   update-goldens.sh [GTEST_FILTER]     default '*Golden*': every test whose suite name says Golden
#   NMKIT_BUILD_DIR=DIR                  test that build folder (built with cmake --build) instead of
#                                        build/ (built by scripts/build.sh)
# 1. runs the golden tests with NMKIT_GOLDEN_CANDIDATES set to a fresh folder: a comparison that fails
#    (or has no golden yet) writes its image there as a candidate, and still fails;
# 2. copies the candidates into tests/golden/;
# 3. runs the same tests again without the variable: they must now pass, so a golden that does not
#    reproduce (or any other failing check in those tests) stops the update.
# Collecting candidates never turns a comparison into a pass, so the normal suite cannot update goldens.
# Look at every image it lists (and git diff --stat tests/golden) before committing.
set -euo pipefail
cd "$(dirname "$0")/.."
filter="${1:-*Golden*}"
if [ -n "${NMKIT_BUILD_DIR:-}" ]; then
  cmake --build "$NMKIT_BUILD_DIR" --parallel "$(nproc)"
  tests="$NMKIT_BUILD_DIR/bin/nmkit_tests"
else
  bash scripts/build.sh
  tests=build/bin/nmkit_tests
fi
unset NMKIT_UPDATE_GOLDENS  # the retired switch fails every comparison
candidates=$(mktemp -d)
trap 'rm -rf "$candidates"' EXIT

status=0
NMKIT_GOLDEN_CANDIDATES="$candidates" "$tests" --gtest_filter="$filter" >"$candidates/run.log" 2>&1 || status=$?
# gtest exits 1 when a test fails; anything else (a crash, a bad filter) is not a golden to update.
if [ "$status" -ne 0 ] && [ "$status" -ne 1 ]; then
  cat "$candidates/run.log"
  echo "update-goldens: the golden tests did not run through (exit $status); nothing updated"
  exit 1
fi
if ! grep -q '^\[  PASSED  \]\|^\[  FAILED  \]' "$candidates/run.log" || grep -q '^\[==========\] 0 tests' "$candidates/run.log"; then
  cat "$candidates/run.log"
  echo "update-goldens: no test matched '$filter'"
  exit 1
fi
shopt -s nullglob
made=("$candidates"/*.png)
if [ ${#made[@]} -eq 0 ]; then
  if [ "$status" -ne 0 ]; then
    grep -A8 'Failure' "$candidates/run.log" || cat "$candidates/run.log"
    echo "update-goldens: tests failed without a golden mismatch; nothing to update"
    exit 1
  fi
  echo "update-goldens: every golden matches ('$filter'); nothing to update"
  exit 0
fi
for f in "${made[@]}"; do
  name=$(basename "$f")
  if [ -e "tests/golden/$name" ]; then echo "updated tests/golden/$name"; else echo "new     tests/golden/$name"; fi
  cp "$f" "tests/golden/$name"
done
# The goldens just written must reproduce, and every other check in these tests must pass.
if ! "$tests" --gtest_filter="$filter" >"$candidates/check.log" 2>&1; then
  grep -B2 -A8 'Failure' "$candidates/check.log" || cat "$candidates/check.log"
  echo "update-goldens: the tests still fail with the new goldens (see above); look before committing"
  exit 1
fi
echo "update-goldens: ${#made[@]} golden(s) written and rechecked; look at each one before committing:"
git status --short tests/golden
