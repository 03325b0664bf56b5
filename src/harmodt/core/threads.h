// Thread settings: one place that sets the intra-op thread count for OpenMP, OpenBLAS and
// LibTorch (the default of 1 would waste the machine) and the malloc policy.
#pragma once

namespace harmodt::core {

// Number of hardware threads (at least 1).
int HardwareThreads();

// Sets OMP_NUM_THREADS for libraries that read it later and calls omp_set_num_threads.
// `n <= 0` means HardwareThreads(). Returns the count used. LibTorch's own setting is applied
// by harmodt::core::ConfigureTorch (which calls this).
int SetOmpThreads(int n);

// Keeps freed large blocks in the heap instead of returning them to the OS, so per-step
// temporaries do not pay for newly touched pages on every step (README "Training speed").
void ConfigureMalloc();

}  // namespace harmodt::core
