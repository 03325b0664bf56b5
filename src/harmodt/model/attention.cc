#include "harmodt/model/attention.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <cmath>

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

class AttentionFn : public torch::autograd::Function<AttentionFn> {
 public:
  // `drop` is an empty tensor for "no dropout" (autograd inputs must be defined).
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& qkv_in,
                               const torch::Tensor& bias, const torch::Tensor& drop, int64_t heads) {
    const torch::Tensor qkv = qkv_in.contiguous();
    const Shape s(qkv, heads);
    const int64_t T = s.T, BH = s.B * s.H;
    const float scale = static_cast<float>(1.0 / std::sqrt(static_cast<double>(s.hd)));
    // scores = scale q k^T + bias, one [T, T] per pair.
    auto scores = bias.expand({s.B, s.H, T, T}).reshape({BH, T, T}).contiguous();
    const float* x = qkv.data_ptr<float>();
    float* sc = scores.data_ptr<float>();
    at::parallel_for(0, BH, 1, [&](int64_t b0, int64_t b1) {
      for (int64_t bh = b0; bh < b1; ++bh)
        RowGemm(false, true, T, T, s.hd, scale, x + s.Qkv(bh, 0), 3 * s.D, x + s.Qkv(bh, 1), 3 * s.D, 1.0f,
                sc + bh * T * T, T);
    });
    const torch::Tensor probs = torch::softmax(scores, -1);
    const torch::Tensor pd = drop.numel() > 0 ? probs * drop : probs;
    auto y = torch::empty({s.B, T, s.D}, qkv.options());
    const float* p = pd.data_ptr<float>();
    float* yo = y.data_ptr<float>();
    at::parallel_for(0, BH, 1, [&](int64_t b0, int64_t b1) {
      for (int64_t bh = b0; bh < b1; ++bh)
        RowGemm(false, false, T, s.hd, T, 1.0f, p + bh * T * T, T, x + s.Qkv(bh, 2), 3 * s.D, 0.0f,
                yo + s.Y(bh), s.D);
    });
    ctx->save_for_backward({qkv, probs, drop});
    ctx->saved_data["heads"] = heads;
    return y;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &qkv = saved[0], &probs = saved[1], &drop = saved[2];
    const Shape s(qkv, ctx->saved_data["heads"].toInt());
    const int64_t T = s.T, BH = s.B * s.H;
    const float scale = static_cast<float>(1.0 / std::sqrt(static_cast<double>(s.hd)));
    const torch::Tensor dy = grads[0].contiguous();
    const bool dropped = drop.numel() > 0;
    const torch::Tensor pd = dropped ? probs * drop : probs;
    auto dqkv = torch::empty_like(qkv);
    auto dpd = torch::empty({BH, T, T}, qkv.options());
    const float *x = qkv.data_ptr<float>(), *g = dy.data_ptr<float>(), *p = pd.data_ptr<float>();
    float *dx = dqkv.data_ptr<float>(), *dp = dpd.data_ptr<float>();
    // d(pd) = dy v^T and dv = pd^T dy.
    at::parallel_for(0, BH, 1, [&](int64_t b0, int64_t b1) {
      for (int64_t bh = b0; bh < b1; ++bh) {
        RowGemm(false, true, T, T, s.hd, 1.0f, g + s.Y(bh), s.D, x + s.Qkv(bh, 2), 3 * s.D, 0.0f,
                dp + bh * T * T, T);
        RowGemm(true, false, T, s.hd, T, 1.0f, p + bh * T * T, T, g + s.Y(bh), s.D, 0.0f, dx + s.Qkv(bh, 2),
                3 * s.D);
      }
    });
    const torch::Tensor dprobs = dropped ? dpd * drop : dpd;
    const torch::Tensor dscores =
        torch::_softmax_backward_data(dprobs, probs, -1, torch::kFloat).contiguous();
    const float* ds = dscores.data_ptr<float>();
    // dq = scale ds k and dk = scale ds^T q.
    at::parallel_for(0, BH, 1, [&](int64_t b0, int64_t b1) {
      for (int64_t bh = b0; bh < b1; ++bh) {
        RowGemm(false, false, T, s.hd, T, scale, ds + bh * T * T, T, x + s.Qkv(bh, 1), 3 * s.D, 0.0f,
                dx + s.Qkv(bh, 0), 3 * s.D);
        RowGemm(true, false, T, s.hd, T, scale, ds + bh * T * T, T, x + s.Qkv(bh, 0), 3 * s.D, 0.0f,
                dx + s.Qkv(bh, 1), 3 * s.D);
      }
    });
    return {dqkv, torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor AttentionReference(const torch::Tensor& qkv, const torch::Tensor& bias,
                                 const torch::Tensor& drop, int64_t heads) {
  const int64_t B = qkv.size(0), T = qkv.size(1), D = qkv.size(2) / 3, hd = D / heads;
  auto parts = qkv.view({B, T, 3, heads, hd}).permute({2, 0, 3, 1, 4});  // [3, B, H, T, hd]
  auto q = parts[0].reshape({B * heads, T, hd}), k = parts[1].reshape({B * heads, T, hd});
  auto v = parts[2].reshape({B * heads, T, hd});
  auto att = torch::baddbmm(bias.expand({B, heads, T, T}).reshape({B * heads, T, T}), q, k.transpose(1, 2),
                            /*beta=*/1.0, /*alpha=*/1.0 / std::sqrt(static_cast<double>(hd)));
  att = torch::softmax(att, -1);
  if (drop.defined()) att = att * drop;
  return torch::bmm(att, v).view({B, heads, T, hd}).transpose(1, 2).reshape({B, T, D});
}

torch::Tensor Attention(const torch::Tensor& qkv, const torch::Tensor& bias, const torch::Tensor& drop,
                        int64_t heads) {
  if (!qkv.device().is_cpu() || qkv.scalar_type() != torch::kFloat)
    return AttentionReference(qkv, bias, drop, heads);
  return AttentionFn::apply(qkv, bias.contiguous(), drop.defined() ? drop : torch::empty({0}, qkv.options()),
                            heads);
}

}  // namespace harmodt::model
