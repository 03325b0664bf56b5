// The CPU attention kernel (model/attention.h) against the same formula in plain torch ops:
// outputs and gradients with causal and padding bias, with and without a dropout pattern.
#include "harmodt/model/attention.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "harmodt/model/dropout.h"

namespace harmodt::model {
namespace {

struct Case {
  torch::Tensor qkv, bias, up;
  DropPattern drop;
  torch::Tensor drop_mask;  // the same pattern as a tensor, for the reference
};

Case MakeCase(int64_t B, int64_t T, int64_t D, int64_t H, bool with_drop) {
  torch::manual_seed(3);
  Case c;
  c.qkv = torch::randn({B, T, 3 * D});
  auto allowed = torch::ones({T, T}).tril().unsqueeze(0).repeat({B, 1, 1});  // causal
  allowed.index_put_({0, torch::indexing::Slice(), 0}, 0);                   // batch 0: key 0 padded
  c.bias = ((1.0 - allowed) * -1e9).unsqueeze(1);                            // [B, 1, T, T]
  if (with_drop) {
    HashDropout d(0.3);
    d.Begin(17);
    c.drop = d.Next(true);
    c.drop_mask = HashDropout::Materialise(c.drop, {B * H, T, T});
  }
  c.up = torch::randn({B, T, D});
  return c;
}

void ExpectSame(const Case& c, int64_t H) {
  auto a = c.qkv.clone().requires_grad_(true), b = c.qkv.clone().requires_grad_(true);
  auto ya = Attention(a, c.bias, c.drop, H), yb = AttentionReference(b, c.bias, c.drop_mask, H);
  ASSERT_EQ(ya.sizes(), yb.sizes());
  EXPECT_LT((ya - yb).abs().max().item<double>(), 1e-5);
  (ya * c.up).sum().backward();
  (yb * c.up).sum().backward();
  EXPECT_LT((a.grad() - b.grad()).abs().max().item<double>(), 1e-5);
  EXPECT_GT(a.grad().abs().sum().item<double>(), 0.0);
}

TEST(Attention, MatchesTorchOpsWithCausalAndPaddingBias) { ExpectSame(MakeCase(2, 7, 8, 2, false), 2); }
TEST(Attention, MatchesTorchOpsWithDropoutMask) { ExpectSame(MakeCase(3, 9, 16, 4, true), 4); }
TEST(Attention, PaperShape) { ExpectSame(MakeCase(2, 75, 256, 8, true), 8); }

TEST(Attention, CausalOutputIgnoresFutureTokens) {
  Case c = MakeCase(1, 6, 8, 2, false);
  auto y0 = Attention(c.qkv, c.bias, c.drop, 2);
  auto changed = c.qkv.clone();
  changed.index_put_({0, 5}, torch::randn({24}));  // the last token's q, k, v
  auto y1 = Attention(changed, c.bias, c.drop, 2);
  // Query 0 of batch 0 sees only the padded key 0 (an all-padding row, whose output is never used
  // and spreads over every key); queries 1..4 must not see the last token.
  EXPECT_TRUE(torch::equal(y0.narrow(1, 1, 4), y1.narrow(1, 1, 4)));
  EXPECT_FALSE(torch::equal(y0.narrow(1, 5, 1), y1.narrow(1, 5, 1)));
}

}  // namespace
}  // namespace harmodt::model
