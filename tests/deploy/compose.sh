#!/usr/bin/env bash
# The containers of deploy/ for real: builds the images (deploy/build-images.sh, cached), then
#   compose up -d --scale actor=4    the learner completes K updates on fragments from 4 actors
#   docker kill of one actor         the learner reports it gone and keeps updating
#   kill -9 of one actor's process   the restart policy brings it back, a new incarnation
#   compose restart learner          it resumes from the checkpoint on the volume; the running
#                                    actors carry on with it
#   network disconnect for 20 s      that actor is gone and unhealthy, and contributes again
#                                    after `docker network connect`
#   compose down -v                  nothing of the project is left
#   --secure, 2 actors               they train over DDS Security; a container without an
#                                    identity on the network gets nothing
#   compose.sh SOURCE_DIR
# Skips (exit 77, with a loud line) when no Docker daemon answers or no compose is installed.
set -euo pipefail
src=$(cd "$1" && pwd)
started=$SECONDS

skip() {
  echo "****************************************************************"
  echo "*** SKIPPED (Deploy.compose): $*"
  echo "*** the container deployment was NOT tested"
  echo "****************************************************************"
  exit 77
}
docker info > /dev/null 2>&1 || skip "no Docker daemon answers 'docker info'"
if docker compose version > /dev/null 2>&1; then
  compose_cmd=(docker compose)
elif command -v docker-compose > /dev/null && docker-compose version > /dev/null 2>&1; then
  compose_cmd=(docker-compose)
else
  skip "Docker answers, but neither 'docker compose' nor 'docker-compose' is installed"
fi

project="swarmtest$$"
octet=$(( $$ % 200 + 20 ))
export SWARM_SUBNET="10.232.$octet.0/24" SWARM_ACTOR_RANGE="10.232.$octet.128/25"
export SWARM_LEARNER_IP="10.232.$octet.2" SWARM_RUN=deploytest SWARM_STEPS=1000000000
export SWARM_STALL_S=5 SWARM_CONFIG_EXTRA=$'envs_per_actor: 1\ncheckpoint_every: 5'
run_dir=/runs/$SWARM_RUN
compose() { "${compose_cmd[@]}" -p "$project" -f "$src/deploy/docker-compose.yml" "$@"; }
certs=$(mktemp -d /tmp/swarm-deploy-certs-XXXXXX)
cleanup() {
  docker rm -f "$project-plain" > /dev/null 2>&1 || true
  compose down -v -t 5 > /dev/null 2>&1 || true
  rm -rf "$certs"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP  # through the EXIT trap: ctest's timeout, ^C

fail() {
  echo "FAIL (Deploy.compose): $*"
  compose ps 2>&1 || true
  compose logs --tail 15 2>&1 | tail -n 60 || true
  exit 1
}
WAIT_FOR_POLL=0.5
source "$src/tests/wait_for.sh"
learner_id() { compose ps -q learner; }
status() { docker exec "$(learner_id)" cat "$run_dir/status.json" 2>/dev/null || true; }
# num NAME [JSON]: a number from the learner's status.json (or from JSON).
num() {
  local s=${2-$(status)} v
  v=$(sed -n "s/.*\"$1\": \([-0-9.e+]*\).*/\1/p" <<< "$s" | head -n 1)
  echo "${v:-0}"
}
at_least() { [ "$(num "$1")" -ge "$2" ]; }
equals() { [ "$(num "$1")" -eq "$2" ]; }
learner_log() { docker logs "$(learner_id)" 2>&1; }
log_count() { learner_log | grep -c -- "$1" || true; }
log_more() { [ "$(log_count "$1")" -gt "$2" ]; }
actor_status() { docker exec "$1" cat /tmp/swarm-actor-status.json 2>/dev/null || true; }
health() { docker inspect -f '{{.State.Health.Status}}' "$1"; }
healthy() { [ "$(health "$1")" = healthy ]; }
step() { echo "[$(printf '%4d' $((SECONDS - started))) s] $*"; }

# 1. Images: the base is made only when missing, the layers come from Docker's cache.
t=$SECONDS
"$src/deploy/build-images.sh" > /tmp/swarm-build-images-$$.log 2>&1 \
  || { tail -n 30 /tmp/swarm-build-images-$$.log; rm -f /tmp/swarm-build-images-$$.log; fail "build-images failed"; }
grep "^build-images:" /tmp/swarm-build-images-$$.log | sed 's/^/    /'
rm -f /tmp/swarm-build-images-$$.log
size() { docker image inspect -f '{{.Size}}' "$1" | awk '{printf "%.0f MB", $1 / 1e6}'; }
step "images in $((SECONDS - t)) s: swarm:latest $(size swarm:latest), debian:bookworm-slim $(size debian:bookworm-slim); ${compose_cmd[*]}"

# 2. Four actors: K updates with fragments from 4 incarnations; healthy learner and actors.
K=20
volumes_before=$(docker volume ls -q | sort)
t=$SECONDS
compose up -d --scale actor=4 > /dev/null 2>&1 || fail "compose up failed: $(compose up -d --scale actor=4 2>&1 | tail -n 3)"
wait_for 180 at_least updates $K || fail "no $K updates within 180 s ($(num updates))"
wait_for 60 equals incarnations 4 || fail "fragments from $(num incarnations) incarnations, want 4"
wait_for 60 at_least live_actors 4 || fail "live actors $(num live_actors), want 4"
step "up --scale actor=4: $(num updates) updates from 4 incarnations in $((SECONDS - t)) s" \
     "(network MTU $(docker exec "$(learner_id)" cat /sys/class/net/eth0/mtu))"
mapfile -t actors < <(compose ps -q actor)
[ "${#actors[@]}" -eq 4 ] || fail "${#actors[@]} actor containers, want 4"
wait_for 60 healthy "$(learner_id)" || fail "learner $(health "$(learner_id)")"
for a in "${actors[@]}"; do wait_for 60 healthy "$a" || fail "actor ${a:0:12} $(health "$a")"; done
step "healthchecks: learner and 4 actors healthy"

# 3. docker kill of one actor (what `compose kill` does to each container of a service):
# the learner reports it gone and keeps updating; Docker leaves a killed container down.
victim=${actors[3]}
gone=$(log_count " gone ")
u=$(num updates)
docker kill "$victim" > /dev/null
wait_for 20 log_more " gone " "$gone" || fail "the learner did not report the killed actor gone"
wait_for 60 at_least updates $((u + 10)) || fail "no updates after the kill"
wait_for 20 equals live_actors 3 || fail "live actors $(num live_actors), want 3"
[ "$(docker inspect -f '{{.State.Running}}' "$victim")" = false ] || fail "the killed actor runs again"
step "docker kill of actor ${victim:0:12}: gone, $(($(num updates) - u)) updates since, 3 live"

# 4. A crash (kill -9 of the process, not through Docker): restart: unless-stopped brings the
# container back; the new incarnation contributes.
crash=${actors[2]}
pid=$(docker inspect -f '{{.State.Pid}}' "$crash")
if kill -9 "$pid" 2> /dev/null; then
  wait_for 60 equals incarnations 5 || fail "the restarted actor did not contribute ($(num incarnations) incarnations)"
  wait_for 20 equals live_actors 3 || fail "live actors $(num live_actors), want 3"
  step "kill -9 of actor ${crash:0:12}'s process: restarted $(docker inspect -f '{{.RestartCount}}' "$crash") time(s), a new incarnation contributes"
else
  step "kill -9 of an actor's process: not possible from here (remote daemon?), not tested"
fi

# 5. compose restart learner: it resumes from the newest checkpoint on the volume, and the
# actors that keep running (the same containers, not restarted) come back to it.
declare -A started_at
for a in "${actors[@]:0:3}"; do started_at[$a]=$(docker inspect -f '{{.State.StartedAt}}' "$a"); done
resumed=$(log_count "resumed from")
t=$SECONDS
compose restart -t 30 learner > /dev/null 2>&1 || fail "compose restart learner failed"
restart_s=$((SECONDS - t))
wait_for 60 log_more "resumed from" "$resumed" || fail "the restarted learner did not resume"
line=$(learner_log | grep "resumed from" | tail -n 1)
n=$(sed -n 's/.*update \([0-9]*\)$/\1/p' <<< "$line")
wait_for 60 at_least updates $((n + 10)) || fail "no updates after the resume ($(num updates))"
wait_for 60 equals incarnations 3 || fail "$(num incarnations) actors came back to the new learner, want 3"
for a in "${actors[@]:0:3}"; do
  [ "$(docker inspect -f '{{.State.StartedAt}}' "$a")" = "${started_at[$a]}" ] || fail "actor ${a:0:12} was restarted"
done
step "compose restart learner (${restart_s} s): ${line##*] }; now $(num updates) updates from the same 3 actor containers"

# 6. One actor off the network for 20 s: the learner reports it gone, its healthcheck fails;
# reattached with its address, it contributes again.
net=$(docker network ls -q --filter "label=com.docker.compose.project=$project")
cut=${actors[0]}
ip=$(docker inspect -f "{{range .NetworkSettings.Networks}}{{.IPAddress}}{{end}}" "$cut")
inc=$(sed -n 's/.*"incarnation": "\([0-9a-f]*\)".*/\1/p' <<< "$(actor_status "$cut")")
[ -n "$inc" ] || fail "no incarnation in the status of actor ${cut:0:12}"
joined=$(log_count "actor $inc joined") gone=$(log_count "actor $inc gone")
docker network disconnect "$net" "$cut"
t=$SECONDS
wait_for 15 log_more "actor $inc gone" "$gone" || fail "the learner did not report the disconnected actor gone"
gone_s=$((SECONDS - t))
# Its healthcheck (SWARM_STALL_S=5 here) fails once its fragments stop.
wait_for 19 eval '! docker exec "$cut" swarm-entrypoint health actor > /dev/null 2>&1' \
  || fail "the cut-off actor's healthcheck passes: $(docker exec "$cut" swarm-entrypoint health actor 2>&1)"
unhealthy_s=$((SECONDS - t))
health_out=$(docker exec "$cut" swarm-entrypoint health actor 2>&1 || true)
u=$(num updates)
while [ $((SECONDS - t)) -lt 20 ]; do sleep 0.5; done
live_cut=$(num live_actors)
frags=$(num fragments "$(actor_status "$cut")")
docker network connect --ip "$ip" "$net" "$cut"
t=$SECONDS
wait_for 60 log_more "actor $inc joined" "$joined" || fail "the reattached actor did not join again"
rejoin_s=$((SECONDS - t))
wait_for 60 eval '[ "$(num fragments "$(actor_status "$cut")")" -ge $((frags + 3)) ]' \
  || fail "the reattached actor publishes no fragments"
wait_for 20 equals live_actors 3 || fail "live actors $(num live_actors), want 3"
docker exec "$cut" swarm-entrypoint health actor > /dev/null || fail "the reattached actor's healthcheck fails"
step "actor $inc ($ip) disconnected 20 s: gone after $gone_s s (live actors $live_cut), healthcheck failing after $unhealthy_s s ('$health_out');" \
     "reconnected: joined after $rejoin_s s, fragments $frags -> $(num fragments "$(actor_status "$cut")"), learner at $(num updates) updates (was $u)"

# 7. compose down -v: no container, network or volume of the project is left.
compose down -v -t 30 > /dev/null 2>&1 || fail "compose down -v failed"
filter="label=com.docker.compose.project=$project"
left="$(docker ps -aq --filter "$filter")$(docker network ls -q --filter "$filter")$(docker volume ls -q --filter "$filter")"
[ -z "$left" ] || fail "left after down -v: $left"
new_volumes=$(comm -13 <(echo "$volumes_before") <(docker volume ls -q | sort))
[ -z "$new_volumes" ] || fail "volumes left after down -v: $new_volumes"
step "compose down -v: no container, network or volume left"

# 8. --secure (docker-compose.secure.yml): ./swarm certs' identities mounted read-only; two
# actors train over DDS Security, and a container without an identity on the same network
# never gets the run.
SWARM_CERTS=$certs/ids
export SWARM_CERTS
bash "$src/tools/certs.sh" "$SWARM_CERTS" > /dev/null || fail "tools/certs.sh failed"
secure=(-f "$src/deploy/docker-compose.yml" -f "$src/deploy/docker-compose.secure.yml")
t=$SECONDS
"${compose_cmd[@]}" -p "$project" "${secure[@]}" up -d --scale actor=2 > /dev/null 2>&1 \
  || fail "secure compose up failed: $("${compose_cmd[@]}" -p "$project" "${secure[@]}" up -d --scale actor=2 2>&1 | tail -n 3)"
wait_for 180 at_least updates 10 || fail "secure: no 10 updates within 180 s ($(num updates))"
wait_for 60 equals incarnations 2 || fail "secure: fragments from $(num incarnations) incarnations, want 2"
grep -q "DDS Security from /run/secrets/swarm" <<< "$(learner_log)" || fail "secure: the learner did not use its identity"
step "secure up --scale actor=2: $(num updates) updates from 2 incarnations in $((SECONDS - t)) s"
docker run -d --name "$project-plain" --network "${project}_swarm" -e SWARM_RUN="$SWARM_RUN" \
  "${SWARM_IMAGE:-swarm:latest}" actor > /dev/null || fail "cannot start a container without an identity"
sleep 15
plain_log=$(docker logs "$project-plain" 2>&1)
docker rm -f "$project-plain" > /dev/null 2>&1 || true
grep -q "waiting for run" <<< "$plain_log" || fail "the container without an identity did not start: $plain_log"
! grep -q "weights v" <<< "$plain_log" || fail "a container without an identity got the weights"
equals incarnations 2 || fail "secure: fragments from $(num incarnations) incarnations after the plain container, want 2"
step "a container without an identity, 15 s on the network: no RunSpec, no weights; the learner still sees 2 incarnations"
compose down -v -t 30 > /dev/null 2>&1 || fail "compose down -v failed"
echo "PASS (Deploy.compose) in $((SECONDS - started)) s"
