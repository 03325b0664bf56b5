#include "harmodt/report/mask_geometry.h"

#include <algorithm>
#include <numeric>

namespace harmodt::report {

std::optional<MaskGeometry> MaskOverlapVsTaskDistance(const MaskRows& masks, const envs::Family& family,
                                                      int permutations) {
  const int n = static_cast<int>(masks.rows.size());
  if (!family.task_distance || n < 4 || masks.task_names.size() != masks.rows.size()) return std::nullopt;
  std::vector<int> task(n);
  for (int a = 0; a < n; ++a) {
    auto it = std::find_if(family.tasks.begin(), family.tasks.end(),
                           [&](const envs::TaskSpec& t) { return t.name == masks.task_names[a]; });
    if (it == family.tasks.end()) return std::nullopt;
    task[a] = static_cast<int>(it - family.tasks.begin());
  }
  MaskGeometry g;
  std::vector<double> jac(size_t(n) * n, 1.0), dist(size_t(n) * n, 0.0);
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const double j = Jaccard(masks.rows[a], masks.rows[b]), d = family.task_distance(task[a], task[b]);
      jac[size_t(a) * n + b] = jac[size_t(b) * n + a] = j;
      dist[size_t(a) * n + b] = dist[size_t(b) * n + a] = d;
      g.overlap.push_back(j);
      g.distance.push_back(d);
    }
  g.mantel = MantelTest(jac, dist, n, permutations);
  std::vector<size_t> order(g.distance.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t x, size_t y) { return g.distance[x] < g.distance[y]; });
  const size_t q = std::max<size_t>(1, order.size() / 4);
  for (size_t k = 0; k < q; ++k) {
    g.near_overlap += g.overlap[order[k]] / static_cast<double>(q);
    g.far_overlap += g.overlap[order[order.size() - 1 - k]] / static_cast<double>(q);
  }
  return g;
}

}  // namespace harmodt::report
