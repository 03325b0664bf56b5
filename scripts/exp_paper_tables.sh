#!/usr/bin/env bash
# The paper's comparisons at the scale of this 2-core machine (issue 6, "Results"):
#   A. MT10 near-optimal and sub-optimal: MTDT, Prompt-DT, HarmoDT-R, HarmoDT-M, HarmoDT-F,
#      3 seeds each (Table 1 shape).
#   B. cheetah-vel unseen tasks: MTDT, Prompt-DT, HarmoDT-F trained on the 35 training tasks and
#      evaluated on the 5 test tasks (voted mask, eq. 14; MTDT with the nearest task id) and on the
#      training tasks (Table 2 shape).
# Same data, model (small preset), budget and evaluation for every method. Everything is resumable:
# rerun the script and finished runs are skipped, unfinished ones resume from their checkpoints.
# Heavy files stay in $WORK (default runs/paper-tables); the JSON results and the report are copied
# into results/paper-tables.
#
# Usage: scripts/exp_paper_tables.sh [BUILD] [all|mt10|cheetah-vel|report]
#   env: STEPS (3000), SEEDS ("0 1 2"), JOBS (2 runs at once, 1 thread each), WORK.
set -euo pipefail
BUILD=${1:-build}
WHAT=${2:-all}
BIN="$BUILD/harmodt"
STEPS=${STEPS:-3000}
SEEDS=${SEEDS:-"0 1 2"}
JOBS=${JOBS:-2}
WORK=${WORK:-runs/paper-tables}
RES=results/paper-tables
export OMP_NUM_THREADS=1
mkdir -p "$WORK" "$RES"

# One training configuration for every method (small preset; mask updates every 500 steps with
# alpha_t up to 2000 entries; online evaluation every 1500 steps, 3 episodes per task).
COMMON="--steps $STEPS --threads 1 --quiet --set model.preset=small --set train.warmup=300
  --set train.lr=3e-4 --set masks.interval=500 --set masks.eta_max=2000 --set train.log_every=100
  --set train.eval_every=1500 --set train.eval_episodes=3"

collect() {
  if [ ! -f "$WORK/mt10-sub-optimal.h5" ]; then
    "$BIN" collect --env mt10 --quality near-optimal,sub-optimal --episodes-per-task 50 --seed 0 \
      --threads 1 --quiet --out "$WORK/mt10-{quality}.h5"
  fi
  local train_tasks test_tasks
  train_tasks=$("$BIN" envs list --json | /usr/bin/env python3 -c \
    'import json,sys; f=json.load(sys.stdin)["cheetah-vel"]; print(",".join(f["tasks"][i] if isinstance(f["tasks"][i], str) else f["tasks"][i]["name"] for i in f["train_tasks"]))')
  test_tasks=$("$BIN" envs list --json | /usr/bin/env python3 -c \
    'import json,sys; f=json.load(sys.stdin)["cheetah-vel"]; print(",".join(f["tasks"][i] if isinstance(f["tasks"][i], str) else f["tasks"][i]["name"] for i in f["test_tasks"]))')
  if [ ! -f "$WORK/cv-train.h5" ]; then
    "$BIN" collect --env cheetah-vel --collector scripted --quality near-optimal --tasks "$train_tasks" \
      --episodes-per-task 20 --seed 0 --threads 1 --quiet --out "$WORK/cv-train.h5"
  fi
  if [ ! -f "$WORK/cv-all.h5" ]; then  # prompts for the unseen tasks (and the trained ones)
    "$BIN" collect --env cheetah-vel --collector scripted --quality near-optimal \
      --episodes-per-task 20 --seed 0 --threads 1 --quiet --out "$WORK/cv-all.h5"
  fi
}

# job DIR DATA METHOD SEED EVAL_ARGS...: train (or resume), then evaluate the final checkpoint.
job() {
  local dir=$1 data=$2 method=$3 seed=$4
  shift 4
  if [ ! -f "$dir/eval.json" ]; then
    # shellcheck disable=SC2086
    "$BIN" train --data "$data" --method "$method" --seed "$seed" --out "$dir" $COMMON >"$dir.log" 2>&1
    "$BIN" eval "$dir" --threads 1 "$@" >>"$dir.log" 2>&1
  fi
  echo "done $dir: $(grep -h '^suite' "$dir.log" | tr '\n' ' ')"
}
export -f job
export BIN COMMON

jobs_mt10() {
  for q in near-optimal sub-optimal; do
    for seed in $SEEDS; do
      for m in harmodt-f harmodt-m harmodt-r prompt-dt mtdt; do
        echo "$WORK/mt10-$q/$m-s$seed $WORK/mt10-$q.h5 $m $seed --episodes 10 --seeds 0"
      done
    done
  done
}
jobs_cv() {
  for seed in $SEEDS; do
    for m in harmodt-f prompt-dt mtdt; do
      echo "$WORK/cheetah-vel/$m-s$seed $WORK/cv-train.h5 $m $seed --split all --episodes 5 --seeds 0 --prompt-data $WORK/cv-all.h5"
    done
  done
}

run_jobs() {
  while read -r line; do mkdir -p "$(dirname "${line%% *}")"; echo "$line"; done |
    xargs -P "$JOBS" -L 1 bash -c 'job "$@"' _
}

report() {
  local dirs=()
  for d in "$WORK"/mt10-*/* "$WORK"/cheetah-vel/*; do
    [ -f "$d/eval.json" ] || continue
    dirs+=("$d")
    local dst="$RES/runs/${d#"$WORK"/}"
    mkdir -p "$dst"
    cp "$d"/{config.json,metrics.jsonl,eval.json} "$dst/"
    [ -f "$d/eval_history.jsonl" ] && cp "$d/eval_history.jsonl" "$dst/"
    "$BIN" masks "$d" --json >"$dst/masks.json" 2>/dev/null || rm -f "$dst/masks.json"
  done
  "$BIN" report "${dirs[@]}" --out "$RES/report" --title "harmodt: MT10 and cheetah-vel at the 2-core scale"
  summary
}

# results/paper-tables/summary.md: final-checkpoint suite means (and the periodic evaluations'
# best, which used 3 episodes per task) as mean +- std over training seeds, from the eval.json files.
summary() {
  /usr/bin/env python3 - "$RES" <<'PY'
import glob, json, os, statistics as st, sys
res = sys.argv[1]
rows = {}
for f in sorted(glob.glob(res + "/runs/*/*/eval.json")):
    j = json.load(open(f))
    group = os.path.basename(os.path.dirname(os.path.dirname(f)))
    for split, sj in j["suite"].items():
        if split == "all":
            continue
        best = j.get("best_over_training") or {}
        rows.setdefault((group, split), {}).setdefault(j["method"], []).append(
            (sj["mean"], best.get("mean") if split == "train" else None))
order = ["mtdt", "prompt-dt", "harmodt-r", "harmodt-m", "harmodt-f"]
def ms(v):
    v = [x for x in v if x is not None]
    if not v:
        return "-"
    return f"{st.mean(v):.3f} ± {st.pstdev(v):.3f}" if len(v) > 1 else f"{v[0]:.3f}"
with open(res + "/summary.md", "w") as out:
    for (group, split), by_m in sorted(rows.items()):
        metric = "success rate" if group.startswith("mt10") else "return"
        out.write(f"\n#### {group}, {split} tasks ({metric}; mean ± population std over training seeds)\n\n")
        out.write("| method | final checkpoint | best periodic evaluation | seeds |\n|---|---|---|---|\n")
        for m in sorted(by_m, key=lambda m: order.index(m) if m in order else 99):
            v = by_m[m]
            out.write(f"| {m} | {ms([x[0] for x in v])} | {ms([x[1] for x in v])} | {len(v)} |\n")
print(open(res + "/summary.md").read())
PY
}

case "$WHAT" in
  all) collect; { jobs_mt10; jobs_cv; } | run_jobs; report ;;
  mt10) collect; jobs_mt10 | run_jobs ;;
  cheetah-vel) collect; jobs_cv | run_jobs ;;
  report) report ;;
  summary) summary ;;
  *) echo "unknown target '$WHAT' (all|mt10|cheetah-vel|report)" >&2; exit 2 ;;
esac
