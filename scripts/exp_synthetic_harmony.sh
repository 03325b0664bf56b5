#!/usr/bin/env bash
# The conflicting-gradient experiment on synthetic tasks (paper Figure 2a claim): the averaged
# harmony score and the training loss with task masks (HarmoDT-F, HarmoDT-R) and without
# (Prompt-DT), same data, model and budget. Writes results/synthetic-harmony/{runs,summary.md}.
# Usage: scripts/exp_synthetic_harmony.sh [BUILD] [STEPS] [SEEDS]
set -euo pipefail
BUILD=${1:-build}
STEPS=${2:-3000}
SEEDS=${3:-"0 1"}
OUT=results/synthetic-harmony
mkdir -p "$OUT/runs"
COMMON=(--data synthetic --synthetic-tasks 8 --steps "$STEPS" --threads 1 --quiet
        --set model.preset=small --set train.warmup=200 --set train.lr=3e-4
        --set masks.interval=250 --set masks.eta_max=2000 --set masks.harmony_every=250
        --set train.log_every=50)
for seed in $SEEDS; do
  for m in harmodt-f harmodt-r prompt-dt; do
    "$BUILD/harmodt" train --method "$m" --seed "$seed" --out "$OUT/runs/$m-s$seed" "${COMMON[@]}" &
  done
  wait
done
/usr/bin/env python3 - "$OUT" <<'PY'
import json, sys, glob, os, statistics as st
out = sys.argv[1]
rows = {}
for d in sorted(glob.glob(out + "/runs/*")):
    method, seed = os.path.basename(d).rsplit("-s", 1)
    loss, harm = [], []
    for line in open(d + "/metrics.jsonl"):
        j = json.loads(line)
        if "train/loss" in j: loss.append(j["train/loss"])
        if "masks/harmony" in j: harm.append(j["masks/harmony"])
    tail = loss[-10:]
    rows.setdefault(method, []).append((st.mean(tail), st.mean(harm), harm[-1]))
with open(out + "/summary.md", "w") as f:
    f.write("| method | final loss (mean of last 10 logs) | mean harmony over training | final harmony | seeds |\n|---|---|---|---|---|\n")
    for m, r in rows.items():
        f.write(f"| {m} | {st.mean(x[0] for x in r):.4f} | {st.mean(x[1] for x in r):.4f} | {st.mean(x[2] for x in r):.4f} | {len(r)} |\n")
print(open(out + "/summary.md").read())
PY
