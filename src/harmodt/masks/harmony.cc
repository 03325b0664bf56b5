#include "harmodt/masks/harmony.h"

#include <ATen/Parallel.h>

namespace harmodt::masks {

HarmonyResult HarmonyScore(const float* g, int N, int64_t n) {
  const std::vector<float> ghat = MeanGradient(g, N, n);
  HarmonyResult r;
  r.per_task.assign(N, 0.0);
  int64_t total_defined = 0;
  double total_sum = 0;
  for (int i = 0; i < N; ++i) {
    const float* gi = g + static_cast<int64_t>(i) * n;
    int64_t defined = 0;
    int64_t agree = 0;
    for (int64_t j = 0; j < n; ++j) {
      const float a = gi[j], b = ghat[j];
      if (a == 0.0f || b == 0.0f) continue;
      ++defined;
      agree += ((a > 0) == (b > 0)) ? 1 : -1;
    }
    r.per_task[i] = defined ? static_cast<double>(agree) / defined : 0.0;
    total_defined += defined;
    total_sum += static_cast<double>(agree);
  }
  r.averaged = total_defined ? total_sum / static_cast<double>(total_defined) : 0.0;
  r.defined_fraction = static_cast<double>(total_defined) / (static_cast<double>(N) * static_cast<double>(n));
  return r;
}

}  // namespace harmodt::masks
