#include "harmodt/report/stats.h"

#include <algorithm>
#include <cmath>

#include "harmodt/core/error.h"

namespace harmodt::report {

namespace {
uint64_t SplitMix(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
// Uniform in [0, n) (the modulo bias is below 2^-40 for the small n used here).
size_t Draw(uint64_t& state, size_t n) { return static_cast<size_t>(SplitMix(state) % n); }
}  // namespace

Interval PairedBootstrap(const std::vector<std::vector<double>>& diff, int resamples, uint64_t seed,
                         double level) {
  HARMODT_REQUIRE(!diff.empty() && !diff[0].empty(), "paired bootstrap: no (seed, task) pairs");
  HARMODT_REQUIRE(resamples >= 1, "paired bootstrap: resamples must be >= 1 (got {})", resamples);
  HARMODT_REQUIRE(level > 0 && level < 1, "paired bootstrap: level must be in (0, 1) (got {})", level);
  const size_t S = diff.size(), T = diff[0].size();
  for (const auto& row : diff)
    HARMODT_REQUIRE(row.size() == T, "paired bootstrap: every seed needs the same {} tasks (got {})", T,
                    row.size());
  Interval out;
  out.level = level, out.resamples = resamples;
  double total = 0;
  for (const auto& row : diff)
    for (double v : row) total += v;
  out.estimate = total / static_cast<double>(S * T);
  std::vector<double> means(resamples);
  std::vector<size_t> seeds(S), tasks(T);
  uint64_t state = seed;
  for (int b = 0; b < resamples; ++b) {
    for (auto& s : seeds) s = Draw(state, S);
    for (auto& t : tasks) t = Draw(state, T);
    double sum = 0;
    for (size_t s : seeds)
      for (size_t t : tasks) sum += diff[s][t];
    means[b] = sum / static_cast<double>(S * T);
  }
  std::sort(means.begin(), means.end());
  auto pct = [&](double q) {  // linear interpolation between order statistics
    const double pos = q * (resamples - 1);
    const size_t i = static_cast<size_t>(std::floor(pos));
    const size_t j = std::min(i + 1, means.size() - 1);
    return means[i] + (pos - static_cast<double>(i)) * (means[j] - means[i]);
  };
  out.lo = pct((1 - level) / 2), out.hi = pct((1 + level) / 2);
  return out;
}

}  // namespace harmodt::report
