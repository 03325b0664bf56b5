// Element kernels of the model's hot paths, torch-free and vectorised (core/simd.h): the hashed
// dropout pattern, and the row softmax and its backward used by the fused attention.
//
// Dropout pattern: element i of a site keeps its value (times 1 / (1 - p)) unless the 16-bit draw
// (Mix64(seed ^ (i / 4) * golden) >> (16 * (i % 4))) & 0xFFFF is below `threshold`. The pattern is a
// pure function of (seed, i), so a backward pass regenerates it instead of storing a mask.
#pragma once
#include <cstdint>

namespace harmodt::model {

struct DropPattern {
  uint64_t seed = 0;
  uint32_t threshold = 0;  // drop if the draw < threshold; 0 = no dropout
  float keep_scale = 1.0f;
  bool active() const { return threshold > 0; }
};

// out[k] = scale of element begin + k (0 or keep_scale), k < n.
void DropScales(const DropPattern& d, int64_t begin, int64_t n, float* out);
// y[k] = x[k] * scale of element begin + k (y may equal x).
void DropApply(const DropPattern& d, int64_t begin, int64_t n, const float* x, float* y);

// For each of `rows` rows of length T: s = softmax(s + bias) in place (bias rows T apart; bias may
// be null). Entries more than 87 below their row's maximum (e.g. a -1e9 mask bias) become exactly 0.
void SoftmaxRows(float* s, const float* bias, int64_t rows, int64_t T);
// For each row: g = p * (g - sum_j g_j p_j) in place (the softmax backward, g = dL/dp on entry).
void SoftmaxBackwardRows(const float* p, float* g, int64_t rows, int64_t T);

}  // namespace harmodt::model
