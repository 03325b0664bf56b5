#include "harmodt/masks/task_masks.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_set>

#include "harmodt/core/error.h"
#include "harmodt/core/rng.h"

namespace harmodt::masks {

ErkSolution SolveErk(const std::vector<LayerInfo>& layers, double sparsity) {
  HARMODT_REQUIRE(sparsity >= 0.0 && sparsity < 1.0, "masks.sparsity must be in [0, 1) (got {})", sparsity);
  const size_t L = layers.size();
  int64_t total = 0;
  std::vector<double> raw(L);
  for (size_t l = 0; l < L; ++l) {
    double sum = 0, prod = 1;
    for (int64_t d : layers[l].shape) sum += static_cast<double>(d), prod *= static_cast<double>(d);
    raw[l] = sum / prod;
    total += layers[l].numel;
  }
  const int64_t target = static_cast<int64_t>(std::llround((1.0 - sparsity) * static_cast<double>(total)));
  ErkSolution sol;
  std::vector<bool> dense(L, false);
  for (;;) {  // solve eps with the current dense set; make layers with density >= 1 dense; repeat
    double dense_n = 0, sparse_raw = 0;
    for (size_t l = 0; l < L; ++l) {
      if (dense[l])
        dense_n += static_cast<double>(layers[l].numel);
      else
        sparse_raw += raw[l] * static_cast<double>(layers[l].numel);
    }
    sol.eps = sparse_raw > 0 ? (static_cast<double>(target) - dense_n) / sparse_raw : 0.0;
    bool changed = false;
    for (size_t l = 0; l < L; ++l) {
      if (!dense[l] && sol.eps * raw[l] >= 1.0) dense[l] = true, changed = true;
    }
    if (!changed) break;
  }
  sol.density.resize(L);
  sol.count.resize(L);
  int64_t assigned = 0;
  std::vector<std::pair<double, size_t>> frac;
  for (size_t l = 0; l < L; ++l) {
    sol.density[l] = dense[l] ? 1.0 : sol.eps * raw[l];
    double exact = sol.density[l] * static_cast<double>(layers[l].numel);
    sol.count[l] = std::min<int64_t>(layers[l].numel, static_cast<int64_t>(std::floor(exact)));
    assigned += sol.count[l];
    if (!dense[l]) frac.push_back({exact - std::floor(exact), l});
  }
  std::stable_sort(frac.begin(), frac.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (size_t k = 0; assigned < target && k < frac.size(); ++k) {
    size_t l = frac[k].second;
    if (sol.count[l] < layers[l].numel) ++sol.count[l], ++assigned;
  }
  return sol;
}

TaskMasks::TaskMasks(int num_tasks, std::vector<LayerInfo> layers)
    : num_tasks_(num_tasks), layers_(std::move(layers)) {
  size_ = 0;
  for (auto& l : layers_) {
    l.offset = size_;
    size_ += l.numel;
  }
  words_ = (size_ + 63) / 64;
  bits_.assign(static_cast<size_t>(num_tasks_) * words_, ~0ull);
  const uint64_t tail = (size_ & 63) ? ((1ull << (size_ & 63)) - 1) : ~0ull;  // clear bits past size_
  for (int t = 0; t < num_tasks_ && words_ > 0; ++t) row(t)[words_ - 1] = tail;
}

void TaskMasks::InitErk(double sparsity, uint64_t seed) {
  const ErkSolution sol = SolveErk(layers_, sparsity);
  std::fill(bits_.begin(), bits_.end(), 0ull);
  for (int t = 0; t < num_tasks_; ++t) {
    std::mt19937_64 rng(core::DeriveSeed(seed, core::kTagMasks, static_cast<uint64_t>(t)));
    for (size_t l = 0; l < layers_.size(); ++l) {
      const int64_t n = layers_[l].numel, k = sol.count[l], off = layers_[l].offset;
      if (k == n) {
        for (int64_t j = 0; j < n; ++j) Set(t, off + j, true);
        continue;
      }
      // Exactly k distinct positions, uniformly: Floyd's algorithm when sparse, else a partial shuffle.
      if (k * 4 < n) {
        for (int64_t j = n - k; j < n; ++j) {
          int64_t r = std::uniform_int_distribution<int64_t>(0, j)(rng);
          if (Get(t, off + r))
            Set(t, off + j, true);
          else
            Set(t, off + r, true);
        }
      } else {
        std::vector<int64_t> idx(n);
        std::iota(idx.begin(), idx.end(), 0);
        for (int64_t j = 0; j < k; ++j) {
          int64_t r = std::uniform_int_distribution<int64_t>(j, n - 1)(rng);
          std::swap(idx[j], idx[r]);
          Set(t, off + idx[j], true);
        }
      }
    }
  }
}

int64_t CountBits(const uint64_t* row, int64_t begin, int64_t end) {
  int64_t n = 0;
  for (int64_t j = begin; j < end && (j & 63); ++j) n += TestBit(row, j);
  int64_t j = begin;
  if (j & 63) j = std::min(end, (j | 63) + 1);
  for (; j + 64 <= end; j += 64) n += __builtin_popcountll(row[j >> 6]);
  for (; j < end; ++j) n += TestBit(row, j);
  return n;
}

int64_t TaskMasks::ActiveCount(int task) const { return CountBits(row(task), 0, size_); }

int64_t TaskMasks::ActiveCount(int task, int layer) const {
  const auto& l = layers_[layer];
  return CountBits(row(task), l.offset, l.offset + l.numel);
}

double TaskMasks::LayerDensity(int task, int layer) const {
  return static_cast<double>(ActiveCount(task, layer)) / static_cast<double>(layers_[layer].numel);
}

double TaskMasks::Overlap(int a, int b) const {
  int64_t inter = 0, uni = 0;
  const uint64_t *ra = row(a), *rb = row(b);
  for (int64_t w = 0; w < words_; ++w) {
    inter += __builtin_popcountll(ra[w] & rb[w]);
    uni += __builtin_popcountll(ra[w] | rb[w]);
  }
  return uni ? static_cast<double>(inter) / static_cast<double>(uni) : 1.0;
}

void TaskMasks::MakeSoft() {
  values_.assign(static_cast<size_t>(num_tasks_) * size_, 0.0f);
  for (int t = 0; t < num_tasks_; ++t) {
    float* v = values(t);
    for (int64_t j = 0; j < size_; ++j) v[j] = Get(t, j) ? 1.0f : 0.0f;
  }
}

double TaskMasks::SoftDensity(int task) const {
  if (!soft()) return Density(task);
  const float* v = values(task);
  double sum = 0;
  for (int64_t j = 0; j < size_; ++j) sum += Get(task, j) ? static_cast<double>(v[j]) : 0.0;
  return size_ ? sum / static_cast<double>(size_) : 1.0;
}

int64_t TaskMasks::SoftCount(int task) const {
  if (!soft()) return 0;
  const float* v = values(task);
  int64_t n = 0;
  for (int64_t j = 0; j < size_; ++j) n += (Get(task, j) && v[j] < 1.0f) ? 1 : 0;
  return n;
}

std::vector<uint64_t> VoteMask(const TaskMasks& masks, double thresh) {
  std::vector<uint64_t> out(masks.words_per_task(), 0ull);
  for (int64_t j = 0; j < masks.size(); ++j) {
    int votes = 0;
    for (int t = 0; t < masks.num_tasks(); ++t) votes += masks.Get(t, j) ? 1 : 0;
    if (votes > thresh) SetBit(out.data(), j, true);  // eq. 14: keep where sum_i M_ij > thresh
  }
  return out;
}

}  // namespace harmodt::masks
