#include "harmodt/core/threads.h"

#include <malloc.h>
#include <omp.h>
#include <unistd.h>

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

void UsePassiveOpenMpWait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;  // the user's choice
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  ::execv("/proc/self/exe", argv);
  ::unsetenv("OMP_WAIT_POLICY");  // exec failed: libgomp keeps its default
}

std::string OpenMpWaitPolicy() {
  const char* p = std::getenv("OMP_WAIT_POLICY");
  return p != nullptr ? p : "spin (libgomp's default)";
}

void ConfigureMalloc() {
  // 1 GiB mmap threshold and no trimming: freed tensors' pages stay mapped and are reused.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, -1);
  mallopt(M_TOP_PAD, 64 << 20);
}

}  // namespace harmodt::core
