// LibTorch process settings: thread counts (intra-op = OMP = OpenBLAS) and device selection.
#pragma once
#include <string>

namespace c10 {
struct Device;
}

namespace harmodt::core {

// Sets OMP, OpenBLAS and LibTorch intra-op threads to `threads` (<= 0: all cores) and
// inter-op threads to 1. Returns the count used. Safe to call more than once.
int ConfigureTorch(int threads);

// The kernel set OpenBLAS chose for this CPU (its own detection, or OPENBLAS_CORETYPE), e.g.
// "Cooperlake" or "Haswell"; "unknown" when the BLAS is not OpenBLAS.
std::string BlasCore();

// Parses "cpu" or "cuda[:N]"; UsageError naming `flag` if unknown or CUDA is unavailable.
c10::Device ParseDevice(const std::string& text, const std::string& flag = "--device");

}  // namespace harmodt::core
