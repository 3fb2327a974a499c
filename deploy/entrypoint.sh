#!/usr/bin/env bash
# The container's entrypoint: the role is the command.
#   learner [ARGS...]   swarm_learner on $SWARM_RUN_DIR; --resume when a checkpoint is there
#   actor [ARGS...]     swarm_actor, its status in $SWARM_ACTOR_STATUS (for the healthcheck)
#   health learner|actor  the healthcheck: 0 while the learner updates / the actor publishes
#   anything else       run as given (bash, swarm_learner --help, ...)
# Settings (environment): SWARM_RUN (run id and DDS partition, default swarm), SWARM_RUN_DIR
# (default /runs/$SWARM_RUN), SWARM_CONFIG, SWARM_SCENARIO (paths in the image or mounted),
# SWARM_CONFIG_EXTRA (config fields in text format that replace the file's: swarm_learner
# --set), SWARM_STEPS, SWARM_ENVS, SWARM_STALL_S (healthcheck: seconds without progress that
# count as not working), SWARM_LEARNER_HOST (the actors' DDS peer, default learner),
# CYCLONEDDS_URI (default: the compose network configuration in the image).
set -euo pipefail

run=${SWARM_RUN:-swarm}
run_dir=${SWARM_RUN_DIR:-/runs/$run}
actor_status=${SWARM_ACTOR_STATUS:-/tmp/swarm-actor-status.json}
stall=${SWARM_STALL_S:-120}
if [ -z "${CYCLONEDDS_URI:-}" ]; then
  # Without it the programs bind the container's loopback only and find no one.
  export CYCLONEDDS_URI=file:///opt/swarm/cyclonedds/compose.xml
fi

# health_progress NAME VALUE: healthy while VALUE changed in the last $stall seconds. The
# first value seen counts as a change; the state lives in /tmp (the container's own).
health_progress() {
  local state=/tmp/swarm-health-$1 now last_value last_change
  now=$(date +%s)
  if [ -f "$state" ]; then read -r last_value last_change < "$state"; else last_value= last_change=0; fi
  if [ "$2" != "$last_value" ]; then
    echo "$2 $now" > "$state.tmp" && mv "$state.tmp" "$state"
    last_change=$now
  fi
  if [ $((now - last_change)) -gt "$stall" ]; then
    echo "no progress for $((now - last_change)) s ($1 stays at $2)"
    return 1
  fi
}
# fresh FILE: the file was written in the last 10 s (both programs write theirs every second).
fresh() {
  [ -f "$1" ] || { echo "no $1 yet"; return 1; }
  local age=$(( $(date +%s) - $(stat -c %Y "$1") ))
  [ "$age" -le 10 ] || { echo "$1 not written for $age s: the process is stuck or gone"; return 1; }
}
num() { sed -n "s/.*\"$2\": \([-0-9.e+]*\).*/\1/p" "$1" | head -n 1; }

role=${1:-actor}
[ $# -gt 0 ] && shift
case "$role" in
  learner)
    rm -f /tmp/swarm-health-*  # a restarted container starts its progress record afresh
    mkdir -p "$run_dir"
    # SWARM_CONFIG_EXTRA: config fields that replace the file's (swarm_learner --set).
    set_extra=()
    [ -z "${SWARM_CONFIG_EXTRA:-}" ] || set_extra=(--set "$SWARM_CONFIG_EXTRA")
    resume=()
    if compgen -G "$run_dir/ckpt-*.pb" > /dev/null; then
      resume=(--resume)
      echo "swarm-entrypoint: checkpoints in $run_dir: resuming" >&2
    fi
    exec swarm_learner --config "${SWARM_CONFIG:-configs/ppo.pbtxt}" "${set_extra[@]}" \
      --scenario "${SWARM_SCENARIO:-scenarios/exp1a_formation.pbtxt}" \
      --run-dir "$run_dir" --run "$run" --steps "${SWARM_STEPS:-20000000}" "${resume[@]}" "$@"
    ;;
  actor)
    # Cyclone resolves its peer once, at start: an actor that starts while the learner is
    # away (docker's DNS then knows no "learner") waits for the name instead of starting
    # with no peer and never finding the learner.
    learner_host=${SWARM_LEARNER_HOST:-learner}
    waited=0
    until getent hosts "$learner_host" > /dev/null; do
      [ $((waited % 30)) -eq 0 ] && echo "swarm-entrypoint: waiting for $learner_host to resolve" >&2
      sleep 1
      waited=$((waited + 1))
    done
    envs=()
    [ -n "${SWARM_ENVS:-}" ] && envs=(--envs "$SWARM_ENVS")
    rm -f "$actor_status" /tmp/swarm-health-*
    exec swarm_actor --run "$run" --status "$actor_status" "${envs[@]}" "$@"
    ;;
  health)
    case "${1:-}" in
      learner)
        status=$run_dir/status.json
        fresh "$status" || exit 1
        health_progress updates "$(num "$status" updates)" || exit 1
        echo "updates $(num "$status" updates), live actors $(num "$status" live_actors)"
        ;;
      actor)
        fresh "$actor_status" || exit 1
        health_progress fragments "$(num "$actor_status" fragments)" || exit 1
        echo "fragments $(num "$actor_status" fragments), policy v$(num "$actor_status" policy_version)"
        ;;
      *) echo "usage: swarm-entrypoint health learner|actor" >&2; exit 2 ;;
    esac
    ;;
  *) exec "$role" "$@" ;;
esac
