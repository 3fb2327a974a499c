#!/usr/bin/env bash
# A learner whose run directory fills up: the checkpoint it cannot write leaves the previous
# one whole, the log says which one is kept, training goes on, a learner killed meanwhile
# resumes from it, and once there is room again checkpoints resume and status.json counts
# the failures. The full file system is a small tmpfs in a mount namespace of this test.
#   full_disk.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 src=$2
if [ "$(id -u)" -ne 0 ] || ! command -v unshare > /dev/null; then
  echo "SKIPPED: needs root and unshare for a private tmpfs"
  exit 0
fi
if [ -z "${SWARM_FULL_DISK_NS:-}" ]; then  # again, in a mount namespace of its own
  SWARM_FULL_DISK_NS=1 exec unshare --mount --propagation private "$0" "$@"
fi
work=$(mktemp -d /tmp/swarm-full-disk-XXXXXX)
pid=
cleanup() {
  [ -n "$pid" ] && kill -9 "$pid" 2> /dev/null || true
  wait 2> /dev/null || true
  umount "$work/disk" 2> /dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$work"/*.log; do echo "--- $f"; tail -n 12 "$f"; done; exit 1; }
source "$src/tests/wait_for.sh"
mkdir "$work/disk"
mount -t tmpfs -o size=16m tmpfs "$work/disk"
run=$work/disk/run
newest() { ls "$run"/ckpt-*.pb 2> /dev/null | tail -n 1; }
newer_than() { [ -n "$(newest)" ] && [ "$(newest)" != "$1" ]; }
learner() {  # learner LOG [ARGS...]: in-process actors, a checkpoint every 2 updates
  local log=$1; shift
  "$build/tools/swarm_learner" --config "$src/configs/ppo.pbtxt" \
    --scenario "$src/scenarios/exp1a_formation.pbtxt" --run-dir "$run" --local-actors 1 \
    --steps 100000000 --set 'envs_per_actor: 1' --set 'checkpoint_every: 2' "$@" \
    > "$work/$log" 2>&1 &
  pid=$!
}

learner first.log
wait_for 120 newer_than "" || fail "no checkpoint"
# Fill the disk: the next checkpoint cannot be written.
dd if=/dev/zero of="$work/disk/fill" bs=64k 2> /dev/null || true
kept=$(newest)
bytes=$(stat -c %s "$kept")
wait_for 60 grep -q "checkpoint of update .* not written: .*No space left on device; the previous one is kept: $kept" "$work/first.log" ||
  fail "no error naming the kept checkpoint $kept"
grep -m 1 "not written" "$work/first.log"
kill -0 "$pid" || fail "the learner stopped on a full disk"
[ "$(newest)" = "$kept" ] && [ "$(stat -c %s "$kept")" -eq "$bytes" ] || fail "$kept changed"
ls "$run"/*.tmp 2> /dev/null && fail "a partial checkpoint was left behind"
# Killed while the disk is full, it resumes from the kept checkpoint and goes on.
kill -9 "$pid"; wait "$pid" 2> /dev/null || true
learner second.log --resume
wait_for 60 grep -q "resumed from $kept" "$work/second.log" || fail "no resume from $kept"
wait_for 60 grep -q "not written: .*the previous one is kept: $kept" "$work/second.log" ||
  fail "the resumed learner did not try a checkpoint"
# Room again: checkpoints go on, and status.json counts what failed.
rm "$work/disk/fill"
wait_for 60 newer_than "$kept" || fail "no checkpoint once there is room"
wait_for 10 grep -q '"checkpoint_failures": [1-9]' "$run/status.json" || fail "status: $(cat "$run/status.json")"
grep -q "status.json is written again" "$work/second.log" || fail "no word that status.json is written again"
kill -INT "$pid"
wait "$pid" || fail "the learner exited with an error on SIGINT"
pid=
echo "kept $(basename "$kept") ($bytes bytes) on the full disk; now $(newest | xargs basename); $(grep -o '"checkpoint_failures": [0-9]*' "$run/status.json")"
