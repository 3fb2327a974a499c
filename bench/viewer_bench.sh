#!/usr/bin/env bash
# bench/viewer_bench.sh [BUILD_DIR]: what the 3D viewer's playback costs per frame in Debian's
# headless Chromium (SwiftShader: WebGL on the CPU, no GPU), for the exp5b replay (23 agents,
# 1400 steps) and the same scenario with 256 agents. The page's #bench draws every step once
# with the trails on, each frame finished (readPixels) before its clock stops; reported per
# frame against the 16.7 ms of 60 frames/s, and as agent-steps/s at one step per frame.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
work=$(mktemp -d /tmp/swarm-viewer-bench-XXXXXX)
trap 'rm -rf "$work"' EXIT
size=${SWARM_VIEWER_BENCH_SIZE:-1280,720}
echo "viewer bench: chromium $(chromium --version 2>/dev/null | awk '{print $2}'), window $size, $(nproc) cores"
printf "%-26s %7s %6s %10s %10s %8s %12s %14s\n" replay agents steps "ms/frame" "update ms" fps "budget use" "agent-steps/s"
for agents in 23 256; do
  sc=$work/exp5b_$agents.pbtxt
  cp "$root/scenarios/exp5b_split_merge.pbtxt" "$sc"
  [ "$agents" -eq 23 ] || echo "agents { count: $agents }" >> "$sc"
  "$build/tools/swarm_sim" --scenario "$sc" --replay "$work/r.pb" --quiet
  "$build/tools/swarm_replay" "$work/r.pb" --html "$work/v.html" 2> /dev/null
  for camera in orbit top; do
    timeout 300 chromium --headless=new --no-sandbox --use-angle=swiftshader \
      --enable-unsafe-swiftshader --allow-file-access-from-files --user-data-dir="$work/profile" \
      --enable-logging=stderr --v=0 --window-size="$size" --screenshot="$work/shot.png" \
      "file://$work/v.html#bench&camera=$camera" > "$work/log" 2>&1 || true
    line=$(sed -n 's/.*"VIEWER bench \({.*}\)".*/\1/p' "$work/log")
    [ -n "$line" ] || { echo "viewer bench: no report from the page"; tail -5 "$work/log"; exit 1; }
    /usr/bin/python3 -c '
import json, sys
r = json.loads(sys.argv[1]); ms = r["ms_per_frame"]
print("%-26s %7d %6d %10.2f %10.2f %8.1f %11.2fx %14.0f" % (sys.argv[2], r["agents"], r["frames"],
      ms, r["update_ms_per_frame"], min(60, 1000 / ms), ms / (1000 / 60),
      r["agents"] * min(60, 1000 / ms)))' \
      "$line" "exp5b, $camera camera"
  done
done
echo "update ms: the page's own work per frame (graph, instances, lines), the rest is drawing"
echo "budget use: ms per frame / 16.7 ms (under 1x plays at 60 frames/s, one step per frame)"
