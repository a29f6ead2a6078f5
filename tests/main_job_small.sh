#!/usr/bin/env bash
# The README's main job (scripts/main-job.sh) at a small size, from nothing cached, and its check
# (scripts/check-main-job.sh: every output, no blank render, baked closer to the high-poly than Gouraud).
# Usage: main_job_small.sh NMKIT_BINARY
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
bash "$here/scripts/main-job.sh" "$1" "$dir" 256 512x384 >"$dir/log" 2>&1 || { cat "$dir/log"; echo "main_job_small: the main job failed"; exit 1; }
bash "$here/scripts/check-main-job.sh" "$dir"
