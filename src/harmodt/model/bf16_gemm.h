// The linear layers' products in bf16 (train.precision = bf16, docs/performance.md, "bf16 products"):
// row-major C[M, N] = op(A) op(B), op(A) [M, K], op(B) [K, N], with both operands rounded to bfloat16
// (round to nearest, ties to even) and the sums kept in fp32 (AVX512_BF16's vdpbf16ps: each step adds
// the products of two consecutive k to an fp32 accumulator; the products of two bf16 values are exact
// in fp32, so the only rounding after the operands' is the fp32 sum's).
//
// Debian's OpenBLAS (0.3.21) has no sbgemm, so this is our own kernel: op(B) is packed into panels of
// 32 columns of k-pairs, op(A) into k-pairs (row-major, or interleaved rows when transposed), and a
// 12 x 32 register tile (24 zmm accumulators) walks them, as harmodt_infer's fp32 kernel does.
// Subnormal results are flushed to zero, as the instruction does.
#pragma once
#include <cstdint>

namespace harmodt::model {

// Whether this CPU executes AVX512_BF16 (AMD Zen 4 and Zen 5 do; most Intel server parts before
// Sapphire Rapids do not).
bool HasBf16Products();

// C = op(A) op(B) (C overwritten; ldc >= N). A CPU without AVX512_BF16 is a programming error
// (callers check HasBf16Products first; train.precision refuses bf16 there).
void RowGemmBf16(bool ta, bool tb, int64_t M, int64_t N, int64_t K, const float* A, int64_t lda,
                 const float* B, int64_t ldb, float* C, int64_t ldc);

// The fused block's linear products: C = op(A) op(B) through single-threaded sgemm (RowGemm, alpha 1,
// beta 0) or, with bf16, RowGemmBf16.
void RowProduct(bool bf16, bool ta, bool tb, int64_t M, int64_t N, int64_t K, const float* A, int64_t lda,
                const float* B, int64_t ldb, float* C, int64_t ldc);

// x rounded to the nearest bfloat16 (ties to even), as a float: the operands' rounding above (NaN stays
// NaN). For tests and the scalar reference.
float RoundToBf16(float x);

}  // namespace harmodt::model
