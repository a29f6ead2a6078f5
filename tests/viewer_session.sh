#!/usr/bin/env bash
# Drives one viewer or demo window under X (run inside xvfb-run): starts COMMAND with its stdout in
# LOG, waits for its first-frame line, finds its window by TITLE, then sends each key of KEYS with
# xdotool and waits for the viewer's answer line ("key NAME: ...") before sending the next, so no
# step depends on timing. The last key should quit; the exit status is the program's.
# A KEYS entry "resize:WxH" resizes the window instead and waits for the viewer's "resize:" line;
# "drag:BUTTON:DX,DY" drags with mouse button 1/2/3 from the window's centre and waits for "drag:";
# "wheel:up" / "wheel:down" turns the wheel one step and waits for "wheel:".
# "type:TEXT" types TEXT (no spaces) as characters and waits for nothing (the viewer answers
# text-entry keys such as Return); "key:NAME" sends key NAME and waits for its answer even where
# NAME is Escape (which otherwise ends the session, e.g. Escape closing the load prompt).
# Usage: viewer_session.sh LOG TITLE "KEYS" COMMAND [ARGS...]
# Waits are generous (60 s for the first frame, 30 s per key) because CI machines are loaded.
set -uo pipefail
log=$1 title=$2 keys=$3
shift 3
"$@" >"$log" 2>&1 &
pid=$!

fail() {
  echo "viewer_session: $*" >&2
  kill "$pid" 2>/dev/null
  cat "$log" >&2
  exit 99
}
wait_for() {  # wait_for PATTERN COUNT SECONDS: until LOG has COUNT lines matching PATTERN
  local deadline=$((SECONDS + $3))
  while [ "$(grep -c -- "$1" "$log")" -lt "$2" ]; do
    kill -0 "$pid" 2>/dev/null || return 1
    [ "$SECONDS" -ge "$deadline" ] && return 1
    sleep 0.05
  done
}

wait_for "^first frame" 1 60 || fail "no first-frame line"
wid=$(xdotool search --sync --limit 1 --name "$title" 2>/dev/null | head -1)
[ -n "$wid" ] || fail "no window titled '$title'"
for key in $keys; do
  answered=$(grep -c "^key " "$log")
  case $key in
    resize:*)
      resized=$(grep -c "^resize: " "$log")
      size=${key#resize:}
      xdotool windowsize "$wid" "${size%x*}" "${size#*x}" || fail "xdotool could not resize"
      wait_for "^resize: " $((resized + 1)) 30 || fail "no answer to $key"
      continue ;;
    drag:*)
      dragged=$(grep -c "^drag: " "$log")
      spec=${key#drag:} button=${spec%%:*} delta=${spec#*:}
      eval "$(xdotool getwindowgeometry --shell "$wid")"
      xdotool mousemove --window "$wid" $((WIDTH / 2)) $((HEIGHT / 2)) mousedown "$button" \
        mousemove_relative -- "${delta%,*}" "${delta#*,}" mouseup "$button" || fail "xdotool could not drag"
      wait_for "^drag: " $((dragged + 1)) 30 || fail "no answer to $key"
      continue ;;
    wheel:*)
      turned=$(grep -c "^wheel: " "$log")
      [ "${key#wheel:}" = up ] && wheel=4 || wheel=5
      eval "$(xdotool getwindowgeometry --shell "$wid")"
      xdotool mousemove --window "$wid" $((WIDTH / 2)) $((HEIGHT / 2)) click "$wheel" || fail "xdotool could not scroll"
      wait_for "^wheel: " $((turned + 1)) 30 || fail "no answer to $key"
      continue ;;
    type:*)
      xdotool type --window "$wid" --delay 20 -- "${key#type:}" || fail "xdotool could not type $key"
      continue ;;
    key:*)
      key=${key#key:} ;;
    q|Escape)
      # The window is gone before xdotool sends the release, which xdotool reports as an error.
      xdotool key --window "$wid" "$key" 2>/dev/null || true
      break ;;
  esac
  xdotool key --window "$wid" "$key" || fail "xdotool could not send $key"
  wait_for "^key " $((answered + 1)) 30 || fail "no answer to key $key"
done
status=0
wait "$pid" || status=$?
exit "$status"
