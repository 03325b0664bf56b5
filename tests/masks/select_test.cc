// The vectorised partial selection (select.h) against a brute-force sort, on data with ties, NaNs,
// several chunks and a length that is not a multiple of 64; and the one-pass pair of selections
// against two single ones.
#include "harmodt/masks/select.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace harmodt::masks {
namespace {

struct Data {
  int64_t n;
  std::vector<uint64_t> row;
  std::vector<float> g, g_hat, theta;
  explicit Data(int64_t n_, uint64_t seed) : n(n_), row((n_ + 63) / 64), g(n_), g_hat(n_), theta(n_) {
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int> q(-20, 20);  // coarse values: many exact ties
    for (auto& w : row) w = rng() & rng();          // about a quarter of the bits set
    for (int64_t j = 0; j < n; ++j) g[j] = q(rng) * 0.25f, g_hat[j] = q(rng) * 0.5f, theta[j] = q(rng) * 0.1f;
    for (int k = 0; k < 50; ++k) g[rng() % n] = std::numeric_limits<float>::quiet_NaN();
  }
  bool Bit(int64_t j) const { return (row[j >> 6] >> (j & 63)) & 1ull; }
};

double Score(const ScoreSpec& sp, int64_t j) {
  double s = 0;
  switch (sp.kind) {
    case ScoreSpec::kHarmonyMagnitude:
      s = sp.weight * static_cast<double>(sp.g[j]) * sp.g_hat[j] +
          sp.lambda * std::fabs(static_cast<double>(sp.theta[j]));
      break;
    case ScoreSpec::kHarmonyFisher: {
      const double f = sp.g[j];
      s = sp.weight * f * sp.g_hat[j] + sp.lambda * f * f;
      break;
    }
    case ScoreSpec::kNegAgreement:
      s = -static_cast<double>(sp.g[j]) * sp.g_hat[j];
      break;
    case ScoreSpec::kPrecomputed:
      s = sp.score[j];
      break;
  }
  return std::isnan(s) ? std::numeric_limits<double>::infinity() : s;
}

std::vector<int64_t> BruteForce(const Data& d, bool want, int64_t k, const ScoreSpec& sp) {
  std::vector<std::pair<double, int64_t>> all;
  for (int64_t j = 0; j < d.n; ++j)
    if (d.Bit(j) == want) all.push_back({Score(sp, j), j});
  std::sort(all.begin(), all.end());
  std::vector<int64_t> out;
  for (int64_t i = 0; i < std::min<int64_t>(k, static_cast<int64_t>(all.size())); ++i)
    out.push_back(all[i].second);
  return out;
}

TEST(Select, SmallestKMatchesBruteForceWithTiesAndNaN) {
  const Data d(3 * 65536 + 1234 + 37, 5);  // several chunks, a partial last block
  for (auto kind : {ScoreSpec::kHarmonyMagnitude, ScoreSpec::kHarmonyFisher, ScoreSpec::kNegAgreement}) {
    ScoreSpec sp;
    sp.kind = kind;
    sp.g = d.g.data();
    sp.g_hat = d.g_hat.data();
    sp.theta = d.theta.data();
    sp.weight = 1.5;
    sp.lambda = 0.7;
    for (bool want : {true, false})
      for (int64_t k : {1, 7, 1000, 5000})
        EXPECT_EQ(SmallestK(d.row.data(), want, d.n, k, sp), BruteForce(d, want, k, sp))
            << "kind " << kind << " want " << want << " k " << k;
  }
}

TEST(Select, MoreThanQualifyReturnsAllQualifyingInOrder) {
  const Data d(300, 9);
  ScoreSpec sp;
  sp.g = d.g.data();
  sp.g_hat = d.g_hat.data();
  const auto all = SmallestK(d.row.data(), true, d.n, 100000, sp);
  int64_t set = 0;
  for (int64_t j = 0; j < d.n; ++j) set += d.Bit(j);
  EXPECT_EQ(static_cast<int64_t>(all.size()), set);
  EXPECT_EQ(all, BruteForce(d, true, 100000, sp));
}

TEST(Select, OnePassPairEqualsTwoSingleSelections) {
  const Data d(70001, 11);
  ScoreSpec prune, recover;
  prune.kind = ScoreSpec::kHarmonyFisher;
  prune.g = d.g.data();
  prune.g_hat = d.g_hat.data();
  prune.lambda = 0.75;
  recover.kind = ScoreSpec::kNegAgreement;
  recover.g = d.theta.data();
  recover.g_hat = d.g_hat.data();
  const auto both =
      SmallestK(d.row.data(), d.n, {Selection{prune, true, 321}, Selection{recover, false, 321}});
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[0], SmallestK(d.row.data(), true, d.n, 321, prune));
  EXPECT_EQ(both[1], SmallestK(d.row.data(), false, d.n, 321, recover));
}

TEST(Select, MeanGradientSumsInTaskOrder) {
  const int N = 3;
  const int64_t n = 2500;  // more than one block
  std::vector<float> g(N * n);
  for (int64_t j = 0; j < n; ++j)
    g[j] = 1e8f, g[n + j] = 1.0f, g[2 * n + j] = -1e8f;  // order-sensitive in float
  const auto m = MeanGradient(g.data(), N, n);
  for (int64_t j = 0; j < n; ++j) ASSERT_FLOAT_EQ(m[j], static_cast<float>(1.0 / 3.0)) << j;
}

}  // namespace
}  // namespace harmodt::masks
