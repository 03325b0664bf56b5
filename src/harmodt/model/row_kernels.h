// Element kernels of the model's hot paths, torch-free and vectorised (core/simd.h): the hashed
// dropout pattern, the row softmax and its backward used by the fused attention, and the row
// LayerNorm, bias and activation kernels of the fused block (block.h), with a row-major sgemm.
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

// Row-major C[M, N] = alpha op(A) op(B) + beta C, op(A) [M, K], op(B) [K, N], through sgemm_ of the
// BLAS LibTorch uses (OpenBLAS); called from inside a parallel region it runs single-threaded.
void RowGemm(bool ta, bool tb, int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda,
             const float* B, int64_t ldb, float beta, float* C, int64_t ldc);

// LayerNorm of `rows` rows of length D: y = (x - mean) rstd w + b, rstd = 1 / sqrt(var + eps) with the
// biased variance (LibTorch's definition); mean and rstd are kept per row for the backward pass.
void LayerNormRows(const float* x, const float* w, const float* b, int64_t rows, int64_t D, float eps,
                   float* y, float* mean, float* rstd);
// Its backward for dy: dx = rstd (g - mean(g) - xhat mean(g xhat)) with g = dy w and
// xhat = (x - mean) rstd, added to dx when `accumulate`; dw += sum_rows dy xhat, db += sum_rows dy.
void LayerNormBackwardRows(const float* dy, const float* x, const float* mean, const float* rstd,
                           const float* w, int64_t rows, int64_t D, bool accumulate, float* dx, float* dw,
                           float* db);
// y[r, :] += b for each of `rows` rows of length N.
void AddRowBias(float* y, const float* b, int64_t rows, int64_t N);
// out[j] += sum_r x[r, j] over `rows` rows of length N (a bias gradient), rows added in order.
void ColumnSumsAdd(const float* x, int64_t rows, int64_t N, float* out);
// y[k] += x[k], k < n.
void AddTo(const float* x, int64_t n, float* y);

enum class Activation { kRelu, kGelu };  // GELU in its erf form, LibTorch's default
// a = act(f) for n elements (a may equal f for ReLU).
void ActivationForward(Activation act, const float* f, int64_t n, float* a);
// g *= act'(.) in place, from the activation's input f (GELU) or its output a (ReLU: a > 0).
void ActivationBackward(Activation act, const float* f, const float* a, int64_t n, float* g);

}  // namespace harmodt::model
