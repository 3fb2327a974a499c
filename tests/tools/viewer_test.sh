#!/usr/bin/env bash
# The 3D viewer in headless Chromium: a recorded exp5b replay (the swarm split in two
# sub-swarms at step 600) written as a page by swarm_replay --html, opened from disk at that
# step with the top camera, screenshotted; viewer_check.py compares the picture with the
# replay's own positions and links (swarm_replay --frame). Also the bad-input refusals.
#   viewer_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 src=$2
work=$(mktemp -d /tmp/swarm-viewer-XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
scenario=$src/scenarios/exp5b_split_merge.pbtxt
step=600

"$build/tools/swarm_sim" --scenario "$scenario" --replay "$work/r.pb" --quiet
"$build/tools/swarm_replay" "$work/r.pb" --html "$work/view.html"
"$build/tools/swarm_replay" "$work/r.pb" --frame $step > "$work/frame.json"
# Debian's chromium, software WebGL (SwiftShader): no GPU, no display, no network.
timeout 120 chromium --headless=new --no-sandbox --use-angle=swiftshader \
  --enable-unsafe-swiftshader --allow-file-access-from-files --user-data-dir="$work/profile" \
  --enable-logging=stderr --v=0 --window-size=800,800 --screenshot="$work/shot.png" \
  "file://$work/view.html#step=$step&camera=top" > "$work/chromium.log" 2>&1 \
  || { rc=$?; cat "$work/chromium.log"; fail "chromium exited $rc"; }
arena=$(sed -n 's/^arena_size: *\([0-9.]*\).*/\1/p' "$scenario")
/usr/bin/python3 "$src/tests/tools/viewer_check.py" --png "$work/shot.png" \
  --log "$work/chromium.log" --frame "$work/frame.json" --arena "$arena" --step $step

# Bad input: a replay that is not one, an unwritable page, three.js missing; each a message
# and a failing status, no page left behind.
refused() {
  local want=$1; shift
  local rc=0
  "$@" > "$work/bad.log" 2>&1 || rc=$?
  [ "$rc" -ne 0 ] || fail "'$*' succeeded"
  grep -q -- "$want" "$work/bad.log" || fail "'$*' did not say '$want': $(cat "$work/bad.log")"
}
head -c 1000 "$work/r.pb" > "$work/cut.pb"
refused "truncated" "$build/tools/swarm_replay" "$work/cut.pb" --html "$work/cut.html"
[ ! -e "$work/cut.html" ] || fail "a page was written for a truncated replay"
refused "$work/no/such/dir" "$build/tools/swarm_replay" "$work/r.pb" --html "$work/no/such/dir/v.html"
SWARM_THREE_JS=$work/none refused "libjs-three" "$build/tools/swarm_replay" "$work/r.pb" --html "$work/x.html"
refused "one of them" "$build/tools/swarm_replay" "$work/r.pb" --html "$work/x.html" --frame 3
refused "no frame at step" "$build/tools/swarm_replay" "$work/r.pb" --frame 99999
refused "non-negative" "$build/tools/swarm_replay" "$work/r.pb" --frame -3
[ ! -e "$work/x.html" ] || fail "a page was written after a refusal"
echo "viewer test passed"
