// Exact t-SNE (see tsne.h).
#include "harmodt/report/tsne.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace harmodt::report {
namespace {

// Row i of the conditional affinities p_{j|i} with entropy log(perplexity), by bisection on beta.
void AffinityRow(const std::vector<double>& d2, int n, int i, double perp, double* p) {
  double lo = 0, hi = 1e300, beta = 1;
  const double target = std::log(perp);
  double dmin = 1e300;
  for (int j = 0; j < n; ++j)
    if (j != i) dmin = std::min(dmin, d2[size_t(i) * n + j]);
  for (int it = 0; it < 200; ++it) {
    double sum = 0, h = 0;
    for (int j = 0; j < n; ++j) {
      p[j] = j == i ? 0.0 : std::exp(-beta * (d2[size_t(i) * n + j] - dmin));
      sum += p[j];
    }
    for (int j = 0; j < n; ++j) {
      p[j] /= sum;
      if (p[j] > 1e-300) h -= p[j] * std::log(p[j]);
    }
    if (std::fabs(h - target) < 1e-6) break;
    if (h > target)
      lo = beta, beta = hi >= 1e300 ? beta * 2 : (beta + hi) / 2;
    else
      hi = beta, beta = (beta + lo) / 2;
  }
}

// Joint affinities P = (P_cond + P_cond^T) / 2N, floored at 1e-12.
std::vector<double> JointP(const std::vector<double>& d2, int n, double perp) {
  std::vector<double> pc(size_t(n) * n), p(size_t(n) * n);
  for (int i = 0; i < n; ++i) AffinityRow(d2, n, i, perp, &pc[size_t(i) * n]);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      p[size_t(i) * n + j] = std::max((pc[size_t(i) * n + j] + pc[size_t(j) * n + i]) / (2.0 * n), 1e-12);
  return p;
}

double ClipPerplexity(double perp, int n) { return std::max(1.0, std::min(perp, (n - 1) / 3.0)); }

}  // namespace

std::vector<double> Tsne(const std::vector<double>& d2, int n, const TsneConfig& cfg) {
  std::vector<double> y(size_t(n) * 2, 0.0);
  if (n <= 1) return y;
  const std::vector<double> p = JointP(d2, n, ClipPerplexity(cfg.perplexity, n));
  std::mt19937_64 rng(cfg.seed);
  std::normal_distribution<double> g(0.0, 1e-2);
  for (double& v : y) v = g(rng);
  std::vector<double> vel(y.size(), 0.0), gain(y.size(), 1.0), grad(y.size()), num(size_t(n) * n);
  for (int it = 0; it < cfg.iterations; ++it) {
    const double ex = it < 250 ? cfg.exaggeration : 1.0, mom = it < 250 ? 0.5 : 0.8;
    double z = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double dx = y[2 * i] - y[2 * j], dy = y[2 * i + 1] - y[2 * j + 1];
        num[size_t(i) * n + j] = i == j ? 0.0 : 1.0 / (1.0 + dx * dx + dy * dy);
        z += num[size_t(i) * n + j];
      }
    std::fill(grad.begin(), grad.end(), 0.0);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double w = num[size_t(i) * n + j], m = 4.0 * (ex * p[size_t(i) * n + j] - w / z) * w;
        grad[2 * i] += m * (y[2 * i] - y[2 * j]);
        grad[2 * i + 1] += m * (y[2 * i + 1] - y[2 * j + 1]);
      }
    for (size_t k = 0; k < y.size(); ++k) {  // delta-bar-delta gains, as in the reference implementation
      gain[k] = (grad[k] > 0) != (vel[k] > 0) ? gain[k] + 0.2 : std::max(0.01, gain[k] * 0.8);
      y[k] += (vel[k] = mom * vel[k] - cfg.learning_rate * gain[k] * grad[k]);
    }
  }
  return y;
}

double TsneKl(const std::vector<double>& d2, int n, const std::vector<double>& y, double perplexity) {
  const std::vector<double> p = JointP(d2, n, ClipPerplexity(perplexity, n));
  std::vector<double> q(size_t(n) * n);
  double z = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double dx = y[2 * i] - y[2 * j], dy = y[2 * i + 1] - y[2 * j + 1];
      z += (q[size_t(i) * n + j] = i == j ? 0.0 : 1.0 / (1.0 + dx * dx + dy * dy));
    }
  double kl = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (i != j)
        kl += p[size_t(i) * n + j] *
              std::log(p[size_t(i) * n + j] / std::max(q[size_t(i) * n + j] / z, 1e-300));
  return kl;
}

}  // namespace harmodt::report
