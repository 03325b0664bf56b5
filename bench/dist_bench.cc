// The all-reduce of the distributed step (docs/distributed.md): c10d Gloo between two ranks on
// loopback (two threads of this process, each with its own Gloo context and TCP pair), summing
// float32 buffers of the sizes one step sends: the paper preset's 4.7M masked entries (19 MB), the
// small preset's 0.6M, and a small one for the latency floor.
//
//   build/dist_bench --benchmark_min_time=1
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <atomic>
#include <thread>

#include "harmodt/core/threads.h"
#include "harmodt/dist/group.h"
#include "harmodt/dist/launch.h"

namespace {

using harmodt::dist::Env;
using harmodt::dist::Group;

void BM_AllReduceTwoRanks(benchmark::State& st) {
  const int64_t n = st.range(0);
  constexpr int kIters = 30;  // fixed: the partner rank must run the same number of collectives
  const int port = harmodt::dist::FreePort();
  std::atomic<bool> failed{false};
  std::thread partner([&] {
    try {
      Env e;
      e.rank = 1, e.world = 2, e.master_port = port;
      Group g(e);
      auto t = torch::ones({n});
      for (int i = 0; i < kIters + 1; ++i) g.AllReduceSum(t, "bench");
    } catch (...) {
      failed = true;
    }
  });
  Env e;
  e.rank = 0, e.world = 2, e.master_port = port;
  Group g(e);
  auto t = torch::ones({n});
  g.AllReduceSum(t, "bench");  // warm-up: connections and buffers
  for (auto _ : st) g.AllReduceSum(t, "bench");
  partner.join();
  if (failed) st.SkipWithError("the partner rank failed");
  st.SetBytesProcessed(st.iterations() * n * static_cast<int64_t>(sizeof(float)));
  st.counters["MB"] = static_cast<double>(n) * sizeof(float) / 1e6;
}
BENCHMARK(BM_AllReduceTwoRanks)
    ->Arg(4096)
    ->Arg(595072)   // small preset, masked set (MT10 run)
    ->Arg(4739072)  // paper preset: the 4.7M masked entries (19 MB)
    ->Iterations(30)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  harmodt::core::UsePassiveOpenMpWait(argv);  // core/threads.h: robust beside a busy process
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
