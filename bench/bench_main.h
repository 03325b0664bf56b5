// The set-up and main() shared by the Google Benchmark programs that train or update networks:
// malloc and LibTorch configured as the CLI does (apps/harmodt/main.cc), and the OpenBLAS kernel set
// in the printed context, so that a figure says which kernels it ran with.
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

inline int RunBenchmarks(int argc, char** argv, int threads) {
  core::ConfigureMalloc();
  core::ConfigureTorch(threads);
  benchmark::AddCustomContext("blas_kernels", core::BlasCore());
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}

}  // namespace harmodt::bench
