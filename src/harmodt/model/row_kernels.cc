#include "harmodt/model/row_kernels.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "harmodt/core/rng.h"
#include "harmodt/core/simd.h"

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
  float total = 0;
  for (int l = 0; l < kLanes; ++l) total += sum[l];
  const float inv = 1.0f / total;
  for (int64_t j = 0; j < T; ++j) s[j] *= inv;
}

HARMODT_CLONES void SoftmaxBackwardRow(const float* __restrict__ p, float* __restrict__ g, int64_t T) {
  const int64_t full = T - T % kLanes;
  V16f dot{};
  for (int64_t j = 0; j < full; j += kLanes) dot += Load16(g + j) * Load16(p + j);
  for (int64_t j = full; j < T; ++j) dot[j - full] += g[j] * p[j];
  float d = 0;
  for (int l = 0; l < kLanes; ++l) d += dot[l];
  for (int64_t j = 0; j < T; ++j) g[j] = p[j] * (g[j] - d);
}

}  // namespace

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
