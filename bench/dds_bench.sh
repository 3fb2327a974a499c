#!/usr/bin/env bash
# bench/dds_bench.sh [BUILD_DIR]: what DDS costs, each figure against a reference measured in
# the same run (docs/benchmarks.md, "DDS"):
#   1. Trajectory samples at the project's part size (one agent of exp1a, 445 steps:
#      225 kB) through our transports, against ddsperf with the same size and configuration;
#   2. weight broadcast latency, p50 and p99, for the 2 x 64 policy and for 2 x 320 (0.54 MiB);
#   3. samples/s consumed by the learner for 1, 2, 4 and 8 actor processes against
#      --local-actors threads with the same total worlds (8), PPO 2 x 64 on exp1a.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
bench="$build/bench/dds_bench" tools="$build/tools"
seconds=${SWARM_DDS_BENCH_SECONDS:-8}
steps=${SWARM_DDS_BENCH_STEPS:-4000000}
work=$(mktemp -d /tmp/swarm-dds-bench-XXXXXX)
pids=()
trap 'kill -9 "${pids[@]}" 2>/dev/null || true; rm -rf "$work"' EXIT
# Every process here, ddsperf included, runs the built-in loopback configuration.
CYCLONEDDS_URI="$("$bench" config)"
export CYCLONEDDS_URI
size=225000

echo "== 1. trajectory samples of $size bytes, reliable, loopback ($seconds s each)"
ddsperf -D $((seconds + 2)) sub > "$work/ddsperf-sub.log" 2>&1 &
pids+=($!)
sleep 0.5
ddsperf -D $((seconds + 1)) pub size $size > /dev/null 2>&1 || true
wait "${pids[-1]}" || true
# ddsperf's sub prints "rate X kS/s" every second; the mean after the first second.
ref=$(awk '/ rate / { for (i = 1; i <= NF; ++i) if ($i == "rate") { r[n++] = $(i + 1) } }
  END { s = 0; c = 0; for (i = 1; i < n; ++i) { s += r[i]; ++c }; if (c) printf "%.0f", 1000 * s / c; else print 0 }' \
  "$work/ddsperf-sub.log")
"$bench" sub bench-tp "$seconds" > "$work/sub.log" &
pids+=($!)
"$bench" pub bench-tp $size $((seconds + 3)) > /dev/null &
pids+=($!)
wait "${pids[-2]}"
ours=$(sed -n 's/samples\/s \([0-9]*\).*/\1/p' "$work/sub.log")
kill "${pids[-1]}" 2>/dev/null || true
echo "ddsperf: $ref samples/s; swarm transports: $ours samples/s ($(cat "$work/sub.log"))"
awk -v a="$ours" -v b="$ref" 'BEGIN { printf "ratio %.2f (budget >= 0.7)\n", (b > 0 ? a / b : 0) }'

echo
for width in 64 320; do
  echo "== 2. weight broadcast latency: a 2 x $width policy (2 x 64 is the PPO policy; 2 x 320"\
       "is 0.54 MiB), 500 versions at 50 Hz"
  "$bench" weights-sub bench-w$width 500 > "$work/recv.log" &
  pids+=($!)
  "$bench" weights-pub bench-w$width $width 500 50 > "$work/send.log"
  echo "$(sed -n 's/^floats //p' "$work/send.log") floats"
  wait "${pids[-1]}" || true
  awk 'FNR == NR { if ($1 == "send") s[$2] = $3; next }
    $1 == "recv" && ($2 in s) { print ($3 - s[$2]) / 1e6 }' "$work/send.log" "$work/recv.log" |
    sort -g | awk '{ d[n++] = $1 }
    END { printf "received %d of 500; latency p50 %.2f ms, p99 %.2f ms, max %.2f ms (budget p99 < 5 ms)\n",
          n, d[int(n * 0.5)], d[int(n * 0.99)], d[n - 1] }'
done

echo
echo "== 3. end to end: samples/s the learner consumes, PPO 2 x 64 on exp1a, 8 worlds in all"
scenario="$root/scenarios/exp1a_formation.pbtxt"
rate() {  # mean samples_per_s of the second half of a run's updates
  awk -F, 'NR > 1 { r[n++] = $9 } END { s = 0; for (i = int(n / 2); i < n; ++i) s += r[i];
    printf "%.0f", s / (n - int(n / 2)) }' "$1/metrics.csv"
}
printf "%-8s %12s %12s %8s\n" actors dds local dds/local
for n in 1 2 4 8; do
  envs=$((8 / n))
  { cat "$root/configs/ppo.pbtxt"; echo "envs_per_actor: $envs"; } > "$work/c$n.pbtxt"
  "$tools/swarm_learner" --config "$work/c$n.pbtxt" --scenario "$scenario" \
    --run-dir "$work/dds$n" --steps "$steps" --quiet &
  learner=$!
  pids+=($learner)
  for _ in $(seq 1 $n); do
    "$tools/swarm_actor" --run "dds$n" --quiet &
    pids+=($!)
  done
  wait $learner
  kill "${pids[@]: -$n}" 2>/dev/null || true
  wait "${pids[@]: -$n}" 2>/dev/null || true
  "$tools/swarm_learner" --config "$work/c$n.pbtxt" --scenario "$scenario" \
    --run-dir "$work/local$n" --steps "$steps" --local-actors $n --quiet
  d=$(rate "$work/dds$n") l=$(rate "$work/local$n")
  printf "%-8s %12s %12s %8s\n" "$n" "$d" "$l" "$(awk -v a="$d" -v b="$l" 'BEGIN { printf "%.2f", a / b }')"
done
echo "(budget: dds/local >= 0.8; at least 30000 samples/s end to end)"
