#!/usr/bin/env bash
# What happens to training speed when two runs share the machine's cores (docs/performance.md).
# For each setting, one run alone and then two runs at once (the same command twice), each
# training STEPS steps on the synthetic tasks; prints the wall seconds of each run.
#   threads=1            --threads 1
#   threads=all,spin     --threads 0 (all cores) with OMP_WAIT_POLICY=active (libgomp spins)
#   threads=all,default  --threads 0 with the binary's own wait policy
# Usage: scripts/oversubscription.sh [BUILD] ; env: STEPS (200), OUT (a temporary folder).
set -euo pipefail
BIN=${1:-build}/harmodt
STEPS=${STEPS:-200}
OUT=${OUT:-$(mktemp -d)}
run() {  # run NAME ENV... -- ARGS...: one train run, prints its wall seconds
  local name=$1
  shift
  local envs=()
  while [ "$1" != "--" ]; do envs+=("$1"); shift; done
  shift
  rm -rf "$OUT/$name"
  local t0
  t0=$(date +%s.%N)
  env "${envs[@]}" "$BIN" train --data synthetic --steps "$STEPS" --quiet --out "$OUT/$name" "$@" >/dev/null 2>&1
  echo "$(date +%s.%N) - $t0" | bc
}
setting() {  # setting LABEL ENV... -- ARGS...
  local label=$1
  shift
  local alone a b
  alone=$(run "$label-alone" "$@")
  run "$label-a" "$@" >"$OUT/a.txt" &
  local pa=$!
  run "$label-b" "$@" >"$OUT/b.txt" &
  local pb=$!
  wait $pa $pb
  a=$(cat "$OUT/a.txt") b=$(cat "$OUT/b.txt")
  printf '%-22s alone %7.1f s   two at once %7.1f s %7.1f s\n' "$label" "$alone" "$a" "$b"
}
kernels=${OPENBLAS_CORETYPE:-unset}
echo "train --data synthetic --steps $STEPS, $(nproc) cores, OPENBLAS_CORETYPE=$kernels"
setting "threads=1" X=1 -- --threads 1
setting "threads=all,spin" OMP_WAIT_POLICY=active -- --threads 0
setting "threads=all,passive" OMP_WAIT_POLICY=passive -- --threads 0
