#!/usr/bin/env bash
# The main job (`make demo`): a short end-to-end run on data it makes itself.
#   1. collect a small near-optimal dataset (scripted experts with a noise curriculum) for three
#      manipulation tasks of MT10,
#   2. train HarmoDT-F and Prompt-DT briefly with the same model and budget,
#   3. evaluate both online (seeded goals),
#   4. write the report (table, learning curves, harmony, masks) and print where it is.
# Everything lands in $DEMO_OUT (default runs/demo). Budget: about 15 minutes on 2 cores.
set -euo pipefail
BUILD=${1:-build}
BIN="$BUILD/harmodt"
OUT=${DEMO_OUT:-runs/demo}
THREADS=${THREADS:-2}
STEPS=${DEMO_STEPS:-3000}
mkdir -p "$OUT"
echo "== 1/4 collect: mt10 reach, push, drawer-open (near-optimal curriculum)"
if [ ! -f "$OUT/data.h5" ]; then
  "$BIN" collect --env mt10 --tasks reach,push,drawer-open --quality near-optimal \
    --episodes-per-task 24 --seed 0 --threads "$THREADS" --out "$OUT/data.h5"
fi
"$BIN" data stats "$OUT/data.h5"
COMMON=(--data "$OUT/data.h5" --steps "$STEPS" --seed 0 --threads "$THREADS"
        --set model.preset=small --set train.warmup=300 --set train.lr=3e-4
        --set masks.interval=500 --set masks.eta_max=2000 --set train.log_every=100)
for m in harmodt-f prompt-dt; do
  echo "== 2/4 train $m ($STEPS steps)"
  "$BIN" train --method "$m" --out "$OUT/$m" "${COMMON[@]}"
done
for m in harmodt-f prompt-dt; do
  echo "== 3/4 eval $m"
  "$BIN" eval "$OUT/$m" --episodes 5 --seeds 0 --threads "$THREADS"
done
echo "== 4/4 report"
"$BIN" report "$OUT/harmodt-f" "$OUT/prompt-dt" --out "$OUT/report" --title "harmodt demo: MT10 subset"
echo
echo "report: $OUT/report/report.md (and report.html)"
