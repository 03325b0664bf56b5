#!/usr/bin/env bash
# The main job (`make demo`): a short end-to-end run on data it makes itself.
#   1. collect a near-optimal MT10 dataset (all 10 tasks, scripted experts with the learning-curve
#      curriculum, 20 episodes of 500 steps per task),
#   2. train HarmoDT-F and Prompt-DT with the same model and budget, 3 training seeds each,
#   3. evaluate every run online (10 seeded episodes per task),
#   4. write the report and print the difference HarmoDT-F - Prompt-DT with its 95% two-way bootstrap
#      interval over seeds and tasks, and whether it is resolved at this scale,
#   5. print, from the committed MT10 study report, each method's difference to Prompt-DT at 10x the
#      budget: the scale at which the comparison is resolved (or not).
# Everything lands in $DEMO_OUT (default runs/demo). Budget: at most 15 minutes on 2 cores (two runs
# at a time, one thread each). The setting (data, 3000 iterations, small preset) is the MT10 setting
# of the studies in results/mt10-study/README.md; the demo does not choose it by its own outcome.
set -euo pipefail
BUILD=${1:-build}
BIN="$BUILD/harmodt"
OUT=${DEMO_OUT:-runs/demo}
STEPS=${DEMO_STEPS:-3000}
SEEDS=${DEMO_SEEDS:-"0 1 2"}
EPISODES=${DEMO_EPISODES:-10}
export OMP_NUM_THREADS=1
mkdir -p "$OUT"
t0=$SECONDS
echo "== 1/4 collect: mt10, 10 tasks, near-optimal learning-curve data (20 episodes per task)"
if [ ! -f "$OUT/data.h5" ]; then
  "$BIN" collect --env mt10 --quality near-optimal --episodes-per-task 20 --seed 0 --threads 1 --quiet \
    --out "$OUT/data.h5"
fi
"$BIN" data stats "$OUT/data.h5" | head -3
COMMON="--data $OUT/data.h5 --steps $STEPS --threads 1 --quiet --set model.preset=small --set train.warmup=300
  --set train.lr=3e-4 --set masks.interval=500 --set masks.eta_max=2000 --set train.log_every=100"
run() {  # METHOD SEED: train and evaluate one run (skipped when done)
  local dir="$OUT/$1-s$2"
  if [ ! -f "$dir/eval.json" ]; then
    # shellcheck disable=SC2086
    "$BIN" train --method "$1" --seed "$2" --out "$dir" $COMMON >"$dir.log" 2>&1 ||
      { echo "   $1 seed $2: training stopped (see $dir.log); not evaluated" >&2; return 1; }
    "$BIN" eval "$dir" --episodes "$EPISODES" --seeds 0 --threads 1 >>"$dir.log" 2>&1
  fi
  echo "   $1 seed $2: $(grep -h '^suite' "$dir.log" | head -1)"
}
export -f run
export BIN OUT COMMON EPISODES
echo "== 2-3/4 train ($STEPS iterations) and evaluate ($EPISODES episodes per task): harmodt-f, prompt-dt x seeds $SEEDS"
for s in $SEEDS; do for m in harmodt-f prompt-dt; do echo "$m $s"; done; done | xargs -P 2 -L 1 bash -c 'run "$@"' _
echo "== 4/4 report"
dirs=()
for s in $SEEDS; do for m in harmodt-f prompt-dt; do dirs+=("$OUT/$m-s$s"); done; done
"$BIN" report "${dirs[@]}" --out "$OUT/report" --title "harmodt demo: MT10, HarmoDT-F vs Prompt-DT" \
  --tsne-iterations 300 >"$OUT/report.log" 2>&1 || { cat "$OUT/report.log"; exit 1; }
echo
line=$(grep -h ", train, final: harmodt-f - prompt-dt" "$OUT/report.log" || true)
echo "result (final checkpoint, success rate): ${line#*final: }"
case "$line" in
  *"resolved, better"*) echo "At this scale HarmoDT-F beats Prompt-DT: the 95% interval excludes 0." ;;
  *"resolved, worse"*) echo "At this scale HarmoDT-F is worse than Prompt-DT: the 95% interval excludes 0." ;;
  *) echo "At this scale the difference is not resolved (the 95% interval contains 0)." ;;
esac
# Where the method does win: the committed MT10 study at 10x the budget (read, not rerun).
study=results/mt10-study/report/report.md
if [ -f "$study" ]; then
  echo "At 10x this budget (the MT10 study: 30k iterations, 20 episodes per task; $study),"
  echo "final checkpoint, near-optimal data, difference to Prompt-DT with its 95% interval:"
  awk '/^\*\*mt10 \/ near-optimal, train tasks, final checkpoint\*\*/ {on = 1; next}
       on && /^\*\*/ {exit}
       on && /^\| (harmodt|mtdt|mtbc)/ {split($0, c, " [|] "); sub(/ [|]$/, "", c[7]); printf "   %-30s %s %s (%s; resolved: %s; Holm: %s)\n", substr(c[1], 3), c[3], c[4], c[7], c[5], c[6]}' \
    "$study"
fi
echo "The study's full table and what it shows are in results/mt10-study/README.md."
echo "report: $OUT/report/report.md (and report.html); $((SECONDS - t0)) s"
