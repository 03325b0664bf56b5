// Manipulation suite steps/s: the whole mt50 family (one instance per registered task) under the
// VectorEnv with 1 and 2 threads, plus one instance of a single task (mt50/pick-place) alone.
// One item = one control step (5 physics steps) of one instance; auto reset at the horizon.
#include <benchmark/benchmark.h>

#include <vector>

#include "harmodt/core/threads.h"
#include "harmodt/envs/env.h"
#include "harmodt/envs/vector_env.h"

namespace {

using harmodt::envs::FindFamily;
using harmodt::envs::StepResult;

// Deterministic pseudo-random actions in [-1, 1] (same sequence for every run).
void FillActions(float* a, int n, uint64_t t) {
  for (int i = 0; i < n; ++i) a[i] = ((t * 7919 + i * 104729) % 2001) / 1000.0f - 1.0f;
}

// args: {threads}
void BM_Mt50Vector(benchmark::State& state) {
  const auto& f = FindFamily("mt50");
  std::vector<int> tasks;
  for (size_t i = 0; i < f.tasks.size(); ++i) tasks.push_back(static_cast<int>(i));
  const int n = static_cast<int>(tasks.size());
  auto vec =
      harmodt::envs::VectorEnv::Make(f, tasks, {static_cast<int>(state.range(0)), /*auto_reset=*/true});
  std::vector<uint64_t> seeds(n);
  for (int i = 0; i < n; ++i) seeds[i] = i;
  vec->Reset(seeds);
  uint64_t t = 0;
  for (auto _ : state) {
    FillActions(vec->actions(), n * vec->act_dim(), t++);
    vec->Step();
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["tasks"] = n;
}
BENCHMARK(BM_Mt50Vector)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_SingleTaskStepInto(benchmark::State& state) {
  auto env = FindFamily("mt50/pick-place").make(0);
  std::vector<float> a(4), obs(39);
  StepResult r;
  env->ResetInto(0, obs.data());
  uint64_t t = 0;
  for (auto _ : state) {
    FillActions(a.data(), 4, t++);
    env->StepInto(a.data(), obs.data(), &r);
    if (r.terminated || r.truncated) env->ResetInto(t, obs.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SingleTaskStepInto);

}  // namespace

int main(int argc, char** argv) {
  harmodt::core::UsePassiveOpenMpWait(argv);  // core/threads.h: robust beside a busy process
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
