#include "harmodt/model/prompt_dt.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "harmodt/model/attention.h"
#include "harmodt/model/block.h"

namespace harmodt::model {
namespace {
namespace F = torch::nn::functional;

torch::Tensor Normal(std::vector<int64_t> shape) { return torch::randn(shape) * 0.02; }

}  // namespace

torch::Tensor PromptDTImpl::AddParam(const std::string& name, torch::Tensor init, bool body,
                                     bool block_weight) {
  std::string reg = name;  // torch module parameter names may not contain dots
  std::replace(reg.begin(), reg.end(), '.', '_');
  auto t = register_parameter(reg, init);
  all_.push_back({name, t, block_weight});
  if (body) body_.push_back(all_.back());
  return t;
}

PromptDTImpl::PromptDTImpl(const ModelConfig& cfg, int obs_dim, int act_dim, int num_tasks)
    : cfg_(cfg), obs_dim_(obs_dim), act_dim_(act_dim), num_tasks_(num_tasks), dropout_(cfg.dropout) {
  cfg_.Validate();
  const int64_t D = cfg.embed;
  // Body: blocks then the final LayerNorm (the maskable set, method-facts "Masks").
  for (int l = 0; l < cfg.layers; ++l) {
    const std::string p = "h" + std::to_string(l) + ".";
    BlockIdx ix{};
    auto idx = [&]() { return static_cast<int>(body_.size()); };
    ix.ln1_w = idx(), AddParam(p + "ln1.weight", torch::ones({D}), true);
    ix.ln1_b = idx(), AddParam(p + "ln1.bias", torch::zeros({D}), true);
    ix.attn_w = idx(), AddParam(p + "attn.c_attn.weight", Normal({3 * D, D}), true, true);
    ix.attn_b = idx(), AddParam(p + "attn.c_attn.bias", torch::zeros({3 * D}), true);
    ix.proj_w = idx(), AddParam(p + "attn.c_proj.weight", Normal({D, D}), true, true);
    ix.proj_b = idx(), AddParam(p + "attn.c_proj.bias", torch::zeros({D}), true);
    ix.ln2_w = idx(), AddParam(p + "ln2.weight", torch::ones({D}), true);
    ix.ln2_b = idx(), AddParam(p + "ln2.bias", torch::zeros({D}), true);
    ix.fc_w = idx(), AddParam(p + "mlp.c_fc.weight", Normal({4 * D, D}), true, true);
    ix.fc_b = idx(), AddParam(p + "mlp.c_fc.bias", torch::zeros({4 * D}), true);
    ix.fc2_w = idx(), AddParam(p + "mlp.c_proj.weight", Normal({D, 4 * D}), true, true);
    ix.fc2_b = idx(), AddParam(p + "mlp.c_proj.bias", torch::zeros({D}), true);
    blocks_.push_back(ix);
  }
  lnf_w_ = static_cast<int>(body_.size());
  AddParam("ln_f.weight", torch::ones({D}), true);
  lnf_b_ = static_cast<int>(body_.size());
  AddParam("ln_f.bias", torch::zeros({D}), true);

  // Embeddings and head: dense and shared by all tasks.
  const int64_t S_in = obs_dim + cfg.task_embed_dim;
  w_state_ = AddParam("embed_state.weight", Normal({D, S_in}), false);
  b_state_ = AddParam("embed_state.bias", torch::zeros({D}), false);
  w_action_ = AddParam("embed_action.weight", Normal({D, act_dim}), false);
  b_action_ = AddParam("embed_action.bias", torch::zeros({D}), false);
  w_return_ = AddParam("embed_return.weight", Normal({D, 1}), false);
  b_return_ = AddParam("embed_return.bias", torch::zeros({D}), false);
  timestep_ = AddParam("embed_timestep.weight", Normal({cfg.max_ep_len, D}), false);
  embed_ln_w_ = AddParam("embed_ln.weight", torch::ones({D}), false);
  embed_ln_b_ = AddParam("embed_ln.bias", torch::zeros({D}), false);
  if (cfg.prompt_length > 0) {
    pw_state_ = AddParam("prompt_embed_state.weight", Normal({D, obs_dim}), false);
    pb_state_ = AddParam("prompt_embed_state.bias", torch::zeros({D}), false);
    pw_action_ = AddParam("prompt_embed_action.weight", Normal({D, act_dim}), false);
    pb_action_ = AddParam("prompt_embed_action.bias", torch::zeros({D}), false);
    pw_return_ = AddParam("prompt_embed_return.weight", Normal({D, 1}), false);
    pb_return_ = AddParam("prompt_embed_return.bias", torch::zeros({D}), false);
    ptimestep_ = AddParam("prompt_embed_timestep.weight", Normal({cfg.max_ep_len, D}), false);
  }
  if (cfg.task_embed_dim > 0) {
    task_embed_ = AddParam("task_embed.weight", Normal({num_tasks, cfg.task_embed_dim}), false);
  }
  head_w_ = AddParam("predict_action.weight", Normal({act_dim, D}), false);
  head_b_ = AddParam("predict_action.bias", torch::zeros({act_dim}), false);
}

int64_t PromptDTImpl::NumParams() const {
  int64_t n = 0;
  for (const auto& p : all_) n += p.tensor.numel();
  return n;
}

double PromptDTImpl::ForwardFlops(int B) const {
  const double T = 3.0 * (cfg_.prompt_length + cfg_.context), D = cfg_.embed;
  const double per_layer = 2.0 * T * (12.0 * D * D) + 2.0 * 2.0 * T * T * D;  // linears + QK^T and AV
  return B * (cfg_.layers * per_layer + 2.0 * cfg_.context * D * act_dim_);
}

torch::Tensor PromptDTImpl::EmbedMain(const TensorBatch& b) const {
  const int64_t B = b.states.size(0), K = b.states.size(1), D = cfg_.embed;
  torch::Tensor s_in = b.states;
  if (cfg_.task_embed_dim > 0) {
    auto z =
        F::embedding(b.task_ids, task_embed_).unsqueeze(1).expand({B, K, cfg_.task_embed_dim});  // [B,K,dz]
    s_in = torch::cat({b.states, z}, -1);
  }
  auto time = F::embedding(b.timesteps, timestep_);  // [B, K, D]
  // MTBC: no return conditioning, the return token sees a zero input (its bias only).
  const torch::Tensor rtg = cfg_.return_conditioning ? b.rtg : torch::zeros_like(b.rtg);
  auto r = torch::linear(rtg, w_return_, b_return_) + time;        // [B, K, D]
  auto s = torch::linear(s_in, w_state_, b_state_) + time;         // [B, K, D]
  auto a = torch::linear(b.actions, w_action_, b_action_) + time;  // [B, K, D]
  auto x = torch::stack({r, s, a}, 2).reshape({B, 3 * K, D});      // [B, 3K, D]
  return torch::layer_norm(x, {D}, embed_ln_w_, embed_ln_b_, 1e-5);
}

torch::Tensor PromptDTImpl::EmbedPrompt(const TensorBatch& b) const {
  const int64_t B = b.prompt_states.size(0), P = b.prompt_states.size(1), D = cfg_.embed;
  auto pt = F::embedding(b.prompt_timesteps, ptimestep_);  // [B, P, D]
  auto pr = torch::linear(b.prompt_rtg, pw_return_, pb_return_) + pt;
  auto ps = torch::linear(b.prompt_states, pw_state_, pb_state_) + pt;
  auto pa = torch::linear(b.prompt_actions, pw_action_, pb_action_) + pt;
  return torch::stack({pr, ps, pa}, 2).reshape({B, 3 * P, D});  // [B, 3P, D]
}

torch::Tensor PromptDTImpl::Embed(const TensorBatch& b) {
  auto x = EmbedMain(b);  // [B, 3K, D]
  if (cfg_.prompt_length > 0 && b.prompt_states.defined())
    x = torch::cat({EmbedPrompt(b), x}, 1);  // [B, T, D]
  return dropout_(x, is_training());
}

torch::Tensor PromptDTImpl::MlpOut(const torch::Tensor& x, const BlockIdx& ix,
                                   const std::vector<torch::Tensor>& p) const {
  auto h = torch::layer_norm(x, {cfg_.embed}, p[ix.ln2_w], p[ix.ln2_b], 1e-5);
  h = torch::linear(h, p[ix.fc_w], p[ix.fc_b]);  // [B, T, 4D]
  // ReLU as threshold(h, 0, 0): the same values and gradient, ~10x faster than clamp_min in LibTorch 1.13.
  h = cfg_.activation == "gelu" ? torch::gelu(h) : torch::threshold(h, 0.0, 0.0);
  return torch::linear(h, p[ix.fc2_w], p[ix.fc2_b]);
}

std::vector<torch::Tensor> PromptDTImpl::Body(const std::vector<torch::Tensor>* body_override) const {
  if (body_override) {
    TORCH_CHECK(body_override->size() == body_.size(), "body_override has ", body_override->size(),
                " tensors, expected ", body_.size());
    return *body_override;
  }
  std::vector<torch::Tensor> own;
  own.reserve(body_.size());
  for (const auto& bp : body_) own.push_back(bp.tensor);
  return own;
}

torch::Tensor PromptDTImpl::Block(const torch::Tensor& x_in, const torch::Tensor& attn_bias,
                                  const BlockIdx& ix, const std::vector<torch::Tensor>& p) {
  const int64_t B = x_in.size(0), T = x_in.size(1), D = cfg_.embed, H = cfg_.heads;
  if (fused_blocks_ && x_in.device().is_cpu() && x_in.scalar_type() == torch::kFloat) {
    BlockSpec spec;  // the dropout sites in the reference's order: probabilities, c_proj, MLP
    spec.heads = H;
    spec.activation = cfg_.activation == "gelu" ? Activation::kGelu : Activation::kRelu;
    spec.attn = dropout_.Next(is_training());
    spec.proj = dropout_.Next(is_training());
    spec.mlp = dropout_.Next(is_training());
    spec.bf16 = bf16_products_;
    return FusedBlock(x_in, attn_bias,
                      {p[ix.ln1_w], p[ix.ln1_b], p[ix.attn_w], p[ix.attn_b], p[ix.proj_w], p[ix.proj_b],
                       p[ix.ln2_w], p[ix.ln2_b], p[ix.fc_w], p[ix.fc_b], p[ix.fc2_w], p[ix.fc2_b]},
                      spec);
  }
  auto h = torch::layer_norm(x_in, {D}, p[ix.ln1_w], p[ix.ln1_b], 1e-5);
  auto qkv = torch::linear(h, p[ix.attn_w], p[ix.attn_b]);  // [B, T, 3D] = q | k | v
  // Attention-probability dropout, then softmax(q k^T / sqrt(hd) + bias) v (attention.h).
  const torch::Tensor y =                                            // [B, T, D]
      x_in.device().is_cpu() && x_in.scalar_type() == torch::kFloat  // the fused kernel's domain
          ? Attention(qkv, attn_bias, dropout_.Next(is_training()), H)
          : AttentionReference(qkv, attn_bias,
                               dropout_.ScaleMask({B * H, T, T}, x_in.options(), is_training()), H);
  auto x = x_in + dropout_(torch::linear(y, p[ix.proj_w], p[ix.proj_b]), is_training());
  return x + dropout_(MlpOut(x, ix, p), is_training());
}

torch::Tensor PromptDTImpl::Forward(const TensorBatch& b, const std::vector<torch::Tensor>* body_override) {
  const std::vector<torch::Tensor> p = Body(body_override);

  auto x = Embed(b);  // [B, T, D]
  const int64_t B = x.size(0), T = x.size(1), K = b.states.size(1), D = cfg_.embed;
  // Additive attention bias [B, 1, T, T]: causal, and padded keys (mask 0) excluded. A large finite
  // negative keeps rows whose keys are all padding finite (their outputs are never used).
  auto key_valid = b.mask.repeat_interleave(3, 1);                                               // [B, 3K]
  if (T > 3 * K) key_valid = torch::cat({b.prompt_mask.repeat_interleave(3, 1), key_valid}, 1);  // [B, T]
  auto causal = torch::ones({T, T}, x.options()).tril();                                         // [T, T]
  auto allowed = causal.unsqueeze(0) * key_valid.unsqueeze(1);                                   // [B, T, T]
  auto attn_bias = ((1.0 - allowed) * -1e9).unsqueeze(1);  // [B, 1, T, T]

  for (const auto& ix : blocks_) x = Block(x, attn_bias, ix, p);
  x = torch::layer_norm(x, {D}, p[lnf_w_], p[lnf_b_], 1e-5);
  auto state_tokens = x.narrow(1, T - 3 * K, 3 * K).view({B, K, 3, D}).select(2, 1);  // [B, K, D]
  return torch::tanh(torch::linear(state_tokens, head_w_, head_b_));                  // [B, K, A]
}

torch::Tensor PromptDTImpl::Loss(const torch::Tensor& pred, const TensorBatch& b) {
  auto m = b.mask.unsqueeze(-1);            // [B, K, 1]
  auto se = (pred - b.actions).pow(2) * m;  // [B, K, A]
  auto denom = (m.sum() * pred.size(-1)).clamp_min(1.0);
  return se.sum() / denom;
}

}  // namespace harmodt::model
