// Env steps/s per family: raw physics (frame_skip x mj_step on the same model, no env code), one
// env instance (Step and the allocation-free StepInto), and VectorEnv with 1 and 2 threads.
// One item = one control step of one instance. Families are registered at run time, so the
// manipulation suite appears here once it registers.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "harmodt/core/threads.h"
#include "harmodt/envs/env.h"
#include "harmodt/envs/mujoco/mj_env.h"
#include "harmodt/envs/vector_env.h"

namespace {

using harmodt::envs::Env;
using harmodt::envs::Family;
using harmodt::envs::StepResult;
using harmodt::envs::mujoco::MjEnv;

// A deterministic pseudo-random action sequence (same for every benchmark).
void FillActions(float* a, int n, uint64_t t) {
  for (int i = 0; i < n; ++i) a[i] = ((t * 7919 + i * 104729) % 2001) / 1000.0f - 1.0f;
}

void BM_RawPhysics(benchmark::State& state, const Family* f) {
  auto env = f->make(0);
  auto* mj = dynamic_cast<MjEnv*>(env.get());
  env->Reset(0);
  mjModel* m = mj->mutable_model();
  mjData* d = mj->mutable_data();
  const int skip = mj->frame_skip();
  std::vector<float> a(m->nu);
  uint64_t t = 0;
  for (auto _ : state) {
    FillActions(a.data(), m->nu, t++);
    for (int i = 0; i < m->nu; ++i) d->ctrl[i] = a[i];
    for (int k = 0; k < skip; ++k) mj_step(m, d);
    if (t % 200 == 0) env->Reset(t);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_EnvStep(benchmark::State& state, const Family* f) {
  auto env = f->make(0);
  std::vector<float> a(env->ActionSpace().dim);
  env->Reset(0);
  uint64_t t = 0;
  for (auto _ : state) {
    FillActions(a.data(), a.size(), t++);
    StepResult r = env->Step(a);
    if (r.terminated || r.truncated) env->Reset(t);
    benchmark::DoNotOptimize(r.reward);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_EnvStepInto(benchmark::State& state, const Family* f) {
  auto env = f->make(0);
  std::vector<float> a(env->ActionSpace().dim), obs(env->ObservationSpace().dim);
  StepResult r;
  env->ResetInto(0, obs.data());
  uint64_t t = 0;
  for (auto _ : state) {
    FillActions(a.data(), a.size(), t++);
    env->StepInto(a.data(), obs.data(), &r);
    if (r.terminated || r.truncated) env->ResetInto(t, obs.data());
    benchmark::DoNotOptimize(r.reward);
  }
  state.SetItemsProcessed(state.iterations());
}

// args: {instances, threads}
void BM_VectorEnv(benchmark::State& state, const Family* f) {
  const int n = state.range(0), threads = state.range(1);
  std::vector<int> tasks;
  for (int i = 0; i < n; ++i) tasks.push_back(i % f->tasks.size());
  auto vec = harmodt::envs::VectorEnv::Make(*f, tasks, {threads, /*auto_reset=*/true});
  std::vector<uint64_t> seeds(n);
  for (int i = 0; i < n; ++i) seeds[i] = i;
  vec->Reset(seeds);
  uint64_t t = 0;
  for (auto _ : state) {
    FillActions(vec->actions(), n * vec->act_dim(), t++);
    vec->Step();
  }
  state.SetItemsProcessed(state.iterations() * n);
}

}  // namespace

int main(int argc, char** argv) {
  harmodt::core::UsePassiveOpenMpWait(argv);  // core/threads.h: robust beside a busy process
  for (const Family& f : harmodt::envs::Families()) {
    if (f.name.find('/') != std::string::npos) continue;  // single-task aliases (mt50/reach)
    auto probe = f.make(0);
    if (dynamic_cast<MjEnv*>(probe.get()) == nullptr) continue;
    const Family* fp = &f;
    benchmark::RegisterBenchmark(("RawPhysics/" + f.name).c_str(), BM_RawPhysics, fp);
    benchmark::RegisterBenchmark(("EnvStep/" + f.name).c_str(), BM_EnvStep, fp);
    benchmark::RegisterBenchmark(("EnvStepInto/" + f.name).c_str(), BM_EnvStepInto, fp);
    benchmark::RegisterBenchmark(("VectorEnv/" + f.name).c_str(), BM_VectorEnv, fp)
        ->ArgNames({"n", "threads"})
        ->Args({16, 1})
        ->Args({16, 2})
        ->UseRealTime();
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
