// A small exact t-SNE (van der Maaten & Hinton 2008) for a handful of points, e.g. the task masks
// of a run (paper Figure 5): Gaussian affinities calibrated to a perplexity by bisection,
// Student-t similarities in 2-D, gradient descent with momentum, per-coordinate gains and early
// exaggeration. O(N^2)
// per iteration, so meant for N up to a few hundred.
#pragma once
#include <cstdint>
#include <vector>

namespace harmodt::report {

struct TsneConfig {
  double perplexity = 5;  // clipped to (N - 1) / 3 for small N
  int iterations = 1000;
  double learning_rate = 50;
  double exaggeration = 4;  // applied for the first 250 iterations
  uint64_t seed = 0;        // initial positions N(0, 1e-4)
};

// `d2` is the [N, N] matrix of squared distances (row-major). Returns [N, 2] positions.
std::vector<double> Tsne(const std::vector<double>& d2, int n, const TsneConfig& cfg = {});

// Kullback-Leibler divergence KL(P || Q) of an embedding `y` [N, 2] (for tests and the report).
double TsneKl(const std::vector<double>& d2, int n, const std::vector<double>& y, double perplexity);

}  // namespace harmodt::report
