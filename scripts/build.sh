#!/usr/bin/env bash
# Installs the dependencies (if missing) and builds nmkit into build/ (executables in build/bin/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE="${NMKIT_BUILD_TYPE:-Release}" >/dev/null
cmake --build build --parallel "$(nproc)"
