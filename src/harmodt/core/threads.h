// Thread settings: one place that sets the intra-op thread count for OpenMP, OpenBLAS and
// LibTorch (the default of 1 would waste the machine) and the malloc policy.
#pragma once
#include <string>

namespace harmodt::core {

// Number of hardware threads (at least 1).
int HardwareThreads();

// Sets OMP_NUM_THREADS for libraries that read it later and calls omp_set_num_threads.
// `n <= 0` means HardwareThreads(). Returns the count used. LibTorch's own setting is applied
// by harmodt::core::ConfigureTorch (which calls this).
int SetOmpThreads(int n);

// OpenMP's wait policy (docs/training.md, "Threads"): libgomp's default spins at every barrier, and when
// another busy process shares the cores each spinning thread takes time from the other process's
// work; two 2-thread runs on this 2-core machine then took 5-8x as long as one. With the policy
// PASSIVE idle threads sleep, and two runs take about 1.5x as long (measured with
// scripts/oversubscription.sh, docs/performance.md). libgomp reads OMP_WAIT_POLICY once, when it loads
// (before main), so when the variable is unset this sets it to PASSIVE and executes the program again (about
// 0.9 s of start-up); a variable the user set is kept. Returns only when no exec happened.
void UsePassiveOpenMpWait(char** argv);
// The wait policy libgomp runs with: OMP_WAIT_POLICY's value, or "spin (libgomp's default)".
std::string OpenMpWaitPolicy();

// Keeps freed large blocks in the heap instead of returning them to the OS, so per-step
// temporaries do not pay for newly touched pages on every step (README "Training speed").
void ConfigureMalloc();

}  // namespace harmodt::core
