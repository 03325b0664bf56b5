// Test helper: a random model batch of B segments of K steps (states of size S, actions of size A
// in [-1, 1], unit masks) with a prompt of P steps when P > 0; every segment is task 0.
#pragma once
#include <torch/torch.h>

#include "harmodt/model/prompt_dt.h"

namespace harmodt::testing {

inline model::TensorBatch RandomBatch(int B, int K, int P, int S, int A, int seed) {
  torch::manual_seed(seed);
  model::TensorBatch b;
  b.states = torch::randn({B, K, S});
  b.actions = torch::rand({B, K, A}) * 2 - 1;
  b.rtg = torch::randn({B, K, 1});
  b.timesteps = torch::arange(K).repeat({B, 1});
  b.mask = torch::ones({B, K});
  if (P > 0) {
    b.prompt_states = torch::randn({B, P, S});
    b.prompt_actions = torch::rand({B, P, A}) * 2 - 1;
    b.prompt_rtg = torch::randn({B, P, 1});
    b.prompt_timesteps = torch::arange(P).repeat({B, 1});
    b.prompt_mask = torch::ones({B, P});
  }
  b.task_ids = torch::zeros({B}, torch::kLong);
  return b;
}

}  // namespace harmodt::testing
