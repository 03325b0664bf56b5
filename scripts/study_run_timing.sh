#!/usr/bin/env bash
# Wall time of one MT10 study run, for two harmodt binaries side by side (one thread each, as a
# study trains two runs at a time): the MT10 study's training of HarmoDT-F (`normalized`), seed 0
# (30,000 iterations, a mask update every 1,000, a periodic evaluation of 3 episodes per task every
# 3,000), then its final evaluation (20 episodes per task, evaluation seed 0). Prints one markdown
# row per binary (docs/performance.md, "One MT10 study run"):
#   total | training process | of it: iterations at the median logged rate | the rest (periodic
#   evaluations, mask updates, checkpoints) | final evaluation | median it/s
# Run on an otherwise idle machine, with the same OPENBLAS_CORETYPE for both.
# Usage: scripts/study_run_timing.sh MT10_NEAR_H5 OUT_DIR BIN_A [BIN_B]
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: $0 MT10_NEAR_H5 OUT_DIR BIN_A [BIN_B]" >&2; exit 2; }
data=$1 out=$2
shift 2
[ -f "$data" ] || { echo "$0: no data file $data" >&2; exit 2; }
for bin in "$@"; do [ -x "$bin" ] || { echo "$0: $bin is not an executable" >&2; exit 2; }; done
mkdir -p "$out"

one() {  # one() BIN DIR: trains and evaluates, writes DIR/times (train and eval wall seconds)
  local bin=$1 dir=$2 t0 t1 t2
  rm -rf "$dir"
  t0=$(date +%s.%N)
  OMP_NUM_THREADS=1 "$bin" train --data "$data" --method harmodt-f --seed 0 --out "$dir" --steps 30000 \
    --threads 1 --quiet --set model.preset=small --set train.lr=3e-4 --set train.warmup=1000 \
    --set masks.interval=1000 --set masks.eta_max=2500 --set train.log_every=250 \
    --set train.checkpoint_every=1000 --set train.eval_every=3000 --set train.eval_episodes=3 \
    --set masks.score=normalized --set masks.lambda=1 > "$dir.train.log" 2>&1
  t1=$(date +%s.%N)
  OMP_NUM_THREADS=1 "$bin" eval "$dir" --split train --episodes 20 --seeds 0 --threads 1 > "$dir.eval.log" 2>&1
  t2=$(date +%s.%N)
  echo "$(echo "$t1 - $t0" | bc) $(echo "$t2 - $t1" | bc)" > "$dir.times"
}

i=0
for bin in "$@"; do
  one "$bin" "$out/run$i" &
  i=$((i + 1))
done
wait

echo "| binary | total (s) | training process (s) | iterations at the median rate (s) | the rest (s) | final evaluation (s) | median it/s |"
echo "|---|---|---|---|---|---|---|"
i=0
for bin in "$@"; do
  read -r train eval < "$out/run$i.times"
  rate=$(/usr/bin/python3 -c "
import json, statistics, sys
r = [json.loads(l)['perf/it_per_s'] for l in open(sys.argv[1]) if 'perf/it_per_s' in l]
print('%.1f' % statistics.median(r))" "$out/run$i/metrics.jsonl")
  /usr/bin/python3 -c "
import sys
bin, train, ev, rate = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
pure = 30000 / rate
print('| %s | %.0f | %.0f | %.0f | %.0f | %.0f | %.1f |' % (bin, train + ev, train, pure, train - pure, ev, rate))
" "$bin" "$train" "$eval" "$rate"
  i=$((i + 1))
done
