// Mask overlap against task distance: the families' goal distances (velocity difference; the angle
// between directions, which wraps), and a constructed run whose close tasks share more of their
// masks, with hand-computed overlaps and the exact Mantel p.
#include "harmodt/report/mask_geometry.h"

#include <gtest/gtest.h>

#include <cmath>

namespace harmodt::report {
namespace {

TEST(MaskGeometry, FamiliesMeasureGoalDistance) {
  const envs::Family& vel = envs::FindFamily("cheetah-vel");
  EXPECT_NEAR(vel.task_distance(0, 1), 0.075, 1e-12);
  EXPECT_NEAR(vel.task_distance(39, 0), 2.925, 1e-12);
  const envs::Family& dir = envs::FindFamily("cheetah-dir");
  EXPECT_DOUBLE_EQ(dir.task_distance(0, 1), 2.0);
  const envs::Family& ant = envs::FindFamily("ant-dir");
  bool wrapped = false;
  for (int a = 0; a < 50; ++a)
    for (int b = 0; b < 50; ++b) {
      const double raw =
          std::abs(ant.tasks[a].params.at("goal_angle") - ant.tasks[b].params.at("goal_angle"));
      const double d = ant.task_distance(a, b);
      EXPECT_NEAR(d, ant.task_distance(b, a), 1e-15);
      EXPECT_NEAR(d, raw > M_PI ? 2 * M_PI - raw : raw, 1e-12) << a << " " << b;
      wrapped = wrapped || raw > M_PI;
    }
  EXPECT_TRUE(wrapped);  // the set has pairs more than half a turn apart
  EXPECT_FALSE(envs::FindFamily("mt10").task_distance);
}

// One 64-bit row per task: the 32 bits from `shift`.
std::vector<uint64_t> Window(int shift) { return {0xFFFFFFFFull << shift}; }

TEST(MaskGeometry, CloseTasksThatShareMoreGiveANegativeR) {
  // cheetah-vel tasks 0, 1, 3, 4 (goal velocities 0.075 apart per index) with windows shifted by 4
  // bits per index: two windows k indices apart overlap (32 - 4k) / (32 + 4k) = (8 - k) / (8 + k).
  MaskRows m;
  m.entries = 64;
  for (int i : {0, 1, 3, 4}) {
    m.task_names.push_back(envs::FindFamily("cheetah-vel").tasks[i].name);
    m.rows.push_back(Window(4 * i));
  }
  const auto g = MaskOverlapVsTaskDistance(m, envs::FindFamily("cheetah-vel"));
  ASSERT_TRUE(g.has_value());
  // Pairs (0,1) (0,3) (0,4) (1,3) (1,4) (3,4): k = 1, 3, 4, 2, 3, 1.
  const std::vector<double> k = {1, 3, 4, 2, 3, 1};
  ASSERT_EQ(g->overlap.size(), 6u);
  for (size_t p = 0; p < 6; ++p) {
    EXPECT_NEAR(g->distance[p], 0.075 * k[p], 1e-12);
    EXPECT_DOUBLE_EQ(g->overlap[p], (8 - k[p]) / (8 + k[p]));
  }
  // Quarter of 6 pairs = 1: the closest is (0,1) at 7/9, the farthest (0,4) at 4/12.
  EXPECT_DOUBLE_EQ(g->near_overlap, 7.0 / 9.0);
  EXPECT_DOUBLE_EQ(g->far_overlap, 4.0 / 12.0);
  EXPECT_LT(g->mantel.r, -0.95);
  // All 24 relabellings: only the identity and the reversal (0 <-> 4, 1 <-> 3) keep every distance.
  EXPECT_TRUE(g->mantel.exact);
  EXPECT_DOUBLE_EQ(g->mantel.p, 2.0 / 24.0);

  // Identical masks carry no relation to distance; no geometry (mt10), a foreign task name or fewer
  // than 4 tasks give nothing.
  MaskRows same = m;
  for (auto& row : same.rows) row = Window(0);
  EXPECT_TRUE(std::isnan(MaskOverlapVsTaskDistance(same, envs::FindFamily("cheetah-vel"))->mantel.r));
  EXPECT_FALSE(MaskOverlapVsTaskDistance(m, envs::FindFamily("mt10")).has_value());
  MaskRows foreign = m;
  foreign.task_names[2] = "reach";
  EXPECT_FALSE(MaskOverlapVsTaskDistance(foreign, envs::FindFamily("cheetah-vel")).has_value());
  MaskRows three = m;
  three.rows.pop_back(), three.task_names.pop_back();
  EXPECT_FALSE(MaskOverlapVsTaskDistance(three, envs::FindFamily("cheetah-vel")).has_value());
}

}  // namespace
}  // namespace harmodt::report
