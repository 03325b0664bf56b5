// Configuration of the Prompt Decision Transformer and its presets (paper Table 6 = "paper").
#pragma once
#include <string>

#include "harmodt/core/error.h"

namespace harmodt::model {

struct ModelConfig {
  std::string preset = "small";     // applied before other model.* overrides
  int layers = 3;                   // transformer blocks
  int heads = 1;                    // attention heads (embed % heads == 0)
  int embed = 128;                  // embedding size D
  int context = 20;                 // K: recent steps in the main sequence
  int prompt_length = 5;            // K*: steps of the trajectory prompt (0 = no prompt)
  double dropout = 0.1;             // on embeddings, attention probabilities and residual paths
  std::string activation = "relu";  // relu | gelu (MLP nonlinearity)
  int max_ep_len = 1000;            // rows of the timestep embedding tables
  int task_embed_dim = 0;  // MTDT: size of the task-ID embedding concatenated to the state (0 = none)
  bool return_conditioning = true;  // false (MTBC): the return-to-go input is replaced by zeros

  template <class V>
  void Visit(V& v) {
    v("preset", preset, "paper (6 layers, 8 heads, 256) or small (3 layers, 1 head, 128)");
    v("layers", layers, "number of transformer blocks");
    v("heads", heads, "attention heads per block");
    v("embed", embed, "embedding size D");
    v("context", context, "K: number of recent steps in the input");
    v("prompt_length", prompt_length, "K*: steps of the trajectory prompt (0 disables the prompt)");
    v("dropout", dropout, "dropout probability");
    v("activation", activation, "MLP activation: relu or gelu");
    v("max_ep_len", max_ep_len, "size of the timestep embedding table");
    v("task_embed_dim", task_embed_dim, "MTDT task-ID embedding size (0 = none)");
    v("return_conditioning", return_conditioning, "condition on the return-to-go (false for MTBC)");
  }

  // Sets layers/heads/embed for a named preset; UsageError naming model.preset when unknown.
  void ApplyPreset(const std::string& name);
  // UsageError naming the first bad key.
  void Validate() const;
};

}  // namespace harmodt::model
