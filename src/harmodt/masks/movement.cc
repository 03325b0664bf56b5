#include "harmodt/masks/movement.h"

#include "harmodt/core/error.h"

namespace harmodt::masks {

MaskMovement MeasureMovement(const TaskMasks& now, const TaskMasks& init) {
  HARMODT_REQUIRE(now.num_tasks() == init.num_tasks() && now.size() == init.size(),
                  "mask movement: masks of {} x {} against an initialisation of {} x {}", now.num_tasks(),
                  now.size(), init.num_tasks(), init.size());
  MaskMovement mv;
  const int N = now.num_tasks();
  mv.changed_since_init.assign(N, 0);
  mv.self_overlap.assign(N, 1.0);
  for (int i = 0; i < N; ++i) {
    const uint64_t *a = now.row(i), *b = init.row(i);
    int64_t inter = 0, uni = 0, diff = 0;
    for (int64_t w = 0; w < now.words_per_task(); ++w) {
      inter += __builtin_popcountll(a[w] & b[w]);
      uni += __builtin_popcountll(a[w] | b[w]);
      diff += __builtin_popcountll(a[w] ^ b[w]);
    }
    mv.changed_since_init[i] = diff;
    mv.self_overlap[i] = uni ? static_cast<double>(inter) / static_cast<double>(uni) : 1.0;
  }
  mv.pairwise_overlap = MeanPairwiseOverlap(now);
  mv.random_overlap = N > 0 ? ExpectedRandomOverlap(now, 0) : 1.0;
  return mv;
}

double MeanPairwiseOverlap(const TaskMasks& m) {
  const int N = m.num_tasks();
  if (N < 2) return 1.0;
  double sum = 0;
  for (int a = 0; a < N; ++a)
    for (int b = a + 1; b < N; ++b) sum += m.Overlap(a, b);
  return sum / (0.5 * N * (N - 1));
}

double ExpectedRandomOverlap(const TaskMasks& m, int task) {
  double inter = 0, uni = 0;
  for (size_t l = 0; l < m.layers().size(); ++l) {
    const double n = static_cast<double>(m.layers()[l].numel);
    if (n <= 0) continue;
    const double c = static_cast<double>(m.ActiveCount(task, static_cast<int>(l)));
    inter += c * c / n;
    uni += 2 * c - c * c / n;
  }
  return uni > 0 ? inter / uni : 1.0;
}

}  // namespace harmodt::masks
