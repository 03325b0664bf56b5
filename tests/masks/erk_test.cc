// ERK initialisation (Appendix C): closed-form densities and exact realised counts per task.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "harmodt/masks/task_masks.h"

namespace harmodt::masks {
namespace {

std::vector<LayerInfo> Layers(const std::vector<std::vector<int64_t>>& shapes) {
  std::vector<LayerInfo> out;
  for (size_t i = 0; i < shapes.size(); ++i) {
    LayerInfo l;
    l.name = "l" + std::to_string(i);
    l.shape = shapes[i];
    l.numel = 1;
    for (auto d : shapes[i]) l.numel *= d;
    out.push_back(l);
  }
  return out;
}

TEST(Erk, HandComputedTwoLayerCase) {
  // [10,10]: raw = 20/100 = 0.2; [10]: raw = 10/10 = 1. S = 0.5 -> target 55 of 110.
  // First solve: eps = 55 / (0.2*100 + 1*10) = 1.833 -> the bias gets density >= 1 and is made dense.
  // Re-solve: eps = (55 - 10) / (0.2*100) = 2.25 -> matrix density 0.45 -> 45 entries.
  auto sol = SolveErk(Layers({{10, 10}, {10}}), 0.5);
  EXPECT_NEAR(sol.eps, 2.25, 1e-12);
  EXPECT_NEAR(sol.density[0], 0.45, 1e-12);
  EXPECT_DOUBLE_EQ(sol.density[1], 1.0);
  EXPECT_EQ(sol.count[0], 45);
  EXPECT_EQ(sol.count[1], 10);
}

TEST(Erk, LargestRemainderHitsTheTotalExactly) {
  // Three matrices with fractional ERK counts: the total must still be round((1-S) n).
  auto layers = Layers({{7, 3}, {5, 5}, {11, 2}});
  auto sol = SolveErk(layers, 0.37);
  int64_t total = 0, n = 0;
  for (size_t l = 0; l < layers.size(); ++l) {
    total += sol.count[l];
    n += layers[l].numel;
    EXPECT_LT(std::fabs(sol.count[l] - sol.density[l] * layers[l].numel), 1.0) << "layer " << l;
  }
  EXPECT_EQ(total, std::llround(0.63 * n));
}

TEST(Erk, PaperBodyDensitiesMatchClosedForm) {
  // One paper-size block (D = 256) + final LN at S = 0.2. Closed form, computed independently: the
  // dense layers are the k largest raw_l; take the smallest k for which the next layer stays < 1.
  const int64_t D = 256;
  auto layers = Layers(
      {{D}, {D}, {3 * D, D}, {3 * D}, {D, D}, {D}, {D}, {D}, {4 * D, D}, {4 * D}, {D, 4 * D}, {D}, {D}, {D}});
  auto sol = SolveErk(layers, 0.2);
  std::vector<std::pair<double, size_t>> by_raw;
  int64_t n = 0;
  for (size_t l = 0; l < layers.size(); ++l) {
    double sum = 0, prod = 1;
    for (auto d : layers[l].shape) sum += d, prod *= d;
    by_raw.push_back({sum / prod, l});
    n += layers[l].numel;
  }
  std::sort(by_raw.begin(), by_raw.end(), [](auto a, auto b) { return a.first > b.first; });
  const double target = std::llround(0.8 * n);
  double eps = 0;
  size_t k = 0;
  for (; k <= by_raw.size(); ++k) {
    double dense_n = 0, sparse = 0;
    for (size_t q = 0; q < by_raw.size(); ++q) {
      const auto& L = layers[by_raw[q].second];
      if (q < k)
        dense_n += L.numel;
      else
        sparse += by_raw[q].first * L.numel;
    }
    eps = (target - dense_n) / sparse;
    if (k == by_raw.size() || eps * by_raw[k].first < 1.0) break;
  }
  EXPECT_NEAR(sol.eps, eps, 1e-9);
  // 1-D tensors and the square attention projection (raw = 2/256) end up dense; the others sparse.
  for (size_t q = 0; q < by_raw.size(); ++q) {
    const size_t l = by_raw[q].second;
    const double want = q < k ? 1.0 : eps * by_raw[q].first;
    EXPECT_NEAR(sol.density[l], want, 1e-12) << layers[l].name;
  }
  EXPECT_DOUBLE_EQ(sol.density[4], 1.0);  // [D, D] projection
  EXPECT_LT(sol.density[2], 1.0);         // [3D, D]
  EXPECT_LT(sol.density[8], 1.0);         // [4D, D]
}

TEST(Erk, EveryTaskRealisesTheExactCountsAndTasksDiffer) {
  auto layers = Layers({{64, 32}, {32}, {32, 96}, {96}});
  TaskMasks m(5, layers);
  m.InitErk(0.3, /*seed=*/7);
  auto sol = SolveErk(m.layers(), 0.3);
  int64_t target = 0;
  for (auto c : sol.count) target += c;
  for (int t = 0; t < 5; ++t) {
    for (size_t l = 0; l < layers.size(); ++l) EXPECT_EQ(m.ActiveCount(t, static_cast<int>(l)), sol.count[l]);
    EXPECT_EQ(m.ActiveCount(t), target);
  }
  EXPECT_LT(m.Overlap(0, 1), 1.0);  // independent draws
  TaskMasks again(5, layers);
  again.InitErk(0.3, 7);
  EXPECT_EQ(again.bits(), m.bits());  // same seed, same masks
  again.InitErk(0.3, 8);
  EXPECT_NE(again.bits(), m.bits());
}

TEST(Erk, RejectsSparsityOutOfRange) {
  auto layers = Layers({{4, 4}});
  EXPECT_ANY_THROW(SolveErk(layers, 1.0));
  EXPECT_ANY_THROW(SolveErk(layers, -0.1));
}

TEST(Vote, MatchesEquation14) {
  // 4 tasks over 6 entries; votes per entry: 4, 3, 2, 1, 0, 2.
  LayerInfo l{"w", {6}, 0, 6};
  TaskMasks m(4, {l});
  const int on[4][6] = {{1, 1, 1, 1, 0, 0}, {1, 1, 1, 0, 0, 1}, {1, 1, 0, 0, 0, 1}, {1, 0, 0, 0, 0, 0}};
  for (int t = 0; t < 4; ++t)
    for (int j = 0; j < 6; ++j) m.Set(t, j, on[t][j]);
  auto v = VoteMask(m, 2.0);  // keep where votes > 2: entries 0 and 1
  EXPECT_EQ(v[0] & 0x3F, 0b000011u);
  v = VoteMask(m, 1.0);  // votes > 1: entries 0, 1, 2, 5
  EXPECT_EQ(v[0] & 0x3F, 0b100111u);
  v = VoteMask(m, 0.0);  // votes > 0: all but entry 4
  EXPECT_EQ(v[0] & 0x3F, 0b101111u);
}

}  // namespace
}  // namespace harmodt::masks
