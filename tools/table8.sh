#!/usr/bin/env bash
# tools/table8.sh [options]: the paper's Table 8 and Fig. 17. Trains PPO (2 x 64), TPPO
# (2 x 128), C-PPO (3 x 128 + LSTM), SAC (2 x 256) and C-SAC (2 x 128 + LSTM), the paper's
# layer counts and widths with Tables 5 and 6's hyperparameters and the experiments' raw
# observations, on one scenario with the same agent-step budget and several training seeds
# each, every run through `./swarm train` (a learner and actor processes on loopback DDS);
# then flies each run's last checkpoint with swarm_eval (deterministic actions, 5 evaluation
# seeds).
#
#   --steps N        agent-steps per run (default 1000000)
#   --seeds "S..."   training seeds, the learner's --seed (default "1 2 3"; the actors
#                    draw their own, so runs over DDS are not bit-reproducible)
#   --algos "A..."   any of ppo tppo cppo sac csac (default: all five)
#   --scenario FILE  default scenarios/exp1b_obstacles.pbtxt
#   --out DIR        default runs/table8; a run's id (its DDS partition) is its directory's
#                    name, ALGO-sSEED: run one table8 at a time on a host
#   --build DIR      default ./build
#
# Writes DIR/table8.tsv (one row per run: agent-steps at the last update, final MCR, the
# mean MCR of the last 10% of the updates, surround fraction, obstacle collisions per agent,
# wall seconds, mean samples/s), DIR/table8.md (per algorithm: mean and standard deviation
# over the seeds) and, with gnuplot, DIR/table8.png (every run's MCR against agent-steps,
# one colour per algorithm).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
steps=1000000 seeds="1 2 3" algos="ppo tppo cppo sac csac"
scenario="$root/scenarios/exp1b_obstacles.pbtxt" out="$root/runs/table8" build="$root/build"
while [ $# -gt 0 ]; do
  case "$1" in
    --steps) steps="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --algos) algos="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    -h|--help) sed -n '2,23p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "table8: unknown option $1 (--help lists them)" >&2; exit 2 ;;
  esac
done
for tool in swarm_learner swarm_actor swarm_eval; do
  [ -x "$build/tools/$tool" ] || { echo "table8: $build/tools/$tool not built (./swarm build)" >&2; exit 1; }
done
[ -f "$scenario" ] || { echo "table8: no scenario $scenario" >&2; exit 2; }
mkdir -p "$out/configs"

# config ALGO: Table 8's network for ALGO, written into $out/configs; prints its path.
config() {
  local base width=""
  case "$1" in
    ppo) base=ppo ;;
    tppo) base=tppo width="128, 128" ;;
    cppo) base=cppo ;;
    sac) base=sac width="256, 256" ;;
    csac) base=csac ;;
    *) echo "table8: unknown algorithm $1 (ppo tppo cppo sac csac)" >&2; exit 2 ;;
  esac
  local file="$out/configs/$1.pbtxt"
  if [ -n "$width" ]; then
    sed "s/hidden: \[64, 64\]/hidden: [$width]/" "$root/configs/$base.pbtxt" > "$file"
    grep -q "hidden: \[$width\]" "$file" ||
      { echo "table8: configs/$base.pbtxt has no 'hidden: [64, 64]' to widen" >&2; exit 1; }
  else
    cp "$root/configs/$base.pbtxt" "$file"
  fi
  # The experiments' raw observations (docs/paper-mapping.md, "Learning the experiments"):
  # normalised ones stalled every obstacle scenario under PPO (docs/results.md).
  grep -q normalize_observations "$file" || echo "normalize_observations: false" >> "$file"
  echo "$file"
}

# stat FIELD FILE: the mean over the episodes of FIELD in an eval.json's summary, to three
# decimals; nan when there is none.
stat() {
  local v
  v="$(grep '"summary"' "$2" | grep -o "\"$1\": {[^}]*}" | sed 's/.*"mean": \([^,}]*\).*/\1/')" || true
  case "$v" in
    ''|null|nan) echo nan ;;
    *) printf '%.3f\n' "$v" ;;
  esac
}

for algo in $algos; do config "$algo" > /dev/null; done  # every name checked before the first run
tsv="$out/table8.tsv"
printf '# algo\tseed\tsteps\tfinal_mcr\tlate_mcr\tsurround\tobstacle_collisions\twall_s\tsamples_per_s\n' > "$tsv"
total=$(( $(echo $algos | wc -w) * $(echo $seeds | wc -w) )) done=0 started=$(date +%s)
for algo in $algos; do
  cfg="$(config "$algo")"
  for seed in $seeds; do
    run="$out/$algo-s$seed"
    rm -rf "$run"
    t0=$(date +%s)
    SWARM_NO_BUILD=1 SWARM_BUILD_DIR="$build" "$root/swarm" train --config "$cfg" \
      --scenario "$scenario" --steps "$steps" --run-dir "$run" --seed "$seed" \
      --log-level warn > "$run.log" 2>&1 ||
      { echo "table8: $algo seed $seed failed; its log is $run.log" >&2; exit 1; }
    wall=$(( $(date +%s) - t0 ))
    ckpt="$(ls "$run"/ckpt-*.pb 2> /dev/null | tail -n 1)" || true
    [ -n "$ckpt" ] || { echo "table8: $algo seed $seed left no checkpoint in $run" >&2; exit 1; }
    "$build/tools/swarm_eval" --policy "$ckpt" --scenarios "$scenario" --seeds 5 --no-pictures \
      --log-level warn --out "$run/eval" > /dev/null ||
      { echo "table8: swarm_eval failed on $ckpt" >&2; exit 1; }
    # metrics.csv: step, mcr, ..., samples_per_s (column 9).
    read -r last_steps final late sps <<< "$(awk -F, 'NR > 1 { n++; s[n] = $1; m[n] = $2; r += $9 }
      END { k = int(n * 0.9) + 1; c = 0; t = 0
            for (i = k; i <= n; i++) if (m[i] != "nan") { t += m[i]; c++ }
            if (!n) { print "0 nan nan nan"; exit }
            printf "%d %s %s %.0f\n", s[n], m[n], c ? sprintf("%.1f", t / c) : "nan", r / n }' "$run/metrics.csv")"
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$algo" "$seed" "$last_steps" "$final" \
      "$late" "$(stat surround_fraction "$run/eval/eval.json")" \
      "$(stat obstacle_collisions_per_agent "$run/eval/eval.json")" "$wall" "$sps" >> "$tsv"
    done=$((done + 1))
    elapsed=$(( $(date +%s) - started ))
    echo "table8: $done/$total $algo seed $seed: MCR $final, $wall s; elapsed ${elapsed}s," \
         "ETA $(( elapsed * (total - done) / done ))s" >&2
  done
done

# Per algorithm: mean and (sample) standard deviation over the seeds.
awk -F'\t' -v steps="$steps" -v scen="$(basename "$scenario" .pbtxt)" '
  /^#/ { next }
  { a = $1; if (!(a in n)) order[++k] = a; n[a]++
    for (c = 4; c <= 9; c++) if ($c != "nan") { s[a, c] += $c; q[a, c] += $c * $c; w[a, c]++ } }
  # Mean +- sample standard deviation over the runs that have the figure.
  function ms(a, c, f,   m, v, k) {
    k = w[a, c]; if (!k) return "-"
    m = s[a, c] / k; v = k > 1 ? (q[a, c] - k * m * m) / (k - 1) : 0
    return sprintf(f " +- " f, m, sqrt(v > 0 ? v : 0)) }
  BEGIN { print "| algorithm | seeds | final MCR | MCR, last 10% | surround | obstacle collisions / agent | wall s | samples/s |"
          print "|---|---|---|---|---|---|---|---|" }
  END { for (i = 1; i <= k; i++) { a = order[i]
          printf "| %s | %d | %s | %s | %s | %s | %s | %s |\n", a, n[a], ms(a, 4, "%.1f"),
                 ms(a, 5, "%.1f"), ms(a, 6, "%.3f"), ms(a, 7, "%.3f"), ms(a, 8, "%.0f"), ms(a, 9, "%.0f") }
        printf "\n%s agent-steps per run on %s.\n", steps, scen }' "$tsv" > "$out/table8.md"
cat "$out/table8.md"

if command -v gnuplot > /dev/null; then
  plot=""
  for algo in $algos; do
    case "$algo" in  # one colour each, far apart (ColorBrewer's Dark2)
      ppo) colour="#1b9e77" ;; tppo) colour="#7570b3" ;; cppo) colour="#66a61e" ;;
      sac) colour="#d95f02" ;; *) colour="#e7298a" ;;
    esac
    for seed in $seeds; do
      sep=${plot:+, }
      title="notitle"; [ "$seed" = "$(echo $seeds | cut -d' ' -f1)" ] && title="title '$algo'"
      plot="$plot$sep'$out/$algo-s$seed/metrics.csv' using 1:2 with lines lw 2 lc rgb '$colour' $title"
    done
  done
  gnuplot -e "set terminal pngcairo size 900,560 noenhanced; set output '$out/table8.png';
    set datafile separator ','; set key autotitle columnhead bottom right;
    set xlabel 'agent-steps'; set ylabel 'MCR (mean return of the last 100 episodes)';
    set title 'Table 8 on $(basename "$scenario" .pbtxt): $steps agent-steps, seeds $seeds';
    plot $plot" && echo "table8: curves in $out/table8.png" >&2 ||
    echo "table8: gnuplot could not draw $out/table8.png" >&2
fi
