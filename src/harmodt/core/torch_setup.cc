#include "harmodt/core/torch_setup.h"

#include <dlfcn.h>
#include <torch/torch.h>

#include "harmodt/core/error.h"
#include "harmodt/core/threads.h"

namespace harmodt::core {

int ConfigureTorch(int threads) {
  int n = core::SetOmpThreads(threads);
  torch::set_num_threads(n);
  static bool interop_set = false;
  if (!interop_set) {
    interop_set = true;
    try {
      torch::set_num_interop_threads(1);
    } catch (const std::exception&) {
      // Already started by an earlier parallel op; harmless.
    }
  }
  return n;
}

std::string BlasCore() {
  // Looked up at run time: present when the BLAS LibTorch loaded is OpenBLAS.
  using CoreName = char* (*)();
  auto fn = reinterpret_cast<CoreName>(dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  const char* name = fn ? fn() : nullptr;
  return name ? name : "unknown";
}

c10::Device ParseDevice(const std::string& text, const std::string& flag) {
  if (text == "cpu") return torch::kCPU;
  if (text.rfind("cuda", 0) == 0) {
    HARMODT_REQUIRE(torch::cuda::is_available(), "{} {}: this build of LibTorch has no CUDA device", flag,
                    text);
    try {
      return c10::Device(text);
    } catch (const std::exception&) {
      core::FailUsage("{} {}: expected cpu, cuda or cuda:N", flag, text);
    }
  }
  core::FailUsage("{} {}: expected cpu, cuda or cuda:N", flag, text);
}

}  // namespace harmodt::core
