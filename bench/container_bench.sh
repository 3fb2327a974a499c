#!/usr/bin/env bash
# bench/container_bench.sh: what containers cost (docs/benchmarks.md, "Containers"). For 1, 2
# and 4 actors, samples/s the learner consumes with a learner and N actors as containers
# (deploy/docker-compose.yml as it is, on its bridge network) against the same learner and N
# actors as plain processes (the built-in loopback configuration), in the same run: the same
# binaries (copied out of the image), the same config (PPO 2 x 64 on exp1a, 8 worlds in all). Rounds alternate which mode goes first, so that a
# drifting background load hits both alike; the table gives the median of the rounds.
# Budget: containers / processes >= 0.9.
#   bench/container_bench.sh
# Settings (environment): SWARM_CONTAINER_BENCH_STEPS (agent-steps per run, default 3000000),
# SWARM_CONTAINER_BENCH_ROUNDS (default 3), SWARM_CONTAINER_BENCH_ACTORS (default "1 2 4"),
# SWARM_CONTAINER_BENCH_BUILD=0 (measure the image as it is, without deploy/build-images.sh),
# and the compose file's: SWARM_MTU=1500 measures the network at Ethernet's MTU.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
steps=${SWARM_CONTAINER_BENCH_STEPS:-3000000}
rounds=${SWARM_CONTAINER_BENCH_ROUNDS:-3}
counts=${SWARM_CONTAINER_BENCH_ACTORS:-"1 2 4"}
worlds=8

docker info > /dev/null 2>&1 || { echo "container_bench: no Docker daemon answers 'docker info'" >&2; exit 1; }
if docker compose version > /dev/null 2>&1; then
  compose_cmd=(docker compose)
elif command -v docker-compose > /dev/null; then
  compose_cmd=(docker-compose)
else
  echo "container_bench: neither 'docker compose' nor 'docker-compose' is installed" >&2
  exit 1
fi
project="swarmbench$$"
work=$(mktemp -d /tmp/swarm-container-bench-XXXXXX)
pids=()
octet=$(( $$ % 200 + 20 ))
export SWARM_SUBNET="10.233.$octet.0/24" SWARM_ACTOR_RANGE="10.233.$octet.128/25"
export SWARM_LEARNER_IP="10.233.$octet.2"
compose() {
  "${compose_cmd[@]}" -p "$project" -f "$root/deploy/docker-compose.yml" "$@"
}
cleanup() {
  kill -9 "${pids[@]}" 2> /dev/null || true
  compose down -v -t 5 > /dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT

if [ "${SWARM_CONTAINER_BENCH_BUILD:-1}" = 1 ]; then
  "$root/deploy/build-images.sh" > "$work/build.log" 2>&1 || { tail -n 20 "$work/build.log"; exit 1; }
  grep "^build-images:" "$work/build.log"
fi
# The processes run the image's own binaries (this host has their libraries after
# ./swarm setup), so the comparison is of the container and nothing else.
cid=$(docker create "${SWARM_IMAGE:-swarm:latest}")
docker cp -q "$cid:/usr/local/bin/swarm_learner" "$work/" 2> /dev/null || docker cp "$cid:/usr/local/bin/swarm_learner" "$work/"
docker cp -q "$cid:/usr/local/bin/swarm_actor" "$work/" 2> /dev/null || docker cp "$cid:/usr/local/bin/swarm_actor" "$work/"
docker rm -v "$cid" > /dev/null
"$work/swarm_actor" --help > /dev/null || { echo "container_bench: the image's binaries do not run here (./swarm setup?)" >&2; exit 1; }

echo "cpu: $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -n 1), $(nproc) cores;" \
     "load before: $(cut -d' ' -f1-3 /proc/loadavg); ${compose_cmd[*]}; network MTU ${SWARM_MTU:-65535};" \
     "$steps agent-steps per run"

# rate DIR: samples/s over the second half of a run's updates: their steps over their time
# (metrics.csv: each update's samples_per_s is its new steps over the time since the last).
rate() {
  awk -F, 'NR > 1 { s[n] = $1; r[n] = $9; ++n }
    END { h = int(n / 2); d = 0; t = 0
          for (i = h + 1; i < n; ++i) { ds = s[i] - s[i - 1]; d += ds; if (r[i] > 0) t += ds / r[i] }
          printf "%.0f", (t > 0 ? d / t : 0) }' "$1/metrics.csv"
}
# reached STATUS_JSON: whether a learner's status says it reached $steps. The actors are
# stopped then: swarm_learner's exit waits (in ~DdsLearnerChannel, draining its reader)
# until the actors have been quiet for 100 ms, which can take a minute while they publish.
reached() { local v; v=$(sed -n 's/.*"steps": \([0-9]*\).*/\1/p' <<< "$1"); [ "${v:-0}" -ge "$steps" ]; }
config() { { cat "$root/configs/ppo.pbtxt"; echo "envs_per_actor: $1"; } > "$2"; }
processes() {  # processes N ENVS DIR
  local n=$1 envs=$2 dir=$3
  config "$envs" "$dir.pbtxt"
  env -u CYCLONEDDS_URI "$work/swarm_learner" --config "$dir.pbtxt" \
    --scenario "$root/scenarios/exp1a_formation.pbtxt" --run-dir "$dir" --steps "$steps" --quiet &
  local learner=$!
  pids+=($learner)
  for _ in $(seq 1 "$n"); do
    env -u CYCLONEDDS_URI "$work/swarm_actor" --run "$(basename "$dir")" --quiet &
    pids+=($!)
  done
  until reached "$(cat "$dir/status.json" 2> /dev/null)" || ! kill -0 $learner 2> /dev/null; do sleep 0.5; done
  kill "${pids[@]: -$n}" 2> /dev/null || true
  wait $learner
  wait "${pids[@]: -$n}" 2> /dev/null || true
}
containers() {  # containers N ENVS DIR
  local n=$1 envs=$2 dir=$3 run
  run=$(basename "$dir")
  SWARM_RUN=$run SWARM_STEPS=$steps SWARM_CONFIG_EXTRA="envs_per_actor: $envs" \
    compose up -d --scale actor="$n" > "$work/up.log" 2>&1 || { cat "$work/up.log"; exit 1; }
  local learner volume pid
  learner=$(compose ps -q learner)
  # Wait as cheaply as processes() does: read status.json where the volume lies on this host
  # and watch the learner's process, not `docker exec` + `docker inspect` every 0.5 s, which
  # cost about 0.23 s of CPU per poll (0.27-0.43 s under load: docker CLI, dockerd,
  # containerd, runc) on this 2-core machine and took that from the containers under test
  # (docs/benchmarks.md, "Containers"). Without access to the volume's directory (a daemon that is not local,
  # no root), docker exec every 5 s.
  volume=$(docker inspect -f '{{range .Mounts}}{{if eq .Destination "/runs"}}{{.Source}}{{end}}{{end}}' "$learner")
  pid=$(docker inspect -f '{{.State.Pid}}' "$learner")
  if [ -n "$volume" ] && [ -r "$volume" ] && [ -d "/proc/$pid" ]; then
    until reached "$(cat "$volume/$run/status.json" 2> /dev/null)" || [ ! -d "/proc/$pid" ]; do sleep 0.5; done
  else
    until reached "$(docker exec "$learner" cat "/runs/$run/status.json" 2> /dev/null)" \
        || [ "$(docker inspect -f '{{.State.Running}}' "$learner")" = false ]; do sleep 5; done
  fi
  SWARM_RUN=$run compose stop -t 5 actor > /dev/null 2>&1
  [ "$(docker wait "$learner")" -eq 0 ] || { docker logs --tail 20 "$learner"; exit 1; }
  mkdir -p "$dir"
  docker cp "$learner:/runs/$run/metrics.csv" "$dir/metrics.csv"
  SWARM_RUN=$run compose down -v -t 5 > /dev/null 2>&1
}

declare -A proc ctr
for round in $(seq 1 "$rounds"); do
  for n in $counts; do
    envs=$((worlds / n))
    if [ $((round % 2)) -eq 1 ]; then order="processes containers"; else order="containers processes"; fi
    for mode in $order; do
      "$mode" "$n" "$envs" "$work/$mode-$n-$round"
    done
    p=$(rate "$work/processes-$n-$round") c=$(rate "$work/containers-$n-$round")
    proc[$n]="${proc[$n]:-} $p" ctr[$n]="${ctr[$n]:-} $c"
    echo "round $round, $n actor(s) of $envs worlds: processes $p, containers $c samples/s" \
         "($(awk -v a="$c" -v b="$p" 'BEGIN { printf "%.2f", a / b }'))"
  done
done
median() { tr ' ' '\n' | grep . | sort -n | awk '{ v[n++] = $1 } END { print (n % 2) ? v[int(n / 2)] : (v[n / 2 - 1] + v[n / 2]) / 2 }'; }
echo
# The verdict is the median of each round's ratio (a round's two runs are back to back, so a
# background load that comes and goes moves them together more than it moves two medians).
printf "%-16s %14s %14s %14s  %s\n" "actors (worlds)" processes containers "median ratio" "rounds: ctr / proc"
for n in $counts; do
  p=$(median <<< "${proc[$n]}") c=$(median <<< "${ctr[$n]}")
  per=$(paste -d/ <(tr ' ' '\n' <<< "${ctr[$n]}" | grep .) <(tr ' ' '\n' <<< "${proc[$n]}" | grep .) \
    | awk -F/ '{ printf "%s%.2f", (NR > 1 ? " " : ""), $1 / $2 }')
  printf "%-16s %14s %14s %14s  %s\n" "$n ($((worlds / n)))" "$p" "$c" \
    "$(median <<< "$per" | awk '{ printf "%.2f", $1 }')" "$per"
done
echo "(samples/s over the second half of each run's updates, median of $rounds rounds;" \
     "budget: median ratio containers / processes >= 0.90); load after: $(cut -d' ' -f1-3 /proc/loadavg)"
