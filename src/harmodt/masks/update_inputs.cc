#include "harmodt/masks/update_inputs.h"

#include <torch/torch.h>

namespace harmodt::masks {

void UpdateInputsBuilder::FillBank(const TaskMasks* masks, const TaskGradientFn& grad, int first, int rows) {
  const int64_t n = set_.size();
  first_ = first, rows_ = rows < 0 ? num_tasks_ - first : rows;
  bank_.resize(static_cast<size_t>(rows_) * n);  // every row is written by `grad`
  loss_.assign(rows_, 0.0);
  for (int r = 0; r < rows_; ++r) {
    const int i = first_ + r;
    loss_[r] = grad(i, masks ? masks->row(i) : nullptr, &bank_[static_cast<size_t>(r) * n]);
  }
}

const MaskUpdateInputs& UpdateInputsBuilder::Inputs(const TaskGradientFn& grad, const float* g_hat) {
  const int64_t n = set_.size();
  theta_.resize(n);
  set_.Gather([&](int l) { return set_.Param(l); }, nullptr, theta_.data());
  dense_.resize(n);
  in_.theta = theta_.data();
  in_.g_bar = bank_.data();
  in_.loss = loss_.data();
  in_.first_task = first_, in_.rows = rows_;
  in_.g_hat = g_hat;
  in_.dense_grad = [this, grad](int i) {
    grad(i, nullptr, dense_.data());
    return dense_.data();
  };
  return in_;
}

}  // namespace harmodt::masks
