#!/usr/bin/env bash
# The main job (`make demo`): a short end-to-end run on data it makes itself.
# Trains HarmoDT-F and Prompt-DT on the built-in synthetic multi-task data and shows the masks.
set -euo pipefail
BUILD=${1:-build}
BIN="$BUILD/harmodt"
OUT=${DEMO_OUT:-runs/demo}
mkdir -p "$OUT"
COMMON=(--data synthetic --synthetic-tasks 4 --steps 600 --set model.preset=tiny --set train.warmup=50
        --set train.lr=1e-3 --set masks.interval=100 --set masks.eta_max=200 --set train.log_every=50)
"$BIN" train --method harmodt-f --out "$OUT/harmodt-f" "${COMMON[@]}"
"$BIN" train --method prompt-dt --out "$OUT/prompt-dt" "${COMMON[@]}"
"$BIN" masks "$OUT/harmodt-f" | head -n 8
echo "demo runs written under $OUT"
