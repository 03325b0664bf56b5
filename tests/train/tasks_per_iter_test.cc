// Several tasks per iteration (train.tasks_per_iter = B, docs/distributed.md): round robin and uniform
// orders take B different tasks, and one step over B tasks updates exactly the union of their masks.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <vector>

#include "harmodt/core/error.h"
#include "harmodt/data/synthetic.h"
#include "harmodt/train/trainer.h"
#include "support/tiny_run.h"

namespace harmodt::train {
namespace {

using harmodt::testing::SyntheticTasks;
using harmodt::testing::TinyRunConfig;

TEST(TasksPerIter, RoundRobinAndUniformTakeDifferentTasks) {
  const auto ds = SyntheticTasks(3);
  Trainer rr(TinyRunConfig("harmodt-f", 10, 2), ds);
  EXPECT_EQ(rr.NextTasks(2), (std::vector<int>{0, 1}));  // iteration 0: slots 0, 1
  rr.TrainIteration({0, 1});
  EXPECT_EQ(rr.NextTasks(2), (std::vector<int>{2, 0}));  // iteration 1: (1 * 2 + j) mod 3
  run::RunConfig u = TinyRunConfig("harmodt-f", 10, 3);
  u.train.task_order = "uniform";
  Trainer un(u, ds);
  for (int it = 0; it < 20; ++it) {
    auto t = un.NextTasks(3);
    std::sort(t.begin(), t.end());
    EXPECT_EQ(t, (std::vector<int>{0, 1, 2}));  // three draws without replacement of three tasks
  }
  run::RunConfig bad = TinyRunConfig("harmodt-f", 10, 4);
  EXPECT_THROW(Trainer(bad, ds), core::UsageError);  // more tasks per iteration than tasks
}

TEST(TasksPerIter, StepChangesExactlyTheUnionOfTheMasks) {
  const auto ds = SyntheticTasks(3);
  run::RunConfig c = TinyRunConfig("harmodt-f", 10, 2);
  c.masks.sparsity = 0.6;  // masks of 40%: the union and the single masks differ widely
  Trainer tr(c, ds);
  tr.TrainIteration({1, 2});  // non-zero moments everywhere in that union
  const masks::MaskedParamSet& set = *tr.masked_set();
  const auto& params = tr.optimizer().params();
  std::vector<torch::Tensor> p0, m0, v0;
  for (size_t k = 0; k < params.size(); ++k) {
    p0.push_back(params[k].tensor.clone());
    m0.push_back(tr.optimizer().exp_avg()[k].clone());
    v0.push_back(tr.optimizer().exp_avg_sq()[k].clone());
  }
  const masks::TaskMasks& M = tr.task_masks();
  tr.TrainIteration({0, 1});
  int64_t outside = 0, only0 = 0, only1 = 0, both = 0, moved_only0 = 0, moved_only1 = 0, moved_both = 0;
  for (int k = 0; k < set.body_size(); ++k) {
    const int l = set.layer_of(k);
    if (l < 0) continue;
    const int64_t off = set.layers()[l].offset, n = set.layers()[l].numel;
    const float* p = params[k].tensor.data_ptr<float>();
    const float* q = p0[k].data_ptr<float>();
    const float* m = tr.optimizer().exp_avg()[k].data_ptr<float>();
    const float* mq = m0[k].data_ptr<float>();
    const float* v = tr.optimizer().exp_avg_sq()[k].data_ptr<float>();
    const float* vq = v0[k].data_ptr<float>();
    for (int64_t j = 0; j < n; ++j) {
      const bool a = M.Get(0, off + j), b = M.Get(1, off + j);
      const bool moved = m[j] != mq[j];
      if (!a && !b) {  // outside the union: parameter and both moments bit-identical
        ++outside;
        EXPECT_TRUE(p[j] == q[j] && m[j] == mq[j] && v[j] == vq[j]) << params[k].name << "[" << j << "]";
      } else if (a && b) {
        ++both, moved_both += moved;
      } else if (a) {
        ++only0, moved_only0 += moved;
      } else {
        ++only1, moved_only1 += moved;
      }
    }
  }
  ASSERT_GT(outside, 0);
  ASSERT_GT(only0, 0);
  ASSERT_GT(only1, 0);
  ASSERT_GT(both, 0);
  // Inside the union every part takes the step (a few entries may have a zero gradient).
  EXPECT_GT(moved_only0, only0 * 9 / 10);
  EXPECT_GT(moved_only1, only1 * 9 / 10);
  EXPECT_GT(moved_both, both * 9 / 10);
}

}  // namespace
}  // namespace harmodt::train
