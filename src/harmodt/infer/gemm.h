// The linear layers' product y = x W^T for harmodt_infer, with the weight W laid out once at load.
//
// Two kernels compute it:
// - avx512: W is packed into panels of 32 output columns, [ceil(out / 32), in, 32], 64-byte aligned
//   and zero-padded, and a register-tiled kernel (12 x 32 outputs in 24 zmm accumulators, fused
//   multiply-add over `in`) walks them. The weights are constant, so no call packs them (OpenBLAS packs
//   both operands on every call). README, "Watching and deploying": about 200 GFLOPS on one core at
//   the model's shapes, against 76-95 (Haswell kernels) and 117-176 (Cooperlake) for sgemm.
// - blas: W^T row-major [in, out] and one sgemm call (the BLAS LibTorch uses).
// kAuto picks avx512 where the CPU has AVX-512F, unless HARMODT_INFER_GEMM=blas is set. The two
// differ only in rounding (the order of the sums), as two BLAS kernel sets do.
#pragma once
#include <cstddef>
#include <vector>

#include "harmodt/core/aligned_buffer.h"

namespace harmodt::infer {

enum class GemmKernel { kAuto, kAvx512, kBlas };

// The kernel kAuto resolves to on this CPU and environment.
GemmKernel AutoGemmKernel();
const char* GemmKernelName(GemmKernel k);

// How the source of a pack is stored: W [out, in] row-major, or W^T [in, out] row-major.
enum class Source { kOutByIn, kInByOut };

class PackedWeight {
 public:
  PackedWeight() = default;
  // W row-major [out, in]. kAvx512 on a CPU without AVX-512F is an Error.
  PackedWeight(const float* w, int out, int in, GemmKernel kernel = GemmKernel::kAuto)
      : kernel_(Resolve(kernel)) {
    Pack(w, in, out, in, Source::kOutByIn);
  }
  // Lays out a new matrix (row stride ld of the source), reusing the storage when it is big enough:
  // the attention packs its keys and values once per head and call.
  void Pack(const float* src, int ld, int out, int in, Source source);

  // For rows i < n and columns col0 <= j < col1 (default: all):
  // y[i, j] = (accumulate ? y[i, j] : 0) + x[i, 0:in] W[j, :]^T, with row strides ldx and ldy (in
  // floats). With the avx512 kernel col0 must be a multiple of 32.
  void Multiply(int n, const float* x, int ldx, bool accumulate, float* y, int ldy, int col0 = 0,
                int col1 = -1) const;

  int out() const { return out_; }
  int in() const { return in_; }
  GemmKernel kernel() const { return kernel_; }
  size_t bytes() const { return floats_ * sizeof(float); }  // the stored layout, padding included

 private:
  static GemmKernel Resolve(GemmKernel k);  // kAuto -> this CPU's; Error for an unavailable kernel
  int out_ = 0, in_ = 0;
  GemmKernel kernel_ = AutoGemmKernel();
  size_t floats_ = 0;
  core::AlignedBuffer<float> data_;  // the panels (avx512) or W^T (blas)
};

}  // namespace harmodt::infer
