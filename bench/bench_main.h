// The set-up and main() shared by the Google Benchmark programs that train or update networks:
// OpenMP's passive wait, malloc and LibTorch configured as the CLI does (apps/harmodt/main.cc), and
// the OpenBLAS kernel set and wait policy in the printed context, so that a figure says what it ran
// with.
#pragma once
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "harmodt/core/threads.h"
#include "harmodt/core/torch_setup.h"

namespace harmodt::bench {

// HARMODT_BENCH_THREADS, else `fallback`.
inline int BenchThreads(int fallback) {
  const char* t = std::getenv("HARMODT_BENCH_THREADS");
  return t ? std::atoi(t) : fallback;
}

// Beside a busy process, libgomp's default (spinning) wait made a 2-thread masked training step
// about 10x slower; the passive wait (core/threads.h) re-executes the program once, keeping a
// policy the user set.
inline void UsePassiveWait(char** argv) { core::UsePassiveOpenMpWait(argv); }

inline int RunBenchmarks(int argc, char** argv, int threads) {
  UsePassiveWait(argv);
  core::ConfigureMalloc();
  core::ConfigureTorch(threads);
  benchmark::AddCustomContext("blas_kernels", core::BlasCore());
  benchmark::AddCustomContext("omp_wait_policy", core::OpenMpWaitPolicy());
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}

}  // namespace harmodt::bench
