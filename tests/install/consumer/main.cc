// Steps a harmodt environment, and shows that harmodt_infer refuses a file that is no policy with
// its message; prints "consumer ok" (checked by consumer_test.cmake).
#include <cstdio>
#include <fstream>
#include <string>

#include "harmodt/envs/env.h"
#include "harmodt/infer/policy.h"

int main() {
  const harmodt::envs::Family& f = harmodt::envs::FindFamily("cheetah-vel");
  auto env = f.make(f.TaskIndex("vel-03"));
  std::vector<float> obs = env->Reset(0);
  double ret = 0;
  for (int t = 0; t < 10; ++t) ret += env->Step(std::vector<float>(f.act_dim, 0.1f)).reward;
  std::ofstream("not-a-policy.hdtp") << "junk";
  std::string err;
  try {
    harmodt::infer::Policy::Load("not-a-policy.hdtp");
  } catch (const harmodt::infer::Error& e) {
    err = e.what();
  }
  if (obs.size() != 20u || err.find("not a harmodt policy") == std::string::npos) return 1;
  std::printf("consumer ok: obs %zu, return over 10 steps %.3f\n", obs.size(), ret);
  return 0;
}
