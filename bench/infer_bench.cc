// Deployment latency: one Act call (the next action of `batch` episodes stepping together) of an
// exported policy in harmodt_infer (no LibTorch) against the LibTorch policy (eval/policy.h) on the
// same weights, same task and same inputs, in the same process. The window is full (K = 20 steps
// of context: 59 main tokens after a 15-token prompt), the steady state of an episode.
// Untrained HarmoDT-F weights with 80% ERK masks, cheetah-vel (S = 20, A = 6); the small and paper
// presets; batch 1 and 32. Threads: OMP_NUM_THREADS (set 1 for single-core latency).
// HARMODT_INFER_GEMM=blas runs harmodt_infer's products on sgemm instead of its packed kernel, and
// OPENBLAS_CORETYPE pins the kernel set of the LibTorch side (state it with the figures).
// Counters: us_per_action (time per call / batch) and the .hdtp size (file_MB).
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <random>

#include "harmodt/core/threads.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/eval/export.h"
#include "harmodt/eval/policy.h"
#include "harmodt/infer/gemm.h"
#include "harmodt/infer/policy.h"
#include "support.h"

namespace {
using namespace harmodt;

template <class P>
void Run(benchmark::State& state, P& p, int batch, int S, int A) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> obs(size_t(batch) * S), act(size_t(batch) * A);
  for (float& x : obs) x = u(rng);
  std::vector<double> rew(batch, 0.5);
  p.Reset(batch);
  for (int t = 0; t < 25; ++t) p.Act(obs.data(), rew.data(), act.data());  // fill the K = 20 window
  for (auto _ : state) {
    p.Act(obs.data(), rew.data(), act.data());
    benchmark::DoNotOptimize(act.data());
  }
  // batch * 1e-6 actions per iteration, as a rate inverted: microseconds per action.
  state.counters["us_per_action"] = benchmark::Counter(
      batch * 1e-6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_Act(benchmark::State& state, const std::string& impl, const std::string& preset) {
  const int batch = static_cast<int>(state.range(0));
  const envs::Family& f = envs::FindFamily("cheetah-vel");
  static const data::Dataset ds = bench::PromptData(f, 10);
  auto s = bench::MakeSetup(f, ds, preset, "harmodt-f");
  const std::string task = ds.tasks[0].name;
  if (impl == "torch") {
    eval::Policy p(s->view, ds, task, batch);
    Run(state, p, batch, f.obs_dim, f.act_dim);
  } else {
    const std::string bytes = infer::Serialize(eval::ExportPolicy(s->view, ds, task, "bench"));
    s.reset();  // only the parsed file stays
    infer::Policy p(infer::Parse(bytes, "bench"), batch);
    state.counters["file_MB"] = bytes.size() / 1e6;
    Run(state, p, batch, f.obs_dim, f.act_dim);
  }
}

// One product y [n, out] = x [n, in] W^T of the model's shapes, on the packed kernel and on sgemm
// (infer/gemm.h); counter GFLOPS = 2 n out in per call. The packed weight is laid out before the loop,
// as at load.
void BM_Gemm(benchmark::State& state, infer::GemmKernel kernel) {
  const int n = static_cast<int>(state.range(0)), out = static_cast<int>(state.range(1));
  const int in = static_cast<int>(state.range(2));
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> w(size_t(out) * in), x(size_t(n) * in), y(size_t(n) * out);
  for (float& v : w) v = u(rng);
  for (float& v : x) v = u(rng);
  const infer::PackedWeight pw(w.data(), out, in, kernel);
  for (auto _ : state) {
    pw.Multiply(n, x.data(), in, false, y.data(), out);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["GFLOPS"] =
      benchmark::Counter(2e-9 * n * out * in, benchmark::Counter::kIsIterationInvariantRate);
}
// {n, out, in}: the paper preset's qkv, fc and fc2 over the 59-token window, the small preset's qkv,
// and the paper's qkv at batch 32.
#define GEMM_SHAPES           \
  ->Args({59, 768, 256})      \
      ->Args({59, 1024, 256}) \
      ->Args({59, 256, 1024}) \
      ->Args({59, 384, 128})  \
      ->Args({1888, 768, 256})
BENCHMARK_CAPTURE(BM_Gemm, packed, infer::AutoGemmKernel()) GEMM_SHAPES->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Gemm, sgemm, infer::GemmKernel::kBlas) GEMM_SHAPES->Unit(benchmark::kMicrosecond);

BENCHMARK_CAPTURE(BM_Act, torch_small, "torch", "small")->Arg(1)->Arg(32)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Act, infer_small, "infer", "small")->Arg(1)->Arg(32)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Act, torch_paper, "torch", "paper")->Arg(1)->Arg(32)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Act, infer_paper, "infer", "paper")->Arg(1)->Arg(32)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  core::UsePassiveOpenMpWait(argv);  // core/threads.h: robust beside a busy process
  core::ConfigureMalloc();
  const char* t = std::getenv("OMP_NUM_THREADS");
  core::ConfigureTorch(t ? std::atoi(t) : 1);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
