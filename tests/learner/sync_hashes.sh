#!/usr/bin/env bash
# The SHA-256 of the final weights of a synchronous (reproducible) run of each algorithm on
# exp1a_formation: two trees that train the same give the same hashes (a refactoring's check).
#   tests/learner/sync_hashes.sh [BUILD_DIR] [STEPS]   (defaults: build, 200000)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$here/build}"
steps="${2:-200000}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for algo in ppo tppo sac cppo; do
  { cat "$here/configs/$algo.pbtxt"; echo "synchronous: true"; } > "$tmp/$algo.pbtxt"
  "$build/tools/swarm_learner" --config "$tmp/$algo.pbtxt" \
    --scenario "$here/scenarios/exp1a_formation.pbtxt" --run-dir "$tmp/$algo" \
    --local-actors 2 --steps "$steps" --quiet > "$tmp/$algo.log" 2>&1 ||
    { cat "$tmp/$algo.log" >&2; exit 1; }
  ckpt="$(ls "$tmp/$algo"/ckpt-*.pb | tail -1)"
  printf '%-5s %s  %s\n' "$algo" \
    "$("$build/tools/swarm_checkpoint" --weights "$ckpt" | sha256sum | cut -d' ' -f1)" \
    "$("$build/tools/swarm_checkpoint" "$ckpt" | grep -E '^(steps|updates) ' | tr '\n' ' ')"
done
