#!/usr/bin/env bash
# bench/secure_bench.sh [BUILD_DIR]: what DDS Security costs (docs/benchmarks.md, "DDS
# Security"). In one run, for no security, the signing governance and the encrypting one
# (./swarm certs --protection sign / encrypt):
#   1. weight broadcast latency of the 2 x 64 policy, p50 and p99, 500 versions at 50 Hz;
#   2. samples/s the learner consumes from 2 actor processes of 4 worlds each, PPO 2 x 64 on
#      exp1a, $SWARM_SECURE_BENCH_STEPS agent-steps (default 4M);
# each as a ratio against no security.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
bench="$build/bench/dds_bench" tools="$build/tools"
steps=${SWARM_SECURE_BENCH_STEPS:-4000000}
work=$(mktemp -d /tmp/swarm-secure-bench-XXXXXX)
pids=()
trap 'kill -9 "${pids[@]}" 2>/dev/null || true; rm -rf "$work"' EXIT
unset CYCLONEDDS_URI SWARM_SECURITY  # the built-in loopback configuration everywhere

for p in sign encrypt; do
  bash "$root/tools/certs.sh" "$work/$p" --protection "$p" > /dev/null
done
{ cat "$root/configs/ppo.pbtxt"; echo "envs_per_actor: 4"; } > "$work/config.pbtxt"
scenario="$root/scenarios/exp1a_formation.pbtxt"

# ident MODE ROLE: ROLE's identity directory for MODE, empty for plain (an empty SWARM_SECURITY
# is no security). Commands start as `env SWARM_SECURITY=... CMD &`: env execs CMD, so $! is
# CMD's pid.
ident() { [ "$1" = plain ] || echo "$work/$1/$2"; }
# latency MODE: writes "received p50 p99" (ms) to $work/latency-MODE, in this shell, so that
# the EXIT trap knows every process it started.
latency() {
  env SWARM_SECURITY="$(ident "$1" actor)" "$bench" weights-sub "sec-w-$1" 500 \
    > "$work/recv-$1.log" 2> "$work/recv-$1.err" &
  pids+=($!)
  env SWARM_SECURITY="$(ident "$1" learner)" "$bench" weights-pub "sec-w-$1" 64 500 50 \
    > "$work/send-$1.log" 2> "$work/send-$1.err"
  wait "${pids[-1]}" || { echo "secure_bench: weights-sub failed ($1): $(tail -n 2 "$work/recv-$1.err")" >&2; exit 1; }
  awk 'FNR == NR { if ($1 == "send") s[$2] = $3; next }
    $1 == "recv" && ($2 in s) { print ($3 - s[$2]) / 1e6 }' "$work/send-$1.log" "$work/recv-$1.log" |
    sort -g | awk '{ d[n++] = $1 } END { printf "%d %.3f %.3f\n", n, d[int(n * 0.5)], d[int(n * 0.99)] }' \
    > "$work/latency-$1"
}
# throughput MODE: writes the mean samples/s of the second half of the updates to
# $work/rate-MODE.
throughput() {
  local dir="$work/run-$1"
  env SWARM_SECURITY="$(ident "$1" learner)" "$tools/swarm_learner" --config "$work/config.pbtxt" \
    --scenario "$scenario" --run-dir "$dir" --run "sec-t-$1" --steps "$steps" --quiet 2> "$dir.err" &
  local learner=$!
  pids+=($learner)
  for _ in 1 2; do
    env SWARM_SECURITY="$(ident "$1" actor)" "$tools/swarm_actor" --run "sec-t-$1" --quiet \
      > /dev/null 2>&1 &
    pids+=($!)
  done
  local status=0
  wait $learner || status=$?
  kill "${pids[@]: -2}" 2>/dev/null || true
  wait "${pids[@]: -2}" 2>/dev/null || true
  [ "$status" -eq 0 ] || { echo "secure_bench: the learner failed ($1): $(tail -n 2 "$dir.err")" >&2; exit 1; }
  awk -F, 'NR > 1 { r[n++] = $9 } END { s = 0; for (i = int(n / 2); i < n; ++i) s += r[i];
    printf "%.0f\n", s / (n - int(n / 2)) }' "$dir/metrics.csv" > "$work/rate-$1"
}

echo "== DDS Security: weights of the 2 x 64 policy (500 at 50 Hz), and the learner's samples/s"
echo "   from 2 actors x 4 worlds, PPO 2 x 64 on exp1a, $steps agent-steps"
printf "%-8s %9s %9s %9s %12s %10s %10s\n" mode received p50_ms p99_ms samples/s p99/plain rate/plain
plain_p99="" plain_rate=""
for mode in plain sign encrypt; do
  latency "$mode"
  throughput "$mode"
  read -r n p50 p99 < "$work/latency-$mode"
  rate=$(cat "$work/rate-$mode")
  [ -n "$plain_p99" ] || plain_p99=$p99 plain_rate=$rate
  printf "%-8s %9s %9s %9s %12s %10s %10s\n" "$mode" "$n/500" "$p50" "$p99" "$rate" \
    "$(awk -v a="$p99" -v b="$plain_p99" 'BEGIN { printf "%.2f", a / b }')" \
    "$(awk -v a="$rate" -v b="$plain_rate" 'BEGIN { printf "%.2f", a / b }')"
done
