#include "harmodt/report/stats.h"

#include <algorithm>
#include <cmath>
#include <utility>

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

namespace {

// Checks the grid; returns (S, T).
std::pair<size_t, size_t> GridShape(const std::vector<std::vector<double>>& diff, int resamples,
                                    double level) {
  HARMODT_REQUIRE(!diff.empty() && !diff[0].empty(), "bootstrap: no (seed, task) pairs");
  HARMODT_REQUIRE(resamples >= 1, "bootstrap: resamples must be >= 1 (got {})", resamples);
  HARMODT_REQUIRE(level > 0 && level < 1, "bootstrap: level must be in (0, 1) (got {})", level);
  const size_t T = diff[0].size();
  for (const auto& row : diff)
    HARMODT_REQUIRE(row.size() == T, "bootstrap: every seed needs the same {} tasks (got {})", T, row.size());
  return {diff.size(), T};
}

// The estimate, percentile interval and p-value from the resampled means.
Interval Summarise(const std::vector<std::vector<double>>& diff, std::vector<double> means, double level) {
  Interval out;
  out.level = level, out.resamples = static_cast<int>(means.size());
  double total = 0, largest = 0;
  size_t n = 0;
  for (const auto& row : diff)
    for (double v : row) total += v, largest = std::max(largest, std::fabs(v)), ++n;
  out.estimate = total / static_cast<double>(n);
  out.tolerance = kRoundOff * std::max(1.0, largest);
  std::sort(means.begin(), means.end());
  auto pct = [&](double q) {  // linear interpolation between order statistics
    const double pos = q * (static_cast<double>(means.size()) - 1);
    const size_t i = static_cast<size_t>(std::floor(pos));
    const size_t j = std::min(i + 1, means.size() - 1);
    return means[i] + (pos - static_cast<double>(i)) * (means[j] - means[i]);
  };
  out.lo = pct((1 - level) / 2), out.hi = pct((1 + level) / 2);
  size_t below = 0, above = 0;
  for (double m : means) below += m <= out.tolerance, above += m >= -out.tolerance;
  out.p =
      std::min(1.0, 2.0 * static_cast<double>(std::min(below, above)) / static_cast<double>(means.size()));
  return out;
}

}  // namespace

Interval TwoWayBootstrap(const std::vector<std::vector<double>>& diff, int resamples, uint64_t seed,
                         double level) {
  const auto [S, T] = GridShape(diff, resamples, level);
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
  return Summarise(diff, std::move(means), level);
}

Interval PairBootstrap(const std::vector<std::vector<double>>& diff, int resamples, uint64_t seed,
                       double level) {
  const auto [S, T] = GridShape(diff, resamples, level);
  const size_t n = S * T;
  std::vector<double> means(resamples);
  uint64_t state = seed;
  for (int b = 0; b < resamples; ++b) {
    double sum = 0;
    for (size_t k = 0; k < n; ++k) {
      const size_t cell = Draw(state, n);
      sum += diff[cell / T][cell % T];
    }
    means[b] = sum / static_cast<double>(n);
  }
  return Summarise(diff, std::move(means), level);
}

std::vector<double> HolmAdjust(const std::vector<double>& p) {
  const size_t m = p.size();
  std::vector<size_t> order(m);
  for (size_t i = 0; i < m; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  std::vector<double> adj(m);
  double running = 0;
  for (size_t k = 0; k < m; ++k) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - k) * p[order[k]]));
    adj[order[k]] = running;
  }
  return adj;
}

namespace {
// Pearson's r of a fixed vector (xc: centred, xn: its norm) and y relabelled by pi, over a < b.
double PermutedR(const std::vector<double>& xc, double xn, const std::vector<double>& y, int n,
                 const std::vector<int>& pi) {
  const size_t pairs = xc.size();
  double sy = 0, syy = 0, sxy = 0;
  size_t k = 0;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b, ++k) {
      const double v = y[size_t(pi[a]) * n + pi[b]];
      sy += v, syy += v * v, sxy += xc[k] * v;
    }
  const double yn = std::sqrt(std::max(0.0, syy - sy * sy / static_cast<double>(pairs)));
  // A matrix constant over the pairs (up to rounding) has no correlation.
  return xn > 0 && yn > 1e-9 * std::sqrt(syy) ? sxy / (xn * yn) : std::nan("");
}
}  // namespace

Mantel MantelTest(const std::vector<double>& x, const std::vector<double>& y, int n, int permutations,
                  uint64_t seed) {
  HARMODT_REQUIRE(n >= 3, "Mantel test: needs at least 3 tasks (got {})", n);
  HARMODT_REQUIRE(x.size() == size_t(n) * n && y.size() == size_t(n) * n,
                  "Mantel test: both matrices must be [{0}, {0}] (got {1} and {2} values)", n, x.size(),
                  y.size());
  HARMODT_REQUIRE(permutations >= 1, "Mantel test: permutations must be >= 1 (got {})", permutations);
  std::vector<double> xc;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) xc.push_back(x[size_t(a) * n + b]);
  double mean = 0, xn = 0, raw = 0;
  for (double v : xc) mean += v / static_cast<double>(xc.size()), raw += v * v;
  for (double& v : xc) v -= mean, xn += v * v;
  xn = std::sqrt(xn);
  if (xn <= 1e-9 * std::sqrt(raw)) xn = 0;  // constant up to rounding
  std::vector<int> pi(n);
  for (int i = 0; i < n; ++i) pi[i] = i;
  Mantel out;
  out.r = PermutedR(xc, xn, y, n, pi);
  if (std::isnan(out.r)) return out;
  const double tol = 1e-12 * std::max(1.0, std::abs(out.r));  // ties with the observed |r| count
  int64_t at_least = 0;
  auto count = [&] {
    ++out.permutations;
    if (std::abs(PermutedR(xc, xn, y, n, pi)) >= std::abs(out.r) - tol) ++at_least;
  };
  double factorial = 1;
  for (int i = 2; i <= n && factorial <= permutations + 1.0; ++i) factorial *= i;
  out.exact = factorial <= permutations + 1.0;
  if (out.exact) {
    do count();
    while (std::next_permutation(pi.begin(), pi.end()));
  } else {
    count();  // the identity
    uint64_t state = seed;
    for (int k = 0; k < permutations; ++k) {
      for (int i = n - 1; i > 0; --i) std::swap(pi[i], pi[Draw(state, size_t(i) + 1)]);
      count();
    }
  }
  out.p = static_cast<double>(at_least) / static_cast<double>(out.permutations);
  return out;
}

}  // namespace harmodt::report
