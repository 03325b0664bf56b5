// The Prompt Decision Transformer (paper Section 2.2, method-facts "Model") and its MTDT variant.
//
// Legend: B = batch, K = context steps, P = prompt steps (K*), T = 3(P + K) tokens,
// D = embedding, H = heads, S = obs_dim, A = act_dim.
// Token order: (r*_1, s*_1, a*_1, ..., r*_P, s*_P, a*_P, r_1, s_1, a_1, ..., r_K, s_K, a_K).
// GPT-2 pre-LN blocks: x += Attn(LN1(x)); x += MLP(LN2(x)); final LN; the action is read at each
// state token of the main sequence through Linear + tanh. No learned position embedding: each
// token adds its timestep embedding. The prompt has its own embeddings and no LayerNorm.
// MTDT (task_embed_dim > 0): a task-ID embedding is concatenated to the state before embedding.
//
// Masking: the "body" (every block tensor and the final LayerNorm) can be replaced per forward by
// `body_override` (same order as BodyParams()), e.g. theta * M_i computed into reused buffers.
// No parameter is ever copied by the model itself.
#pragma once
#include <torch/nn/module.h>
#include <torch/types.h>

#include <string>
#include <vector>

#include "harmodt/model/config.h"
#include "harmodt/model/dropout.h"

namespace harmodt::model {

// A training or inference batch as tensors on the model's device.
struct TensorBatch {
  torch::Tensor states;            // [B, K, S] normalised
  torch::Tensor actions;           // [B, K, A] (-10 where padded)
  torch::Tensor rtg;               // [B, K, 1] scaled returns-to-go
  torch::Tensor timesteps;         // [B, K] int64
  torch::Tensor mask;              // [B, K] float, 1 = valid
  torch::Tensor prompt_states;     // [B, P, S] (undefined when P = 0)
  torch::Tensor prompt_actions;    // [B, P, A]
  torch::Tensor prompt_rtg;        // [B, P, 1]
  torch::Tensor prompt_timesteps;  // [B, P] int64
  torch::Tensor prompt_mask;       // [B, P] float
  torch::Tensor task_ids;          // [B] int64 (MTDT)
};

// Inference: the prompt tokens' keys and values per layer, computed once per episode. Under causal
// attention the prompt tokens (which come first) attend only to themselves, so their K/V never change
// while the episode runs. Tp = 3P prompt tokens, hd = D / H.
struct KVCache {
  std::vector<torch::Tensor> k, v;  // per layer [B, H, Tp, hd]
  torch::Tensor key_bias;           // [B, 1, 1, Tp]: 0 for valid prompt tokens, -1e9 for padding
};

struct NamedParam {
  std::string name;
  torch::Tensor tensor;
  bool is_block_weight = false;  // a 2-D weight matrix inside a block
};

class PromptDTImpl : public torch::nn::Module {
 public:
  PromptDTImpl(const ModelConfig& cfg, int obs_dim, int act_dim, int num_tasks);

  // Predicted actions [B, K, A] in (-1, 1).
  torch::Tensor Forward(const TensorBatch& b, const std::vector<torch::Tensor>* body_override = nullptr);
  // Inference (paper Algorithm 1, inference stage), without autograd or dropout, on the same
  // parameters and the same body override as Forward (e.g. theta * M_i from MaskedParamSet::Masked):
  //   EncodePrompt: the prompt fields of `b` ([B, P, .]) through the blocks once (an empty cache
  //   when the model has no prompt);
  //   ActLast: the action [B, A] at the last state token of `b`'s L unpadded context steps (its
  //   mask is unused); the prompt K/V come from `cache`, or with cache == nullptr this is Forward
  //   (prompt fields of `b` used) read at the last state token.
  // Tm = 3L - 1 main tokens: the trailing action token a_L is dropped (the last state token never sees it).
  KVCache EncodePrompt(const TensorBatch& b, const std::vector<torch::Tensor>* body_override = nullptr) const;
  torch::Tensor ActLast(const TensorBatch& b, const KVCache* cache,
                        const std::vector<torch::Tensor>* body_override = nullptr);
  // Mean squared action error over valid positions (mask = 1) and action dims.
  static torch::Tensor Loss(const torch::Tensor& pred, const TensorBatch& b);

  // The block tensors and final LayerNorm, in a fixed order (the maskable set).
  const std::vector<NamedParam>& BodyParams() const { return body_; }
  // Every parameter (body first, then embeddings and heads), in a fixed order. Names use dots
  // ("h0.attn.c_attn.weight"); the torch module registers them with underscores.
  const std::vector<NamedParam>& AllParams() const { return all_; }
  int64_t NumParams() const;
  // Forward-pass FLOPs (multiply-adds x 2) of the matmuls for one batch of size B.
  double ForwardFlops(int B) const;

  HashDropout& dropout() { return dropout_; }
  // Training-time blocks on float CPU tensors: the fused block (block.h, the default) or LibTorch's
  // ops (the reference). Other devices always use LibTorch's ops.
  void set_fused_blocks(bool on) { fused_blocks_ = on; }
  // The fused blocks' linear products in bf16 (train.precision = bf16; needs the fused blocks).
  void set_bf16_products(bool on) { bf16_products_ = on; }
  const ModelConfig& config() const { return cfg_; }
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }

 private:
  struct BlockIdx {  // indices into body_
    int ln1_w, ln1_b, attn_w, attn_b, proj_w, proj_b, ln2_w, ln2_b, fc_w, fc_b, fc2_w, fc2_b;
  };
  torch::Tensor AddParam(const std::string& name, torch::Tensor init, bool body, bool block_weight = false);
  torch::Tensor Block(const torch::Tensor& x, const torch::Tensor& attn_bias, const BlockIdx& ix,
                      const std::vector<torch::Tensor>& p);
  torch::Tensor Embed(const TensorBatch& b);
  torch::Tensor EmbedMain(const TensorBatch& b) const;    // [B, 3K, D] after the embedding LayerNorm
  torch::Tensor EmbedPrompt(const TensorBatch& b) const;  // [B, 3P, D] (no LayerNorm, as in the paper's code)
  // LN2, fc, activation, fc2 of a block (without the residual and the dropout).
  torch::Tensor MlpOut(const torch::Tensor& x, const BlockIdx& ix, const std::vector<torch::Tensor>& p) const;
  // The body tensors: the override, or the model's own parameters.
  std::vector<torch::Tensor> Body(const std::vector<torch::Tensor>* body_override) const;

  ModelConfig cfg_;
  int obs_dim_, act_dim_, num_tasks_;
  std::vector<NamedParam> body_, all_;
  std::vector<BlockIdx> blocks_;
  int lnf_w_ = 0, lnf_b_ = 0;
  // Dense, shared parameters.
  torch::Tensor w_state_, b_state_, w_action_, b_action_, w_return_, b_return_, timestep_;  // main embeddings
  torch::Tensor pw_state_, pb_state_, pw_action_, pb_action_, pw_return_, pb_return_, ptimestep_;  // prompt
  torch::Tensor embed_ln_w_, embed_ln_b_, task_embed_;  // task_embed_: [N, task_embed_dim] (MTDT)
  torch::Tensor head_w_, head_b_;                       // [A, D], [A]
  HashDropout dropout_;
  bool fused_blocks_ = true;
  bool bf16_products_ = false;
};
TORCH_MODULE(PromptDT);

}  // namespace harmodt::model
