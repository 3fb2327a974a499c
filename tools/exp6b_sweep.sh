#!/usr/bin/env bash
# tools/exp6b_sweep.sh [BUILD_DIR] [OUT_DIR]: Experiment 6b's robustness to the environment,
# with the scripted controller: linear drag 0 to 1 in steps of 0.1 and on to 2 (gravity 9.81), and
# gravity on against off (drag 0.25), 5 seeds each, through swarm_eval --set. Writes
# OUT_DIR/exp6b_sweep.tsv (one row per setting: mean speed, first-surround step and seconds,
# surround fraction, mean z offset, each the mean over the seeds) and, with gnuplot,
# OUT_DIR/exp6b_sweep.png. Defaults: ./build, docs/results.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
out="${2:-$root/docs/results}"
eval_bin="$build/tools/swarm_eval"
[ -x "$eval_bin" ] || { echo "exp6b_sweep: $eval_bin not built (./swarm build)" >&2; exit 1; }
scenario="$root/scenarios/exp6b_environment.pbtxt"
# Seconds per step: the scenario's physics.time_step, else the default 0.02.
dt=$(sed -n 's/.*time_step: *\([0-9.]*\).*/\1/p' "$scenario" | head -n 1)
dt="${dt:-0.02}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"

# stat STAT FIELD FILE: the mean or std over the episodes of FIELD, from eval.json's summary.
stat() {
  grep '"summary"' "$3" | grep -o "\"$2\": {[^}]*}" | sed "s/.*\"$1\": \([^,}]*\).*/\1/"
}
mean() { stat mean "$@"; }
std() { stat std "$@"; }

tsv="$out/exp6b_sweep.tsv"
printf '# setting\tgravity\tlinear_drag\tmean_speed\tspeed_std\tfirst_surround_step\tfirst_surround_s\tfirst_s_std\tsurround\tz_offset\n' > "$tsv"
run() {  # run NAME GRAVITY DRAG
  local dir="$work/$1"
  "$eval_bin" --scenarios "$scenario" --seeds 5 --no-pictures --log-level warn --out "$dir" \
    --set "physics { gravity: $2 linear_drag: $3 }" > /dev/null
  local j="$dir/eval.json" first first_std
  first="$(mean first_surround_step "$j")" first_std="$(std first_surround_step "$j")"
  printf '%s\t%s\t%s\t%.3f\t%.3f\t%.1f\t%.2f\t%.2f\t%.3f\t%.3f\n' "$1" "$2" "$3" \
    "$(mean mean_speed "$j")" "$(std mean_speed "$j")" "$first" \
    "$(awk -v s="$first" -v dt="$dt" 'BEGIN { print s * dt }')" \
    "$(awk -v s="$first_std" -v dt="$dt" 'BEGIN { print s * dt }')" \
    "$(mean surround_fraction "$j")" "$(mean mean_z_offset "$j")" >> "$tsv"
}

start=$(date +%s)
# 0 to 1 in steps of 0.1 with the paper's 0.25 and 0.37; 1.25 to 2 where the thrust left beside
# the weight, sqrt(12^2 - 9.81^2) = 6.9, no longer holds top speed (6) against drag * 6.
for drag in 0 0.1 0.2 0.25 0.3 0.37 0.4 0.5 0.6 0.7 0.8 0.9 1 1.25 1.5 2; do
  run "drag" 9.81 "$drag"
  echo "exp6b_sweep: gravity 9.81, drag $drag done ($(( $(date +%s) - start ))s)" >&2
done
run "gravity_off" 0 0.25
run "gravity_on" 9.81 0.25
column -t "$tsv"

if command -v gnuplot > /dev/null; then
  gnuplot <<EOF
set terminal pngcairo size 1100,420 font ",10"
set output "$out/exp6b_sweep.png"
set multiplot layout 1,2 title "Experiment 6b, scripted controller, gravity 9.81, 5 seeds per drag value"
set xlabel "linear drag (Unity's, per second)"
set grid
set key top right
set ylabel "mean speed |v|"
plot "< grep '^drag' $tsv" using 3:4:5 with yerrorlines lw 2 pt 7 title "mean speed (std over seeds)"
set ylabel "seconds to first surround (80% of the agents)"
plot "< grep '^drag' $tsv" using 3:7:8 with yerrorlines lw 2 pt 7 lc 2 title "time to surround (std over seeds)"
unset multiplot
EOF
  echo "exp6b_sweep: wrote $tsv and $out/exp6b_sweep.png in $(( $(date +%s) - start ))s" >&2
else
  echo "exp6b_sweep: wrote $tsv (no gnuplot: no picture) in $(( $(date +%s) - start ))s" >&2
fi
