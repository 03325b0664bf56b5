// Batched inference for the Prompt-DT family at evaluation time (Algorithm 1, inference stage):
// the action at the last state token of a window of L <= K steps, with the prompt's keys and
// values computed once per episode (under causal attention the prompt tokens, which come first,
// attend only to themselves, so their K/V per layer never change while the episode runs).
//
// Legend: B = rows (episodes), L = context steps in use (<= K), P = prompt steps (K*),
// Tm = 3L - 1 main tokens (the trailing action token a_L is dropped: under causal attention the
// last state token never sees it), Tp = 3P prompt tokens, D = embed, H = heads, hd = D / H.
#pragma once
#include <torch/types.h>

#include <string>
#include <vector>

#include "harmodt/data/dataset.h"
#include "harmodt/masks/masked_params.h"
#include "harmodt/masks/task_masks.h"
#include "harmodt/model/prompt_dt.h"
#include "harmodt/run/snapshot.h"

namespace harmodt::eval {

// theta * M for one packed mask row (or theta when row == nullptr), in BodyParams() order.
// Unmasked body tensors are the parameters themselves; masked ones are fresh tensors.
std::vector<torch::Tensor> MaskedBody(const run::Snapshot& v, const uint64_t* row);

// Per-layer prompt keys and values plus the additive key bias of padded prompt steps.
struct PromptCache {
  std::vector<torch::Tensor> k, v;  // per layer [B, H, Tp, hd]
  torch::Tensor key_bias;           // [B, 1, 1, Tp]: 0 for valid prompt tokens, -1e9 for padding
};

class BatchPolicy {
 public:
  explicit BatchPolicy(model::PromptDTImpl& m);

  // Runs the prompt tokens of `b` (prompt_* fields, [B, P, .]) through the blocks once.
  PromptCache EncodePrompt(const model::TensorBatch& b, const std::vector<torch::Tensor>& body) const;
  // Actions [B, A] at the last state token. `b` holds L unpadded context steps (mask unused).
  // With `cache`, the prompt K/V come from it; without, this is PromptDT::Forward (prompt fields
  // of `b` used), read at the last state token.
  torch::Tensor Act(const model::TensorBatch& b, const std::vector<torch::Tensor>& body,
                    const PromptCache* cache) const;

 private:
  struct Layer {  // indices into the body vector
    int ln1_w, ln1_b, attn_w, attn_b, proj_w, proj_b, ln2_w, ln2_b, fc_w, fc_b, fc2_w, fc2_b;
  };
  const torch::Tensor& P(const std::string& name) const;
  torch::Tensor EmbedMain(const model::TensorBatch& b) const;    // [B, Tm, D]
  torch::Tensor EmbedPrompt(const model::TensorBatch& b) const;  // [B, Tp, D]
  torch::Tensor Mlp(const torch::Tensor& x, const Layer& ly, const std::vector<torch::Tensor>& w) const;

  model::PromptDTImpl& m_;
  std::vector<Layer> layers_;
  int lnf_w_ = 0, lnf_b_ = 0;
};

}  // namespace harmodt::eval
