// Uses harmodt_infer alone (no environments, no LibTorch): a file that is no policy is refused with
// its message; prints "consumer ok" (checked by consumer_test.cmake).
#include <cstdio>
#include <fstream>
#include <string>

#include "harmodt/infer/policy.h"

int main() {
  std::ofstream("not-a-policy.hdtp") << "junk";
  std::string err;
  try {
    harmodt::infer::Policy::Load("not-a-policy.hdtp");
  } catch (const harmodt::infer::Error& e) {
    err = e.what();
  }
  if (err.find("not a harmodt policy") == std::string::npos) return 1;
  std::printf("consumer ok: infer only\n");
  return 0;
}
