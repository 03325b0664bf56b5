// Training-speed benchmarks: ms per iteration (masked HarmoDT step and dense Prompt-DT step) at the
// paper and small presets, seconds per mask update (N = 5 and 50) with the selection measured
// apart from the gradient passes, and a plain fp32 matmul measured in the same run as the limit.
// Batch 8, K = 20, K* = 5 (75 tokens), obs 39, act 4, as in the paper's Meta-World setting.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <random>

#include "bench_main.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/data/synthetic.h"
#include "harmodt/infer/gemm.h"
#include "harmodt/masks/mask_updater.h"
#include "harmodt/model/bf16_gemm.h"
#include "harmodt/model/row_kernels.h"
#include "harmodt/train/trainer.h"
#include "train_setup.h"

namespace {
using harmodt::run::RunConfig;
using harmodt::train::Trainer;

// Standard-normal inputs, drawn in call order from one seeded stream.
struct NormalDraws {
  std::mt19937 rng{0};
  std::normal_distribution<float> nd;
  std::vector<float> operator()(size_t n) {
    std::vector<float> v(n);
    for (auto& x : v) x = nd(rng);
    return v;
  }
};

int Threads() { return harmodt::bench::BenchThreads(2); }

harmodt::data::Dataset& Data(int tasks) {
  static std::map<int, harmodt::data::Dataset> cache;
  auto it = cache.find(tasks);
  if (it == cache.end()) it = cache.emplace(tasks, harmodt::bench::MetaWorldShapedTasks(tasks)).first;
  return it->second;
}

RunConfig Config(const std::string& preset, const std::string& method) {
  RunConfig c = harmodt::bench::TimedRunConfig(preset, method);
  c.train.threads = Threads();
  return c;
}

void BM_Matmul(benchmark::State& st) {
  harmodt::core::ConfigureTorch(Threads());
  const int64_t n = st.range(0), k = st.range(1), m = st.range(2);
  auto a = torch::randn({n, k}), b = torch::randn({k, m});
  auto c = torch::empty({n, m});
  for (auto _ : st) {
    torch::mm_out(c, a, b);
    benchmark::DoNotOptimize(c.data_ptr<float>());
  }
  st.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * k * m, benchmark::Counter::kIsIterationInvariantRate,
                                              benchmark::Counter::kIs1000);
  st.counters["GFLOP/s"].value /= 1e9;
}
BENCHMARK(BM_Matmul)
    ->Args({1024, 1024, 1024})
    ->Args({600, 256, 1024})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The matmuls of one paper-size iteration's linear layers alone, at their own shapes (600 token
// rows): forward addmm, input gradient and weight gradient of the qkv, projection and two MLP
// linears, times 6 layers. Their rate is the limit the whole iteration can approach.
void BM_PaperIterationLinearsOnly(benchmark::State& st) {
  harmodt::core::ConfigureTorch(Threads());
  const int64_t M = 8 * 75, D = 256;
  struct Lin {
    torch::Tensor x, w, b, dy, y, dx, dw;
  };
  std::vector<Lin> lins;
  double flops = 0;
  for (auto [in, out] :
       std::vector<std::pair<int64_t, int64_t>>{{D, 3 * D}, {D, D}, {D, 4 * D}, {4 * D, D}}) {
    lins.push_back({torch::randn({M, in}), torch::randn({out, in}), torch::randn({out}),
                    torch::randn({M, out}), torch::empty({M, out}), torch::empty({M, in}),
                    torch::empty({out, in})});
    flops += 3 * 2.0 * M * in * out;
  }
  for (auto _ : st)
    for (int layer = 0; layer < 6; ++layer)
      for (auto& l : lins) {
        torch::addmm_out(l.y, l.b, l.x, l.w.t());
        torch::mm_out(l.dx, l.dy, l.w);
        torch::mm_out(l.dw, l.dy.t(), l.x);
      }
  st.counters["GFLOP"] = 6 * flops / 1e9;
  st.counters["GFLOP/s"] = benchmark::Counter(6 * flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PaperIterationLinearsOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

using harmodt::model::RowProduct;  // the fused block's products: fp32 (sgemm) or bf16

bool SkipWithoutBf16(benchmark::State& st, bool bf16) {
  if (bf16 && !harmodt::model::HasBf16Products()) {
    st.SkipWithError("no AVX512_BF16");
    return true;
  }
  return false;
}

// One forward product of the fused block's half batch (300 rows of the small preset: B = 4
// segments of 75 tokens), y = x W^T, through single-threaded sgemm (what the fused block calls), the
// bf16 kernel, and harmodt_infer's packed AVX-512 kernel with W packed inside the loop (training
// weights change every step, so a step would pack them again). Arguments: in, out.
enum class Engine { kSgemm, kBf16, kPacked };
void ForwardProduct(benchmark::State& st, Engine engine) {
  if (SkipWithoutBf16(st, engine == Engine::kBf16)) return;
  harmodt::core::ConfigureTorch(1);
  const int R = 300, in = static_cast<int>(st.range(0)), out = static_cast<int>(st.range(1));
  NormalDraws draw;
  const std::vector<float> x = draw(static_cast<size_t>(R) * in), w = draw(static_cast<size_t>(out) * in);
  std::vector<float> y(static_cast<size_t>(R) * out);
  for (auto _ : st) {
    if (engine == Engine::kPacked) {
      const harmodt::infer::PackedWeight pw(w.data(), out, in, harmodt::infer::GemmKernel::kAvx512);
      pw.Multiply(R, x.data(), in, false, y.data(), out);
    } else {
      RowProduct(engine == Engine::kBf16, false, true, R, out, in, x.data(), in, w.data(), in, y.data(), out);
    }
    benchmark::DoNotOptimize(y.data());
  }
  st.counters["GFLOP/s"] =
      benchmark::Counter(2.0 * R * in * out / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}
void BM_ForwardProductSgemm(benchmark::State& st) { ForwardProduct(st, Engine::kSgemm); }
void BM_ForwardProductBf16(benchmark::State& st) { ForwardProduct(st, Engine::kBf16); }
void BM_ForwardProductPacked(benchmark::State& st) {
  if (harmodt::infer::AutoGemmKernel() != harmodt::infer::GemmKernel::kAvx512) {
    st.SkipWithError("no AVX-512F");
    return;
  }
  ForwardProduct(st, Engine::kPacked);
}
// The small preset's four linear layers (in, out): q|k|v, c_proj, c_fc, the MLP's c_proj.
void ForwardProductShapes(benchmark::internal::Benchmark* b) {
  for (auto [in, out] : {std::pair{128, 384}, std::pair{128, 128}, std::pair{128, 512}, std::pair{512, 128}})
    b->Args({in, out});
  b->UseRealTime();
}
BENCHMARK(BM_ForwardProductSgemm)->Apply(ForwardProductShapes);
BENCHMARK(BM_ForwardProductBf16)->Apply(ForwardProductShapes);
BENCHMARK(BM_ForwardProductPacked)->Apply(ForwardProductShapes);

// The backward products of the same layers, as the fused block calls them: the input gradient
// dX = dY W ([300 x out] by [out x in]) and the weight gradient dW = dY^T X ([out x 300] by
// [300 x in], a reduction over the rows), in fp32 (sgemm) or bf16. Arguments: in, out.
void BackwardProduct(benchmark::State& st, bool weight, bool bf16) {
  if (SkipWithoutBf16(st, bf16)) return;
  harmodt::core::ConfigureTorch(1);
  const int R = 300, in = static_cast<int>(st.range(0)), out = static_cast<int>(st.range(1));
  NormalDraws draw;
  const std::vector<float> x = draw(static_cast<size_t>(R) * in), w = draw(static_cast<size_t>(out) * in),
                           dy = draw(static_cast<size_t>(R) * out);
  std::vector<float> g(static_cast<size_t>(R) * in + static_cast<size_t>(out) * in);
  for (auto _ : st) {
    if (weight)
      RowProduct(bf16, true, false, out, in, R, dy.data(), out, x.data(), in, g.data(), in);
    else
      RowProduct(bf16, false, false, R, in, out, dy.data(), out, w.data(), in, g.data(), in);
    benchmark::DoNotOptimize(g.data());
  }
  st.counters["GFLOP/s"] =
      benchmark::Counter(2.0 * R * in * out / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}
void BM_BackwardProductInput(benchmark::State& st) { BackwardProduct(st, false, false); }
void BM_BackwardProductWeight(benchmark::State& st) { BackwardProduct(st, true, false); }
void BM_BackwardProductInputBf16(benchmark::State& st) { BackwardProduct(st, false, true); }
void BM_BackwardProductWeightBf16(benchmark::State& st) { BackwardProduct(st, true, true); }
BENCHMARK(BM_BackwardProductInput)->Apply(ForwardProductShapes);
BENCHMARK(BM_BackwardProductWeight)->Apply(ForwardProductShapes);
BENCHMARK(BM_BackwardProductInputBf16)->Apply(ForwardProductShapes);
BENCHMARK(BM_BackwardProductWeightBf16)->Apply(ForwardProductShapes);

void TrainIteration(benchmark::State& st, const std::string& preset, const std::string& method,
                    const std::string& kernels = "fused", const std::string& precision = "fp32") {
  if (SkipWithoutBf16(st, precision == "bf16")) return;
  RunConfig c = Config(preset, method);
  c.train.kernels = kernels;
  c.train.precision = precision;
  Trainer tr(c, Data(5));
  for (int i = 0; i < 3; ++i) tr.TrainStep(i % 5);  // warm-up: allocator and caches
  int task = 0;
  for (auto _ : st) tr.TrainStep(task++ % 5);
  // forward + backward = 3x the forward matmul FLOPs
  const double flops = 3.0 * tr.model()->ForwardFlops(8);
  st.counters["GFLOP"] = flops / 1e9;
  st.counters["GFLOP/s"] = benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}
void BM_TrainIterPaperMasked(benchmark::State& st) { TrainIteration(st, "paper", "harmodt-f"); }
void BM_TrainIterPaperDense(benchmark::State& st) { TrainIteration(st, "paper", "prompt-dt"); }
void BM_TrainIterSmallMasked(benchmark::State& st) { TrainIteration(st, "small", "harmodt-f"); }
void BM_TrainIterSmallDense(benchmark::State& st) { TrainIteration(st, "small", "prompt-dt"); }
// The same steps on LibTorch's ops (train.kernels = libtorch, the reference).
void BM_TrainIterPaperMaskedLibtorch(benchmark::State& st) {
  TrainIteration(st, "paper", "harmodt-f", "libtorch");
}
void BM_TrainIterSmallMaskedLibtorch(benchmark::State& st) {
  TrainIteration(st, "small", "harmodt-f", "libtorch");
}
void BM_TrainIterSmallDenseLibtorch(benchmark::State& st) {
  TrainIteration(st, "small", "prompt-dt", "libtorch");
}
// The same fused steps with train.precision = bf16.
void BM_TrainIterPaperMaskedBf16(benchmark::State& st) {
  TrainIteration(st, "paper", "harmodt-f", "fused", "bf16");
}
void BM_TrainIterSmallMaskedBf16(benchmark::State& st) {
  TrainIteration(st, "small", "harmodt-f", "fused", "bf16");
}
void BM_TrainIterSmallDenseBf16(benchmark::State& st) {
  TrainIteration(st, "small", "prompt-dt", "fused", "bf16");
}
BENCHMARK(BM_TrainIterPaperMasked)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3);
BENCHMARK(BM_TrainIterPaperDense)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3);
BENCHMARK(BM_TrainIterSmallMasked)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2);
BENCHMARK(BM_TrainIterSmallDense)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2);
BENCHMARK(BM_TrainIterPaperMaskedLibtorch)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3);
BENCHMARK(BM_TrainIterSmallMaskedLibtorch)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2);
BENCHMARK(BM_TrainIterSmallDenseLibtorch)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2);
BENCHMARK(BM_TrainIterPaperMaskedBf16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3);
BENCHMARK(BM_TrainIterSmallMaskedBf16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2);
BENCHMARK(BM_TrainIterSmallDenseBf16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2);

// Full mask update: 2N gradient passes (masked and dense) plus scoring and selection.
void MaskUpdateFull(benchmark::State& st, const std::string& preset) {
  const int N = static_cast<int>(st.range(0));
  Trainer tr(Config(preset, "harmodt-f"), Data(N));
  tr.TrainStep(0);
  for (auto _ : st) benchmark::DoNotOptimize(tr.UpdateMasks(/*t=*/500000).alpha);  // alpha_t = eta_max
}
void BM_MaskUpdatePaper(benchmark::State& st) { MaskUpdateFull(st, "paper"); }
void BM_MaskUpdateSmall(benchmark::State& st) { MaskUpdateFull(st, "small"); }
BENCHMARK(BM_MaskUpdatePaper)->Arg(5)->Arg(50)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_MaskUpdateSmall)->Arg(5)->Arg(50)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

// Selection only (g_hat, scores, prune, recover) on the paper-size masked set, gradients given.
void BM_MaskSelectionPaper(benchmark::State& st) {
  harmodt::core::ConfigureTorch(Threads());
  const int N = static_cast<int>(st.range(0));
  Trainer tr(Config("paper", "harmodt-f"), Data(1));
  const int64_t n = tr.masked_set()->size();
  harmodt::masks::TaskMasks masks(N, tr.masked_set()->layers());
  masks.InitErk(0.2, 0);
  NormalDraws draw;
  const std::vector<float> g_bar = draw(static_cast<size_t>(N) * n), theta = draw(n), dense = draw(n);
  std::vector<double> loss(N, 0.5);
  harmodt::masks::MaskUpdateInputs in;
  in.theta = theta.data();
  in.g_bar = g_bar.data();
  in.loss = loss.data();
  in.dense_grad = [&](int) { return dense.data(); };  // the gradient passes are not timed here
  harmodt::masks::MaskUpdater up(harmodt::masks::MaskUpdateConfig{});
  for (auto _ : st) benchmark::DoNotOptimize(up.Step(masks, in, 100).alpha);
  st.counters["entries_per_task"] = static_cast<double>(n);
}
BENCHMARK(BM_MaskSelectionPaper)->Arg(5)->Arg(50)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) { return harmodt::bench::RunBenchmarks(argc, argv, Threads()); }
