# Sourced by the shell tests and bench/soak.
# wait_for SECONDS COMMAND...: polls COMMAND every 0.2 s (WAIT_FOR_POLL) until it succeeds;
# fails once SECONDS times SWARM_TIME_SCALE have passed (a sanitizer build's tests set it:
# their processes run several times slower).
wait_for() {
  local end=$((SECONDS + $1 * ${SWARM_TIME_SCALE:-1})); shift
  until "$@"; do
    [ "$SECONDS" -lt "$end" ] || return 1
    sleep "${WAIT_FOR_POLL:-0.2}"
  done
}
