#include "harmodt/infer/gemm.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cstdlib>
#include <new>
#include <string>
#include <utility>

#include "harmodt/infer/policy_file.h"

extern "C" void sgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
                       const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
                       const float* beta, float* c, const int* ldc);

namespace harmodt::infer {
namespace {

constexpr int kNR = 32;  // output columns per panel: two zmm registers
constexpr int kMR = 12;  // rows per register tile: 24 accumulators, 2 weight rows, 1 broadcast

#if defined(__x86_64__)
// One tile: C[0:MR, 0:nc] (+)= A[0:MR, 0:kc] P, P a packed panel [kc, 32]; nc <= 32 columns are kept.
template <int MR>
__attribute__((target("avx512f"))) void Tile(int kc, const float* A, int lda, const float* P, bool acc,
                                             float* C, int ldc, int nc) {
  const __mmask16 m0 = nc >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << nc) - 1);
  const __mmask16 m1 = nc >= 32  ? __mmask16(0xFFFF)
                       : nc > 16 ? __mmask16((1u << (nc - 16)) - 1)
                                 : __mmask16(0);
  __m512 c0[MR], c1[MR];
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r) {
    c0[r] = acc ? _mm512_maskz_loadu_ps(m0, C + size_t(r) * ldc) : _mm512_setzero_ps();
    c1[r] = acc ? _mm512_maskz_loadu_ps(m1, C + size_t(r) * ldc + 16) : _mm512_setzero_ps();
  }
  for (int k = 0; k < kc; ++k) {
    const __m512 b0 = _mm512_load_ps(P + size_t(k) * kNR), b1 = _mm512_load_ps(P + size_t(k) * kNR + 16);
#pragma GCC unroll 16
    for (int r = 0; r < MR; ++r) {
      const __m512 a = _mm512_set1_ps(A[size_t(r) * lda + k]);
      c0[r] = _mm512_fmadd_ps(a, b0, c0[r]);
      c1[r] = _mm512_fmadd_ps(a, b1, c1[r]);
    }
  }
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r) {
    _mm512_mask_storeu_ps(C + size_t(r) * ldc, m0, c0[r]);
    _mm512_mask_storeu_ps(C + size_t(r) * ldc + 16, m1, c1[r]);
  }
}

using TileFn = void (*)(int, const float*, int, const float*, bool, float*, int, int);
template <int... R>
constexpr std::array<TileFn, sizeof...(R)> Tiles(std::integer_sequence<int, R...>) {
  return {&Tile<R + 1>...};
}
const auto kTiles = Tiles(std::make_integer_sequence<int, kMR>());  // kTiles[m - 1]: an m-row tile

void MultiplyPacked(const float* packed, int out, int in, int n, const float* x, int ldx, bool acc, float* y,
                    int ldy) {
  // Rows in chunks whose x block stays in L2 (256 KB) while every panel passes over it; each panel
  // ([in, 32]: 32 KB at in = 256) then comes from L3 once per chunk.
  const int chunk = std::max(kMR, (65536 / std::max(in, 1)) / kMR * kMR);
  const int panels = (out + kNR - 1) / kNR;
  for (int i0 = 0; i0 < n; i0 += chunk) {
    const int i1 = std::min(n, i0 + chunk);
    for (int p = 0; p < panels; ++p) {
      const float* P = packed + size_t(p) * in * kNR;
      const int nc = std::min(kNR, out - p * kNR);
      for (int i = i0; i < i1; i += kMR) {
        const int m = std::min(kMR, i1 - i);
        kTiles[m - 1](in, x + size_t(i) * ldx, ldx, P, acc, y + size_t(i) * ldy + p * kNR, ldy, nc);
      }
    }
  }
}

#else
void MultiplyPacked(const float*, int, int, int, const float*, int, bool, float*, int) {}  // never called
#endif

bool HasAvx512() {
#if defined(__x86_64__)
  static const bool has = __builtin_cpu_supports("avx512f");
  return has;
#else
  return false;
#endif
}

}  // namespace

GemmKernel AutoGemmKernel() {
  static const GemmKernel k = [] {
    const char* e = std::getenv("HARMODT_INFER_GEMM");
    if (e != nullptr && std::string(e) == "blas") return GemmKernel::kBlas;
    return HasAvx512() ? GemmKernel::kAvx512 : GemmKernel::kBlas;
  }();
  return k;
}

const char* GemmKernelName(GemmKernel k) {
  switch (k) {
    case GemmKernel::kAuto:
      return GemmKernelName(AutoGemmKernel());
    case GemmKernel::kAvx512:
      return "avx512";
    case GemmKernel::kBlas:
      return "blas";
  }
  return "?";
}

GemmKernel PackedWeight::Resolve(GemmKernel k) {
  if (k == GemmKernel::kAuto) return AutoGemmKernel();
  if (k == GemmKernel::kAvx512 && !HasAvx512())
    throw Error("PackedWeight: the avx512 kernel needs a CPU with AVX-512F");
  return k;
}

void PackedWeight::Pack(const float* src, int ld, int out, int in, Source source) {
  if (out < 0 || in < 0) throw Error("PackedWeight: negative shape");
  const int panels = (out + kNR - 1) / kNR;
  const size_t floats = kernel_ == GemmKernel::kAvx512 ? size_t(panels) * in * kNR : size_t(out) * in;
  float* d;
  try {
    d = data_.Reserve(floats);
  } catch (const std::bad_alloc&) {
    throw Error("PackedWeight: out of memory for a " + std::to_string(out) + " x " + std::to_string(in) +
                " weight");
  }
  out_ = out, in_ = in, floats_ = floats;
  // W[j, k] of the source, either layout.
  auto w = [&](int j, int k) {
    return source == Source::kOutByIn ? src[size_t(j) * ld + k] : src[size_t(k) * ld + j];
  };
  if (kernel_ == GemmKernel::kAvx512) {  // panels [p][k][32], zero beyond out
    for (int p = 0; p < panels; ++p) {
      const int nc = std::min(kNR, out - p * kNR);
      for (int k = 0; k < in; ++k) {
        float* row = d + (size_t(p) * in + k) * kNR;
        for (int j = 0; j < nc; ++j) row[j] = w(p * kNR + j, k);
        std::fill(row + nc, row + kNR, 0.0f);
      }
    }
  } else {  // W^T [in, out]
    for (int k = 0; k < in; ++k)
      for (int j = 0; j < out; ++j) d[size_t(k) * out + j] = w(j, k);
  }
}

void PackedWeight::Multiply(int n, const float* x, int ldx, bool accumulate, float* y, int ldy, int col0,
                            int col1) const {
  if (col1 < 0) col1 = out_;
  if (col0 < 0 || col1 > out_ || col0 > col1) throw Error("PackedWeight::Multiply: bad column range");
  const int cols = col1 - col0;
  if (n <= 0 || cols == 0) return;
  if (in_ == 0) {
    if (!accumulate)
      for (int i = 0; i < n; ++i) std::fill_n(y + size_t(i) * ldy + col0, cols, 0.0f);
    return;
  }
  if (kernel_ == GemmKernel::kAvx512) {
    if (col0 % kNR != 0) throw Error("PackedWeight::Multiply: col0 must be a multiple of 32 (avx512)");
    return MultiplyPacked(data_.data() + size_t(col0 / kNR) * in_ * kNR, cols, in_, n, x, ldx, accumulate,
                          y + col0, ldy);
  }
  // Row-major y [n, cols] += x [n, in] Wt[:, col0:col1] is column-major y^T = Wt^T x^T.
  const float one = 1, beta = accumulate ? 1.0f : 0.0f;
  sgemm_("N", "N", &cols, &n, &in_, &one, data_.data() + col0, &out_, x, &ldx, &beta, y + col0, &ldy);
}

}  // namespace harmodt::infer
