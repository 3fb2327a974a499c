#!/usr/bin/env bash
# Integration tests with real processes: swarm_learner and swarm_actor over loopback DDS (or
# in network namespaces this script creates), one case per call:
#   integration.sh CASE BUILD_DIR SOURCE_DIR
# CASE: train kill_actor late_actor kill_learner bad_input hostile_weights secure partitions netns
# Each case runs in its own DDS partition (run id) and temp directory, and kills what it
# started on exit.
set -euo pipefail
case_=$1 build=$2 src=$3
bin=$build/tools
work=$(mktemp -d /tmp/swarm-dds-XXXXXX)
run="it-$case_-$$"
pids=()
namespaces=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  for ns in "${namespaces[@]}"; do ip netns del "$ns" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
unset CYCLONEDDS_URI SWARM_SECURITY  # the cases choose; `secure` gives identities itself

fail() {
  echo "FAIL ($case_): $*"; sleep 1
  for f in "$work"/*.log; do [ -f "$f" ] && { echo "--- $f"; tail -n 15 "$f"; }; done
  exit 1
}
# field DIR NAME: a number from DIR/status.json (rejection reasons included), empty if none.
field() { sed -n "s/.*\"$2\": \([-0-9.e+]*\).*/\1/p" "$1/status.json" 2>/dev/null | head -n 1; }
num() { local v; v=$(field "$1" "$2"); echo "${v:-0}"; }
source "$src/tests/wait_for.sh"
at_least() { [ "$(num "$1" "$2")" -ge "$3" ] 2>/dev/null; }
equals() { [ "$(num "$1" "$2")" -eq "$3" ] 2>/dev/null; }

# The Table 5 PPO config, one world per actor, a checkpoint every 5 updates.
{ cat "$src/configs/ppo.pbtxt"; echo "envs_per_actor: 1"; echo "checkpoint_every: 5"; } \
  > "$work/config.pbtxt"
scenario="$src/scenarios/exp1a_formation.pbtxt"

# learner DIR [ARGS...]: a learner in the background writing DIR and DIR.log.
learner() {
  local dir=$1; shift
  "${prefix[@]}" "$bin/swarm_learner" --config "$work/config.pbtxt" --scenario "$scenario" \
    --run-dir "$dir" --run "${learner_run:-$run}" "$@" > "$dir.log" 2>&1 &
  learner_pid=$!
  pids+=("$learner_pid")
}
# actor NAME [ARGS...]: an actor in the background logging to $work/NAME.log.
actor() {
  local name=$1; shift
  "${prefix[@]}" "$bin/swarm_actor" --run "${actor_run:-$run}" "$@" > "$work/$name.log" 2>&1 &
  actor_pid=$!
  pids+=("$actor_pid")
}
prefix=(env)

case "$case_" in
train)
  # A learner and 3 actors train exp1a: fragments from 3 incarnations, MCR rising.
  learner "$work/run" --steps 1500000
  for i in 1 2 3; do actor "a$i"; done
  wait "$learner_pid" || fail "learner exited with an error"
  [ "$(num "$work/run" incarnations)" -eq 3 ] || fail "fragments from $(num "$work/run" incarnations) incarnations, want 3"
  updates=$(num "$work/run" updates)
  [ "$updates" -ge 100 ] || fail "only $updates updates"
  # MCR: the first value after episodes ended against the mean of the last five.
  read -r first last < <(awk -F, 'NR > 1 && $2 != "nan" { v[n++] = $2 }
    END { s = 0; for (i = n - 5; i < n; ++i) s += v[i]; print v[0], s / 5 }' "$work/run/metrics.csv")
  echo "updates $updates, incarnations 3, MCR $first -> $last"
  # Outside the sanitizers both run on jemalloc (common/allocator.h).
  if grep -q '^SWARM_SANITIZE:STRING=OFF' "$build/CMakeCache.txt" &&
    grep -q '^SWARM_FUZZ:BOOL=OFF' "$build/CMakeCache.txt"; then
    for log in "$work/run.log" "$work/a1.log"; do
      grep -q "malloc: jemalloc)" "$log" || fail "$(basename "$log"): not on jemalloc: $(grep -o "malloc: [a-z]*" "$log")"
    done
  fi
  awk -v a="$first" -v b="$last" 'BEGIN { exit !(b > a + 20) }' || fail "MCR did not rise: $first -> $last"
  ;;
kill_actor)
  # kill -9 of one actor: the learner keeps updating and reports it gone; a new actor joins
  # and contributes.
  learner "$work/run" --steps 100000000
  actor a1; victim=$actor_pid
  actor a2
  wait_for 60 at_least "$work/run" updates 5 || fail "no updates"
  wait_for 20 at_least "$work/run" live_actors 2 || fail "the learner never saw both actors"
  kill -9 "$victim"
  wait_for 15 grep -q "gone" "$work/run.log" || fail "the learner did not report the actor gone"
  u=$(num "$work/run" updates)
  wait_for 30 at_least "$work/run" updates $((u + 5)) || fail "no updates after the kill"
  actor a3
  wait_for 30 at_least "$work/run" incarnations 3 || fail "the new actor did not contribute"
  wait_for 10 at_least "$work/run" live_actors 2 || fail "live actors $(num "$work/run" live_actors), want 2"
  kill -INT "$learner_pid"
  wait "$learner_pid" || fail "learner did not stop cleanly on SIGINT"
  echo "gone reported; $(num "$work/run" updates) updates; 3 incarnations"
  ;;
late_actor)
  # An actor that starts late gets the current weights within 1 s.
  learner "$work/run" --steps 100000000
  actor a1
  wait_for 60 at_least "$work/run" updates 10 || fail "no updates"
  before=$(num "$work/run" version)
  actor a2
  wait_for 10 grep -q "\[info\] weights v" "$work/a2.log" || fail "the late actor got no weights"
  line=$(grep "\[info\] weights v" "$work/a2.log")
  got=$(sed -n 's/.*weights v\([0-9]*\) after.*/\1/p' <<< "$line")
  ms=$(sed -n 's/.*after \([0-9]*\) ms.*/\1/p' <<< "$line")
  echo "late actor: weights v$got (learner was at v$before) after $ms ms from its start"
  [ "$got" -ge "$before" ] || fail "stale weights v$got, learner at v$before"
  [ "$ms" -le $((1000 * ${SWARM_TIME_SCALE:-1})) ] || fail "weights after $ms ms"
  ;;
kill_learner)
  # kill -9 of the learner, then --resume: it goes on from the last checkpoint, and the
  # running actors pick up its weights without a restart.
  learner "$work/run" --steps 100000000
  actor a1; a1=$actor_pid
  actor a2; a2=$actor_pid
  wait_for 90 at_least "$work/run" updates 12 || fail "no updates"
  kill -9 "$learner_pid"
  ckpt=$(ls "$work/run"/ckpt-*.pb | tail -n 1)
  n=$(basename "$ckpt" .pb); n=$((10#${n#ckpt-}))
  mv "$work/run.log" "$work/run-first.log"
  learner "$work/run" --steps 100000000 --resume
  wait_for 30 grep -q "resumed from" "$work/run.log" || fail "no resume"
  line=$(grep "resumed from" "$work/run.log")
  echo "$line"
  grep -q "update $n\$" <<< "$line" || fail "resumed elsewhere than checkpoint $n"
  wait_for 60 at_least "$work/run" updates $((n + 5)) || fail "no updates after the resume"
  kill -0 "$a1" && kill -0 "$a2" || fail "an actor died"
  # Each actor follows the new learner when it sees the old one gone, not at the same instant.
  wait_for 20 equals "$work/run" incarnations 2 || fail "the running actors did not come back"
  echo "resumed at update $n; now $(num "$work/run" updates) updates from the same 2 actors"
  # Ctrl-C: the learner writes a checkpoint of its current version, and the resumed one
  # publishes that same version again; the actors, which by then wait for the next version,
  # must take it for a new learner's weights.
  kill -INT "$learner_pid"
  wait "$learner_pid" || fail "the learner exited with an error on SIGINT"
  ckpt=$(ls "$work/run"/ckpt-*.pb | tail -n 1)
  n=$(basename "$ckpt" .pb); n=$((10#${n#ckpt-}))
  mv "$work/run.log" "$work/run-second.log"
  learner "$work/run" --steps 100000000 --resume
  wait_for 30 grep -q "resumed from" "$work/run.log" || fail "no resume after SIGINT"
  wait_for 60 at_least "$work/run" updates $((n + 5)) || fail "no updates after SIGINT and resume"
  kill -0 "$a1" && kill -0 "$a2" || fail "an actor died"
  # Each actor follows the new learner when it sees the old one gone, not at the same instant.
  wait_for 20 equals "$work/run" incarnations 2 || fail "the running actors did not come back"
  echo "stopped with SIGINT at update $n, resumed: now $(num "$work/run" updates) updates"
  ;;
bad_input)
  # A hostile publisher on the run's partition: every bad sample counted and dropped, the
  # weights finite, training going on.
  learner "$work/run" --steps 100000000
  actor a1
  wait_for 60 at_least "$work/run" updates 3 || fail "no updates"
  declare -A before
  # One sample of each kind, each counted under its own reason: NaN, short obs, a foreign
  # run id, a stale version, 64 x the steps, an action of 1e9.
  reasons="non-finite obs-length run-id policy-lag step-count action-range"
  for why in $reasons; do before[$why]=$(num "$work/run" "$why"); done
  "$build/tests/dds/bad_publisher" "$run" 16 > "$work/bad.log" 2>&1 || fail "bad_publisher failed"
  u=$(num "$work/run" updates)
  wait_for 20 at_least "$work/run" updates $((u + 3)) || fail "training stopped"
  for why in $reasons; do
    want=$((before[$why] + 1))
    [ "$(num "$work/run" "$why")" -ge "$want" ] || fail "$why: $(num "$work/run" "$why") counted, want $want"
  done
  # Each bad kind is also a warning in the learner's log, naming its reason.
  for why in non-finite obs-length step-count action-range; do
    grep -q "\[warning\] rejected a fragment .*: $why" "$work/run.log" || fail "no warning for $why"
  done
  grep -q '"weights_finite": true' "$work/run/status.json" || fail "weights not finite"
  sed -n 's/.*"rejected": \(.*\)}/\1/p' "$work/run/status.json"
  ;;
hostile_weights)
  # Without security: a participant that is not the learner publishes NaN weights with the
  # run's id, the learner's weight count and a version 1000 above the learner's, ten times a
  # second for 5 s, then weights of the wrong size, plausible finite weights, a RunSpec of
  # another learner and one with a negative arena size. The actors act on none of it (their status counts each refusal),
  # the learner rejects no fragment as non-finite, and training goes on.
  learner "$work/run" --steps 100000000
  mkdir -p "$work/a1" "$work/a2"
  actor a1 --status "$work/a1/status.json"
  actor a2 --status "$work/a2/status.json"
  wait_for 60 at_least "$work/run" updates 5 || fail "no updates"
  nonfinite=$(num "$work/run" non-finite)
  "$build/tests/dds/bad_publisher" "$run" weights > "$work/bad.log" 2>&1 || fail "bad_publisher failed"
  u=$(num "$work/run" updates)
  wait_for 30 at_least "$work/run" updates $((u + 5)) || fail "training stopped"
  sleep $((2 * ${SWARM_TIME_SCALE:-1}))  # a heartbeat's status file after the last refusal
  [ "$(num "$work/run" non-finite)" -eq "$nonfinite" ] || fail "the learner rejected $(( $(num "$work/run" non-finite) - nonfinite )) fragments as non-finite"
  # The hostile's lowest version: the learner's latest when it started, + 1000.
  hostile=$(sed -n 's/.*sent NaN weights v\([0-9]*\).*/\1/p' "$work/bad.log" | head -n 1)
  [ -n "$hostile" ] || fail "bad_publisher sent no NaN weights"
  for a in a1 a2; do
    v=$(num "$work/$a" policy_version)
    [ "$v" -lt "$hostile" ] || fail "$a acts on v$v, a hostile version (from v$hostile)"
    for why in non-finite weights-size not-learner foreign-runspec runspec-invalid; do
      [ "$(num "$work/$a" "$why")" -ge 1 ] || fail "$a counted no $why refusal: $(cat "$work/$a/status.json")"
    done
    grep -q "\[warning\] refused weights v.*: non-finite" "$work/$a.log" || fail "$a did not warn of the NaN weights"
    echo "$a: policy v$v (the hostile's from v$hostile); $(sed -n 's/.*"refused": \({.*}\)}/\1/p' "$work/$a/status.json")"
  done
  echo "learner: non-finite fragments $nonfinite before and after; $(num "$work/run" updates) updates"
  ;;
secure)
  # DDS Security (./swarm certs): a learner and two actors with their identities train;
  # a participant without an identity reads nothing and injects nothing; one with the
  # actor identity cannot publish weights or a RunSpec. Nothing of theirs is counted
  # anywhere, and the MCR rises as in the plain run.
  bash "$src/tools/certs.sh" "$work/certs" > "$work/certs.log" 2>&1 || fail "certs failed"
  learner "$work/run" --steps 100000000 --security "$work/certs/learner"
  mkdir -p "$work/a1" "$work/a2"
  actor a1 --status "$work/a1/status.json" --security "$work/certs/actor"
  SWARM_SECURITY="$work/certs/actor" actor a2 --status "$work/a2/status.json"
  wait_for 60 at_least "$work/run" updates 5 || fail "no updates"
  grep -q "DDS Security from $work/certs/learner" "$work/run.log" || fail "the learner did not say it is secure"
  # The learner's rejections but policy lag, which normal training has too.
  rejected() { sed -n 's/.*"rejected": \({[^}]*}\).*/\1/p' "$work/run/status.json" |
    sed 's/"policy-lag": [0-9]*,\{0,1\} \{0,1\}//'; }
  before=$(rejected)
  # No identity: no RunSpec (it cannot read), and what it writes blind reaches nobody.
  if "$build/tests/dds/bad_publisher" "$run" weights > "$work/plain.log" 2>&1; then
    fail "a participant without an identity read the run"; fi
  grep -q "no RunSpec or no weights" "$work/plain.log" || fail "plain: $(tail -n 3 "$work/plain.log")"
  "$build/tests/dds/bad_publisher" "$run" weights --blind > "$work/blind-w.log" 2>&1 || fail "blind weights: $(tail -n 3 "$work/blind-w.log")"
  if "$build/tests/dds/bad_publisher" "$run" 16 --blind > "$work/blind-t.log" 2>&1; then
    fail "a participant without an identity found the learner's trajectory reader"; fi
  grep -q "no learner on run" "$work/blind-t.log" || fail "blind trajectories: $(tail -n 3 "$work/blind-t.log")"
  # The actor identity: it reads the run, but may write neither topic.
  status=0
  SWARM_SECURITY="$work/certs/actor" "$build/tests/dds/bad_publisher" "$run" weights > "$work/as-actor.log" 2>&1 || status=$?
  [ "$status" -eq 3 ] || fail "with the actor identity: status $status, want 3: $(tail -n 3 "$work/as-actor.log")"
  for topic in swarm_PolicyWeights swarm_RunSpec; do
    grep -q "cannot write $topic: .*Not Allowed By Security" "$work/as-actor.log" || fail "the actor identity could write $topic"
  done
  u=$(num "$work/run" updates)
  wait_for 30 at_least "$work/run" updates $((u + 5)) || fail "training stopped"
  sleep $((2 * ${SWARM_TIME_SCALE:-1}))
  [ "$(rejected)" = "$before" ] || fail "the learner counted rejections: $before -> $(rejected)"
  [ "$(num "$work/run" incarnations)" -eq 2 ] || fail "fragments from $(num "$work/run" incarnations) incarnations, want 2"
  for a in a1 a2; do
    grep -q '"refused": {}' "$work/$a/status.json" || fail "$a refused something: $(cat "$work/$a/status.json")"
  done
  kill -INT "$learner_pid"
  wait "$learner_pid" || fail "the learner did not stop cleanly"
  read -r first last < <(awk -F, 'NR > 1 && $2 != "nan" { v[n++] = $2 }
    END { s = 0; for (i = n - 5; i < n; ++i) s += v[i]; print v[0], s / 5 }' "$work/run/metrics.csv")
  awk -v a="$first" -v b="$last" 'BEGIN { exit !(b > a + 20) }' || fail "MCR did not rise: $first -> $last"
  echo "secure: $(num "$work/run" updates) updates from 2 actors, MCR $first -> $last; rejected $before before and after; actors refused nothing"
  ;;
partitions)
  # Two runs on one domain, different partitions: neither sees the other's data.
  learner_run="$run-a" learner "$work/a"
  learner_run="$run-b" learner "$work/b"
  actor_run="$run-a" actor a1
  wait_for 60 at_least "$work/a" updates 5 || fail "run a did not train"
  sleep 2
  [ "$(num "$work/b" updates)" -eq 0 ] || fail "run b updated on run a's data"
  [ "$(num "$work/b" incarnations)" -eq 0 ] || fail "run b got fragments"
  [ "$(num "$work/b" live_actors)" -eq 0 ] || fail "run b sees run a's actor"
  [ "$(num "$work/a" live_actors)" -eq 1 ] || fail "run a sees $(num "$work/a" live_actors) actors"
  echo "run a: $(num "$work/a" updates) updates; run b: 0 updates, 0 actors"
  ;;
netns)
  # Learner and actor in two network namespaces joined by a bridge in a third, unicast
  # peers from an XML configuration, multicast off.
  if [ "$(id -u)" -ne 0 ] || ! command -v ip > /dev/null; then
    echo "SKIPPED ($case_): needs root and iproute2 for network namespaces"
    exit 0
  fi
  tag=$$
  for ns in swl$tag swa$tag swb$tag; do ip netns add "$ns"; namespaces+=("$ns"); done
  ip -n swb$tag link add br0 type bridge
  ip -n swb$tag link set br0 up
  for side in l a; do
    ip link add v$side$tag type veth peer name b$side$tag
    ip link set v$side$tag netns sw$side$tag
    ip link set b$side$tag netns swb$tag
    ip -n swb$tag link set b$side$tag master br0 up
    ip -n sw$side$tag link set lo up
  done
  ip -n swl$tag addr add 10.231.7.1/24 dev vl$tag && ip -n swl$tag link set vl$tag up
  ip -n swa$tag addr add 10.231.7.2/24 dev va$tag && ip -n swa$tag link set va$tag up
  xml() {  # xml INTERFACE PEERS...
    echo "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"$1\"/></Interfaces>"
    echo "<AllowMulticast>false</AllowMulticast><MaxMessageSize>65500B</MaxMessageSize><FragmentSize>65000B</FragmentSize></General>"
    echo "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>50</MaxAutoParticipantIndex><Peers>"
    shift
    for p in "$@"; do echo "<Peer address=\"$p\"/>"; done
    echo "</Peers></Discovery></Domain></CycloneDDS>"
  }
  xml vl$tag > "$work/learner.xml"
  xml va$tag 10.231.7.1 > "$work/actor.xml"
  prefix=(ip netns exec swl$tag env CYCLONEDDS_URI="file://$work/learner.xml")
  learner "$work/run" --steps 100000000
  prefix=(ip netns exec swa$tag env CYCLONEDDS_URI="file://$work/actor.xml")
  actor a1
  wait_for 90 at_least "$work/run" updates 5 || fail "no training across the namespaces"
  [ "$(num "$work/run" incarnations)" -eq 1 ] || fail "no fragments across the bridge"
  echo "across namespaces: $(num "$work/run" updates) updates from the actor at 10.231.7.2"
  ;;
*)
  echo "unknown case $case_" >&2
  exit 2
  ;;
esac
echo "PASS ($case_)"
