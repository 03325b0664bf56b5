// How far the task masks have moved: per task, the entries that differ from
// the task's own ERK initialisation and the Jaccard overlap with it; across tasks, the mean pairwise
// overlap next to what two independent random ERK masks with the same per-layer counts would give.
#pragma once
#include <cstdint>
#include <vector>

#include "harmodt/masks/task_masks.h"

namespace harmodt::masks {

struct MaskMovement {
  std::vector<int64_t> changed_since_init;  // |{j : M_ij != M0_ij}| (= 2 x entries pruned for good)
  std::vector<double> self_overlap;         // Jaccard(M_i, M0_i)
  double pairwise_overlap = 0;              // mean over task pairs a < b of Jaccard(M_a, M_b)
  double random_overlap = 0;                // ExpectedRandomOverlap of task 0's per-layer counts
};

// `init` holds the masks at initialisation (same shape as `now`).
MaskMovement MeasureMovement(const TaskMasks& now, const TaskMasks& init);

// Mean pairwise Jaccard overlap over all task pairs (1 for a single task).
double MeanPairwiseOverlap(const TaskMasks& m);

// Expected Jaccard overlap of two independent masks drawn uniformly with task `task`'s active
// count c_l in each layer of n_l entries: E|a AND b| = sum_l c_l^2 / n_l, E|a OR b| = sum_l (2 c_l -
// c_l^2 / n_l); the ratio of the expectations (exact as n grows). One layer at density d gives
// d^2 / (2d - d^2), 0.667 at d = 0.8.
double ExpectedRandomOverlap(const TaskMasks& m, int task = 0);

}  // namespace harmodt::masks
