// SAC, the locomotion collectors' learner (src/harmodt/collect/sac.h): one gradient update
// (critics, actor, temperature, Polyak targets) and one batched action call, at ant-dir's sizes
// (obs 27, act 8). Args: hidden width, batch. A collection's time is almost all updates (one per
// env step): 100,000 ant-dir transitions at 256 / 256 are 100,000 of BM_SacUpdate/256/256.
// Threads: HARMODT_BENCH_THREADS (default 1, as the collections run).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "bench_main.h"
#include "harmodt/collect/replay_buffer.h"
#include "harmodt/collect/sac.h"

namespace {

using harmodt::collect::ReplayBuffer;
using harmodt::collect::Sac;
using harmodt::collect::SacConfig;

constexpr int kObs = 27, kAct = 8;  // ant-dir

// A buffer of 20,000 random transitions (speed does not depend on their values).
ReplayBuffer& Buffer() {
  static ReplayBuffer* buf = [] {
    const int n = 20000;
    auto* b = new ReplayBuffer(n, kObs, kAct, torch::kCPU, /*seed=*/3);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<float> obs(n * kObs), act(n * kAct), rew(n), next(n * kObs), term(n, 0.0f);
    for (float* v : {obs.data(), next.data()})
      for (int i = 0; i < n * kObs; ++i) v[i] = u(rng);
    for (float& x : act) x = u(rng);
    for (float& x : rew) x = u(rng);
    b->Add(n, obs.data(), act.data(), rew.data(), next.data(), term.data());
    return b;
  }();
  return *buf;
}

SacConfig Config(benchmark::State& st) {
  SacConfig c;
  c.hidden = static_cast<int>(st.range(0));
  c.batch_size = static_cast<int>(st.range(1));
  return c;
}

void BM_SacUpdate(benchmark::State& st) {
  const SacConfig c = Config(st);
  Sac sac(kObs, kAct, c, torch::kCPU, /*seed=*/1);
  ReplayBuffer& buf = Buffer();
  for (int i = 0; i < 20; ++i) sac.Update(buf.Sample(c.batch_size));  // warm the allocator
  for (auto _ : st) benchmark::DoNotOptimize(sac.Update(buf.Sample(c.batch_size)).q_loss);
  st.SetItemsProcessed(st.iterations());  // updates
}
BENCHMARK(BM_SacUpdate)->Args({128, 128})->Args({256, 256})->Unit(benchmark::kMillisecond)->UseRealTime();

// The replay sample alone (part of every update above).
void BM_SacSample(benchmark::State& st) {
  ReplayBuffer& buf = Buffer();
  for (auto _ : st) benchmark::DoNotOptimize(buf.Sample(static_cast<int>(st.range(1))).obs.data_ptr());
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_SacSample)->Args({0, 256})->Unit(benchmark::kMicrosecond)->UseRealTime();

// The optimiser part of one update: LibTorch's Adam steps over tensors of the critics' and the
// actor's shapes (the update runs three Adams: critics, actor, temperature) and the Polyak
// interpolation of the critics' targets. Arg: hidden width (two hidden layers, as SacConfig).
void BM_SacOptimiserSteps(benchmark::State& st) {
  const int64_t h = st.range(0), in = kObs + kAct;
  auto make = [](std::vector<std::vector<int64_t>> shapes) {
    std::vector<torch::Tensor> ps;
    for (auto& s : shapes) {
      ps.push_back(torch::randn(s).requires_grad_());
      ps.back().mutable_grad() = torch::randn(s);
    }
    return ps;
  };
  // Critics: [E, in, out] weights and [E, 1, out] biases per layer; actor: Linear layers.
  auto critic = make({{2, in, h}, {2, 1, h}, {2, h, h}, {2, 1, h}, {2, h, 1}, {2, 1, 1}});
  auto target = make({{2, in, h}, {2, 1, h}, {2, h, h}, {2, 1, h}, {2, h, 1}, {2, 1, 1}});
  auto actor = make({{h, kObs}, {h}, {h, h}, {h}, {kAct, h}, {kAct}, {kAct, h}, {kAct}});
  torch::optim::Adam copt(critic, torch::optim::AdamOptions(3e-4));
  torch::optim::Adam aopt(actor, torch::optim::AdamOptions(3e-4));
  for (auto _ : st) {
    copt.step();
    aopt.step();
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < critic.size(); ++i) target[i].lerp_(critic[i], 0.005);
  }
  int64_t n = 0;
  for (auto& p : critic) n += p.numel();
  for (auto& p : actor) n += p.numel();
  st.counters["params"] = static_cast<double>(n);
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_SacOptimiserSteps)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();

// One stochastic action call for the collector's 4 environments.
void BM_SacAct(benchmark::State& st) {
  const SacConfig c = Config(st);
  Sac sac(kObs, kAct, c, torch::kCPU, /*seed=*/1);
  auto obs = torch::rand({4, kObs});
  for (auto _ : st) benchmark::DoNotOptimize(sac.Act(obs, /*deterministic=*/false).data_ptr());
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_SacAct)->Args({256, 256})->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  return harmodt::bench::RunBenchmarks(argc, argv, harmodt::bench::BenchThreads(1));
}
