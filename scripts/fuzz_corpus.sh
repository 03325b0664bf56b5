#!/usr/bin/env bash
# Corrupted-input corpus: generates some 1350 broken inputs with scripts/fuzz_corpus.py from a seed
# (truncations, byte flips, zeroed blocks and overwritten header bytes of a sealed harmodt file and
# of h5py-written files; files h5py writes with wrong dims, dtypes, links, values and metadata;
# flipped bytes in the chunk index of a gzip-chunked file; npz episodes with lying npy headers,
# lying zip fields and zip bombs; npz episode paths that are FIFOs, /dev/zero or symlink loops), then
#   1. reads every case in-process, each in a child of its own (BUILD/harmodt_data_tests, test
#      FuzzCorpus.*: ReadHdf5, or ImportNpzDir + WriteHdf5), counting reads, refusals (UsageError
#      naming the file), other exceptions, crashes (a signal) and hangs (no result in 120 s);
#   2. runs the CLI, `harmodt data stats FILE` or `harmodt data import-npz DIR --out F`, on every
#      FUZZ_CLI_EVERY-th case and every hand-made one (default 8; 1 = all, about 1-5 s each on 2
#      cores, LibTorch start-up) under an address-space limit (FUZZ_ULIMIT_V KiB, default 6291456 =
#      6 GiB, as `ulimit -v`), counting exit codes, signals and hangs (FUZZ_TIMEOUT s), and checking
#      that every refusal is exit code 2 with one printable line naming the file (and holding the
#      case's expected text) and leaves no output file.
# Both print the count of cases per outcome class.
# A bounded sample of the same kinds runs under ctest (tests/data/fuzz_test.cc).
#
# Usage: scripts/fuzz_corpus.sh [BUILD]   (default build; needs BUILD/harmodt,
#        BUILD/harmodt_data_tests and Debian's /usr/bin/python3 with h5py and numpy). Environment:
#        FUZZ_OUT (work folder, kept; default a new one under /tmp, removed after a clean run
#        unless FUZZ_KEEP=1), FUZZ_TIMEOUT (default 60), FUZZ_CLI_EVERY (default 8), FUZZ_SEED
#        (seed of the mutations; default a new one from the clock, printed, so a run can be
#        repeated), FUZZ_ULIMIT_V (0 = no limit).
# Exit code 0 when there is no crash, hang, other exit code or exception, unnamed refusal or
# unexpected outcome.
set -uo pipefail
BUILD=${1:-build}
BIN=$(realpath "$BUILD/harmodt")
PY=/usr/bin/python3
T=${FUZZ_TIMEOUT:-60}
HERE=$(cd "$(dirname "$0")" && pwd)
"$PY" -c "import h5py, numpy" || { echo "fuzz_corpus: needs $PY with h5py and numpy" >&2; exit 1; }
TESTS=$(realpath "$BUILD/harmodt_data_tests")
EVERY=${FUZZ_CLI_EVERY:-8}
SEED=${FUZZ_SEED:-$(date +%s%N | cut -c8-16)}
VLIMIT=${FUZZ_ULIMIT_V:-6291456}
[ -x "$BIN" ] && [ -x "$TESTS" ] || { echo "fuzz_corpus: build harmodt and harmodt_data_tests" >&2; exit 1; }
if [ -n "${FUZZ_OUT:-}" ]; then
  OUT=$FUZZ_OUT
  mine=0
else
  OUT=$(mktemp -d /tmp/harmodt_fuzz.XXXXXX)
  mine=1
fi
mkdir -p "$OUT/base/npz/reach"
export OMP_NUM_THREADS=1

# Bases: a valid npz layout and the sealed file harmodt imports from it.
"$PY" - "$OUT/base/npz/reach" <<'PY'
import sys, numpy as np
r = np.random.default_rng(1)
for i in range(3):
    T = 8 + i
    np.savez(f"{sys.argv[1]}/{i}.npz", observations=r.standard_normal((T, 5)).astype(np.float32),
             actions=r.uniform(-1, 1, (T, 2)).astype(np.float32), rewards=r.standard_normal(T).astype(np.float32),
             terminals=np.eye(T, dtype=bool)[-1])
PY
"$BIN" data import-npz "$OUT/base/npz" --out "$OUT/base/sealed.h5" --family fuzz >/dev/null || exit 1
echo "== corpus of seed $SEED (FUZZ_SEED=$SEED repeats it)"
"$PY" "$HERE/fuzz_corpus.py" "$OUT/work" "$OUT/base/sealed.h5" "$OUT/base/npz" "$SEED" || exit 1

echo "== 1/2 every case in-process ($TESTS --gtest_filter=FuzzCorpus.*)"
t_start=$SECONDS
HARMODT_FUZZ_MANIFEST="$OUT/work/manifest.tsv" HARMODT_FUZZ_RESULTS="$OUT/inprocess.tsv" \
  "$TESTS" --gtest_filter='FuzzCorpus.*' >"$OUT/inprocess.log" 2>&1
inproc_rc=$?
grep -E "^fuzz corpus|^  [a-z-]+ +[0-9]+$" "$OUT/inprocess.log"
grep -A2 "Failure" "$OUT/inprocess.log" | head -40
echo "  in-process: $((SECONDS - t_start)) s, gtest exit code $inproc_rc"

echo "== 2/2 the CLI on every ${EVERY}th case and every hand-made one, address space $VLIMIT KiB"
if [ "$VLIMIT" != 0 ]; then
  (ulimit -v "$VLIMIT" && "$BIN" --help >/dev/null) ||
    { echo "fuzz_corpus: harmodt does not start under ulimit -v $VLIMIT" >&2; exit 1; }
fi
declare -A count
bad=()
[ $inproc_rc -eq 0 ] || bad+=("in-process run failed (exit $inproc_rc), see $OUT/inprocess.log")
results="$OUT/results.tsv"
: >"$results"
t_start=$SECONDS
while IFS=$'\t' read -r id cmd input expect contains; do
  if [ "$cmd" = stats ]; then
    args=(data stats "$input")
    made=""
  else
    dir=$(dirname "$(dirname "$input")")
    made="$dir/out.h5"
    args=(data import-npz "$dir" --out "$made")
  fi
  t0=$(date +%s%N)
  (
    [ "$VLIMIT" = 0 ] || ulimit -v "$VLIMIT"
    exec timeout -k 5 "$T" "$BIN" "${args[@]}" >"$OUT/stdout.txt" 2>"$OUT/stderr.txt" </dev/null
  )
  rc=$?
  # The refusal: from the error line to the end of stderr, which must be that one line.
  errline=$(grep -n '^harmodt: error' "$OUT/stderr.txt" | head -1 | cut -d: -f1)
  errline=${errline:-1}
  tail_lines=$(tail -n +"$errline" "$OUT/stderr.txt" | wc -l)
  ms=$((($(date +%s%N) - t0) / 1000000))
  err=$(head -c 400 "$OUT/stderr.txt" | tr '\t\n' '  ')
  if [ $rc -eq 124 ] || [ $rc -eq 137 ]; then
    class=hang
  elif [ $rc -gt 128 ]; then
    class="crash-signal-$((rc - 128))"
  elif [ $rc -eq 0 ]; then
    class=read
    [ "$expect" = refuse ] && class=unexpected-read
  elif [ $rc -eq 2 ]; then
    class=refused
    if ! grep -qF -- "$input" "$OUT/stderr.txt"; then
      class=refused-unnamed
    elif [ "$tail_lines" != 1 ]; then
      class=refused-multiline
    elif tail -n +"$errline" "$OUT/stderr.txt" | tr -d '\n' | LC_ALL=C grep -q '[[:cntrl:]]'; then
      class=refused-raw-bytes
    elif [ -n "$contains" ] && ! grep -qF -- "$contains" "$OUT/stderr.txt"; then
      class=refused-wrong-message
    elif [ "$expect" = read ]; then
      class=unexpected-refusal
    elif [ -n "$made" ] && [ -e "$made" ]; then
      class=refused-left-output
    elif grep -qF "the HDF5 library failed reading its metadata" "$OUT/stderr.txt"; then
      class=refused-isolated
    fi
  else
    class="exit-$rc"
  fi
  [ -n "$made" ] && rm -f "$made"
  count[$class]=$((${count[$class]:-0} + 1))
  printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$id" "$class" "$rc" "$ms" "$input" "$err" >>"$results"
  case $class in
    read | refused | refused-isolated) ;;
    *) bad+=("$id $class $input: $err") ;;
  esac
done < <(awk -F'\t' -v n="$EVERY" 'NR % n == 1 || n == 1 || $5 != ""' "$OUT/work/manifest.tsv")

total=$(wc -l <"$results")
echo "  CLI: $total cases in $((SECONDS - t_start)) s ($BIN, timeout $T s)"
for k in $(printf '%s\n' "${!count[@]}" | sort); do printf '  %-24s %6d\n' "$k" "${count[$k]}"; done
echo "  (refused-isolated: libhdf5 crashed or hung in the isolated read and the file was refused)"
awk -F'\t' '{print $4}' "$results" | sort -n | awk '{a[NR]=$1} END {printf "  time per case: median %d ms, max %d ms\n", a[int((NR+1)/2)], a[NR]}'
if [ ${#bad[@]} -gt 0 ]; then
  echo "fuzz_corpus: ${#bad[@]} problem cases:"
  printf '  %s\n' "${bad[@]}"
fi
if [ $mine = 0 ] || [ "${FUZZ_KEEP:-0}" = 1 ] || [ ${#bad[@]} -gt 0 ]; then
  echo "fuzz_corpus: cases and results kept in $OUT ($results)"
else
  rm -rf "$OUT"
fi
[ ${#bad[@]} -eq 0 ]
