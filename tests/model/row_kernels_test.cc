// The model's element kernels (model/row_kernels.h): the hashed dropout pattern against its scalar
// definition, the dropout autograd function, the row softmax and its backward against torch, and
// the fused block's LayerNorm (a hand-computed row, and its backward against autograd) and GELU.
#include "harmodt/model/row_kernels.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "harmodt/core/rng.h"
#include "harmodt/model/dropout.h"

namespace harmodt::model {
namespace {

// The pattern's definition, one element at a time.
float ScalarScale(const DropPattern& d, int64_t i) {
  const uint64_t h = core::Mix64(d.seed ^ (static_cast<uint64_t>(i / 4) * 0x9E3779B97F4A7C15ull));
  const uint32_t draw = static_cast<uint32_t>((h >> (16 * (i % 4))) & 0xFFFF);
  return draw < d.threshold ? 0.0f : d.keep_scale;
}

DropPattern Pattern(double p, uint64_t stream) {
  HashDropout d(p);
  d.Begin(stream);
  return d.Next(true);
}

TEST(RowKernels, DropScalesMatchTheDefinitionAtAnyOffset) {
  const DropPattern d = Pattern(0.3, 9);
  ASSERT_TRUE(d.active());
  // Offsets not a multiple of 4 and lengths that cross the 256-draw pieces.
  for (int64_t begin : {0, 1, 3, 255, 1001}) {
    for (int64_t n : {1, 5, 256, 700}) {
      std::vector<float> out(n), x(n), y(n);
      DropScales(d, begin, n, out.data());
      for (int64_t k = 0; k < n; ++k) {
        ASSERT_EQ(out[k], ScalarScale(d, begin + k)) << "begin " << begin << " k " << k;
        x[k] = 0.5f + static_cast<float>(k);
      }
      DropApply(d, begin, n, x.data(), y.data());
      for (int64_t k = 0; k < n; ++k) ASSERT_EQ(y[k], x[k] * out[k]);
    }
  }
  // Both outcomes occur, at about the rate p.
  std::vector<float> many(100000);
  DropScales(d, 0, 100000, many.data());
  int64_t zeros = 0;
  for (float v : many) zeros += v == 0.0f;
  EXPECT_NEAR(zeros / 100000.0, 0.3, 0.01);
}

TEST(RowKernels, DropoutGradientIsTheSamePattern) {
  torch::manual_seed(4);
  HashDropout d(0.25);
  d.Begin(4);
  auto x = torch::randn({3, 50, 7}).requires_grad_(true);
  auto y = d(x, /*training=*/true);
  const torch::Tensor mask = HashDropout::Materialise(Pattern(0.25, 4), {3, 50, 7});  // the same site
  EXPECT_TRUE(torch::equal(y, x.detach() * mask));
  auto up = torch::randn({3, 50, 7});
  (y * up).sum().backward();
  EXPECT_TRUE(torch::equal(x.grad(), up * mask));
  // Not training: the identity, and no site is used.
  EXPECT_TRUE(torch::equal(d(x, false), x));
}

TEST(RowKernels, SoftmaxRowsMatchTorch) {
  torch::manual_seed(5);
  for (int64_t T : {1, 7, 16, 17, 75, 100}) {
    auto s = torch::randn({6, T}) * 8;
    auto bias = torch::zeros({6, T});
    if (T > 1) bias.index_put_({torch::indexing::Slice(), T - 1}, -1e9);  // a masked key per row
    auto ref = torch::softmax(s + bias, -1);
    auto out = s.clone();
    SoftmaxRows(out.data_ptr<float>(), bias.data_ptr<float>(), 6, T);
    EXPECT_LT(((out - ref).abs() / ref.clamp_min(1e-30)).max().item<double>(), 2e-6) << "T " << T;
    if (T > 1) {
      EXPECT_TRUE(torch::all(out.select(1, T - 1) == 0).item<bool>()) << "masked keys are exactly 0";
    }
    // Without a bias.
    auto plain = s.clone();
    SoftmaxRows(plain.data_ptr<float>(), nullptr, 6, T);
    EXPECT_LT((plain - torch::softmax(s, -1)).abs().max().item<double>(), 1e-6);
  }
}

TEST(RowKernels, SoftmaxBackwardMatchesTorch) {
  torch::manual_seed(6);
  for (int64_t T : {3, 16, 75}) {
    auto p = torch::softmax(torch::randn({5, T}) * 3, -1);
    auto g = torch::randn({5, T});
    auto ref = torch::_softmax_backward_data(g, p, -1, torch::kFloat);
    auto out = g.clone();
    SoftmaxBackwardRows(p.data_ptr<float>(), out.data_ptr<float>(), 5, T);
    EXPECT_LT((out - ref).abs().max().item<double>(), 1e-6) << "T " << T;
  }
}

// x = 1..20 (D = 20: one full 16-lane vector and a tail of 4): mean 10.5, biased variance 33.25.
TEST(RowKernels, LayerNormRowByHand) {
  std::vector<float> x(20), w(20, 2.0f), b(20, 0.5f), y(20);
  for (int j = 0; j < 20; ++j) x[j] = static_cast<float>(j + 1);
  float mean = 0, rstd = 0;
  LayerNormRows(x.data(), w.data(), b.data(), 1, 20, 1e-5f, y.data(), &mean, &rstd);
  EXPECT_FLOAT_EQ(mean, 10.5f);
  EXPECT_NEAR(rstd, 1.0 / std::sqrt(33.25 + 1e-5), 1e-7);
  for (int j = 0; j < 20; ++j) EXPECT_NEAR(y[j], (j + 1 - 10.5) / std::sqrt(33.25 + 1e-5) * 2.0 + 0.5, 1e-5);
}

TEST(RowKernels, LayerNormBackwardMatchesAutograd) {
  torch::manual_seed(4);
  const int64_t rows = 5, D = 20;
  auto x = torch::randn({rows, D}), w = torch::randn({D}), b = torch::randn({D}),
       dy = torch::randn({rows, D});
  auto xr = x.clone().requires_grad_(true), wr = w.clone().requires_grad_(true),
       br = b.clone().requires_grad_(true);
  (torch::layer_norm(xr, {D}, wr, br, 1e-5) * dy).sum().backward();
  auto y = torch::empty({rows, D}), mean = torch::empty({rows}), rstd = torch::empty({rows});
  LayerNormRows(x.data_ptr<float>(), w.data_ptr<float>(), b.data_ptr<float>(), rows, D, 1e-5f,
                y.data_ptr<float>(), mean.data_ptr<float>(), rstd.data_ptr<float>());
  EXPECT_LT((y - torch::layer_norm(x, {D}, w, b, 1e-5)).abs().max().item<double>(), 1e-5);
  auto dx = torch::full({rows, D}, 1.0f), dw = torch::zeros({D}), db = torch::zeros({D});
  LayerNormBackwardRows(dy.data_ptr<float>(), x.data_ptr<float>(), mean.data_ptr<float>(),
                        rstd.data_ptr<float>(), w.data_ptr<float>(), rows, D, /*accumulate=*/true,
                        dx.data_ptr<float>(), dw.data_ptr<float>(), db.data_ptr<float>());
  EXPECT_LT((dx - 1.0 - xr.grad()).abs().max().item<double>(), 1e-5);  // added to the 1s already there
  EXPECT_LT((dw - wr.grad()).abs().max().item<double>(), 1e-5);
  EXPECT_LT((db - br.grad()).abs().max().item<double>(), 1e-5);
}

TEST(RowKernels, GeluAndItsDerivativeMatchTorch) {
  auto f = torch::linspace(-4, 4, 81), a = torch::empty({81}), g = torch::ones({81});
  ActivationForward(Activation::kGelu, f.data_ptr<float>(), 81, a.data_ptr<float>());
  ActivationBackward(Activation::kGelu, f.data_ptr<float>(), a.data_ptr<float>(), 81, g.data_ptr<float>());
  auto fr = f.clone().requires_grad_(true);
  auto ar = torch::gelu(fr);
  ar.sum().backward();
  EXPECT_LT((a - ar.detach()).abs().max().item<double>(), 1e-6);
  EXPECT_LT((g - fr.grad()).abs().max().item<double>(), 1e-6);
}

}  // namespace
}  // namespace harmodt::model
