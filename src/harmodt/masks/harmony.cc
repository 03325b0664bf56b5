#include "harmodt/masks/harmony.h"

#include <ATen/Parallel.h>

namespace harmodt::masks {

void HarmonyCounts(const float* g, int rows, int64_t n, const float* g_hat, int64_t* agree,
                   int64_t* defined) {
  for (int i = 0; i < rows; ++i) {
    const float* gi = g + static_cast<int64_t>(i) * n;
    int64_t d = 0, a = 0;
    for (int64_t j = 0; j < n; ++j) {
      const float x = gi[j], y = g_hat[j];
      if (x == 0.0f || y == 0.0f) continue;
      ++d;
      a += ((x > 0) == (y > 0)) ? 1 : -1;
    }
    agree[i] = a, defined[i] = d;
  }
}

HarmonyResult HarmonyFromCounts(const int64_t* agree, const int64_t* defined, int N, int64_t n) {
  HarmonyResult r;
  r.per_task.assign(N, 0.0);
  int64_t total_defined = 0;
  double total_sum = 0;
  for (int i = 0; i < N; ++i) {
    r.per_task[i] = defined[i] ? static_cast<double>(agree[i]) / static_cast<double>(defined[i]) : 0.0;
    total_defined += defined[i];
    total_sum += static_cast<double>(agree[i]);
  }
  r.averaged = total_defined ? total_sum / static_cast<double>(total_defined) : 0.0;
  r.defined_fraction = static_cast<double>(total_defined) / (static_cast<double>(N) * static_cast<double>(n));
  return r;
}

HarmonyResult HarmonyScore(const float* g, int N, int64_t n) {
  const std::vector<float> ghat = MeanGradient(g, N, n);
  std::vector<int64_t> agree(N), defined(N);
  HarmonyCounts(g, N, n, ghat.data(), agree.data(), defined.data());
  return HarmonyFromCounts(agree.data(), defined.data(), N, n);
}

}  // namespace harmodt::masks
