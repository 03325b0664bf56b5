#include "harmodt/masks/update_inputs.h"

#include <torch/torch.h>

namespace harmodt::masks {

void UpdateInputsBuilder::FillBank(const TaskMasks* masks, const TaskGradientFn& grad) {
  const int64_t n = set_.size();
  bank_.resize(static_cast<size_t>(num_tasks_) * n);  // every row is written by `grad`
  loss_.assign(num_tasks_, 0.0);
  for (int i = 0; i < num_tasks_; ++i)
    loss_[i] = grad(i, masks ? masks->row(i) : nullptr, &bank_[static_cast<size_t>(i) * n]);
}

const MaskUpdateInputs& UpdateInputsBuilder::Inputs(const TaskGradientFn& grad) {
  const int64_t n = set_.size();
  theta_.resize(n);
  set_.Gather([&](int l) { return set_.Param(l); }, nullptr, theta_.data());
  dense_.resize(n);
  in_.theta = theta_.data();
  in_.g_bar = bank_.data();
  in_.loss = loss_.data();
  in_.dense_grad = [this, grad](int i) {
    grad(i, nullptr, dense_.data());
    return dense_.data();
  };
  return in_;
}

}  // namespace harmodt::masks
