#include "harmodt/model/row_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "harmodt/core/rng.h"
#include "harmodt/core/simd.h"

extern "C" void sgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
                       const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
                       const float* beta, float* c, const int* ldc);

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the dropout draws read a hash as 16-bit words");

namespace harmodt::model {
namespace {

// Vector types with a fixed lane count: the same arithmetic (and rounding, with -ffp-contract=off)
// on every target clone; GCC splits them into the registers each target has.
typedef float V16f __attribute__((vector_size(64)));
typedef int32_t V16i __attribute__((vector_size(64)));
constexpr int kLanes = 16;

inline V16f Splat(float x) { return V16f{} + x; }
inline V16f Load16(const float* p) {
  V16f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void Store16(float* p, V16f v) { std::memcpy(p, &v, sizeof v); }

// exp(x) for x <= 0 (Cephes' expf: 2^n e^r with |r| <= ln2 / 2, degree-6 polynomial, ~1 ulp);
// exactly 0 below -87 (e^-87 ~ 1.6e-38, near the smallest normal float).
inline V16f ExpNonPositive(V16f x) {
  const V16i tiny = x < -87.0f;
  x = tiny ? Splat(-87.0f) : x;
  const float kRound = 12582912.0f;  // 1.5 * 2^23: adding it rounds to an integer
  const V16f t = x * 1.44269504088896341f + kRound;
  const V16f n = t - kRound;
  V16f r = x - n * 0.693359375f;
  r = r - n * -2.12194440e-4f;
  V16f p = Splat(1.9875691500e-4f);
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const V16f e = p * (r * r) + r + 1.0f;
  const V16i ni = (V16i)t - (V16i)Splat(kRound);  // n as an integer, in [-126, 0]
  const V16f pow2 = (V16f)((ni + 127) << 23);
  return tiny ? Splat(0.0f) : e * pow2;
}

// h[k] = Mix64(seed ^ (c0 + k) * golden): the hash of draw chunk c0 + k.
HARMODT_CLONES void HashChunks(uint64_t seed, int64_t c0, int count, uint64_t* __restrict__ h) {
  for (int k = 0; k < count; ++k)
    h[k] = core::Mix64(seed ^ (static_cast<uint64_t>(c0 + k) * 0x9E3779B97F4A7C15ull));
}

// y may equal x (in-place dropout of a gradient), so neither is __restrict__.
HARMODT_CLONES void ScalesFromDraws(const uint16_t* __restrict__ draw, int64_t n, uint32_t threshold,
                                    float keep, const float* x, float* y) {
  if (x == nullptr) {
    for (int64_t k = 0; k < n; ++k) y[k] = draw[k] < threshold ? 0.0f : keep;
  } else {
    for (int64_t k = 0; k < n; ++k) y[k] = x[k] * (draw[k] < threshold ? 0.0f : keep);
  }
}

// Walks [begin, begin + n) in pieces of at most 256 draws: f(draws, offset into the range, count).
template <typename F>
void ForDraws(const DropPattern& d, int64_t begin, int64_t n, F f) {
  constexpr int kChunks = 64;  // 4 draws per hash
  uint64_t h[kChunks];
  uint16_t draws[4 * kChunks];
  const int64_t end = begin + n;
  for (int64_t pos = begin; pos < end;) {
    const int64_t c0 = pos >> 2, c1 = std::min<int64_t>(c0 + kChunks, (end + 3) >> 2);
    HashChunks(d.seed, c0, static_cast<int>(c1 - c0), h);
    std::memcpy(draws, h, sizeof(uint64_t) * (c1 - c0));  // little-endian: draw k of chunk c at 4c + k
    const int64_t first = pos - 4 * c0, cnt = std::min(end, 4 * c1) - pos;
    f(draws + first, pos - begin, cnt);
    pos += cnt;
  }
}

// The lanes of a 16-lane partial sum added in order.
inline float LaneSum(V16f v) {
  float t = 0;
  for (int l = 0; l < kLanes; ++l) t += v[l];
  return t;
}

// Row reductions and exp run on whole 16-lane vectors; the last T % 16 entries go through one padded
// vector (or into the first lanes), so every target clone adds in the same order.
HARMODT_CLONES void SoftmaxRow(float* __restrict__ s, const float* __restrict__ bias, int64_t T) {
  const float inf = std::numeric_limits<float>::infinity();
  if (bias != nullptr)
    for (int64_t j = 0; j < T; ++j) s[j] += bias[j];
  const int64_t full = T - T % kLanes;
  const int tail = static_cast<int>(T - full);
  V16f mx = Splat(-inf);
  for (int64_t j = 0; j < full; j += kLanes) {
    const V16f v = Load16(s + j);
    mx = v > mx ? v : mx;
  }
  for (int l = 0; l < tail; ++l) mx[l] = std::max(mx[l], s[full + l]);
  float m = -inf;
  for (int l = 0; l < kLanes; ++l) m = std::max(m, mx[l]);
  V16f sum{};
  for (int64_t j = 0; j < full; j += kLanes) {
    const V16f e = ExpNonPositive(Load16(s + j) - m);
    Store16(s + j, e);
    sum += e;
  }
  if (tail > 0) {
    V16f t = Splat(-inf);  // padding: exp(-inf) = 0
    for (int l = 0; l < tail; ++l) t[l] = s[full + l];
    const V16f e = ExpNonPositive(t - m);
    for (int l = 0; l < tail; ++l) s[full + l] = e[l];
    sum += e;
  }
  const float inv = 1.0f / LaneSum(sum);
  for (int64_t j = 0; j < T; ++j) s[j] *= inv;
}

HARMODT_CLONES void SoftmaxBackwardRow(const float* __restrict__ p, float* __restrict__ g, int64_t T) {
  const int64_t full = T - T % kLanes;
  V16f dot{};
  for (int64_t j = 0; j < full; j += kLanes) dot += Load16(g + j) * Load16(p + j);
  for (int64_t j = full; j < T; ++j) dot[j - full] += g[j] * p[j];
  const float d = LaneSum(dot);
  for (int64_t j = 0; j < T; ++j) g[j] = p[j] * (g[j] - d);
}

// LayerNorm's row sums run on 16 lanes like the softmax's (the tail into the first lanes), so every
// target clone adds in the same order.
HARMODT_CLONES void LayerNormRow(const float* __restrict__ x, const float* __restrict__ w,
                                 const float* __restrict__ b, int64_t D, float eps, float* __restrict__ y,
                                 float* mean, float* rstd) {
  const int64_t full = D - D % kLanes;
  V16f s{};
  for (int64_t j = 0; j < full; j += kLanes) s += Load16(x + j);
  for (int64_t j = full; j < D; ++j) s[j - full] += x[j];
  const float mu = LaneSum(s) / static_cast<float>(D);
  V16f v{};
  for (int64_t j = 0; j < full; j += kLanes) {
    const V16f d = Load16(x + j) - mu;
    v += d * d;
  }
  for (int64_t j = full; j < D; ++j) v[j - full] += (x[j] - mu) * (x[j] - mu);
  const float r = 1.0f / std::sqrt(LaneSum(v) / static_cast<float>(D) + eps);
  for (int64_t j = 0; j < D; ++j) y[j] = (x[j] - mu) * r * w[j] + b[j];
  *mean = mu;
  *rstd = r;
}

HARMODT_CLONES void LayerNormBackwardRow(const float* __restrict__ dy, const float* __restrict__ x, float mu,
                                         float r, const float* __restrict__ w, int64_t D, bool accumulate,
                                         float* __restrict__ dx, float* __restrict__ dw,
                                         float* __restrict__ db) {
  const int64_t full = D - D % kLanes;
  V16f sg{}, sgx{};
  for (int64_t j = 0; j < full; j += kLanes) {
    const V16f xh = (Load16(x + j) - mu) * r, g = Load16(dy + j) * Load16(w + j);
    sg += g;
    sgx += g * xh;
  }
  for (int64_t j = full; j < D; ++j) {
    const float xh = (x[j] - mu) * r, g = dy[j] * w[j];
    sg[j - full] += g;
    sgx[j - full] += g * xh;
  }
  const float mg = LaneSum(sg) / static_cast<float>(D), mgx = LaneSum(sgx) / static_cast<float>(D);
  for (int64_t j = 0; j < D; ++j) {
    const float xh = (x[j] - mu) * r;
    const float d = r * (dy[j] * w[j] - mg - xh * mgx);
    dx[j] = accumulate ? dx[j] + d : d;
    dw[j] += dy[j] * xh;
    db[j] += dy[j];
  }
}

HARMODT_CLONES void AddRow(const float* __restrict__ b, int64_t n, float* __restrict__ y) {
  for (int64_t j = 0; j < n; ++j) y[j] += b[j];
}

HARMODT_CLONES void Relu(const float* f, int64_t n, float* a) {
  for (int64_t k = 0; k < n; ++k) a[k] = f[k] > 0.0f ? f[k] : 0.0f;
}

HARMODT_CLONES void ReluBackward(const float* __restrict__ a, int64_t n, float* __restrict__ g) {
  for (int64_t k = 0; k < n; ++k) g[k] = a[k] > 0.0f ? g[k] : 0.0f;
}

void Gelu(const float* f, int64_t n, float* a) {
  for (int64_t k = 0; k < n; ++k)
    a[k] = 0.5f * f[k] * (1.0f + std::erf(f[k] * static_cast<float>(M_SQRT1_2)));
}

void GeluBackward(const float* __restrict__ f, int64_t n, float* __restrict__ g) {
  const float kPdf = static_cast<float>(0.5 * M_2_SQRTPI * M_SQRT1_2);  // 1 / sqrt(2 pi)
  for (int64_t k = 0; k < n; ++k) {
    const float cdf = 0.5f * (1.0f + std::erf(f[k] * static_cast<float>(M_SQRT1_2)));
    g[k] *= cdf + f[k] * kPdf * std::exp(-0.5f * f[k] * f[k]);
  }
}

}  // namespace

void RowGemm(bool ta, bool tb, int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda,
             const float* B, int64_t ldb, float beta, float* C, int64_t ldc) {
  // C^T = op(B)^T op(A)^T in the column-major BLAS: the same flags, operands swapped.
  const char tA = tb ? 'T' : 'N', tB = ta ? 'T' : 'N';
  const int m = static_cast<int>(N), n = static_cast<int>(M), k = static_cast<int>(K);
  const int la = static_cast<int>(ldb), lb = static_cast<int>(lda), lc = static_cast<int>(ldc);
  sgemm_(&tA, &tB, &m, &n, &k, &alpha, B, &la, A, &lb, &beta, C, &lc);
}

void LayerNormRows(const float* x, const float* w, const float* b, int64_t rows, int64_t D, float eps,
                   float* y, float* mean, float* rstd) {
  for (int64_t r = 0; r < rows; ++r) LayerNormRow(x + r * D, w, b, D, eps, y + r * D, mean + r, rstd + r);
}

void LayerNormBackwardRows(const float* dy, const float* x, const float* mean, const float* rstd,
                           const float* w, int64_t rows, int64_t D, bool accumulate, float* dx, float* dw,
                           float* db) {
  for (int64_t r = 0; r < rows; ++r)
    LayerNormBackwardRow(dy + r * D, x + r * D, mean[r], rstd[r], w, D, accumulate, dx + r * D, dw, db);
}

void AddRowBias(float* y, const float* b, int64_t rows, int64_t N) {
  for (int64_t r = 0; r < rows; ++r) AddRow(b, N, y + r * N);
}

void ColumnSumsAdd(const float* x, int64_t rows, int64_t N, float* out) {
  for (int64_t r = 0; r < rows; ++r) AddRow(x + r * N, N, out);
}

void AddTo(const float* x, int64_t n, float* y) { AddRow(x, n, y); }

void ActivationForward(Activation act, const float* f, int64_t n, float* a) {
  if (act == Activation::kRelu)
    Relu(f, n, a);
  else
    Gelu(f, n, a);
}

void ActivationBackward(Activation act, const float* f, const float* a, int64_t n, float* g) {
  if (act == Activation::kRelu)
    ReluBackward(a, n, g);
  else
    GeluBackward(f, n, g);
}

void DropScales(const DropPattern& d, int64_t begin, int64_t n, float* out) {
  ForDraws(d, begin, n, [&](const uint16_t* draw, int64_t off, int64_t cnt) {
    ScalesFromDraws(draw, cnt, d.threshold, d.keep_scale, nullptr, out + off);
  });
}

void DropApply(const DropPattern& d, int64_t begin, int64_t n, const float* x, float* y) {
  ForDraws(d, begin, n, [&](const uint16_t* draw, int64_t off, int64_t cnt) {
    ScalesFromDraws(draw, cnt, d.threshold, d.keep_scale, x + off, y + off);
  });
}

void SoftmaxRows(float* s, const float* bias, int64_t rows, int64_t T) {
  for (int64_t r = 0; r < rows; ++r) SoftmaxRow(s + r * T, bias ? bias + r * T : nullptr, T);
}

void SoftmaxBackwardRows(const float* p, float* g, int64_t rows, int64_t T) {
  for (int64_t r = 0; r < rows; ++r) SoftmaxBackwardRow(p + r * T, g + r * T, T);
}

}  // namespace harmodt::model
