// Do the task masks encode how the tasks relate? For families whose tasks have a goal geometry
// (Family::task_distance: cheetah-vel's velocities, ant-dir's directions), the pairwise Jaccard
// overlap of a run's task masks against the distance between the tasks' goals, with the Mantel
// permutation test. Independent random masks overlap the same whatever the distance (r = 0 in
// expectation), so a negative r is structure that training put into the masks. Torch-free.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "harmodt/envs/env.h"
#include "harmodt/report/runs.h"
#include "harmodt/report/stats.h"

namespace harmodt::report {

struct MaskGeometry {
  std::vector<double> distance, overlap;  // one value per task pair a < b, in the same order
  Mantel mantel;                          // overlap against distance
  // Mean overlap of the closest and of the farthest quarter of the pairs (by distance; ties kept
  // in pair order).
  double near_overlap = 0, far_overlap = 0;
};

// nullopt when the family has no task_distance, a mask row names a task the family does not have,
// or there are fewer than 4 tasks. Deterministic (the Mantel test's permutations are seeded).
std::optional<MaskGeometry> MaskOverlapVsTaskDistance(const MaskRows& masks, const envs::Family& family,
                                                      int permutations = 9999);

}  // namespace harmodt::report
