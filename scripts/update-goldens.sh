#!/usr/bin/env bash
# The one way to regenerate the golden images in tests/golden/: builds, then runs the golden tests
# with NMKIT_UPDATE_GOLDENS=1, which writes each rendered image as its golden. Look at every changed
# image (git diff --stat tests/golden; open them) before committing.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
NMKIT_UPDATE_GOLDENS=1 build/bin/nmkit_tests --gtest_filter='RenderGolden.*'
git status --short tests/golden
