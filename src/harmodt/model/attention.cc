#include "harmodt/model/attention.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "harmodt/model/dropout.h"
#include "harmodt/model/row_kernels.h"

// The BLAS LibTorch itself uses (OpenBLAS through libblas.so.3); called from inside a parallel
// region it runs single-threaded.
extern "C" void sgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
                       const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
                       const float* beta, float* c, const int* ldc);

namespace harmodt::model {
namespace {

// Row-major C[M, N] = alpha op(A) op(B) + beta C, op(A) [M, K], op(B) [K, N], through the column-major
// BLAS (C^T = op(B)^T op(A)^T: the same flags, operands swapped).
void RowGemm(bool ta, bool tb, int64_t M, int64_t N, int64_t K, float alpha, const float* A, int64_t lda,
             const float* B, int64_t ldb, float beta, float* C, int64_t ldc) {
  const char tA = tb ? 'T' : 'N', tB = ta ? 'T' : 'N';
  const int m = static_cast<int>(N), n = static_cast<int>(M), k = static_cast<int>(K);
  const int la = static_cast<int>(ldb), lb = static_cast<int>(lda), lc = static_cast<int>(ldc);
  sgemm_(&tA, &tB, &m, &n, &k, &alpha, B, &la, A, &lb, &beta, C, &lc);
}

struct Shape {
  int64_t B, T, D, H, hd;
  Shape(const torch::Tensor& qkv, int64_t heads)
      : B(qkv.size(0)), T(qkv.size(1)), D(qkv.size(2) / 3), H(heads), hd(qkv.size(2) / 3 / heads) {}
  // Start of q (part 0), k (1) or v (2) of pair bh in a [B, T, 3D] buffer; rows are 3D apart.
  int64_t Qkv(int64_t bh, int part) const { return (bh / H) * T * 3 * D + part * D + (bh % H) * hd; }
  int64_t Y(int64_t bh) const { return (bh / H) * T * D + (bh % H) * hd; }  // in [B, T, D]; rows D apart
};

// Everything for one (batch, head) pair happens in one task on [T, T] blocks that stay in cache:
// the two BLAS products, the softmax with the bias, and the dropout pattern (applied inline and
// regenerated in the backward pass). Only the probabilities are kept for the backward pass.
class AttentionFn : public torch::autograd::Function<AttentionFn> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& qkv_in,
                               const torch::Tensor& bias_in, int64_t heads, int64_t seed, int64_t threshold,
                               double keep) {
    const torch::Tensor qkv = qkv_in.contiguous(), bias = bias_in.contiguous();
    DropPattern drop;
    drop.seed = static_cast<uint64_t>(seed);
    drop.threshold = static_cast<uint32_t>(threshold);
    drop.keep_scale = static_cast<float>(keep);
    ctx->saved_data["heads"] = heads;
    SavePattern(ctx, drop);
    const Shape s(qkv, heads);
    const int64_t T = s.T, TT = T * T, BH = s.B * s.H;
    const float scale = static_cast<float>(1.0 / std::sqrt(static_cast<double>(s.hd)));
    auto probs = torch::empty({BH, T, T}, qkv.options());
    auto y = torch::empty({s.B, T, s.D}, qkv.options());
    const float *x = qkv.data_ptr<float>(), *bs = bias.data_ptr<float>();
    float *pr = probs.data_ptr<float>(), *yo = y.data_ptr<float>();
    at::parallel_for(0, BH, 1, [&](int64_t b0, int64_t b1) {
      std::vector<float> dropped(drop.active() ? TT : 0);
      for (int64_t bh = b0; bh < b1; ++bh) {
        float* P = pr + bh * TT;
        // P = softmax(scale q k^T + bias); y = (P * drop) v
        RowGemm(false, true, T, T, s.hd, scale, x + s.Qkv(bh, 0), 3 * s.D, x + s.Qkv(bh, 1), 3 * s.D, 0.0f, P,
                T);
        SoftmaxRows(P, bs + (bh / s.H) * TT, T, T);
        const float* A = P;
        if (drop.active()) {
          DropApply(drop, bh * TT, TT, P, dropped.data());
          A = dropped.data();
        }
        RowGemm(false, false, T, s.hd, T, 1.0f, A, T, x + s.Qkv(bh, 2), 3 * s.D, 0.0f, yo + s.Y(bh), s.D);
      }
    });
    ctx->save_for_backward({qkv, probs});
    return y;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &qkv = saved[0], &probs = saved[1];
    const DropPattern drop = SavedPattern(ctx);
    const Shape s(qkv, ctx->saved_data["heads"].toInt());
    const int64_t T = s.T, TT = T * T, BH = s.B * s.H;
    const float scale = static_cast<float>(1.0 / std::sqrt(static_cast<double>(s.hd)));
    const torch::Tensor dy = grads[0].contiguous();
    auto dqkv = torch::empty_like(qkv);
    const float *x = qkv.data_ptr<float>(), *g = dy.data_ptr<float>(), *pr = probs.data_ptr<float>();
    float* dx = dqkv.data_ptr<float>();
    at::parallel_for(0, BH, 1, [&](int64_t b0, int64_t b1) {
      std::vector<float> dp(TT), dropped(drop.active() ? TT : 0);
      for (int64_t bh = b0; bh < b1; ++bh) {
        const float* P = pr + bh * TT;
        const float* A = P;  // the probabilities after dropout
        if (drop.active()) {
          DropApply(drop, bh * TT, TT, P, dropped.data());
          A = dropped.data();
        }
        // d(P * drop) = dy v^T; dv = (P * drop)^T dy
        RowGemm(false, true, T, T, s.hd, 1.0f, g + s.Y(bh), s.D, x + s.Qkv(bh, 2), 3 * s.D, 0.0f, dp.data(),
                T);
        RowGemm(true, false, T, s.hd, T, 1.0f, A, T, g + s.Y(bh), s.D, 0.0f, dx + s.Qkv(bh, 2), 3 * s.D);
        // dP = d(P * drop) * drop; d scores = P (dP - rowsum(dP P))
        if (drop.active()) DropApply(drop, bh * TT, TT, dp.data(), dp.data());
        SoftmaxBackwardRows(P, dp.data(), T, T);
        // dq = scale dS k; dk = scale dS^T q
        RowGemm(false, false, T, s.hd, T, scale, dp.data(), T, x + s.Qkv(bh, 1), 3 * s.D, 0.0f,
                dx + s.Qkv(bh, 0), 3 * s.D);
        RowGemm(true, false, T, s.hd, T, scale, dp.data(), T, x + s.Qkv(bh, 0), 3 * s.D, 0.0f,
                dx + s.Qkv(bh, 1), 3 * s.D);
      }
    });
    return {dqkv, torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor AttendHeads(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                          const torch::Tensor& bias, const torch::Tensor& drop) {
  const int64_t B = q.size(0), H = q.size(1), Tq = q.size(2), Tk = k.size(2), hd = q.size(3);
  auto att = torch::baddbmm(bias.expand({B, H, Tq, Tk}).reshape({B * H, Tq, Tk}), q.reshape({B * H, Tq, hd}),
                            k.reshape({B * H, Tk, hd}).transpose(1, 2),
                            /*beta=*/1.0, /*alpha=*/1.0 / std::sqrt(static_cast<double>(hd)));
  att = torch::softmax(att, -1);
  if (drop.defined()) att = att * drop;
  return torch::bmm(att, v.reshape({B * H, Tk, hd}))
      .view({B, H, Tq, hd})
      .transpose(1, 2)
      .reshape({B, Tq, H * hd});
}

torch::Tensor AttentionReference(const torch::Tensor& qkv, const torch::Tensor& bias,
                                 const torch::Tensor& drop, int64_t heads) {
  const int64_t B = qkv.size(0), T = qkv.size(1), D = qkv.size(2) / 3, hd = D / heads;
  auto parts = qkv.view({B, T, 3, heads, hd}).permute({2, 0, 3, 1, 4});  // [3, B, H, T, hd]
  return AttendHeads(parts[0], parts[1], parts[2], bias, drop);
}

torch::Tensor Attention(const torch::Tensor& qkv, const torch::Tensor& bias, const DropPattern& drop,
                        int64_t heads) {
  TORCH_CHECK(qkv.device().is_cpu() && qkv.scalar_type() == torch::kFloat,
              "Attention: the fused kernel is for float CPU tensors (use AttentionReference)");
  TORCH_CHECK(bias.dim() == 4 && bias.size(1) == 1, "Attention: bias must be [B, 1, T, T]");
  return AttentionFn::apply(qkv, bias.expand({qkv.size(0), 1, qkv.size(1), qkv.size(1)}), heads,
                            static_cast<int64_t>(drop.seed), static_cast<int64_t>(drop.threshold),
                            static_cast<double>(drop.keep_scale));
}

}  // namespace harmodt::model
