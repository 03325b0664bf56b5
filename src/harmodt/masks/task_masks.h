// Task masks: one binary mask per task over the flattened masked parameter set (paper Section 4),
// stored as packed bits (N = 50 tasks at the paper size take about 30 MB), with per-layer views.
// ERK initialisation (Appendix C) draws each task's mask independently with EXACT per-layer counts.
// Soft masks (harmodt-s, soft_update.h) add one value in [0, 1] per entry and task: the forward
// uses theta * m_i with m_ij = value where the bit is set and 0 elsewhere (values outside the bits
// are kept at 0). The bits stay the support: the entries the optimiser updates.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "harmodt/masks/bits.h"

namespace harmodt::masks {

// One masked tensor ("layer") of the flat vector: entries [offset, offset + numel).
struct LayerInfo {
  std::string name;
  std::vector<int64_t> shape;
  int64_t offset = 0;
  int64_t numel = 0;
};

// ERK (Erdos-Renyi-Kernel) solution for sparsity S: per-layer active counts summing to
// round((1 - S) * total). raw_l = sum(dims) / prod(dims); density_l = eps * raw_l with eps solved
// for the total, layers with eps * raw_l >= 1 made dense and eps re-solved; fractional counts are
// rounded down and the remainder given to the largest fractions (ties: lower layer index).
struct ErkSolution {
  double eps = 0;
  std::vector<double> density;  // real-valued ERK density per layer
  std::vector<int64_t> count;   // exact active entries per layer
};
ErkSolution SolveErk(const std::vector<LayerInfo>& layers, double sparsity);

class TaskMasks {
 public:
  TaskMasks() = default;
  TaskMasks(int num_tasks, std::vector<LayerInfo> layers);  // all entries active

  // ERK initialisation at sparsity S; task i's entries are drawn from DeriveSeed(seed, kTagMasks, i).
  void InitErk(double sparsity, uint64_t seed);

  int num_tasks() const { return num_tasks_; }
  int64_t size() const { return size_; }  // entries per task
  const std::vector<LayerInfo>& layers() const { return layers_; }
  int64_t words_per_task() const { return words_; }

  bool Get(int task, int64_t j) const { return TestBit(row(task), j); }
  void Set(int task, int64_t j, bool on) { SetBit(row(task), j, on); }
  const uint64_t* row(int task) const { return bits_.data() + task * words_; }
  uint64_t* row(int task) { return bits_.data() + task * words_; }

  int64_t ActiveCount(int task) const;
  int64_t ActiveCount(int task, int layer) const;
  double Density(int task) const { return size_ ? static_cast<double>(ActiveCount(task)) / size_ : 1.0; }
  double LayerDensity(int task, int layer) const;
  // |M_a AND M_b| / |M_a OR M_b| (Jaccard overlap of active entries).
  double Overlap(int a, int b) const;

  const std::vector<uint64_t>& bits() const { return bits_; }
  std::vector<uint64_t>& mutable_bits() { return bits_; }

  // Soft masks: MakeSoft() gives every task a value per entry, 1 on its bits and 0 elsewhere (the
  // binary mask, exactly). values(task) is null for a binary mask.
  void MakeSoft();
  bool soft() const { return !values_.empty(); }
  const float* values(int task) const { return soft() ? values_.data() + task * size_ : nullptr; }
  float* values(int task) { return soft() ? values_.data() + task * size_ : nullptr; }
  const std::vector<float>& all_values() const { return values_; }  // [num_tasks, size], empty if binary
  std::vector<float>& mutable_values() { return values_; }
  // sum_j m_ij / size: the effective density (Density() for a binary mask).
  double SoftDensity(int task) const;
  // Entries with 0 < m_ij < 1 (0 for a binary mask).
  int64_t SoftCount(int task) const;

 private:
  int num_tasks_ = 0;
  int64_t size_ = 0, words_ = 0;
  std::vector<LayerInfo> layers_;
  std::vector<uint64_t> bits_;  // [num_tasks, words_]
  std::vector<float> values_;   // [num_tasks, size_] soft masks only
};

// Number of set bits in [begin, end) of a packed row.
int64_t CountBits(const uint64_t* row, int64_t begin, int64_t end);

// Unseen-task mask (paper eq. 14): entry j is kept where sum_i M_ij > thresh.
std::vector<uint64_t> VoteMask(const TaskMasks& masks, double thresh);

}  // namespace harmodt::masks
