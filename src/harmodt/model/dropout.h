// Counter-based dropout: the keep/drop pattern is a hash of (stream seed, site, element index)
// (row_kernels.h DropPattern). LibTorch 1.13 draws dropout's random numbers serially on CPU (about
// a third of a forward pass at the paper size); this is parallel, independent of the thread count,
// and resumes exactly from a step counter. On CPU the pattern is applied inline and regenerated in
// the backward pass, so no mask tensor is stored. Other devices use torch::dropout.
#pragma once
#include <torch/types.h>

#include <cstdint>
#include <string>

#include "harmodt/model/row_kernels.h"

namespace torch::autograd {
struct AutogradContext;
}

namespace harmodt::model {

// A pattern kept in (and read back from) a custom autograd function's context, so the backward
// pass regenerates it; `name` tells apart several patterns in one context.
void SavePattern(torch::autograd::AutogradContext* ctx, const DropPattern& d,
                 const std::string& name = "drop");
DropPattern SavedPattern(torch::autograd::AutogradContext* ctx, const std::string& name = "drop");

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
  // x * keep / (1 - p) when training and p > 0; x otherwise. Uses one site.
  torch::Tensor operator()(const torch::Tensor& x, bool training);
  // The pattern the next call would apply (inactive when not training or p = 0), for kernels that
  // apply it themselves (fused attention). Uses one site, like a call.
  DropPattern Next(bool training);
  // The next site's pattern as a scale-mask tensor (0 or 1 / (1 - p)); undefined when not training
  // or p = 0. On other devices than the CPU it is a torch bernoulli draw. Uses one site.
  torch::Tensor ScaleMask(at::IntArrayRef sizes, const torch::TensorOptions& options, bool training);

  // A pattern as a CPU scale-mask tensor of `sizes` (elements in row-major order).
  static torch::Tensor Materialise(const DropPattern& d, at::IntArrayRef sizes);

 private:
  double p_;
  uint64_t stream_ = 0;
  uint64_t site_ = 0;
};

}  // namespace harmodt::model
