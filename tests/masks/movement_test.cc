// Mask movement diagnostics on constructed masks: entries changed since initialisation, overlap
// with the initial mask, mean pairwise overlap, and the random-ERK expectation.
#include "harmodt/masks/movement.h"

#include <gtest/gtest.h>

namespace harmodt::masks {
namespace {

TaskMasks Make(const std::vector<std::vector<int>>& on) {
  const int64_t n = static_cast<int64_t>(on[0].size());
  TaskMasks m(static_cast<int>(on.size()), {LayerInfo{"w", {n}, 0, n}});
  for (size_t t = 0; t < on.size(); ++t)
    for (int64_t j = 0; j < n; ++j) m.Set(static_cast<int>(t), j, on[t][j]);
  return m;
}

TEST(Movement, ChangedAndSelfOverlapAgainstTheInitialisation) {
  TaskMasks init = Make({{1, 1, 1, 0, 0, 0}, {0, 0, 1, 1, 1, 0}});
  TaskMasks now = init;
  // Task 0 swaps one entry (prune 0, recover 3): 2 entries differ; overlap {1,2} / {0,1,2,3} = 0.5.
  now.Set(0, 0, false), now.Set(0, 3, true);
  const MaskMovement mv = MeasureMovement(now, init);
  EXPECT_EQ(mv.changed_since_init, (std::vector<int64_t>{2, 0}));
  EXPECT_DOUBLE_EQ(mv.self_overlap[0], 0.5);
  EXPECT_DOUBLE_EQ(mv.self_overlap[1], 1.0);
  // Pairwise now: task 0 {1,2,3}, task 1 {2,3,4}: |{2,3}| / |{1,2,3,4}| = 0.5.
  EXPECT_DOUBLE_EQ(mv.pairwise_overlap, 0.5);
  EXPECT_DOUBLE_EQ(MeanPairwiseOverlap(init), 1.0 / 5.0);  // {2} / {0,1,2,3,4}
}

TEST(Movement, RandomErkExpectationMatchesTheClosedForm) {
  // One layer at density 0.8: d^2 / (2d - d^2) = 0.64 / 0.96.
  TaskMasks one(2, {LayerInfo{"w", {1000}, 0, 1000}});
  one.InitErk(0.2, 1);
  EXPECT_NEAR(ExpectedRandomOverlap(one), 0.64 / 0.96, 1e-12);
  // Two layers, counts 50 of 100 and 100 of 100: inter = 25 + 100, union = 75 + 100.
  TaskMasks two(1, {LayerInfo{"a", {100}, 0, 100}, LayerInfo{"b", {100}, 100, 100}});
  for (int64_t j = 0; j < 200; ++j) two.Set(0, j, j >= 50);
  EXPECT_NEAR(ExpectedRandomOverlap(two), 125.0 / 175.0, 1e-12);
  // The expectation is what independent ERK draws give (many tasks, large layers).
  TaskMasks many(20, {LayerInfo{"a", {64, 64}, 0, 4096}, LayerInfo{"b", {4096}, 4096, 4096}});
  many.InitErk(0.3, 7);
  EXPECT_NEAR(MeanPairwiseOverlap(many), ExpectedRandomOverlap(many), 0.01);
}

TEST(Movement, RefusesMismatchedShapes) {
  TaskMasks a(2, {LayerInfo{"w", {10}, 0, 10}}), b(3, {LayerInfo{"w", {10}, 0, 10}});
  EXPECT_ANY_THROW(MeasureMovement(a, b));
}

}  // namespace
}  // namespace harmodt::masks
