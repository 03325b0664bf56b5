// The fused CPU block (model/block.h) against LibTorch's ops (the reference path of
// PromptDTImpl::Block): the model's output and every parameter's gradient, with dropout on every
// site, padding, ReLU and GELU, one and several heads, batches of 1 (one half), 3 (uneven halves)
// and 8, and a masked body override; its output and block gradients at one and two threads, bit
// for bit; and its bf16 products (BlockSpec::bf16) against fp32.
#include "harmodt/model/block.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "harmodt/model/bf16_gemm.h"
#include "harmodt/model/prompt_dt.h"
#include "support/cpu.h"
#include "support/model_batch.h"

namespace harmodt::model {
namespace {

// A random batch whose segment 0 starts with two padded steps.
TensorBatch Batch(int B, int K, int P, int S, int A, int seed) {
  TensorBatch b = harmodt::testing::RandomBatch(B, K, P, S, A, seed);
  b.mask.index_put_({0, torch::indexing::Slice(0, 2)}, 0);
  return b;
}

ModelConfig Config(int layers, int heads, int embed, const std::string& activation) {
  ModelConfig c;
  c.layers = layers, c.heads = heads, c.embed = embed;
  c.context = 6, c.prompt_length = 3, c.max_ep_len = 50;
  c.dropout = 0.2;
  c.activation = activation;
  return c;
}

struct Result {
  torch::Tensor out;
  std::vector<torch::Tensor> grads;  // every parameter's, in AllParams order
};

// Forward, the loss times fixed random weights, backward; `masks` (optional) multiplies the body.
Result Step(PromptDT& m, const TensorBatch& b, bool fused, const std::vector<torch::Tensor>* masks = nullptr,
            bool bf16 = false) {
  m->set_fused_blocks(fused);
  m->set_bf16_products(bf16);
  m->train();
  m->zero_grad();
  m->dropout().Begin(41);
  std::vector<torch::Tensor> body;
  if (masks != nullptr)
    for (size_t i = 0; i < m->BodyParams().size(); ++i)
      body.push_back(m->BodyParams()[i].tensor * (*masks)[i]);
  Result r;
  r.out = m->Forward(b, masks != nullptr ? &body : nullptr);
  torch::manual_seed(99);
  (r.out * torch::randn(r.out.sizes())).sum().backward();
  for (const auto& p : m->AllParams())
    r.grads.push_back(p.tensor.grad().defined() ? p.tensor.grad().clone() : torch::zeros_like(p.tensor));
  return r;
}

void ExpectClose(const Result& a, const Result& b, const std::vector<NamedParam>& params) {
  ASSERT_EQ(a.out.sizes(), b.out.sizes());
  EXPECT_LT((a.out - b.out).abs().max().item<double>(), 2e-5);
  double total = 0;
  for (size_t i = 0; i < a.grads.size(); ++i) {
    const double scale = 1.0 + b.grads[i].abs().max().item<double>();
    EXPECT_LT((a.grads[i] - b.grads[i]).abs().max().item<double>(), 2e-5 * scale) << params[i].name;
    total += a.grads[i].abs().sum().item<double>();
  }
  EXPECT_GT(total, 0.0);
}

void Compare(int B, int layers, int heads, int embed, const std::string& act) {
  PromptDT m(Config(layers, heads, embed, act), 5, 3, 2);
  const TensorBatch b = Batch(B, 6, 3, 5, 3, 7);
  ExpectClose(Step(m, b, true), Step(m, b, false), m->AllParams());
}

TEST(FusedBlock, MatchesLibTorchReluOneHead) { Compare(8, 2, 1, 32, "relu"); }
TEST(FusedBlock, MatchesLibTorchGeluTwoHeads) { Compare(3, 2, 2, 32, "gelu"); }
TEST(FusedBlock, MatchesLibTorchBatchOfOne) { Compare(1, 1, 4, 64, "relu"); }
TEST(FusedBlock, MatchesLibTorchSmallPresetShape) { Compare(4, 3, 1, 128, "relu"); }

TEST(FusedBlock, MatchesLibTorchWithMaskedBody) {
  PromptDT m(Config(2, 2, 32, "relu"), 5, 3, 2);
  const TensorBatch b = Batch(4, 6, 3, 5, 3, 8);
  torch::manual_seed(5);
  std::vector<torch::Tensor> masks;
  for (const auto& p : m->BodyParams())
    masks.push_back((torch::rand(p.tensor.sizes()) > 0.3).to(torch::kFloat));
  const Result fused = Step(m, b, true, &masks), ref = Step(m, b, false, &masks);
  ExpectClose(fused, ref, m->AllParams());
  // Entries outside a mask get no gradient on either path.
  for (size_t i = 0; i < masks.size(); ++i)
    EXPECT_EQ(fused.grads[i].masked_select(masks[i] == 0).abs().max().item<float>(), 0.0f)
        << m->BodyParams()[i].name;
}

TEST(FusedBlock, DropoutChangesTheOutputAsInTheReference) {
  PromptDT m(Config(2, 1, 32, "relu"), 5, 3, 2);
  const TensorBatch b = Batch(2, 6, 3, 5, 3, 9);
  m->set_fused_blocks(true);
  m->train();
  m->dropout().Begin(41);
  const torch::Tensor dropped = m->Forward(b);
  m->eval();
  const torch::Tensor clean = m->Forward(b);
  EXPECT_GT((dropped - clean).abs().max().item<double>(), 1e-3);
}

TEST(FusedBlock, SameBitsAtOneAndTwoThreads) {
  PromptDT m(Config(2, 2, 64, "relu"), 5, 3, 2);
  const TensorBatch b = Batch(8, 6, 3, 5, 3, 10);
  const int before = at::get_num_threads();
  at::set_num_threads(1);
  const Result one = Step(m, b, true);
  at::set_num_threads(2);
  const Result two = Step(m, b, true);
  at::set_num_threads(before);
  EXPECT_TRUE(torch::equal(one.out, two.out));
  // The blocks' parameters (h<l>.*); LibTorch's own LayerNorm outside them (embed_ln, ln_f) sums its
  // weight gradient over rows in an order that depends on the thread count.
  int blocks = 0;
  for (size_t i = 0; i < one.grads.size(); ++i)
    if (m->AllParams()[i].name.rfind('h', 0) == 0) {
      ++blocks;
      EXPECT_TRUE(torch::equal(one.grads[i], two.grads[i])) << m->AllParams()[i].name;
    }
  EXPECT_EQ(blocks, 2 * 12);
}

// train.precision = bf16: the linear products in bf16 move the output and the gradients by about the
// operands' rounding (2^-9 relative), no more; and the two halves still make the same bits at one and two
// threads.
TEST(FusedBlock, Bf16ProductsStayWithinTheirRoundingOfFp32) {
  HARMODT_SKIP_WITHOUT_BF16();
  PromptDT m(Config(2, 2, 64, "gelu"), 5, 3, 2);
  const TensorBatch b = Batch(8, 6, 3, 5, 3, 11);
  const Result fp32 = Step(m, b, true), bf16 = Step(m, b, true, nullptr, true);
  const double out_gap = (bf16.out - fp32.out).abs().max().item<double>(),
               out_scale = fp32.out.abs().max().item<double>();
  EXPECT_GT(out_gap, 1e-6 * out_scale);  // the bf16 products did run
  EXPECT_LT(out_gap, 3e-2 * out_scale);
  for (size_t i = 0; i < fp32.grads.size(); ++i) {
    const double norm = fp32.grads[i].norm().item<double>();
    EXPECT_LE((bf16.grads[i] - fp32.grads[i]).norm().item<double>(), 3e-2 * norm + 1e-7)
        << m->AllParams()[i].name;
  }
  const int before = at::get_num_threads();
  at::set_num_threads(1);
  const Result one = Step(m, b, true, nullptr, true);
  at::set_num_threads(2);
  const Result two = Step(m, b, true, nullptr, true);
  at::set_num_threads(before);
  EXPECT_TRUE(torch::equal(one.out, two.out));
  for (size_t i = 0; i < one.grads.size(); ++i) {
    if (m->AllParams()[i].name.rfind('h', 0) == 0) {
      EXPECT_TRUE(torch::equal(one.grads[i], two.grads[i])) << m->AllParams()[i].name;
    }
  }
}

}  // namespace
}  // namespace harmodt::model
