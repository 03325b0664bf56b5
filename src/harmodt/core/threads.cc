#include "harmodt/core/threads.h"

#include <malloc.h>
#include <omp.h>

#include <cstdlib>
#include <string>
#include <thread>

namespace harmodt::core {

int HardwareThreads() {
  unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

int SetOmpThreads(int n) {
  if (n <= 0) n = HardwareThreads();
  ::setenv("OMP_NUM_THREADS", std::to_string(n).c_str(), 1);
  omp_set_num_threads(n);
  return n;
}

void ConfigureMalloc() {
  // 1 GiB mmap threshold and no trimming: freed tensors' pages stay mapped and are reused.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, -1);
  mallopt(M_TOP_PAD, 64 << 20);
}

}  // namespace harmodt::core
