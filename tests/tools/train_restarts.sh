#!/usr/bin/env bash
# ./swarm train --restarts: N runs over loopback DDS with seeds S..S+N-1, each validated, the
# best score linked as best.pb; and the refusals of options that do not go together.
#   train_restarts.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 src=$2
work=$(mktemp -d /tmp/swarm-restarts-XXXXXX)
trap 'rm -rf "$work"' EXIT
unset CYCLONEDDS_URI
fail() { echo "FAIL: $*"; [ -f "$work/train.log" ] && tail -n 20 "$work/train.log"; exit 1; }
train() { SWARM_NO_BUILD=1 SWARM_BUILD_DIR="$build" "$src/swarm" train "$@"; }
exp1a=$src/scenarios/exp1a_formation.pbtxt

# Bad options and combinations stop before anything runs, with status 2 and a message.
refused() {
  local want=$1; shift
  local rc=0
  train --run-dir "$work/bad" "$@" > "$work/bad.log" 2>&1 || rc=$?
  [ "$rc" -eq 2 ] || fail "'$*' exited $rc, want 2"
  grep -q -- "$want" "$work/bad.log" || fail "'$*' did not say '$want': $(cat "$work/bad.log")"
  [ ! -e "$work/bad" ] || fail "'$*' created its run directory"
}
refused "needs --validate" --restarts 2
refused "count from 1" --restarts 0 --validate "$exp1a"
refused "count from 1" --restarts abc --validate "$exp1a"
refused "does not go with --restarts" --restarts 2 --resume --validate "$exp1a"
refused "--seed must be a number" --restarts 2 --seed x --validate "$exp1a"
refused "--validate-seeds takes" --restarts 2 --validate "$exp1a" --validate-seeds 1-x
refused "no scenario file or folder" --restarts 2 --validate "$work/missing.pbtxt"
refused "choose among --restarts" --validate "$exp1a"

# Validation on two scenarios: exp1a and exp1a with a box in the way (the same observation,
# so the same checkpoint flies both), where drones can touch an obstacle.
{ cat "$exp1a"; echo 'name: "exp1a_box"'; echo 'obstacles { shape: BOX center { x: 20 y: 20 z: 20 } size { x: 12 y: 12 z: 12 } }'; } \
  | sed '0,/^name:/{/^name: "exp1a_formation"/d}' > "$work/exp1a_box.pbtxt"
run=$work/$(basename "$work")  # a unique name: the run ids (DDS partitions) derive from it
train --scenario "$exp1a" --steps 60000 --actors 1 --seed 7 --restarts 2 \
  --validate "$exp1a,$work/exp1a_box.pbtxt" --validate-seeds 1-2 --run-dir "$run" \
  > "$work/train.log" 2>&1 || fail "swarm train exited with an error"

table=$run/restarts.tsv
[ "$(wc -l < "$table")" -eq 3 ] || fail "restarts.tsv has $(wc -l < "$table") lines, want a header and 2"
best="" best_score=""
for k in 1 2; do
  dir=$run/restart-$k
  # The learner trained with the restart's seed (its run directory's config says so).
  grep -qx "seed: $((6 + k))" "$dir/config.pbtxt" || fail "restart $k did not train with seed $((6 + k))"
  json=$dir/validation/eval.json
  [ "$(jq '.scenarios | length' "$json")" -eq 2 ] || fail "restart $k: not validated on both scenarios"
  # The table's figures: the means over both scenarios of the validation file's own.
  read -r s c < <(jq -r '[.scenarios[].controllers.policy.summary
    | [.surround_fraction.mean, .obstacle_collisions_per_agent.mean]]
    | "\(map(.[0]) | add / 2) \(map(.[1]) | add / 2)"' "$json")
  row=$(awk -F'\t' -v k="$k" 'NR > 1 && $1 == k' "$table")
  awk -F'\t' -v s="$s" -v c="$c" '{ d1 = $3 - s; d2 = $4 - c; d3 = $5 - ($3 - $4)
      exit !(d1 * d1 < 1e-10 && d2 * d2 < 1e-10 && d3 * d3 < 1e-10) }' <<< "$row" \
    || fail "restart $k: table row '$row', validation surround $s collisions $c"
  score=$(awk -F'\t' '{ print $5 }' <<< "$row")
  if [ -z "$best_score" ] || awk -v a="$score" -v b="$best_score" 'BEGIN { exit !(a > b) }'; then
    best_score=$score best=$(awk -F'\t' '{ print $6 }' <<< "$row")
  fi
done
[ -L "$run/best.pb" ] || fail "no best.pb link"
[ "$(readlink "$run/best.pb")" = "$best" ] || fail "best.pb -> $(readlink "$run/best.pb"), want $best"
[ -f "$run/best.pb" ] || fail "best.pb does not resolve to a file"
[ -f "$run/eval.json" ] || fail "no eval.json of the best policy"
grep -q "is the best on validation" "$work/train.log" || fail "no line naming the chosen restart"
echo "restarts: best $best; $(awk -F'\t' 'NR > 1 { printf "restart %s (seed %s) score %s; ", $1, $2, $5 }' "$table")"
