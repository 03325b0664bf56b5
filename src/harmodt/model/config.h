// Configuration of the Prompt Decision Transformer and its presets (paper Table 6 = "paper").
#pragma once
#include <string>

#include "harmodt/core/error.h"

namespace harmodt::model {

struct ModelConfig {
  std::string preset = "small";
  int layers = 3;
  int heads = 1;
  int embed = 128;
  int context = 20;
  int prompt_length = 5;
  double dropout = 0.1;
  std::string activation = "relu";
  int max_ep_len = 1000;
  int task_embed_dim = 0;
  bool return_conditioning = true;

  template <class V>
  void Visit(V& v) {
    v("preset", preset,
      "paper (6 layers, 8 heads, 256) or small (3 layers, 1 head, 128); applied before the other model.* "
      "keys");
    v("layers", layers, "number of transformer blocks");
    v("heads", heads, "attention heads per block (embed % heads == 0)");
    v("embed", embed, "embedding size D");
    v("context", context, "K: number of recent steps in the input");
    v("prompt_length", prompt_length, "K*: steps of the trajectory prompt (0 disables the prompt)");
    v("dropout", dropout, "dropout probability on embeddings, attention probabilities and residual paths");
    v("activation", activation, "MLP activation: relu or gelu");
    v("max_ep_len", max_ep_len, "rows of the timestep embedding table (timesteps are clipped below it)");
    v("task_embed_dim", task_embed_dim,
      "MTDT: size of the task-ID embedding concatenated to the state (0 = none)");
    v("return_conditioning", return_conditioning,
      "condition on the return-to-go (false for MTBC: the input is zero)");
  }

  // Sets layers/heads/embed for a named preset; UsageError naming model.preset when unknown.
  void ApplyPreset(const std::string& name);
  // UsageError naming the first bad key.
  void Validate() const;
};

}  // namespace harmodt::model
