#!/usr/bin/env bash
# One demo's smoke test (ctest runs it per demo): headless (--offscreen --frames 2 --screenshot),
# then in a window under Xvfb: first-frame line, a 'p' screenshot, 'q' exits 0. Both run without the
# text overlay (its panel would pass for content), and each screenshot must be the asked size and show
# the scene: at least 10% of its pixels differ from the background (the frame's most common colour).
# The demos show 23-73%; a blank frame at most a split screen's 2-pixel divider (2%).
# Without xvfb-run or xdotool the window part is skipped, except under CI=true, where that fails.
# Usage: demo_smoke.sh DEMO_BINARY
set -euo pipefail
demo=$1
here=$(cd "$(dirname "$0")" && pwd)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
min_foreground=10

# check_frame PNG WHAT: the size and the share of foreground pixels.
check_frame() {
  local size pixels background
  size=$(identify -format '%wx%h' "$1")
  [ "$size" = 160x120 ] || { echo "demo_smoke: the $2 frame is $size, not 160x120"; exit 1; }
  pixels=$((160 * 120))
  background=$(convert "$1" -format %c histogram:info:- | awk -F: '$1 + 0 > most { most = $1 + 0 } END { print most }')
  foreground=$((100 * (pixels - background) / pixels))
  echo "demo_smoke: the $2 frame: ${foreground}% foreground"
  [ "$foreground" -ge "$min_foreground" ] ||
    { echo "demo_smoke: the $2 frame is (nearly) blank: ${foreground}% foreground, under ${min_foreground}%"; exit 1; }
}

"$demo" --offscreen --frames 2 --size 160x120 --samples 1 --no-overlay --screenshot headless.png >headless.log 2>&1 ||
  { cat headless.log; echo "demo_smoke: headless run failed"; exit 1; }
grep -q "^first frame after" headless.log || { cat headless.log; echo "demo_smoke: no first-frame line"; exit 1; }
[ -f headless.png ] || { cat headless.log; echo "demo_smoke: --screenshot wrote nothing"; exit 1; }
check_frame headless.png headless
if ! command -v xvfb-run >/dev/null || ! command -v xdotool >/dev/null; then
  if [ "${CI:-}" = true ] || [ "${CI:-}" = 1 ]; then
    echo "demo_smoke: no xvfb-run/xdotool, and CI is set: the window part must run"
    exit 1
  fi
  echo "demo_smoke: no xvfb-run/xdotool: window part skipped"
  exit 0
fi
timeout 180 xvfb-run -a -s '-screen 0 640x480x24' bash "$here/viewer_session.sh" window.log "nmkit demo" "p q" \
  "$demo" --size 160x120 --samples 1 --no-overlay || { cat window.log; echo "demo_smoke: window session failed"; exit 1; }
[ -f nmkit-view-001.png ] || { cat window.log; echo "demo_smoke: 'p' wrote no screenshot"; exit 1; }
check_frame nmkit-view-001.png window
cat window.log
echo "demo_smoke: $(basename "$demo") ok"
