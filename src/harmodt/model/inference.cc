// PromptDTImpl::EncodePrompt and ActLast (prompt_dt.h): batched inference with a per-episode prompt
// K/V cache, on the modules and parameters that training uses.
//
// Legend: B = rows (episodes), L = context steps in use (<= K), Tm = 3L - 1 main tokens, Tp = 3P
// prompt tokens, D = embed, H = heads, hd = D / H.
#include <torch/torch.h>

#include "harmodt/model/attention.h"
#include "harmodt/model/prompt_dt.h"

namespace harmodt::model {
namespace {

constexpr double kNegInf = -1e9;  // the model's additive mask value

// Additive causal bias [T, T]: 0 on and below the diagonal, -1e9 above.
torch::Tensor CausalBias(int64_t T, const torch::TensorOptions& o) {
  return (1.0 - torch::ones({T, T}, o).tril()) * kNegInf;
}

}  // namespace

KVCache PromptDTImpl::EncodePrompt(const TensorBatch& b,
                                   const std::vector<torch::Tensor>* body_override) const {
  torch::NoGradGuard ng;
  KVCache c;
  if (cfg_.prompt_length == 0 || !b.prompt_states.defined()) return c;  // no prompt tokens (MTDT, MTBC)
  const std::vector<torch::Tensor> w = Body(body_override);
  const int64_t D = cfg_.embed, H = cfg_.heads, hd = D / H;
  auto x = EmbedPrompt(b);  // [B, Tp, D]
  const int64_t B = x.size(0), Tp = x.size(1);
  c.key_bias = ((1.0 - b.prompt_mask.repeat_interleave(3, 1)) * kNegInf).view({B, 1, 1, Tp});  // [B,1,1,Tp]
  auto bias = CausalBias(Tp, x.options()).view({1, 1, Tp, Tp}) + c.key_bias;                   // [B,1,Tp,Tp]
  for (size_t l = 0; l < blocks_.size(); ++l) {
    const BlockIdx& ix = blocks_[l];
    auto h = torch::layer_norm(x, {D}, w[ix.ln1_w], w[ix.ln1_b], 1e-5);
    auto qkv = torch::linear(h, w[ix.attn_w], w[ix.attn_b]).view({B, Tp, 3, H, hd}).permute({2, 0, 3, 1, 4});
    c.k.push_back(qkv[1].contiguous());  // [B, H, Tp, hd]
    c.v.push_back(qkv[2].contiguous());
    if (l + 1 == blocks_.size()) break;  // the last block's prompt outputs are never read
    x = x + torch::linear(AttendHeads(qkv[0], qkv[1], qkv[2], bias), w[ix.proj_w], w[ix.proj_b]);
    x = x + MlpOut(x, ix, w);
  }
  return c;
}

torch::Tensor PromptDTImpl::ActLast(const TensorBatch& b, const KVCache* cache,
                                    const std::vector<torch::Tensor>* body_override) {
  torch::NoGradGuard ng;
  const int64_t L = b.states.size(1);
  if (cache == nullptr) {  // the plain path: the training forward over prompt + context
    TensorBatch full = b;
    if (!full.mask.defined()) full.mask = torch::ones({b.states.size(0), L}, b.states.options());
    // Mode switches only when needed: evaluation calls this from several threads at once on a
    // module already in eval mode, which must then stay untouched.
    const bool was_training = is_training();
    if (was_training) eval();
    torch::Tensor a = Forward(full, body_override).select(1, L - 1);  // [B, A]
    if (was_training) train();
    return a;
  }
  const std::vector<torch::Tensor> w = Body(body_override);
  const int64_t D = cfg_.embed, H = cfg_.heads, hd = D / H;
  auto x = EmbedMain(b);          // [B, 3L, D]
  x = x.narrow(1, 0, 3 * L - 1);  // [B, Tm, D]: drop a_L
  const int64_t B = x.size(0), Tm = x.size(1);
  const bool prompt = !cache->k.empty();
  const int64_t Tp = prompt ? cache->k[0].size(2) : 0;
  auto bias = CausalBias(Tm, x.options()).view({1, 1, Tm, Tm}).expand({B, 1, Tm, Tm});  // [B,1,Tm,Tm]
  if (prompt) bias = torch::cat({cache->key_bias.expand({B, 1, Tm, Tp}), bias}, 3);     // [B,1,Tm,Tp+Tm]
  for (size_t l = 0; l < blocks_.size(); ++l) {
    const BlockIdx& ix = blocks_[l];
    auto h = torch::layer_norm(x, {D}, w[ix.ln1_w], w[ix.ln1_b], 1e-5);
    auto qkv = torch::linear(h, w[ix.attn_w], w[ix.attn_b]).view({B, Tm, 3, H, hd}).permute({2, 0, 3, 1, 4});
    auto q = qkv[0], k = qkv[1], v = qkv[2];  // [B, H, Tm, hd]
    if (prompt) {
      k = torch::cat({cache->k[l], k}, 2);  // [B, H, Tp + Tm, hd]
      v = torch::cat({cache->v[l], v}, 2);
    }
    torch::Tensor bl = bias;
    if (l + 1 == blocks_.size()) {  // last block: only the last state token's output is read
      q = q.narrow(2, Tm - 1, 1);
      bl = bias.narrow(2, Tm - 1, 1);
      x = x.narrow(1, Tm - 1, 1);
    }
    x = x + torch::linear(AttendHeads(q, k, v, bl), w[ix.proj_w], w[ix.proj_b]);
    x = x + MlpOut(x, ix, w);
  }
  x = torch::layer_norm(x.select(1, x.size(1) - 1), {D}, w[lnf_w_], w[lnf_b_], 1e-5);  // [B, D]
  return torch::tanh(torch::linear(x, head_w_, head_b_));                              // [B, A]
}

}  // namespace harmodt::model
