#!/usr/bin/env bash
# Drives `nmkit view` under Xvfb: waits for its first frame, injects keys 1, 2, q with xdotool,
# optionally saves a screenshot ($2), and prints the viewer's output. Exit status = the viewer's.
# Usage: view_keys.sh NMKIT_BINARY [SCREENSHOT.png]   (run inside xvfb-run)
set -euo pipefail
nmkit=$1
shot=${2:-}
log=$(mktemp)
"$nmkit" view --size 320x240 >"$log" 2>&1 &
pid=$!
for _ in $(seq 300); do grep -q "first frame" "$log" && break; sleep 0.1; done
wid=$(xdotool search --sync --name "nmkit view" | head -1)
[ -n "$shot" ] && import -window "$wid" "$shot"
for key in 1 2; do
  xdotool key --window "$wid" "$key"
  sleep 0.3
done
# The window is gone before xdotool sends q's release, which xdotool reports as an error.
xdotool key --window "$wid" q 2>/dev/null || true
status=0
wait "$pid" || status=$?
cat "$log"
rm -f "$log"
exit "$status"
