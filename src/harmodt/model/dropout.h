// Counter-based dropout: the keep/drop pattern is a hash of (stream seed, site, element index),
// drawn in parallel into a reused buffer. LibTorch 1.13 draws dropout's random numbers serially on
// CPU (about a third of a forward pass at the paper size); this is parallel, independent of the
// thread count, and resumes exactly from a step counter. Other devices use torch::dropout.
#pragma once
#include <torch/types.h>

#include <cstdint>

namespace harmodt::model {

class HashDropout {
 public:
  // `p` = drop probability, quantised to 1/65536.
  explicit HashDropout(double p = 0.0) : p_(p) {}
  double p() const { return p_; }

  // Starts a new forward pass whose pattern derives from `stream` (e.g. DeriveSeed(seed, step)).
  void Begin(uint64_t stream) {
    stream_ = stream;
    site_ = 0;
  }
  // x * keep / (1 - p) when training and p > 0; x otherwise.
  torch::Tensor operator()(const torch::Tensor& x, bool training);
  // The scale mask (0 or 1 / (1 - p)) the next call would multiply by, for kernels that apply it
  // themselves (fused attention); undefined when not training or p = 0. Uses one site, like a call.
  torch::Tensor ScaleMask(at::IntArrayRef sizes, const torch::TensorOptions& options, bool training);

 private:
  double p_;
  uint64_t stream_ = 0;
  uint64_t site_ = 0;
};

}  // namespace harmodt::model
