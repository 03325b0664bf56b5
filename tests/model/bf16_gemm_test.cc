// The bf16 products (model/bf16_gemm.h): the operands' rounding on hand-computed values, products of
// values that bf16 holds exactly (so the result is exact and equals fp32's), and random operands against
// a double-precision sum of the rounded operands, for every transpose, edge tiles, odd K and row
// strides whose padding is NaN (read it and the result is NaN).
#include "harmodt/model/bf16_gemm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "support/cpu.h"

namespace harmodt::model {
namespace {

float Bits(uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

TEST(Bf16Gemm, RoundsToNearestWithTiesToEven) {
  EXPECT_EQ(RoundToBf16(1.0f), 1.0f);
  EXPECT_EQ(RoundToBf16(1.0f + 0x1p-8f), 1.0f);                       // halfway, 1.0 is even
  EXPECT_EQ(RoundToBf16(1.0f + 3 * 0x1p-8f), 1.0f + 0x1p-6f);         // halfway, 1 + 2^-7 is odd
  EXPECT_EQ(RoundToBf16(1.0f + 0x1p-8f + 0x1p-20f), 1.0f + 0x1p-7f);  // above halfway
  EXPECT_EQ(RoundToBf16(-3.0f - 0x1p-7f), -3.0f);                     // 2^-7 is below half an ulp of 3
  EXPECT_EQ(RoundToBf16(0x1.fffffep127f), std::numeric_limits<float>::infinity());
  EXPECT_EQ(RoundToBf16(1e-40f), 0.0f);  // subnormal: zero, with its sign
  EXPECT_TRUE(std::signbit(RoundToBf16(-1e-40f)));
  EXPECT_TRUE(std::isnan(RoundToBf16(Bits(0x7F800001u))));  // a NaN whose payload is below bit 16
}

// C = op(A) op(B) in double from the bf16-rounded operands; also the sum of |products| (error bound).
void Reference(bool ta, bool tb, int M, int N, int K, const std::vector<float>& A, int lda,
               const std::vector<float>& B, int ldb, std::vector<double>* C, std::vector<double>* mag) {
  C->assign(size_t(M) * N, 0.0);
  mag->assign(size_t(M) * N, 0.0);
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < N; ++j)
      for (int k = 0; k < K; ++k) {
        const double a = RoundToBf16(ta ? A[size_t(k) * lda + i] : A[size_t(i) * lda + k]);
        const double b = RoundToBf16(tb ? B[size_t(j) * ldb + k] : B[size_t(k) * ldb + j]);
        (*C)[size_t(i) * N + j] += a * b;
        (*mag)[size_t(i) * N + j] += std::fabs(a * b);
      }
}

struct Case {
  int M, N, K;
};
const Case kCases[] = {{1, 1, 1},    {5, 16, 2},    {12, 32, 3},     {13, 31, 17},
                       {30, 33, 64}, {25, 70, 129}, {300, 128, 128}, {7, 512, 300}};

// Operands with row strides 3 wider than they need, the padding NaN.
void Operands(bool ta, bool tb, const Case& c, std::mt19937& rng, bool integers, std::vector<float>* A,
              int* lda, std::vector<float>* B, int* ldb) {
  const int a_rows = ta ? c.K : c.M, a_cols = ta ? c.M : c.K, b_rows = tb ? c.N : c.K,
            b_cols = tb ? c.K : c.N;
  *lda = a_cols + 3;
  *ldb = b_cols + 3;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  A->assign(size_t(a_rows) * *lda, nan);
  B->assign(size_t(b_rows) * *ldb, nan);
  std::uniform_int_distribution<int> small(-8, 8);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  auto draw = [&] { return integers ? 0.5f * small(rng) : normal(rng); };
  for (int r = 0; r < a_rows; ++r)
    for (int k = 0; k < a_cols; ++k) (*A)[size_t(r) * *lda + k] = draw();
  for (int r = 0; r < b_rows; ++r)
    for (int k = 0; k < b_cols; ++k) (*B)[size_t(r) * *ldb + k] = draw();
}

TEST(Bf16Gemm, ProductsOfExactValuesAreExact) {
  HARMODT_SKIP_WITHOUT_BF16();
  std::mt19937 rng(11);
  for (bool ta : {false, true})
    for (bool tb : {false, true})
      for (const Case& c : kCases) {
        std::vector<float> A, B;
        int lda, ldb;
        Operands(ta, tb, c, rng, true, &A, &lda, &B, &ldb);
        const int ldc = c.N + 2;
        std::vector<float> C(size_t(c.M) * ldc, -7.0f);
        RowGemmBf16(ta, tb, c.M, c.N, c.K, A.data(), lda, B.data(), ldb, C.data(), ldc);
        std::vector<double> ref, mag;
        Reference(ta, tb, c.M, c.N, c.K, A, lda, B, ldb, &ref, &mag);
        for (int i = 0; i < c.M; ++i) {
          for (int j = 0; j < c.N; ++j)
            ASSERT_EQ(C[size_t(i) * ldc + j], ref[size_t(i) * c.N + j])
                << "ta " << ta << " tb " << tb << " " << c.M << "x" << c.N << "x" << c.K << " at " << i << ","
                << j;
          EXPECT_EQ(C[size_t(i) * ldc + c.N], -7.0f) << "wrote past row " << i;  // beyond N: untouched
        }
      }
}

TEST(Bf16Gemm, RandomOperandsMatchTheRoundedSumWithinTheSummationBound) {
  HARMODT_SKIP_WITHOUT_BF16();
  std::mt19937 rng(12);
  const double u = 0x1p-24;
  for (bool ta : {false, true})
    for (bool tb : {false, true})
      for (const Case& c : kCases) {
        std::vector<float> A, B;
        int lda, ldb;
        Operands(ta, tb, c, rng, false, &A, &lda, &B, &ldb);
        std::vector<float> C(size_t(c.M) * c.N);
        RowGemmBf16(ta, tb, c.M, c.N, c.K, A.data(), lda, B.data(), ldb, C.data(), c.N);
        std::vector<double> ref, mag;
        Reference(ta, tb, c.M, c.N, c.K, A, lda, B, ldb, &ref, &mag);
        double worst = 0;
        for (size_t e = 0; e < C.size(); ++e) {
          // K fp32 additions in some order: |error| <= K u sum |a b| (plus second-order terms).
          const double bound = (c.K + 1) * u * mag[e] * 1.01 + 1e-30;
          ASSERT_LE(std::fabs(C[e] - ref[e]), bound)
              << "ta " << ta << " tb " << tb << " " << c.M << "x" << c.N << "x" << c.K << " element " << e;
          worst = std::max(worst, std::fabs(C[e] - ref[e]) / (mag[e] + 1e-30));
        }
        EXPECT_LT(worst, 1e-5);
      }
}

TEST(Bf16Gemm, TheKernelRoundsItsOperandsAsRoundToBf16) {
  HARMODT_SKIP_WITHOUT_BF16();
  // C = a * 1 for each a: the product returns the operand's rounding.
  const std::vector<float> values = {
      1.0f + 0x1p-8f, 1.0f + 3 * 0x1p-8f, 1.0f + 0x1p-8f + 0x1p-20f, -3.0f - 0x1p-7f, 0.1f, -123.456f, 1e-40f,
      3.0e38f};
  for (float a : values) {
    const float one = 1.0f;
    float c = -1.0f;
    RowGemmBf16(false, false, 1, 1, 1, &a, 1, &one, 1, &c, 1);
    EXPECT_EQ(c, RoundToBf16(a)) << a;
  }
}

TEST(Bf16Gemm, ThePairsOfAnOddKAreClosedWithZero) {
  HARMODT_SKIP_WITHOUT_BF16();
  // K = 3 with a NaN just past the last k of each operand, in both layouts: the missing fourth k must
  // not be read.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> a = {1, 2, 3, nan};   // A [1, 3] (ta = false), NaN at k = 3
  const std::vector<float> bt = {4, 5, 6, nan};  // B [1, 3] (tb = true)
  const std::vector<float> b = {4, 5, 6, nan};   // B [3, 1] (tb = false), the NaN a fourth row
  const std::vector<float> at = {1, 2, 3, nan};  // A [3, 1] (ta = true)
  float c = 0;
  RowGemmBf16(false, true, 1, 1, 3, a.data(), 3, bt.data(), 3, &c, 1);
  EXPECT_EQ(c, 32.0f);
  RowGemmBf16(true, false, 1, 1, 3, at.data(), 1, b.data(), 1, &c, 1);
  EXPECT_EQ(c, 32.0f);
}

}  // namespace
}  // namespace harmodt::model
