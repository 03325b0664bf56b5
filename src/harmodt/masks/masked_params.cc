#include "harmodt/masks/masked_params.h"

#include <torch/torch.h>

#include <cmath>

#include "harmodt/core/error.h"

namespace harmodt::masks {

MaskedParamSet::MaskedParamSet(const std::vector<model::NamedParam>& body, const std::string& scope)
    : body_(body) {
  HARMODT_REQUIRE(scope == "blocks" || scope == "block_weights",
                  "masks.scope '{}': expected blocks or block_weights", scope);
  layer_of_.assign(body_.size(), -1);
  for (size_t k = 0; k < body_.size(); ++k) {
    const auto& bp = body_[k];
    if (scope == "block_weights" && !bp.is_block_weight) {
      eff_.push_back(bp.tensor);
      continue;
    }
    LayerInfo L;
    L.name = bp.name;
    L.shape = bp.tensor.sizes().vec();
    L.numel = bp.tensor.numel();
    L.offset = size_;
    size_ += L.numel;
    layer_of_[k] = static_cast<int>(layers_.size());
    body_of_.push_back(static_cast<int>(k));
    layers_.push_back(L);
    eff_.push_back(torch::zeros_like(bp.tensor).set_requires_grad(true));  // theta * M_i buffer
  }
}

const std::vector<torch::Tensor>& MaskedParamSet::Bind(const uint64_t* row) {
  torch::NoGradGuard ng;
  for (size_t l = 0; l < layers_.size(); ++l) {
    const torch::Tensor& p = body_[body_of_[l]].tensor;
    torch::Tensor& e = eff_[body_of_[l]];
    if (p.device().is_cpu()) {
      ApplyMask(p, row, layers_[l].offset, e);
    } else {
      e.copy_(p * UnpackMask(row, layers_[l].offset, layers_[l].numel, p.device()).view(p.sizes()));
    }
  }
  return eff_;
}

void MaskedParamSet::ZeroGrad() {
  for (int k : body_of_) eff_[k].mutable_grad().reset();
}

void MaskedParamSet::Gather(const std::function<torch::Tensor(int layer)>& src, const uint64_t* row,
                            float* out) const {
  for (size_t l = 0; l < layers_.size(); ++l) {
    const LayerInfo& L = layers_[l];
    torch::Tensor t = src(static_cast<int>(l));
    float* o = out + L.offset;
    if (!t.defined()) {
      std::fill(o, o + L.numel, 0.0f);
      continue;
    }
    torch::Tensor c = t.detach().to(torch::kCPU).contiguous();
    ApplyMaskRaw(c.data_ptr<float>(), row, L.offset, L.numel, o);
  }
}

MaskedAdamW::MaskedAdamW(std::vector<model::NamedParam> all, const MaskedParamSet* set, Options opt)
    : all_(std::move(all)), set_(set), opt_(opt) {
  for (const auto& p : all_) {
    m_.push_back(torch::zeros_like(p.tensor));
    v_.push_back(torch::zeros_like(p.tensor));
  }
}

int MaskedAdamW::MaskedLayer(size_t k, const uint64_t* row) const {
  if (row == nullptr || set_ == nullptr || k >= static_cast<size_t>(set_->body_size())) return -1;
  return set_->layer_of(static_cast<int>(k));
}

double MaskedAdamW::Step(const uint64_t* row, double lr, double clip) {
  ++step_;
  // Gradient norm over the masked gradient grad L(theta * M_i) * M_i (and the dense tensors).
  std::vector<torch::Tensor> grads(all_.size());
  double sumsq = 0;
  for (size_t k = 0; k < all_.size(); ++k) {
    const int l = MaskedLayer(k, row);
    grads[k] = l >= 0 ? set_->Grad(l) : all_[k].tensor.grad();
    if (!grads[k].defined()) continue;
    if (grads[k].device().is_cpu()) {
      sumsq += MaskedSumSquares(grads[k], l >= 0 ? row : nullptr, l >= 0 ? set_->layers()[l].offset : 0);
    } else {
      auto g = l >= 0
                   ? grads[k] * UnpackMask(row, set_->layers()[l].offset, grads[k].numel(), grads[k].device())
                                    .view(grads[k].sizes())
                   : grads[k];
      sumsq += g.pow(2).sum().item<double>();
    }
  }
  const double norm = std::sqrt(sumsq);
  AdamWScalars s;
  s.lr = lr;
  s.beta1 = opt_.beta1, s.beta2 = opt_.beta2, s.eps = opt_.eps, s.weight_decay = opt_.weight_decay;
  s.step = step_;
  s.grad_scale = (clip > 0 && norm > clip) ? clip / (norm + 1e-6) : 1.0;
  torch::NoGradGuard ng;
  for (size_t k = 0; k < all_.size(); ++k) {
    if (!grads[k].defined()) continue;  // unused this step (e.g. MTDT's prompt tables): untouched
    const int l = MaskedLayer(k, row);
    torch::Tensor p = all_[k].tensor;
    if (p.device().is_cpu()) {
      AdamWKernel(p, grads[k], m_[k], v_[k], l >= 0 ? row : nullptr, l >= 0 ? set_->layers()[l].offset : 0,
                  s);
    } else {
      auto mask = l >= 0 ? UnpackMask(row, set_->layers()[l].offset, p.numel(), p.device())
                         : torch::ones({p.numel()}, p.options());
      AdamWKernelTorch(p, grads[k], m_[k], v_[k], mask, s);
    }
  }
  return norm;
}

void MaskedAdamW::ZeroGrad() {
  for (auto& p : all_) p.tensor.mutable_grad().reset();
}

}  // namespace harmodt::masks
