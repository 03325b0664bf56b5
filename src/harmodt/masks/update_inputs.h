// The inputs of one mask update (MaskUpdateInputs, Algorithm 2) assembled from a task-gradient
// function, so that the trainer only says how to compute one task's gradient:
//   g_bar_i = grad L_i(theta * M_i) * M_i and L_i for every task, into one bank [N, n];
//   theta, gathered from the masked set;
//   g_i = grad L_i(theta), computed on demand (only for tasks that recover entries).
// The same bank with dense gradients gives the harmony score of unmasked methods (Definition 3.2).
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "harmodt/masks/mask_updater.h"
#include "harmodt/masks/masked_params.h"
#include "harmodt/masks/task_masks.h"

namespace harmodt::masks {

class UpdateInputsBuilder {
 public:
  // Writes task `task`'s gradient over the set into `out` [n]: masked by `row` (g_bar_i) when `row`
  // is not null, dense (g_i) otherwise. Returns the task's loss.
  using TaskGradientFn = std::function<double(int task, const uint64_t* row, float* out)>;

  UpdateInputsBuilder(const MaskedParamSet& set, int num_tasks) : set_(set), num_tasks_(num_tasks) {}

  // Fills the bank with the gradients of tasks [first, first + rows) (all by default; a rank's shard
  // under several ranks), masked by `masks` (null: dense), and their losses.
  void FillBank(const TaskMasks* masks, const TaskGradientFn& grad, int first = 0, int rows = -1);
  // The inputs of MaskUpdater::Step after FillBank(&masks, grad, ...) for the bank's tasks, with
  // g_hat given (null: computed from the bank, which must then hold every task); valid until the
  // next call.
  const MaskUpdateInputs& Inputs(const TaskGradientFn& grad, const float* g_hat = nullptr);

  const float* bank() const { return bank_.data(); }  // [rows, n]: tasks first() .. first() + rows() - 1
  int first() const { return first_; }
  int rows() const { return rows_; }
  int num_tasks() const { return num_tasks_; }
  int64_t size() const { return set_.size(); }

 private:
  const MaskedParamSet& set_;
  int num_tasks_;
  int first_ = 0, rows_ = 0;
  std::vector<float> bank_, theta_, dense_;
  std::vector<double> loss_;
  MaskUpdateInputs in_;
};

}  // namespace harmodt::masks
