#!/usr/bin/env bash
# bench/train_throughput.sh [BUILD_DIR] [STEPS]: end-to-end training throughput beside the
# world's own speed, measured together on one machine: the single-thread World::Step rate on
# table1_arena100 (world_bench's FULL, agent-steps/s), then `./swarm train` on the same
# scenario (the paper's full observation: K = 32, J = 18; a learner and one actor process per
# core on loopback DDS, configs/ppo_fast.pbtxt) for STEPS agent-steps (default 4M), and the
# samples/s its learner consumed (metrics.csv, the mean after the first 10% of the run).
# Prints both and their ratio (docs/benchmarks.md, "End to end on table1_arena100").
# BUILD_DIR is used as built (SWARM_NO_BUILD), so that two builds can be compared.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
steps="${2:-4000000}"
[ -x "$build/bench/world_bench" ] || { echo "train_throughput: build first (./swarm build)" >&2; exit 1; }
work=$(mktemp -d /tmp/swarm-train-throughput-XXXXXX)
trap 'rm -rf "$work"' EXIT
scenario="$root/scenarios/table1_arena100.pbtxt"

world_rate() {
  "$build/bench/world_bench" --scenarios "$root/scenarios" --only full --episodes 2 |
    sed -n 's/.*FULL  World::Step *\([0-9]*\) agent-steps\/s.*/\1/p'
}
before=$(world_rate)
echo "train_throughput: World::Step on table1_arena100, one thread: $before agent-steps/s" >&2
start=$(date +%s.%N)
SWARM_BUILD_DIR="$build" SWARM_NO_BUILD=1 "$root/swarm" train --scenario "$scenario" --steps "$steps" \
  --run-dir "$work/run" > "$work/train.log" 2>&1 || { tail -n 30 "$work/train.log"; exit 1; }
wall=$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }')
after=$(world_rate)
# metrics.csv: the column samples_per_s, averaged over the rows after the first 10%.
train=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "samples_per_s") c = i; next }
  { v[n++] = $c } END { s = 0; k = 0; for (i = int(n / 10); i < n; ++i) { s += v[i]; ++k }
  if (k) printf "%.0f", s / k; else print 0 }' "$work/run/metrics.csv")
world=$(( (before + after) / 2 ))
echo "World::Step, one thread (before / after the run): $before / $after agent-steps/s"
echo "./swarm train, $(nproc) cores, $steps agent-steps in ${wall}s (with set-up and evaluation):" \
     "$train samples/s consumed by the learner"
awk -v t="$train" -v w="$world" 'BEGIN { printf "ratio: train / one-thread world step = %.2f\n", t / w }'
