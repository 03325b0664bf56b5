// The Prompt Decision Transformer: parameter count at the paper preset, causality, padding and
// loss masking, prompt conditioning, MTDT task-ID conditioning, and the body override.
#include "harmodt/model/prompt_dt.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "support/model_batch.h"

namespace harmodt::model {
namespace {

using harmodt::testing::RandomBatch;

ModelConfig Tiny() {
  ModelConfig c;
  c.ApplyPreset("tiny");
  c.context = 6;
  c.prompt_length = 3;
  c.max_ep_len = 50;
  c.dropout = 0.0;
  return c;
}

TEST(PromptDT, PaperPresetParameterCount) {
  ModelConfig c;
  c.ApplyPreset("paper");
  PromptDT m(c, /*obs=*/39, /*act=*/4, /*tasks=*/50);
  const int64_t D = 256, L = 6;
  const int64_t block =
      2 * D + (3 * D * D + 3 * D) + (D * D + D) + 2 * D + (4 * D * D + 4 * D) + (4 * D * D + D);
  const int64_t emb =
      (D * 39 + D) + (D * 4 + D) + (D + D) + 1000 * D + 2 * D;  // state, action, return, time, LN
  const int64_t prompt = (D * 39 + D) + (D * 4 + D) + (D + D) + 1000 * D;
  const int64_t head = 4 * D + 4;
  EXPECT_EQ(m->NumParams(), L * block + 2 * D + emb + prompt + head);
  // About 5.29 M, as in the authors' reference code at d = 256, 6 layers, obs 39, act 4 (the
  // paper's tables print 1.47 M).
  EXPECT_NEAR(m->NumParams() / 1e6, 5.29, 0.02);
}

TEST(PromptDT, OutputShapeAndRange) {
  PromptDT m(Tiny(), 5, 3, 2);
  auto b = RandomBatch(4, 6, 3, 5, 3, 0);
  auto y = m->Forward(b);
  EXPECT_EQ(y.sizes(), (std::vector<int64_t>{4, 6, 3}));
  EXPECT_TRUE((y.abs() < 1).all().item<bool>());
}

TEST(PromptDT, CausalFutureStepsDoNotChangeEarlierActions) {
  PromptDT m(Tiny(), 5, 3, 2);
  m->eval();
  auto b = RandomBatch(2, 6, 3, 5, 3, 1);
  auto y1 = m->Forward(b);
  auto b2 = b;
  b2.states = b.states.clone();
  b2.states.index_put_({torch::indexing::Slice(), 4}, torch::randn({2, 5}));  // change step 4
  auto y2 = m->Forward(b2);
  EXPECT_TRUE(torch::allclose(y1.narrow(1, 0, 4), y2.narrow(1, 0, 4), 1e-6, 1e-6));
  EXPECT_FALSE(torch::allclose(y1.narrow(1, 4, 1), y2.narrow(1, 4, 1), 1e-6, 1e-6));
}

TEST(PromptDT, PaddedStepsAreIgnored) {
  // Left padding: positions with mask 0 neither influence valid outputs nor the loss.
  PromptDT m(Tiny(), 5, 3, 2);
  m->eval();
  auto b = RandomBatch(2, 6, 3, 5, 3, 2);
  b.mask.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, 2)}, 0.0);
  auto y1 = m->Forward(b);
  auto l1 = PromptDTImpl::Loss(y1, b);
  auto b2 = b;
  b2.states = b.states.clone();
  b2.actions = b.actions.clone();
  b2.states.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, 2)}, 7.0);
  b2.actions.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, 2)}, -10.0);
  auto y2 = m->Forward(b2);
  EXPECT_TRUE(torch::allclose(y1.narrow(1, 2, 4), y2.narrow(1, 2, 4), 1e-5, 1e-6));
  EXPECT_NEAR(l1.item<double>(), PromptDTImpl::Loss(y2, b2).item<double>(), 1e-6);
  // The loss is the mean over valid positions and action dims.
  auto manual = (y1.narrow(1, 2, 4) - b.actions.narrow(1, 2, 4)).pow(2).mean();
  EXPECT_NEAR(l1.item<double>(), manual.item<double>(), 1e-6);
}

TEST(PromptDT, PromptConditionsTheOutput) {
  PromptDT m(Tiny(), 5, 3, 2);
  m->eval();
  auto b = RandomBatch(2, 6, 3, 5, 3, 3);
  auto y1 = m->Forward(b);
  b.prompt_states = torch::randn({2, 3, 5});
  EXPECT_FALSE(torch::allclose(y1, m->Forward(b), 1e-5, 1e-6));
}

TEST(PromptDT, MtdtUsesTheTaskId) {
  ModelConfig c = Tiny();
  c.prompt_length = 0;
  c.task_embed_dim = 8;
  PromptDT m(c, 5, 3, 4);
  m->eval();
  auto b = RandomBatch(2, 6, 0, 5, 3, 4);
  auto y0 = m->Forward(b);
  b.task_ids = torch::full({2}, 3, torch::kLong);
  EXPECT_FALSE(torch::allclose(y0, m->Forward(b), 1e-5, 1e-6));
}

TEST(PromptDT, BodyOverrideReplacesTheBlockWeights) {
  PromptDT m(Tiny(), 5, 3, 2);
  m->eval();
  auto b = RandomBatch(2, 6, 3, 5, 3, 5);
  std::vector<torch::Tensor> same, zeroed;
  for (const auto& p : m->BodyParams()) {
    same.push_back(p.tensor);
    zeroed.push_back(p.is_block_weight ? torch::zeros_like(p.tensor) : p.tensor);
  }
  EXPECT_TRUE(torch::equal(m->Forward(b), m->Forward(b, &same)));
  EXPECT_FALSE(torch::allclose(m->Forward(b), m->Forward(b, &zeroed), 1e-5, 1e-6));
}

TEST(PromptDT, DropoutIsDeterministicPerStream) {
  ModelConfig c = Tiny();
  c.dropout = 0.3;
  PromptDT m(c, 5, 3, 2);
  m->train();
  auto b = RandomBatch(2, 6, 3, 5, 3, 6);
  m->dropout().Begin(11);
  auto y1 = m->Forward(b);
  m->dropout().Begin(11);
  auto y2 = m->Forward(b);
  m->dropout().Begin(12);
  auto y3 = m->Forward(b);
  EXPECT_TRUE(torch::equal(y1, y2));
  EXPECT_FALSE(torch::equal(y1, y3));
  // Drop rate close to p on a large tensor.
  HashDropout d(0.3);
  d.Begin(5);
  auto z = d(torch::ones({200000}), true);
  const double dropped = (z == 0).to(torch::kFloat).mean().item<double>();
  EXPECT_NEAR(dropped, 0.3, 0.005);
  EXPECT_NEAR(z.mean().item<double>(), 1.0, 0.01);  // inverted scaling keeps the mean
}

}  // namespace
}  // namespace harmodt::model
