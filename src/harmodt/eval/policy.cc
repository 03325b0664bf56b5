// Batched inference with a per-episode prompt K/V cache (see policy.h); theta * M_i for inference.
#include "harmodt/eval/policy.h"

#include <torch/torch.h>

#include <cmath>

#include "harmodt/core/error.h"
#include "harmodt/masks/kernels.h"

namespace harmodt::eval {
namespace {
namespace F = torch::nn::functional;
constexpr double kNegInf = -1e9;  // the model's additive mask value

int BodyIndex(const model::PromptDTImpl& m, const std::string& name) {
  const auto& body = m.BodyParams();
  for (size_t k = 0; k < body.size(); ++k)
    if (body[k].name == name) return static_cast<int>(k);
  throw std::logic_error("PromptDT has no body tensor " + name);
}

// Additive causal bias [T, T]: 0 on and below the diagonal, -1e9 above.
torch::Tensor CausalBias(int64_t T, const torch::TensorOptions& o) {
  return (1.0 - torch::ones({T, T}, o).tril()) * kNegInf;
}

// softmax(q k^T / sqrt(hd) + bias) v for q [B,H,Tq,hd], k/v [B,H,Tk,hd], bias broadcastable to
// [B,H,Tq,Tk]; returns [B, Tq, D].
torch::Tensor Attend(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                     const torch::Tensor& bias) {
  const int64_t B = q.size(0), H = q.size(1), Tq = q.size(2), hd = q.size(3);
  auto att = torch::matmul(q, k.transpose(-2, -1)) * (1.0 / std::sqrt(static_cast<double>(hd))) + bias;
  auto y = torch::matmul(torch::softmax(att, -1), v);  // [B, H, Tq, hd]
  return y.transpose(1, 2).reshape({B, Tq, H * hd});
}

}  // namespace

std::vector<torch::Tensor> MaskedBody(const run::Snapshot& v, const uint64_t* row) {
  torch::NoGradGuard ng;
  const auto& body = v.model->BodyParams();
  std::vector<torch::Tensor> out;
  out.reserve(body.size());
  torch::Tensor words;  // torch-op path: the row's packed words on the model's device, uploaded once
  for (size_t k = 0; k < body.size(); ++k) {
    const torch::Tensor& p = body[k].tensor;
    const int l = (row && v.set) ? v.set->layer_of(static_cast<int>(k)) : -1;
    if (l < 0) {
      out.push_back(p.detach());
      continue;
    }
    const auto& L = v.set->layers()[l];
    if (masks::UsesCpuKernels(p)) {
      torch::Tensor e = torch::empty_like(p);
      masks::ApplyMask(p.detach(), row, L.offset, e);
      out.push_back(e);
    } else {
      if (!words.defined()) words = masks::UploadBits(row, v.set->size(), p.device());
      out.push_back(p.detach() * masks::UnpackBits(words, L.offset, L.numel).view(p.sizes()));
    }
  }
  return out;
}

BatchPolicy::BatchPolicy(model::PromptDTImpl& m) : m_(m) {
  for (int l = 0; l < m.config().layers; ++l) {
    const std::string p = "h" + std::to_string(l) + ".";
    auto ix = [&](const char* n) { return BodyIndex(m, p + n); };
    layers_.push_back({ix("ln1.weight"), ix("ln1.bias"), ix("attn.c_attn.weight"), ix("attn.c_attn.bias"),
                       ix("attn.c_proj.weight"), ix("attn.c_proj.bias"), ix("ln2.weight"), ix("ln2.bias"),
                       ix("mlp.c_fc.weight"), ix("mlp.c_fc.bias"), ix("mlp.c_proj.weight"),
                       ix("mlp.c_proj.bias")});
  }
  lnf_w_ = BodyIndex(m, "ln_f.weight");
  lnf_b_ = BodyIndex(m, "ln_f.bias");
}

const torch::Tensor& BatchPolicy::P(const std::string& name) const {
  for (const auto& p : m_.AllParams())
    if (p.name == name) return p.tensor;
  throw std::logic_error("PromptDT has no parameter " + name);
}

torch::Tensor BatchPolicy::EmbedMain(const model::TensorBatch& b) const {
  const int64_t B = b.states.size(0), L = b.states.size(1), D = m_.config().embed;
  torch::Tensor s_in = b.states;  // [B, L, S]
  const int dz = m_.config().task_embed_dim;
  if (dz > 0) {
    auto z = F::embedding(b.task_ids, P("task_embed.weight")).unsqueeze(1).expand({B, L, dz});  // [B, L, dz]
    s_in = torch::cat({b.states, z}, -1);
  }
  auto time = F::embedding(b.timesteps, P("embed_timestep.weight"));                             // [B, L, D]
  const torch::Tensor rtg = m_.config().return_conditioning ? b.rtg : torch::zeros_like(b.rtg);  // MTBC
  auto r = torch::linear(rtg, P("embed_return.weight"), P("embed_return.bias")) + time;          // [B, L, D]
  auto s = torch::linear(s_in, P("embed_state.weight"), P("embed_state.bias")) + time;
  auto a = torch::linear(b.actions, P("embed_action.weight"), P("embed_action.bias")) + time;
  auto x = torch::stack({r, s, a}, 2).reshape({B, 3 * L, D});  // [B, 3L, D]
  x = torch::layer_norm(x, {D}, P("embed_ln.weight"), P("embed_ln.bias"), 1e-5);
  return x.narrow(1, 0, 3 * L - 1);  // [B, Tm, D]: drop a_L
}

torch::Tensor BatchPolicy::EmbedPrompt(const model::TensorBatch& b) const {
  const int64_t B = b.prompt_states.size(0), Pn = b.prompt_states.size(1), D = m_.config().embed;
  auto t = F::embedding(b.prompt_timesteps, P("prompt_embed_timestep.weight"));  // [B, P, D]
  auto r = torch::linear(b.prompt_rtg, P("prompt_embed_return.weight"), P("prompt_embed_return.bias")) + t;
  auto s = torch::linear(b.prompt_states, P("prompt_embed_state.weight"), P("prompt_embed_state.bias")) + t;
  auto a =
      torch::linear(b.prompt_actions, P("prompt_embed_action.weight"), P("prompt_embed_action.bias")) + t;
  return torch::stack({r, s, a}, 2).reshape({B, 3 * Pn, D});  // [B, Tp, D], no LayerNorm (as in training)
}

torch::Tensor BatchPolicy::Mlp(const torch::Tensor& x, const Layer& ly,
                               const std::vector<torch::Tensor>& w) const {
  const int64_t D = m_.config().embed;
  auto h = torch::layer_norm(x, {D}, w[ly.ln2_w], w[ly.ln2_b], 1e-5);
  h = torch::linear(h, w[ly.fc_w], w[ly.fc_b]);  // [B, T, 4D]
  h = m_.config().activation == "gelu" ? torch::gelu(h) : torch::relu(h);
  return x + torch::linear(h, w[ly.fc2_w], w[ly.fc2_b]);
}

PromptCache BatchPolicy::EncodePrompt(const model::TensorBatch& b,
                                      const std::vector<torch::Tensor>& w) const {
  torch::NoGradGuard ng;
  const int64_t D = m_.config().embed, H = m_.config().heads, hd = D / H;
  PromptCache c;
  auto x = EmbedPrompt(b);  // [B, Tp, D]
  const int64_t B = x.size(0), Tp = x.size(1);
  c.key_bias = ((1.0 - b.prompt_mask.repeat_interleave(3, 1)) * kNegInf).view({B, 1, 1, Tp});  // [B,1,1,Tp]
  auto bias = CausalBias(Tp, x.options()).view({1, 1, Tp, Tp}) + c.key_bias;                   // [B,1,Tp,Tp]
  for (size_t l = 0; l < layers_.size(); ++l) {
    const Layer& ly = layers_[l];
    auto h = torch::layer_norm(x, {D}, w[ly.ln1_w], w[ly.ln1_b], 1e-5);
    auto qkv = torch::linear(h, w[ly.attn_w], w[ly.attn_b]).view({B, Tp, 3, H, hd}).permute({2, 0, 3, 1, 4});
    c.k.push_back(qkv[1].contiguous());  // [B, H, Tp, hd]
    c.v.push_back(qkv[2].contiguous());
    if (l + 1 == layers_.size()) break;  // the last block's prompt outputs are never read
    x = x + torch::linear(Attend(qkv[0], qkv[1], qkv[2], bias), w[ly.proj_w], w[ly.proj_b]);
    x = Mlp(x, ly, w);
  }
  return c;
}

torch::Tensor BatchPolicy::Act(const model::TensorBatch& b, const std::vector<torch::Tensor>& w,
                               const PromptCache* cache) const {
  torch::NoGradGuard ng;
  const int64_t L = b.states.size(1);
  if (cache == nullptr) {  // the plain path: the model's own forward over prompt + context
    model::TensorBatch full = b;
    if (!full.mask.defined()) full.mask = torch::ones({b.states.size(0), L}, b.states.options());
    return m_.Forward(full, &w).select(1, L - 1);  // [B, A]
  }
  const int64_t D = m_.config().embed, H = m_.config().heads, hd = D / H;
  auto x = EmbedMain(b);  // [B, Tm, D]
  const int64_t B = x.size(0), Tm = x.size(1);
  const bool prompt = !cache->k.empty();
  const int64_t Tp = prompt ? cache->k[0].size(2) : 0;
  auto bias = CausalBias(Tm, x.options()).view({1, 1, Tm, Tm}).expand({B, 1, Tm, Tm});  // [B,1,Tm,Tm]
  if (prompt) bias = torch::cat({cache->key_bias.expand({B, 1, Tm, Tp}), bias}, 3);     // [B,1,Tm,Tp+Tm]
  for (size_t l = 0; l < layers_.size(); ++l) {
    const Layer& ly = layers_[l];
    auto h = torch::layer_norm(x, {D}, w[ly.ln1_w], w[ly.ln1_b], 1e-5);
    auto qkv = torch::linear(h, w[ly.attn_w], w[ly.attn_b]).view({B, Tm, 3, H, hd}).permute({2, 0, 3, 1, 4});
    auto q = qkv[0], k = qkv[1], v = qkv[2];  // [B, H, Tm, hd]
    if (prompt) {
      k = torch::cat({cache->k[l], k}, 2);  // [B, H, Tp + Tm, hd]
      v = torch::cat({cache->v[l], v}, 2);
    }
    torch::Tensor bl = bias;
    if (l + 1 == layers_.size()) {  // last block: only the last state token's output is read
      q = q.narrow(2, Tm - 1, 1);
      bl = bias.narrow(2, Tm - 1, 1);
      x = x.narrow(1, Tm - 1, 1);
    }
    x = x + torch::linear(Attend(q, k, v, bl), w[ly.proj_w], w[ly.proj_b]);
    x = Mlp(x, ly, w);
  }
  x = torch::layer_norm(x.select(1, x.size(1) - 1), {D}, w[lnf_w_], w[lnf_b_], 1e-5);          // [B, D]
  return torch::tanh(torch::linear(x, P("predict_action.weight"), P("predict_action.bias")));  // [B, A]
}

}  // namespace harmodt::eval
