// Evaluation speed: policy-steps/s for 10 tasks x 10 episodes at the paper and small presets,
// batched (one forward per mask group per step, prompt K/V cached) vs one episode at a time
// (batch-1 forward of the full prompt + left-padded K context every step, the reference's way).
// Untrained weights (speed does not depend on them); cheetah-vel envs (K = 20, K* = 5: 75 tokens).
// HARMODT_BENCH_STEPS (default 60) steps per episode (0 skips this table), HARMODT_BENCH_THREADS
// (default 2).
// Second table, the shape users evaluate at: the paper preset on MT50, 50 tasks x 10
// episodes, in waves of 10, 25 and 50 tasks (100 to 500 rows per forward), HARMODT_BENCH_MT50_STEPS
// (default 30) steps per episode; 0 skips it. HARMODT_BENCH_WAVE=N runs only waves of N tasks,
// HARMODT_BENCH_METHOD=NAME only that method.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "harmodt/core/threads.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/envs/env.h"
#include "harmodt/eval/evaluator.h"
#include "harmodt/masks/masked_params.h"
#include "harmodt/run/method.h"
#include "support.h"

namespace {
using namespace harmodt;
using bench::MakeSetup;
using bench::PromptData;
using bench::Setup;

int EnvInt(const char* name, int def) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : def;
}

double Rate(const Setup& s, const data::Dataset& ds, bool batched, bool cache, int episodes, int steps,
            int threads) {
  eval::EvalOptions o;
  o.episodes = episodes;
  o.max_steps = steps;
  o.threads = threads;
  o.batched = batched;
  o.prompt_cache = cache;
  o.pad_context = !cache;
  const eval::EvalResult r = eval::Evaluate(s.view, ds, o);
  return r.policy_steps / r.wall_s;
}

// Table 1: cheetah-vel, 10 tasks, single vs batched and plain vs cached.
void CheetahTable(int steps, int threads) {
  const envs::Family& f = envs::FindFamily("cheetah-vel");
  const data::Dataset ds = PromptData(f, 10);
  std::printf("eval_bench: 10 tasks, %d steps per episode, %d threads (policy-steps/s)\n", steps, threads);
  std::printf("%-7s %-10s %14s %14s %14s %14s %8s\n", "preset", "method", "single+plain", "single+cache",
              "batch10+plain", "batch10+cache", "speedup");
  for (const char* preset : {"small", "paper"}) {
    for (const char* method : {"harmodt-f", "prompt-dt"}) {
      auto s = MakeSetup(f, ds, preset, method);
      // One episode at a time: 1 episode per task is enough for a rate (10 x steps policy steps).
      const double single_plain = Rate(*s, ds, false, false, 1, steps, threads);
      const double single_cache = Rate(*s, ds, false, true, 1, steps, threads);
      const double batch_plain = Rate(*s, ds, true, false, 10, steps, threads);
      const double batch_cache = Rate(*s, ds, true, true, 10, steps, threads);
      std::printf("%-7s %-10s %14.1f %14.1f %14.1f %14.1f %7.2fx\n", preset, method, single_plain,
                  single_cache, batch_plain, batch_cache, batch_cache / single_plain);
      std::fflush(stdout);
    }
  }
}

// Table 2: MT50 at the paper preset in waves of 10, 25 and 50 tasks.
void Mt50Table(int steps, int threads) {
  const envs::Family& mt50 = envs::FindFamily("mt50");
  const data::Dataset ds50 = PromptData(mt50, static_cast<int>(mt50.train_tasks.size()));
  std::printf(
      "\nmt50, paper preset: %zu tasks x 10 episodes, %d steps per episode, %d threads (policy-steps/s)\n",
      ds50.tasks.size(), steps, threads);
  std::printf("%-10s %12s %12s %12s\n", "method", "wave10", "wave25", "wave50");
  const char* only = std::getenv("HARMODT_BENCH_METHOD");  // e.g. harmodt-f: only that method
  for (const char* method : {"harmodt-f", "prompt-dt"}) {
    if (only != nullptr && std::string(only) != method) continue;
    auto s = MakeSetup(mt50, ds50, "paper", method);
    std::printf("%-10s", method);
    for (int wave : {10, 25, 50}) {
      if (EnvInt("HARMODT_BENCH_WAVE", wave) != wave) {  // HARMODT_BENCH_WAVE=N: only that wave
        std::printf(" %12s", "-");
        continue;
      }
      eval::EvalOptions o;
      o.episodes = 10;
      o.max_steps = steps;
      o.threads = threads;
      o.wave_tasks = wave;
      const eval::EvalResult r = eval::Evaluate(s->view, ds50, o);
      std::printf(" %12.1f", r.policy_steps / r.wall_s);
      std::fflush(stdout);
    }
    std::printf("\n");
  }
}

}  // namespace

int main(int, char** argv) {
  core::UsePassiveOpenMpWait(argv);  // core/threads.h: robust beside a busy process
  const int threads = EnvInt("HARMODT_BENCH_THREADS", 2), steps = EnvInt("HARMODT_BENCH_STEPS", 60);
  core::ConfigureMalloc();  // as the CLI does (apps/harmodt/main.cc)
  core::ConfigureTorch(threads);
  if (steps > 0) CheetahTable(steps, threads);
  const int mt50_steps = EnvInt("HARMODT_BENCH_MT50_STEPS", 30);
  if (mt50_steps > 0) Mt50Table(mt50_steps, threads);
  return 0;
}
