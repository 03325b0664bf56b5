#!/usr/bin/env bash
# Issue 11: HarmoDT's claims at the 2-core scale, on MT10 with learning-curve data.
#   data:     MT10 near- and sub-optimal from the scripted collector's learning_curve curriculum
#             (50 episodes x 500 steps per task; sub-optimal = the first half of each task's run).
#   ablation: the pruning-score forms (masks.score = paper | reference | normalized) for HarmoDT-F
#             (and HarmoDT-M) against HarmoDT-R and Prompt-DT, near-optimal, 3 seeds each.
#   table:    MTBC, MTDT, Prompt-DT, HarmoDT-R/M/F on near- and sub-optimal, 3 seeds each.
#   churn:    how far the masks move: HarmoDT-F (paper form) at eta_max 500 and 100 below the
#             study's 2500 (less churn, nearer the paper's <1% of entries), near-optimal, 3 seeds,
#             as a `harmodt sweep` in $WORK/eta-sweep.
# Every run: small preset, 30k iterations (3k per task), 30 mask updates (t_m = 1000, eta_max 2500),
# 10 periodic evaluations (every 3000 steps, 3 episodes per task) and a final evaluation of 20
# seeded episodes per task. Same data, model, budget and evaluation for every method.
#
# Resumable: rerun the script and finished runs are skipped (also those committed under
# results/mt10-study/runs by an earlier session), unfinished ones resume from their checkpoints
# (train) or are re-evaluated (eval). `stash` keeps unfinished runs in results/mt10-study/inprogress
# across sessions (a new session has no $WORK); the data are collected again, bit-identical. The runs of session 4 used the binary of commit f74b104; later
# commits do not change training or evaluation numerics (session 5 checked this for the issue 12
# redesign: identical metrics and eval returns). Runs are started in the order of PHASES, JOBS at
# a time with one thread each. Heavy files stay in $WORK; results/mt10-study gets the JSON files
# and the report.
#
# Usage: scripts/exp_mt10_study.sh [BUILD] [all|data|ablation|table|sub|churn|report|stash]
#   env: STEPS (30000), SEEDS ("0 1 2"), JOBS (2), WORK (runs/mt10-study).
set -euo pipefail
BUILD=${1:-build}
WHAT=${2:-all}
BIN="$BUILD/harmodt"
STEPS=${STEPS:-30000}
SEEDS=${SEEDS:-"0 1 2"}
JOBS=${JOBS:-2}
WORK=${WORK:-runs/mt10-study}
RES=${RES:-results/mt10-study}
export OMP_NUM_THREADS=1
# OpenBLAS picks its kernels for this CPU (as `make` does; the train log prints the set): on this
# AVX-512 machine the small-preset step is about 1.5x faster than with the Haswell kernels that the
# environment's OPENBLAS_CORETYPE pins. BLAS_CORE=NAME pins a set on purpose.
if [ -n "${BLAS_CORE:-}" ]; then export OPENBLAS_CORETYPE=$BLAS_CORE; else unset OPENBLAS_CORETYPE; fi
mkdir -p "$WORK" "$RES"

COMMON="--steps $STEPS --threads 1 --quiet --set model.preset=small --set train.lr=3e-4
  --set train.warmup=1000 --set masks.interval=1000 --set masks.eta_max=2500 --set train.log_every=250
  --set train.checkpoint_every=1000 --set train.eval_every=3000 --set train.eval_episodes=3"
FINAL_EVAL="--episodes 20 --seeds 0 --threads 1"

data() {
  if [ ! -f "$WORK/mt10-sub-optimal.h5" ]; then
    "$BIN" collect --env mt10 --quality near-optimal,sub-optimal --episodes-per-task 50 --seed 0 \
      --threads 1 --quiet --out "$WORK/mt10-{quality}.h5" | tee "$WORK/collect.txt"
    # Copied only when collected (the data are bit-identical each time; the timing column is not).
    cp "$WORK/mt10-near-optimal.h5.report.json" "$RES/data-learning-curve.report.json"
    cp "$WORK/collect.txt" "$RES/data-learning-curve.txt"
  fi
  return 0
}

# job DIR DATA METHOD SEED [--set ...]: train (or resume), then evaluate the final checkpoint.
job() {
  local dir=$1 data=$2 method=$3 seed=$4
  shift 4
  local committed="$RES/runs/${dir#"$WORK"/}"
  if [ ! -f "$dir/eval.json" ] && [ -f "$committed/eval.json" ]; then  # finished in an earlier session
    echo "done $dir (committed in $committed)"
    return 0
  fi
  local stashed="$RES/inprogress/${dir#"$WORK"/}"
  if [ ! -d "$dir" ] && [ -f "$stashed/checkpoint" ]; then  # stashed by an earlier session (stash)
    mkdir -p "$(dirname "$dir")"
    cp -r "$stashed" "$dir"
    echo "resuming $dir from $stashed (step $(tail -1 "$dir/metrics.jsonl" | grep -o '"step":[0-9]*'))"
  fi
  if [ ! -f "$dir/eval.json" ]; then
    mkdir -p "$(dirname "$dir")"
    local t0=$SECONDS
    # shellcheck disable=SC2086
    "$BIN" train --data "$data" --method "$method" --seed "$seed" --out "$dir" $COMMON "$@" >>"$dir.log" 2>&1 || {
      # A stopped training (a signal, a full disk) is not evaluated: its checkpoint is not the final one.
      echo "train of $dir stopped (exit $?): not evaluated; rerun to resume" | tee -a "$dir.log"
      return 1
    }
    local t1=$SECONDS
    # shellcheck disable=SC2086
    "$BIN" eval "$dir" $FINAL_EVAL >>"$dir.log" 2>&1
    echo "wall: train $((t1 - t0)) s, eval $((SECONDS - t1)) s (this invocation)" >>"$dir.log"
  fi
  echo "done $dir: $(grep -h '^suite' "$dir.log" | tr '\n' ' ')"
}
export -f job
export BIN COMMON FINAL_EVAL WORK RES

# Job lines: DIR DATA METHOD SEED [overrides]. Score-form runs live in <method>-<form>-s<seed>.
near="$WORK/mt10-near-optimal.h5"
sub="$WORK/mt10-sub-optimal.h5"
jobs_ablation() {
  for seed in $SEEDS; do
    echo "$WORK/near/harmodt-r-s$seed $near harmodt-r $seed"
    for form in paper reference normalized rank; do
      extra="--set masks.score=$form"
      # The scale-free forms balance their two terms at lambda 1.
      [ "$form" = normalized ] || [ "$form" = rank ] && extra="$extra --set masks.lambda=1"
      echo "$WORK/near/harmodt-f-$form-s$seed $near harmodt-f $seed $extra"
    done
    echo "$WORK/near/prompt-dt-s$seed $near prompt-dt $seed"  # the baseline of every CI
  done
}
jobs_table() {
  for seed in $SEEDS; do
    echo "$WORK/near/harmodt-m-paper-s$seed $near harmodt-m $seed --set masks.score=paper"
    for m in mtdt mtbc; do echo "$WORK/near/$m-s$seed $near $m $seed"; done
  done
  for seed in $SEEDS; do
    for form in reference normalized; do
      extra="--set masks.score=$form"
      [ "$form" = normalized ] && extra="$extra --set masks.lambda=1"
      echo "$WORK/near/harmodt-m-$form-s$seed $near harmodt-m $seed $extra"
    done
  done
}
jobs_sub() {
  for seed in $SEEDS; do
    for m in harmodt-f harmodt-m; do echo "$WORK/sub/$m-paper-s$seed $sub $m $seed --set masks.score=paper"; done
    for m in harmodt-r prompt-dt mtdt mtbc; do echo "$WORK/sub/$m-s$seed $sub $m $seed"; done
  done
}

run_jobs() { xargs -P "$JOBS" -L 1 bash -c 'job "$@"' _; }

# churn: the mask-movement ablation as a `harmodt sweep` (one folder per eta_max, the report's
# ablation figure). Points finished in an earlier session (committed under $RES/runs/eta-sweep) and
# stashed ones are put back first, so the sweep skips or resumes them.
SWEEP="$WORK/eta-sweep"
churn() {
  local c
  for c in "$RES"/runs/eta-sweep/*/*/s* "$RES"/inprogress/eta-sweep/*/*/s*; do
    [ -f "$c/config.json" ] && [ ! -d "$SWEEP/${c#"$RES"/*/eta-sweep/}" ] || continue
    mkdir -p "$SWEEP/${c#"$RES"/*/eta-sweep/}"
    cp "$c"/* "$SWEEP/${c#"$RES"/*/eta-sweep/}/"
    echo "restored $SWEEP/${c#"$RES"/*/eta-sweep/} from $c"
  done
  # shellcheck disable=SC2086
  "$BIN" sweep --data "$near" --method harmodt-f --out "$SWEEP" --grid masks.eta_max=500,100 \
    --seeds "$(echo $SEEDS | tr ' ' ,)" --jobs "$JOBS" --eval-episodes 20 --set masks.score=paper \
    $(echo "$COMMON" | sed -e 's/--set masks.eta_max=[0-9]*//' -e 's/--quiet//')  # the sweep quiets its runs
}

report() {
  local dirs=()
  for d in "$WORK"/near/* "$WORK"/sub/* "$SWEEP"/*/*/s*; do
    [ -d "$d" ] && [ -f "$d/eval.json" ] || continue
    dirs+=("$d")
    local dst="$RES/runs/${d#"$WORK"/}"
    mkdir -p "$dst"
    cp "$d"/{config.json,metrics.jsonl,eval.json} "$dst/"
    [ -f "$d/eval_history.jsonl" ] && cp "$d/eval_history.jsonl" "$dst/"
    [ -f "$d/sweep_point.json" ] && cp "$d/sweep_point.json" "$dst/"
    [ -f "$d.log" ] && grep -h '^wall\|^suite' "$d.log" >"$dst/wall.txt" || true
  done
  # Runs finished in an earlier session (only their committed copy exists; no masks figures).
  for c in "$RES"/runs/near/* "$RES"/runs/sub/* "$RES"/runs/eta-sweep/*/*/s*; do
    [ -f "$c/eval.json" ] && [ ! -f "$WORK/${c#"$RES"/runs/}/eval.json" ] && dirs+=("$c")
  done
  [ ${#dirs[@]} -gt 0 ] || { echo "no finished runs yet"; return 0; }
  "$BIN" report "${dirs[@]}" --out "$RES/report" --title "harmodt: MT10 study (issue 11) at the 2-core scale"
}

# stash: the unfinished runs (checkpoint, config, metrics) into $RES/inprogress, to be committed at
# the end of a session; a session starts from a fresh checkout, without $WORK, and job() resumes
# from the stash. Runs that finished are removed from the stash.
stash() {
  rm -rf "$RES/inprogress"
  for d in "$WORK"/near/* "$WORK"/sub/* "$SWEEP"/*/*/s*; do
    [ -d "$d" ] && [ -f "$d/checkpoint" ] && [ ! -f "$d/eval.json" ] || continue
    local dst="$RES/inprogress/${d#"$WORK"/}"
    mkdir -p "$dst"
    cp "$d"/{checkpoint,config.json,metrics.jsonl} "$dst/"
    [ -f "$d/sweep_point.json" ] && cp "$d/sweep_point.json" "$dst/"
    [ -f "$d/eval_history.jsonl" ] && cp "$d/eval_history.jsonl" "$dst/"  # not checkpoint.best: the study reads the history
    echo "stashed $d at $(tail -1 "$d/metrics.jsonl" | grep -o '"step":[0-9]*')"
  done
  return 0
}

case "$WHAT" in
  all) data; { jobs_ablation; jobs_table; jobs_sub; } | run_jobs; report ;;
  data) data ;;
  ablation) data; jobs_ablation | run_jobs ;;
  table) data; jobs_table | run_jobs ;;
  sub) data; jobs_sub | run_jobs ;;
  churn) data; churn ;;
  report) report ;;
  stash) stash ;;
  *) echo "unknown target '$WHAT' (all|data|ablation|table|sub|churn|report|stash)" >&2; exit 2 ;;
esac
