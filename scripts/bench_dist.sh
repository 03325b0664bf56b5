#!/usr/bin/env bash
# Throughput of the distributed step (docs/distributed.md, README "Several processes and machines"):
# task-iterations per second of HarmoDT-F for
#   1 process, 1 thread, B = 1      (the reference)
#   1 process, 2 threads, B = 1     (today's default on 2 cores)
#   2 ranks x 1 thread, B = 2       (--nproc 2, c10d Gloo on loopback)
#   1 process, 2 threads, B = 2     (two tasks per iteration on one process)
# at the small and paper presets, on 10 synthetic tasks (the step's cost does not depend on the
# data), without mask updates in the timed window. Each figure is the mean of the trainer's own
# perf records after the first (warm-up) one. Run on an otherwise idle machine.
#
# Usage: scripts/bench_dist.sh [BUILD] [presets...]   (default: build small paper)
set -euo pipefail
BIN=${1:-build}/harmodt
shift || true
PRESETS=${*:-small paper}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT

rate() {  # mean perf/task_it_per_s (or perf/it_per_s for B = 1) after the first record
  /usr/bin/python3 - "$1" <<'EOF'
import json, sys
recs = [json.loads(l) for l in open(sys.argv[1]) if '"perf/it_per_s"' in l]
vals = [r.get("perf/task_it_per_s", r["perf/it_per_s"]) for r in recs[1:]]
print(f"{sum(vals) / len(vals):.2f}" if vals else "n/a")
EOF
}

echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(nproc) cores"
printf "%-7s %-28s %14s\n" preset setup "task-it/s"
for preset in $PRESETS; do
  if [ "$preset" = paper ]; then steps=50 log=10; else steps=300 log=50; fi
  common="--data synthetic --synthetic-tasks 10 --method harmodt-f --quiet --steps $steps
    --set model.preset=$preset --set train.warmup=10 --set train.log_every=$log
    --set masks.interval=100000 --set train.checkpoint_every=100000"
  while read -r name args; do
    dir="$OUT/$preset-${name// /}"
    # shellcheck disable=SC2086
    "$BIN" train $common $args --out "$dir" >/dev/null 2>"$dir.log" || { cat "$dir.log"; exit 1; }
    printf "%-7s %-28s %14s\n" "$preset" "$name" "$(rate "$dir/metrics.jsonl")"
  done <<EOF
1proc-1thread-B1 --threads 1
1proc-2threads-B1 --threads 2
2ranks-1thread-B2 --threads 1 --nproc 2
1proc-2threads-B2 --threads 2 --set train.tasks_per_iter=2
EOF
done
