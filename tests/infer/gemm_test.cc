// The linear layers' product of harmodt_infer (infer/gemm.h), both kernels, against a double-precision
// reference: every shape class of the packed kernel (full and partial 12-row tiles, full and partial
// 32-column panels, more rows than one L2 chunk), both accumulate modes, and row strides wider than
// the matrices, whose gaps must stay untouched.
#include "harmodt/infer/gemm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "harmodt/infer/policy_file.h"

namespace harmodt::infer {
namespace {

bool CpuHasAvx512() {
#if defined(__x86_64__)
  return __builtin_cpu_supports("avx512f");
#else
  return false;
#endif
}

void Check(GemmKernel kernel, int n, int out, int in, bool accumulate) {
  std::mt19937 rng(n * 7919 + out * 131 + in);
  std::uniform_real_distribution<float> u(-1, 1);
  const int ldx = in + 3, ldy = out + 5;
  std::vector<float> w(size_t(out) * in), x(size_t(n) * ldx), y(size_t(n) * ldy);
  for (float& v : w) v = u(rng);
  for (float& v : x) v = u(rng);
  for (float& v : y) v = u(rng);
  const std::vector<float> y0 = y;
  const PackedWeight pw(w.data(), out, in, kernel);
  ASSERT_EQ(pw.kernel(), kernel);
  pw.Multiply(n, x.data(), ldx, accumulate, y.data(), ldy);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < out; ++j) {
      double ref = accumulate ? y0[size_t(i) * ldy + j] : 0.0, mag = std::abs(ref);
      for (int k = 0; k < in; ++k) {
        ref += double(x[size_t(i) * ldx + k]) * w[size_t(j) * in + k];
        mag += std::abs(double(x[size_t(i) * ldx + k]) * w[size_t(j) * in + k]);
      }
      // float32 sums of in + 1 terms: the error is below (in + 1) * 2^-24 * sum |terms|.
      const double tol = (in + 2) * std::ldexp(1.0, -24) * mag;
      ASSERT_NEAR(y[size_t(i) * ldy + j], ref, tol) << GemmKernelName(kernel) << " n=" << n << " out=" << out
                                                    << " in=" << in << " at " << i << "," << j;
    }
    for (int j = out; j < ldy; ++j)  // the stride's gap
      ASSERT_EQ(y[size_t(i) * ldy + j], y0[size_t(i) * ldy + j])
          << GemmKernelName(kernel) << " gap " << i << "," << j;
  }
}

void CheckAllShapes(GemmKernel kernel) {
  for (int n : {1, 5, 12, 13, 59, 300})
    for (int out : {1, 6, 16, 31, 32, 33, 100})
      for (int in : {1, 7, 20, 129, 300})
        for (bool acc : {false, true}) Check(kernel, n, out, in, acc);
}

TEST(Gemm, Avx512KernelMatchesTheReference) {
  if (!CpuHasAvx512()) GTEST_SKIP() << "no AVX-512F on this CPU";
  CheckAllShapes(GemmKernel::kAvx512);
}

TEST(Gemm, BlasKernelMatchesTheReference) { CheckAllShapes(GemmKernel::kBlas); }

TEST(Gemm, ManyRowsSpanSeveralChunks) {  // 65536 / 1024 = 64 rows per chunk: 1500 rows take 24
  if (CpuHasAvx512()) Check(GemmKernel::kAvx512, 1500, 70, 1024, true);
  Check(GemmKernel::kBlas, 1500, 70, 1024, true);
}

TEST(Gemm, ZeroSizesAndUnavailableKernel) {
  std::vector<float> y(6, 2.0f), x(4, 1.0f);
  const PackedWeight none(nullptr, 3, 0, GemmKernel::kBlas);  // in = 0: y = 0 or y
  none.Multiply(2, x.data(), 0, true, y.data(), 3);
  EXPECT_EQ(y, std::vector<float>(6, 2.0f));
  none.Multiply(2, x.data(), 0, false, y.data(), 3);
  EXPECT_EQ(y, std::vector<float>(6, 0.0f));
  if (!CpuHasAvx512()) {
    const float w = 1;
    EXPECT_THROW(PackedWeight(&w, 1, 1, GemmKernel::kAvx512), Error);
  }
  const char* e = std::getenv("HARMODT_INFER_GEMM");
  const bool forced_blas = e != nullptr && std::string(e) == "blas";
  EXPECT_EQ(AutoGemmKernel(), CpuHasAvx512() && !forced_blas ? GemmKernel::kAvx512 : GemmKernel::kBlas);
}

// A pack too large for memory is an Error naming the shape, and leaves the weight as it was: the
// earlier pack's shape, storage and products.
TEST(Gemm, APackThatCannotBeAllocatedKeepsTheEarlierWeight) {
  for (GemmKernel kernel : {GemmKernel::kBlas, GemmKernel::kAvx512}) {
    if (kernel == GemmKernel::kAvx512 && !CpuHasAvx512()) continue;
    const std::vector<float> w = {1, 2, 3, 4, 5, 6}, x = {1, -1, 2};
    PackedWeight pw(w.data(), 2, 3, kernel);
    const float huge_source = 0;  // never read: the storage is reserved before the copy
    try {
      pw.Pack(&huge_source, 0, 1 << 30, 1 << 30, Source::kOutByIn);
      FAIL() << "a 2^60-float pack was allocated";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("1073741824 x 1073741824"), std::string::npos) << e.what();
    }
    EXPECT_EQ(pw.out(), 2);
    EXPECT_EQ(pw.in(), 3);
    std::vector<float> y(2, 0.0f);
    pw.Multiply(1, x.data(), 3, false, y.data(), 2);
    EXPECT_EQ(y, (std::vector<float>{1 - 2 + 6, 4 - 5 + 12})) << GemmKernelName(kernel);
  }
}

}  // namespace
}  // namespace harmodt::infer
