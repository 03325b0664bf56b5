#include "harmodt/model/bf16_gemm.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "harmodt/core/aligned_buffer.h"
#include "harmodt/model/row_kernels.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace harmodt::model {

float RoundToBf16(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  if ((u & 0x7FFFFFFFu) > 0x7F800000u) {
    u = (u | 0x00400000u) & 0xFFFF0000u;  // NaN: quiet, truncated
  } else if ((u & 0x7F800000u) == 0) {
    u &= 0x80000000u;  // zero and subnormal: signed zero, as vcvtne2ps2bf16
  } else {
    u = (u + 0x7FFFu + ((u >> 16) & 1u)) & 0xFFFF0000u;  // nearest, ties to even
  }
  std::memcpy(&x, &u, sizeof u);
  return x;
}

void RowProduct(bool bf16, bool ta, bool tb, int64_t M, int64_t N, int64_t K, const float* A, int64_t lda,
                const float* B, int64_t ldb, float* C, int64_t ldc) {
  if (bf16)
    RowGemmBf16(ta, tb, M, N, K, A, lda, B, ldb, C, ldc);
  else
    RowGemm(ta, tb, M, N, K, 1.0f, A, lda, B, ldb, 0.0f, C, ldc);
}

#if defined(__x86_64__)
namespace {

#define HARMODT_BF16 __attribute__((target("avx512f,avx512bw,avx512bf16")))

constexpr int kNR = 32;  // output columns per panel: two zmm registers of 16 fp32 sums
constexpr int kMR = 12;  // rows per register tile: 24 accumulators, 2 panel vectors, 1 broadcast

// Per-thread panels of bf16 pairs, grown on demand.
thread_local core::AlignedBuffer<uint32_t> a_scratch, b_scratch, t_scratch;

__mmask16 FirstLanes(int64_t n) {
  return n >= 16 ? __mmask16(0xFFFF) : n <= 0 ? __mmask16(0) : __mmask16((1u << n) - 1);
}

// 32 consecutive floats x[0:n] (the rest 0) as 16 pairs: lane j = bf16(x[2j]) | bf16(x[2j + 1]) << 16.
HARMODT_BF16 inline __m512i PairsAlong(const float* x, int64_t n) {
  const __m512 lo = _mm512_maskz_loadu_ps(FirstLanes(n), x);
  const __m512 hi = _mm512_maskz_loadu_ps(FirstLanes(n - 16), x + 16);
  return reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo));
}

// Two rows' 16 floats r0[0:n], r1[0:n] (r1 null: zeros) as 16 pairs: lane j = bf16(r0[j]) | bf16(r1[j])
// << 16.
HARMODT_BF16 inline __m512i PairsAcross(const float* r0, const float* r1, int64_t n) {
  alignas(64) static constexpr uint16_t kInterleave[32] = {0,  16, 1,  17, 2,  18, 3,  19, 4,  20, 5,
                                                           21, 6,  22, 7,  23, 8,  24, 9,  25, 10, 26,
                                                           11, 27, 12, 28, 13, 29, 14, 30, 15, 31};
  const __mmask16 m = FirstLanes(n);
  const __m512 a = _mm512_maskz_loadu_ps(m, r0);
  const __m512 b = r1 != nullptr ? _mm512_maskz_loadu_ps(m, r1) : _mm512_setzero_ps();
  const __m512i v = reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(b, a));  // r0's 16 | r1's 16
  return _mm512_permutexvar_epi16(_mm512_load_si512(kInterleave), v);
}

// C[0:MR, 0:nc] = sum over kp of A's pair (r, kp) times the panel's row kp, A's pair (r, kp) at
// A[r * rs + kp * ks], the panel [kp_n, 32] pairs.
template <int MR>
HARMODT_BF16 void Tile(int64_t kp_n, const uint32_t* A, int64_t rs, int64_t ks, const uint32_t* P, float* C,
                       int64_t ldc, int nc) {
  const __mmask16 m0 = FirstLanes(nc), m1 = FirstLanes(nc - 16);
  __m512 c0[MR], c1[MR];
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r) c0[r] = c1[r] = _mm512_setzero_ps();
  for (int64_t kp = 0; kp < kp_n; ++kp) {
    const __m512bh b0 = reinterpret_cast<__m512bh>(_mm512_load_si512(P + kp * kNR));
    const __m512bh b1 = reinterpret_cast<__m512bh>(_mm512_load_si512(P + kp * kNR + 16));
    const uint32_t* a = A + kp * ks;
#pragma GCC unroll 16
    for (int r = 0; r < MR; ++r) {
      const __m512bh av = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(a[r * rs])));
      c0[r] = _mm512_dpbf16_ps(c0[r], av, b0);
      c1[r] = _mm512_dpbf16_ps(c1[r], av, b1);
    }
  }
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r) {
    _mm512_mask_storeu_ps(C + r * ldc, m0, c0[r]);
    _mm512_mask_storeu_ps(C + r * ldc + 16, m1, c1[r]);
  }
}

using TileFn = void (*)(int64_t, const uint32_t*, int64_t, int64_t, const uint32_t*, float*, int64_t, int);
template <int... R>
constexpr std::array<TileFn, sizeof...(R)> Tiles(std::integer_sequence<int, R...>) {
  return {&Tile<R + 1>...};
}
const auto kTiles = Tiles(std::make_integer_sequence<int, kMR>());  // kTiles[m - 1]: an m-row tile

// op(B) [K, N] into panels [ceil(N / 32)][Kp][32] of pairs (zero-padded).
HARMODT_BF16 const uint32_t* PackB(bool tb, int64_t N, int64_t K, const float* B, int64_t ldb) {
  const int64_t Kp = (K + 1) / 2, panels = (N + kNR - 1) / kNR;
  uint32_t* P = b_scratch.Reserve(static_cast<size_t>(panels * Kp * kNR));
  if (!tb) {  // B [K, N]: pair rows 2kp and 2kp + 1
    for (int64_t p = 0; p < panels; ++p)
      for (int64_t kp = 0; kp < Kp; ++kp) {
        const float* r0 = B + 2 * kp * ldb;
        const float* r1 = 2 * kp + 1 < K ? r0 + ldb : nullptr;
        for (int64_t h = 0; h < 2; ++h) {
          const int64_t n = p * kNR + h * 16;
          _mm512_store_si512(P + (p * Kp + kp) * kNR + h * 16,
                             PairsAcross(r0 + n, r1 == nullptr ? nullptr : r1 + n, N - n));
        }
      }
    return P;
  }
  // B [N, K] (op(B) = B^T): each row's pairs are consecutive; lay them out [N][Kp], then gather the
  // panels' columns.
  uint32_t* T = t_scratch.Reserve(static_cast<size_t>(N * Kp + 16));
  for (int64_t n = 0; n < N; ++n)
    for (int64_t kp = 0; kp < Kp; kp += 16)
      _mm512_mask_storeu_epi32(T + n * Kp + kp, FirstLanes(Kp - kp),
                               PairsAlong(B + n * ldb + 2 * kp, K - 2 * kp));
  const __m512i lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  for (int64_t p = 0; p < panels; ++p)
    for (int64_t h = 0; h < 2; ++h) {
      const int64_t n = p * kNR + h * 16;
      const __mmask16 m = FirstLanes(N - n);
      __m512i idx = _mm512_mullo_epi32(_mm512_add_epi32(lane, _mm512_set1_epi32(static_cast<int>(n))),
                                       _mm512_set1_epi32(static_cast<int>(Kp)));
      for (int64_t kp = 0; kp < Kp; ++kp) {
        _mm512_store_si512(P + (p * Kp + kp) * kNR + h * 16,
                           _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m, idx, T, 4));
        idx = _mm512_add_epi32(idx, _mm512_set1_epi32(1));
      }
    }
  return P;
}

// op(A) [M, K] as pairs; pair (m, kp) at Q[m * rs + kp * ks].
HARMODT_BF16 const uint32_t* PackA(bool ta, int64_t M, int64_t K, const float* A, int64_t lda, int64_t* rs,
                                   int64_t* ks) {
  const int64_t Kp = (K + 1) / 2;
  if (!ta) {  // A [M, K]: row m's pairs are consecutive; rows Kp apart
    uint32_t* Q = a_scratch.Reserve(static_cast<size_t>(M * Kp + 16));
    for (int64_t m = 0; m < M; ++m)
      for (int64_t kp = 0; kp < Kp; kp += 16)
        _mm512_mask_storeu_epi32(Q + m * Kp + kp, FirstLanes(Kp - kp),
                                 PairsAlong(A + m * lda + 2 * kp, K - 2 * kp));
    *rs = Kp;
    *ks = 1;
    return Q;
  }
  // A [K, M] (op(A) = A^T): pair rows 2kp and 2kp + 1; each kp a row of Mp pairs
  const int64_t Mp = (M + 15) / 16 * 16;
  uint32_t* Q = a_scratch.Reserve(static_cast<size_t>(Kp * Mp));
  for (int64_t kp = 0; kp < Kp; ++kp) {
    const float* r0 = A + 2 * kp * lda;
    const float* r1 = 2 * kp + 1 < K ? r0 + lda : nullptr;
    for (int64_t m = 0; m < Mp; m += 16)
      _mm512_store_si512(Q + kp * Mp + m, PairsAcross(r0 + m, r1 == nullptr ? nullptr : r1 + m, M - m));
  }
  *rs = 1;
  *ks = Mp;
  return Q;
}

}  // namespace

bool HasBf16Products() {
  static const bool has = __builtin_cpu_supports("avx512bf16") && __builtin_cpu_supports("avx512bw");
  return has;
}

void RowGemmBf16(bool ta, bool tb, int64_t M, int64_t N, int64_t K, const float* A, int64_t lda,
                 const float* B, int64_t ldb, float* C, int64_t ldc) {
  if (!HasBf16Products()) throw std::logic_error("RowGemmBf16: this CPU has no AVX512_BF16");
  if (M <= 0 || N <= 0) return;
  if (K <= 0) {
    for (int64_t i = 0; i < M; ++i) std::fill(C + i * ldc, C + i * ldc + N, 0.0f);
    return;
  }
  const int64_t Kp = (K + 1) / 2, panels = (N + kNR - 1) / kNR;
  const uint32_t* P = PackB(tb, N, K, B, ldb);
  int64_t rs = 0, ks = 0;
  const uint32_t* Q = PackA(ta, M, K, A, lda, &rs, &ks);
  // Each panel ([Kp, 32] pairs: 16 KB at K = 256) stays in L1 while every row tile passes over it.
  for (int64_t p = 0; p < panels; ++p) {
    const int nc = static_cast<int>(std::min<int64_t>(kNR, N - p * kNR));
    const uint32_t* Pp = P + p * Kp * kNR;
    for (int64_t i = 0; i < M; i += kMR) {
      const int m = static_cast<int>(std::min<int64_t>(kMR, M - i));
      kTiles[m - 1](Kp, Q + i * rs, rs, ks, Pp, C + i * ldc + p * kNR, ldc, nc);
    }
  }
}

#else

bool HasBf16Products() { return false; }
void RowGemmBf16(bool, bool, int64_t, int64_t, int64_t, const float*, int64_t, const float*, int64_t, float*,
                 int64_t) {
  throw std::logic_error("RowGemmBf16: this CPU has no AVX512_BF16");
}

#endif

}  // namespace harmodt::model
