#!/usr/bin/env bash
# One demo's smoke test (ctest runs it per demo): headless (--offscreen --frames 2 --screenshot),
# then in a window under Xvfb: first-frame line, a 'p' screenshot, 'q' exits 0. Both screenshots
# must show more than the background (imagemagick counts the colours).
# Usage: demo_smoke.sh DEMO_BINARY
set -euo pipefail
demo=$1
here=$(cd "$(dirname "$0")" && pwd)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
"$demo" --offscreen --frames 2 --size 160x120 --samples 1 --screenshot headless.png >headless.log 2>&1 ||
  { cat headless.log; echo "demo_smoke: headless run failed"; exit 1; }
grep -q "^first frame after" headless.log || { cat headless.log; echo "demo_smoke: no first-frame line"; exit 1; }
colours() { convert "$1" -format %k info:; }
[ "$(colours headless.png)" -gt 16 ] || { echo "demo_smoke: the headless frame is (nearly) blank"; exit 1; }
if ! command -v xvfb-run >/dev/null || ! command -v xdotool >/dev/null; then
  echo "demo_smoke: no xvfb-run/xdotool: window part skipped"
  exit 0
fi
timeout 180 xvfb-run -a -s '-screen 0 640x480x24' bash "$here/viewer_session.sh" window.log "nmkit demo" "p q" \
  "$demo" --size 160x120 --samples 1 || { cat window.log; echo "demo_smoke: window session failed"; exit 1; }
[ -f nmkit-view-001.png ] || { cat window.log; echo "demo_smoke: 'p' wrote no screenshot"; exit 1; }
[ "$(colours nmkit-view-001.png)" -gt 16 ] || { echo "demo_smoke: the window frame is (nearly) blank"; exit 1; }
cat window.log
echo "demo_smoke: $(basename "$demo") ok"
