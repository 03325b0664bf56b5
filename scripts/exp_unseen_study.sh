#!/usr/bin/env bash
# Issue 11, section 4: unseen tasks on cheetah-vel and ant-dir with SAC replay data, as in the paper.
#   data:  one SAC per task (`harmodt collect --collector sac`), TRANS transitions per task (ant-dir:
#          ANT_TRANS, with the paper's SAC width and batch, 256 and 256; see fam_collect). The
#          training tasks' replay is the training data (near-optimal: the whole run); the test tasks
#          get their own SAC runs only for their prompts (held-out episodes of the final policy).
#          Resumable per task (`--resume`, OUT.parts/); each task's learning curve is in
#          OUT.curve.jsonl, copied to results/ and drawn by `harmodt report --collection`
#          (results/unseen-study/data/sac_*.md: the mean over tasks with its band, a per-task table).
#          SHARDS > 1 collects a split in that many processes at once (collect_shards): the same data,
#          since a task's data depend on (seed, task) only.
#   train: HarmoDT-F, Prompt-DT and MTDT on the training tasks, SEEDS seeds, small preset.
#   eval:  the final checkpoint on the training tasks (eval.json) and on the unseen test tasks:
#          HarmoDT-F with the eq. 14 voted mask at vote thresholds of FRACTIONS of the training tasks
#          (eval_test_f<F>.json; evaluation only, the paper's 25 of 50 is 0.5), Prompt-DT and MTDT
#          once (eval_test.json; MTDT takes the nearest training task's id).
#   report: results/unseen-study/report-FAMILY/ (each family of this call: every figure, the mask
#          figures from the runs' checkpoints in WORK), test-vote-F/ (the test tasks at each vote
#          fraction, every family in results/) and unseen.md (the test-task table and intervals).
# Order (all, runs): the training split, the training runs with their training-split evaluations,
# then the test split and the test evaluations. A run checkpoints every 1000 iterations, a SAC task
# only when it ends, so the runs go first: a stop then loses seconds, not a task.
# Same data, model, budget and evaluation for every method. Rerun the script and finished steps are
# skipped; unfinished runs resume from their checkpoints. `stash` keeps unfinished runs in
# results/unseen-study/inprogress for a later session (the data are collected again, bit-identical).
#
# Usage: scripts/exp_unseen_study.sh [BUILD] [all|data|runs|report|stash] [FAMILIES]
#   env: TRANS (40000), ANT_TRANS (100000), STEPS_PER_TASK (1000), SEEDS ("0 1 2"), JOBS (1), SHARDS
#        (1), FRACTIONS ("0.25 0.5 0.75"), EPISODES (10 per task and seed), WORK (runs/unseen-study).
set -euo pipefail
BUILD=${1:-build}
WHAT=${2:-all}
FAMILIES=${3:-"cheetah-vel ant-dir"}
BIN="$BUILD/harmodt"
TRANS=${TRANS:-40000}
ANT_TRANS=${ANT_TRANS:-100000}
STEPS_PER_TASK=${STEPS_PER_TASK:-1000}
SEEDS=${SEEDS:-"0 1 2"}
JOBS=${JOBS:-1}
SHARDS=${SHARDS:-1}
FRACTIONS=${FRACTIONS:-"0.25 0.5 0.75"}
EPISODES=${EPISODES:-10}
WORK=${WORK:-runs/unseen-study}
RES=${RES:-results/unseen-study}
export OMP_NUM_THREADS=1
if [ -n "${BLAS_CORE:-}" ]; then export OPENBLAS_CORETYPE=$BLAS_CORE; else unset OPENBLAS_CORETYPE; fi
mkdir -p "$WORK" "$RES"

# tasks FAMILY train|test: the split's task names, comma-separated.
tasks() {
  "$BIN" envs list --json | /usr/bin/env python3 -c '
import json, sys
f = json.load(sys.stdin)[sys.argv[1]]
name = lambda t: t if isinstance(t, str) else t["name"]
print(",".join(name(f["tasks"][i]) for i in f[sys.argv[2] + "_tasks"]))' "$1" "$2"
}

# fam_collect FAMILY: the family's collection flags. ant-dir's SAC stood still at the default width
# (128, batch 128) on 7 of 8 tasks at 40k transitions and on dir-00 at 200k; with the paper's 256 and
# 256 it walked on dir-00 at 100k (README, "ant-dir"; results/unseen-study/ant-budget).
fam_collect() {
  case $1 in
    ant-dir) echo "--transitions-per-task $ANT_TRANS --set sac.hidden=256 --set sac.batch_size=256" ;;
    *) echo "--transitions-per-task $TRANS" ;;
  esac
}

# collect_shards FAMILY SPLIT NAMES: collects the split's tasks in SHARDS processes at once, task i in
# shard i mod SHARDS. Every shard checkpoints into the split's own OUT.parts/ (its parts folder is a
# link to it; collect removes the link, not the folder, when the shard is done) and logs its learning
# curve apart. Then the split's curve is rebuilt in task order: a task's lines from the shard that
# collected it, else from the split's own curve (tasks finished before). The split's own `collect
# --resume` then finds every task checkpointed and writes the dataset and its report.
collect_shards() {
  local fam=$1 split=$2 names=$3 dir="$WORK/shards" k sub
  local base="$WORK/$fam-$split-near-optimal.h5"
  local -a pids=()
  mkdir -p "$dir" "$base.parts"
  for ((k = 0; k < SHARDS; k++)); do
    sub=$(tr , '\n' <<<"$names" | awk -v s="$SHARDS" -v k="$k" '(NR - 1) % s == k' | paste -sd,)
    [ -n "$sub" ] || continue
    local out="$dir/$fam-$split-s$k-near-optimal.h5"
    ln -sfn "$(realpath "$base.parts")" "$out.parts"
    # shellcheck disable=SC2046
    "$BIN" collect --env "$fam" --collector sac --tasks "$sub" --quality near-optimal $(fam_collect "$fam") \
      --seed 0 --threads 1 --quiet --resume --log "$dir/$fam-$split-s$k.curve.jsonl" --out "$out" \
      >"$dir/$fam-$split-s$k-collect.txt" &
    pids+=($!)
  done
  for k in "${pids[@]}"; do wait "$k"; done
  /usr/bin/env python3 - "$base.curve.jsonl" "$names" "$dir/$fam-$split-s"*.curve.jsonl <<'PY'
import json, os, sys
main, names, shards = sys.argv[1], sys.argv[2].split(","), sys.argv[3:]
def by_task(path):
    lines = {}
    if os.path.exists(path):
        for line in open(path):
            if line.strip():
                lines.setdefault(json.loads(line)["task"], []).append(line)
    return lines
own, got = by_task(main), {}
for path in shards:
    got.update(by_task(path))
with open(main + ".tmp", "w") as out:
    for t in names:
        out.writelines(got.get(t) or own.get(t, []))
os.replace(main + ".tmp", main)
PY
  rm -rf "$dir/$fam-$split-s"*  # the shards' copies, curves and tables; the split's dataset follows
}

# data [SPLITS]: collects each family's splits (default: train, then test) and copies their reports.
data() {
  local fam split
  for fam in $FAMILIES; do
    for split in ${1:-train test}; do
      local base="$WORK/$fam-$split-near-optimal.h5" names
      if [ ! -f "$base" ]; then
        names=$(tasks "$fam" "$split")
        [ "$SHARDS" -gt 1 ] && collect_shards "$fam" "$split" "$names"
        # shellcheck disable=SC2046
        "$BIN" collect --env "$fam" --collector sac --tasks "$names" \
          --quality near-optimal $(fam_collect "$fam") --seed 0 --threads 1 --quiet --resume \
          --out "$WORK/$fam-$split-{quality}.h5" | tee "$WORK/$fam-$split-collect.txt"
      fi
      cp "$base.report.json" "$RES/$fam-$split-data.report.json"
      cp "$base.curve.jsonl" "$RES/$fam-$split-sac-curve.jsonl"
      [ -f "$WORK/$fam-$split-collect.txt" ] && cp "$WORK/$fam-$split-collect.txt" "$RES/$fam-$split-data.txt"
      "$BIN" report --collection "$base.curve.jsonl" --out "$RES/data"  # the per-task learning curves
    done
  done
  return 0
}

eval_failed() { echo "eval of $1 on the $2 split failed: see $1.log" | tee -a "$1.log"; }

# job DIR FAMILY METHOD SEED: train (or resume), then evaluate on the training and the test tasks.
job() {
  local dir=$1 fam=$2 method=$3 seed=$4
  local committed="$RES/runs/${dir#"$WORK"/runs/}" stashed="$RES/inprogress/${dir#"$WORK"/runs/}"
  if [ ! -f "$dir/eval.json" ] && [ -f "$committed/eval.json" ]; then
    echo "done $dir (committed in $committed)"
    return 0
  fi
  if [ ! -d "$dir" ] && [ -f "$stashed/checkpoint" ]; then
    mkdir -p "$(dirname "$dir")"
    cp -r "$stashed" "$dir"
    echo "resuming $dir from $stashed"
  fi
  mkdir -p "$(dirname "$dir")"
  local train="$WORK/$fam-train-near-optimal.h5" test="$WORK/$fam-test-near-optimal.h5"
  local ntasks
  ntasks=$(tasks "$fam" train | tr ',' '\n' | wc -l)
  local steps=$((ntasks * STEPS_PER_TASK))
  if [ ! -f "$dir/eval.json" ]; then
    local t0=$SECONDS
    "$BIN" train --data "$train" --method "$method" --seed "$seed" --out "$dir" --steps "$steps" --threads 1 \
      --quiet --set model.preset=small --set train.lr=3e-4 --set train.warmup=1000 \
      --set masks.interval="$STEPS_PER_TASK" --set masks.eta_max=2500 --set train.log_every=250 \
      --set train.checkpoint_every=1000 --set train.eval_every=$((steps / 10)) \
      --set train.eval_episodes=3 >>"$dir.log" 2>&1 || {
      # A stopped training (a signal, a full disk) is not evaluated: its checkpoint is not the final one.
      echo "train of $dir stopped (exit $?): not evaluated; rerun to resume" | tee -a "$dir.log"
      return 1
    }
    local t1=$SECONDS
    "$BIN" eval "$dir" --split train --episodes "$EPISODES" --seeds 0 --threads 1 --quiet >>"$dir.log" 2>&1 ||
      { eval_failed "$dir" train; return 1; }
    echo "wall: train $((t1 - t0)) s, eval train $((SECONDS - t1)) s (this invocation)" >>"$dir.log"
  fi
  if [ ! -f "$test" ]; then
    echo "trained $dir; the test split is not collected yet, so its test evaluations come later"
    return 0
  fi
  if [ "$method" = harmodt-f ]; then
    local f
    for f in $FRACTIONS; do
      [ -f "$dir/eval_test_f$f.json" ] && continue
      "$BIN" eval "$dir" --split test --prompt-data "$test" --unseen-fraction "$f" --episodes "$EPISODES" \
        --seeds 0 --threads 1 --quiet --out "$dir/eval_test_f$f.json" >>"$dir.log" 2>&1 ||
        { eval_failed "$dir" "test (vote fraction $f)"; return 1; }
    done
  elif [ ! -f "$dir/eval_test.json" ]; then
    "$BIN" eval "$dir" --split test --prompt-data "$test" --episodes "$EPISODES" --seeds 0 --threads 1 \
      --quiet --out "$dir/eval_test.json" >>"$dir.log" 2>&1 || { eval_failed "$dir" test; return 1; }
  fi
  echo "done $dir: $(grep -h '^suite' "$dir.log" | tr '\n' ' ')"
}
export -f job tasks eval_failed
export BIN WORK RES STEPS_PER_TASK FRACTIONS EPISODES

jobs_all() {
  local fam seed m
  for fam in $FAMILIES; do
    for seed in $SEEDS; do
      for m in harmodt-f prompt-dt mtdt; do echo "$WORK/runs/$fam/$m-s$seed $fam $m $seed"; done
    done
  done
}
run_jobs() { xargs -P "$JOBS" -L 1 bash -c 'job "$@"' _; }

report() {
  local dirs=() d
  for d in "$WORK"/runs/*/*; do
    [ -d "$d" ] && [ -f "$d/eval.json" ] || continue
    dirs+=("$d")
    local dst="$RES/runs/${d#"$WORK"/runs/}"
    mkdir -p "$dst"
    cp "$d"/{config.json,metrics.jsonl,eval.json} "$dst/"
    cp "$d"/eval_test*.json "$dst/" 2>/dev/null || true
    [ -f "$d/eval_history.jsonl" ] && cp "$d/eval_history.jsonl" "$dst/"
    [ -f "$d.log" ] && grep -h '^wall\|^suite' "$d.log" >"$dst/wall.txt" || true
  done
  for d in "$RES"/runs/*/*; do
    [ -f "$d/eval.json" ] && [ ! -f "$WORK/runs/${d#"$RES"/runs/}/eval.json" ] && dirs+=("$d")
  done
  [ ${#dirs[@]} -gt 0 ] || { echo "no finished runs yet"; return 0; }
  # One full report per family of this call, in report-FAMILY/. Its mask figures need the runs'
  # checkpoints, which stay in $WORK (not committed), so an earlier family's report is left as it is.
  local fam fd
  for fam in $FAMILIES; do
    local famdirs=()
    for fd in "${dirs[@]}"; do [[ ${fd%/*} == */"$fam" ]] && famdirs+=("$fd"); done  # FAMILY/RUN
    [ ${#famdirs[@]} -gt 0 ] || continue
    "$BIN" report "${famdirs[@]}" --out "$RES/report-$fam" --title "harmodt: unseen tasks with SAC data, $fam (issue 11)"
  done
  # The unseen test tasks, one report per vote fraction: HarmoDT-F's voted-mask evaluation at that
  # fraction against Prompt-DT's and MTDT's test evaluation, with the paired bootstrap over
  # (seed, task) pairs. The committed copies hold every evaluation file. Each report covers every
  # family in $RES (one column each), not only this call's FAMILIES, so that a later family's
  # report keeps the earlier families' tables and intervals.
  local f
  : >"$RES/unseen-ci.txt"
  for f in $FRACTIONS; do
    "$BIN" report "$RES"/runs/*/* --eval-file "eval_test_f$f.json,eval_test.json" --no-masks \
      --out "$RES/test-vote-$f" --title "harmodt: unseen test tasks, HarmoDT-F's voted mask at vote fraction $f" |
      grep ', test, final:' | sed "s/^/vote $f: /" >>"$RES/unseen-ci.txt" || true
  done
  # The unseen-task table: test-split suite means per method (and vote fraction), over seeds.
  /usr/bin/env python3 - "$RES" <<'EOF'
import glob, json, os, statistics, sys
res = sys.argv[1]
rows = {}
for f in sorted(glob.glob(os.path.join(res, "runs", "*", "*", "eval_test*.json"))):
    fam, run = f.split(os.sep)[-3:-1]
    j = json.load(open(f))
    tag = os.path.basename(f)[len("eval_test"):-len(".json")].lstrip("_")
    if "test" not in j["suite"]:  # a family whose test tasks are training tasks (cheetah-dir)
        continue
    key = (fam, j["method"] + (f" [vote {tag[1:]}]" if tag else ""))
    rows.setdefault(key, []).append(j["suite"]["test"]["mean"])
with open(os.path.join(res, "unseen.md"), "w") as out:
    out.write("| family | method | unseen test tasks: mean ± population std over seeds | seeds |\n|---|---|---|---|\n")
    for (fam, m), v in sorted(rows.items()):
        sd = statistics.pstdev(v) if len(v) > 1 else 0.0
        out.write(f"| {fam} | {m} | {statistics.mean(v):.2f} ± {sd:.2f} | {len(v)} |\n")
    ci = open(os.path.join(res, "unseen-ci.txt")).read().splitlines()
    if ci:
        out.write("\nDifferences to Prompt-DT on the unseen test tasks (95% paired bootstrap over (seed, task) "
                  "pairs; HarmoDT-F with its voted mask at each vote fraction; `harmodt report --eval-file`, "
                  "reports in test-vote-F/):\n\n")
        seen = set()
        # Grouped by family (the text before " / "), the baselines before the vote fractions; the
        # baselines' lines are the same at every vote fraction, so they are written once.
        ci.sort(key=lambda line: (line.split(": ", 1)[1].split(" / ")[0], "harmodt-f -" in line, line))
        for line in ci:
            rest = line.split(": ", 1)[1]
            if rest in seen:
                continue
            seen.add(rest)
            out.write(f"- {line if 'harmodt-f -' in line else rest}\n")
print(open(os.path.join(res, "unseen.md")).read())
EOF
}

stash() {
  rm -rf "$RES/inprogress"
  local d
  for d in "$WORK"/runs/*/*; do
    [ -d "$d" ] && [ -f "$d/checkpoint" ] && [ ! -f "$d/eval.json" ] || continue
    local dst="$RES/inprogress/${d#"$WORK"/runs/}"
    mkdir -p "$dst"
    cp "$d"/{checkpoint,config.json,metrics.jsonl} "$dst/"
    [ -f "$d/eval_history.jsonl" ] && cp "$d/eval_history.jsonl" "$dst/"
    echo "stashed $d"
  done
  return 0
}

# runs: the training split, its runs (trained, evaluated on it), then the test split and the runs'
# test evaluations.
runs() { data train; jobs_all | run_jobs; data test; jobs_all | run_jobs; }

case "$WHAT" in
  all) runs; report ;;
  data) data ;;
  runs) runs ;;
  report) report ;;
  stash) stash ;;
  *) echo "unknown target '$WHAT' (all|data|runs|report|stash)" >&2; exit 2 ;;
esac
