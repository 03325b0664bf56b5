#!/usr/bin/env bash
# The core-only build (-DHARMODT_CORE_ONLY=ON, cmake/core_only.cmake) and its tests on a machine
# without the Debian packages, against the LibTorch inside its Python's PyTorch (README "Building
# for a GPU machine"). Run from the repository root:
#   OUT=/some/folder scripts/gpu_check.sh          # default OUT=./gpu-out
# It needs build-gpu-deps/ (scripts/prepare_gpu_deps.sh on the Debian machine; ignored by git, so a
# device machine gets it with carry: ["build-gpu-deps"]) unless fmt, nlohmann_json and GoogleTest
# are installed there. Every step logs to $OUT/<step>.log under its own timeout and a deadline for
# the whole script (HARMODT_GPU_BUDGET seconds, default 540); a failed step is recorded in
# $OUT/summary.txt and the script goes on. Environment: JOBS (default 16), HARMODT_GPU_DEPS,
# HARMODT_GPU_BUILD (default build-gpu), PYTHON.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
OUT=${OUT:-$ROOT/gpu-out}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
DEPS=${HARMODT_GPU_DEPS:-$ROOT/build-gpu-deps}
BUILD=${HARMODT_GPU_BUILD:-$ROOT/build-gpu}
JOBS=${JOBS:-16}
DEADLINE=$(($(date +%s) + ${HARMODT_GPU_BUDGET:-540}))
SUMMARY=$OUT/summary.txt
: >"$SUMMARY"
note() { echo "$*" | tee -a "$SUMMARY"; }

# step NAME SECONDS CMD...: runs CMD with its output in $OUT/NAME.log, for at most SECONDS and never
# past the deadline; sets RC (124: timed out; 125: skipped, no time left) and always returns 0.
RC=0
step() {
  local name=$1 want=$2
  shift 2
  local left=$((DEADLINE - $(date +%s) - 5))
  local limit=$((want < left ? want : left))
  if ((limit < 10)); then
    RC=125
    note "$name: skipped (no time left)"
    return 0
  fi
  local t0
  t0=$(date +%s)
  set +e
  timeout -k 10 "$limit" "$@" >"$OUT/$name.log" 2>&1
  RC=$?
  set -e
  note "$name: rc=$RC in $(($(date +%s) - t0)) s (limit $limit s)$( ((RC == 124)) && echo ', timed out')"
  return 0
}

# 1. The machine, Python and PyTorch.
PY=${PYTHON:-}
if [[ -z $PY ]]; then
  for c in python3 python; do
    if command -v "$c" >/dev/null && "$c" -c 'import torch' >/dev/null 2>&1; then
      PY=$(command -v "$c")
      break
    fi
  done
fi
if [[ -z $PY ]]; then
  note "no python with torch on PATH: nothing to build against"
  exit 0
fi
cat >"$OUT/torch_info.py" <<'EOF'
import os, torch
print("torch", torch.__version__, "cuda", torch.version.cuda, "available", torch.cuda.is_available())
print("cmake_prefix_path", torch.utils.cmake_prefix_path)
print("root", os.path.dirname(torch.__file__))
print("cxx11_abi", int(torch._C._GLIBCXX_USE_CXX11_ABI))
print("config", torch.__config__.show().replace("\n", " | "))
if torch.cuda.is_available():
    print("device", torch.cuda.get_device_name(0))
    a = torch.randn(1024, 1024, device="cuda")
    print("cuda matmul ok", float((a @ a).sum().isfinite()))
EOF
step torch_info 120 "$PY" "$OUT/torch_info.py"
step machine 30 bash -c 'uname -a; cat /etc/os-release; nproc; free -g; df -h .; nvidia-smi;
  command -v cmake ninja make c++ g++ gcc nvcc; cmake --version; c++ --version; ninja --version'
TORCH_PREFIX=$("$PY" -c 'import torch; print(torch.utils.cmake_prefix_path)')
TORCH_ROOT=$("$PY" -c 'import os, torch; print(os.path.dirname(torch.__file__))')
TORCH_ABI=$("$PY" -c 'import torch; print(int(torch._C._GLIBCXX_USE_CXX11_ABI))')
CUDA_OK=$("$PY" -c 'import torch; print(int(torch.cuda.is_available()))' 2>/dev/null || echo 0)
note "python $PY, torch at $TORCH_ROOT (cxx11 abi $TORCH_ABI, cuda available $CUDA_OK)"
# What the build relies on: sgemm_ exported by LibTorch (no libblas here), fmt/gloo headers shipped.
step torch_files 30 bash -c "ls '$TORCH_ROOT/lib'; ls -d '$TORCH_ROOT'/include/{fmt,gloo,nlohmann} 2>&1;
  echo 'sgemm_ exported by:'; for l in '$TORCH_ROOT'/lib/libtorch_cpu.so '$TORCH_ROOT'/lib/libtorch.so; do
  nm -D --defined-only \"\$l\" | grep -w sgemm_ && echo \"  \$l\"; done; true"

# 2. Configure: PyTorch's CMake config, or, if that fails (e.g. a CUDA wheel without the CUDA
# toolkit), the package folder directly (HARMODT_TORCH_ROOT).
GEN=()
command -v ninja >/dev/null && GEN=(-G Ninja)
ARGS=(-DCMAKE_BUILD_TYPE=Release -DHARMODT_CORE_ONLY=ON)
if [[ -d $DEPS ]]; then
  ARGS+=(-DHARMODT_FETCH_DIR="$DEPS")
else
  note "no $DEPS: fmt, nlohmann_json and GoogleTest must be installed"
fi
step configure 180 cmake -S "$ROOT" -B "$BUILD" "${GEN[@]}" "${ARGS[@]}" -DCMAKE_PREFIX_PATH="$TORCH_PREFIX"
if ((RC != 0)); then
  rm -rf "$BUILD"
  step configure_torch_root 120 cmake -S "$ROOT" -B "$BUILD" "${GEN[@]}" "${ARGS[@]}" \
    -DHARMODT_TORCH_ROOT="$TORCH_ROOT" -DHARMODT_TORCH_CXX11_ABI="$TORCH_ABI"
fi
cp "$BUILD/CMakeCache.txt" "$OUT/" 2>/dev/null || true
if ((RC != 0)); then
  note "configure failed: see configure*.log"
  exit 0
fi

# 3. Build (keep going past a failed file, so one log shows every error).
KEEP=(-k)
((${#GEN[@]})) && KEEP=(-k 0)
step build 360 cmake --build "$BUILD" -j "$JOBS" -- "${KEEP[@]}"
BUILD_RC=$RC
grep -E 'error|FAILED' "$OUT/build.log" | head -100 >"$OUT/build_errors.txt" || true

# 4. The masks, model and train tests. With HARMODT_TEST_DEVICE=cuda the train tests' runs
# (tests/support/tiny_run.h) train on the GPU; the other tests stay on the CPU.
if [[ -n $(ls "$BUILD"/harmodt_*_tests 2>/dev/null) ]]; then
  ((CUDA_OK)) && export HARMODT_TEST_DEVICE=cuda
  export OMP_WAIT_POLICY=PASSIVE
  step tests 240 bash -c "cd '$BUILD' && ctest -j 8 --timeout 120 --output-on-failure"
  grep -E 'tests passed|tests failed|\(Failed\)|\(Timeout\)|Not Run' "$OUT/tests.log" | tee -a "$SUMMARY" || true
  for t in "$BUILD"/harmodt_*_tests; do
    note "$(basename "$t"): $("$t" --gtest_list_tests 2>/dev/null | grep -c '^  ' || true) cases"
  done
else
  note "tests: none built (build rc=$BUILD_RC)"
fi

# 5. Timings (bench/step_timer.cc, no Google Benchmark): ms per paper-preset iteration, masked and
# dense, and s per mask update with N = 50, on CUDA (the masked step uploads the task's packed words
# once per step and unpacks them on the device) and on the CPU for comparison.
if [[ -x $BUILD/step_timer ]]; then
  ((CUDA_OK)) && step timing_cuda 150 "$BUILD/step_timer" --device cuda --preset paper --iters 20 --tasks 50 --updates 2
  ((CUDA_OK)) && grep '^{' "$OUT/timing_cuda.log" | tee -a "$SUMMARY" || true
  step timing_cpu 150 "$BUILD/step_timer" --device cpu --preset paper --iters 5 --tasks 50 --updates 1
  grep '^{' "$OUT/timing_cpu.log" | tee -a "$SUMMARY" || true
else
  note "timing: step_timer not built (build rc=$BUILD_RC)"
fi
note "done, $((DEADLINE - $(date +%s))) s of the budget left"
