// The evaluator's two engines in one run (eval/evaluator.h, eval.engine): policy-steps/s of
// eval::Evaluate with the packed engine (harmodt_infer's kernels) and with LibTorch, on MT10 (10
// tasks in one wave) at the small preset for 1, 3, 10 and 25 episodes per task (10 to 250 rows per
// step), and at the paper preset for 3; HarmoDT-F (one mask group per task) and Prompt-DT (one
// group); and on MT50 (five waves of 10 tasks) at the small preset for 10 episodes per task, the
// MT50 study's evaluation. Untrained weights and random-action prompts (speed does not depend on them).
// One iteration is one whole evaluation; its time is the evaluator's wall time (environments, the
// packing of the weights and the prompts' keys and values included; an untimed 2-step evaluation
// first, so neither engine pays for the process's fresh heap pages), and the counter
// policy_steps_per_s its rate. HARMODT_BENCH_STEPS (default 150) steps per episode,
// HARMODT_BENCH_THREADS (default 2) threads. On a shared machine run with
// --benchmark_repetitions=N --benchmark_enable_random_interleaving=true and read the medians.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include "bench_main.h"
#include "harmodt/envs/env.h"
#include "harmodt/eval/evaluator.h"
#include "harmodt/infer/gemm.h"
#include "support.h"

namespace {
using namespace harmodt;

int Steps() {
  const char* s = std::getenv("HARMODT_BENCH_STEPS");
  return s ? std::atoi(s) : 150;
}

// The suite's prompt data (every training task), made on first use and kept for the process.
const data::Dataset& DataOf(const std::string& suite) {
  static std::map<std::string, data::Dataset> data;
  auto it = data.find(suite);
  if (it == data.end()) {
    const envs::Family& f = envs::FindFamily(suite);
    it = data.emplace(suite, bench::PromptData(f, static_cast<int>(f.train_tasks.size()))).first;
  }
  return it->second;
}

// One untrained run per (suite, preset, method), made on first use and kept for the process.
const bench::Setup& SetupOf(const std::string& suite, const std::string& preset, const std::string& method) {
  static std::map<std::string, std::unique_ptr<bench::Setup>> setups;
  auto& s = setups[suite + "/" + preset + "/" + method];
  if (!s) s = bench::MakeSetup(envs::FindFamily(suite), DataOf(suite), preset, method);
  return *s;
}

void BM_Eval(benchmark::State& state, const std::string& engine, const std::string& suite,
             const std::string& preset, const std::string& method) {
  const data::Dataset& ds = DataOf(suite);
  const bench::Setup& s = SetupOf(suite, preset, method);
  eval::EvalOptions o;
  o.episodes = static_cast<int>(state.range(0));
  o.max_steps = Steps();
  o.threads = bench::BenchThreads(2);
  o.engine = engine;
  {  // untimed: the process's first evaluation of a shape pays for fresh heap pages (environments)
    eval::EvalOptions warm = o;
    warm.max_steps = 2;
    eval::Evaluate(s.view, ds, warm);
  }
  int64_t steps = 0;
  double wall = 0;
  for (auto _ : state) {
    const eval::EvalResult r = eval::Evaluate(s.view, ds, o);
    state.SetIterationTime(r.wall_s);
    steps += r.policy_steps, wall += r.wall_s;
  }
  state.counters["policy_steps_per_s"] = steps / wall;
  // Rows of one wave's step: its tasks times the episodes per task.
  state.counters["rows"] = static_cast<double>(std::min<size_t>(ds.tasks.size(), o.wave_tasks)) * o.episodes;
}

#define ENGINES(name, suite, preset, method, ...)                                \
  BENCHMARK_CAPTURE(BM_Eval, packed_##name, "packed", suite, preset, method)     \
  __VA_ARGS__->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);    \
  BENCHMARK_CAPTURE(BM_Eval, libtorch_##name, "libtorch", suite, preset, method) \
  __VA_ARGS__->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond)

ENGINES(small_harmodt_f, "mt10", "small", "harmodt-f", ->Arg(1)->Arg(3)->Arg(10)->Arg(25));
ENGINES(small_prompt_dt, "mt10", "small", "prompt-dt", ->Arg(1)->Arg(3)->Arg(10)->Arg(25));
ENGINES(paper_harmodt_f, "mt10", "paper", "harmodt-f", ->Arg(3));
ENGINES(paper_prompt_dt, "mt10", "paper", "prompt-dt", ->Arg(3));
ENGINES(mt50_small_harmodt_f, "mt50", "small", "harmodt-f", ->Arg(10));
ENGINES(mt50_small_prompt_dt, "mt50", "small", "prompt-dt", ->Arg(10));

}  // namespace

int main(int argc, char** argv) {
  benchmark::AddCustomContext("infer_kernel", infer::GemmKernelName(infer::AutoGemmKernel()));
  return harmodt::bench::RunBenchmarks(argc, argv, harmodt::bench::BenchThreads(2));
}
