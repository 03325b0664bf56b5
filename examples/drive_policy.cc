// drive_policy: an exported policy (harmodt export) driving a harmodt environment, with
// harmodt_infer and the environments only (no LibTorch). docs/export.md walks through it.
//   drive_policy policy.hdtp [episodes] [seed]
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "harmodt/envs/env.h"
#include "harmodt/infer/policy.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s POLICY.hdtp [EPISODES] [SEED]\n", argv[0]);
    return 2;
  }
  char* end = nullptr;  // EPISODES and SEED must be whole numbers: "abc" is an error, not 0
  const long long episodes = argc > 2 ? std::strtoll(argv[2], &end, 10) : 3;
  if (argc > 2 && (*end != '\0' || end == argv[2] || episodes < 1))
    return std::fprintf(stderr, "drive_policy: EPISODES '%s' is not a whole number >= 1\n", argv[2]), 2;
  const uint64_t seed = argc > 3 ? std::strtoull(argv[3], &end, 10) : 0;
  if (argc > 3 && (*end != '\0' || end == argv[3] || argv[3][0] == '-'))
    return std::fprintf(stderr, "drive_policy: SEED '%s' is not a whole number >= 0\n", argv[3]), 2;
  harmodt::infer::SetBlasThreads(1);  // one action is too small to split over threads
  try {
    harmodt::infer::Policy policy = harmodt::infer::Policy::Load(argv[1]);
    const harmodt::infer::PolicyFile& f = policy.file();
    const std::string family = f.family.substr(0, f.family.find('/'));  // "mt50/<task>" -> "mt50"
    const harmodt::envs::Family& fam = harmodt::envs::FindFamily(family);
    auto env = fam.make(fam.TaskIndex(f.task));
    std::printf("%s on %s/%s (%s)\n", f.method.c_str(), family.c_str(), f.task.c_str(),
                f.conditioning.c_str());
    for (long long e = 0; e < episodes; ++e) {
      std::vector<float> obs = env->Reset(seed + e), action(policy.act_dim());
      policy.Reset();
      double reward = 0, ret = 0;
      bool success = false;
      int steps = 0;
      while (steps < env->MaxEpisodeSteps()) {
        policy.Act(obs.data(), &reward, action.data());  // reward: of the previous action
        harmodt::envs::StepResult r = env->Step(action);
        obs = r.obs, reward = r.reward, ret += r.reward, ++steps;
        success = success || r.info.success;
        if (r.terminated || r.truncated) break;
      }
      std::printf("episode %lld: return %.2f, %d steps%s\n", e, ret, steps, success ? ", success" : "");
    }
  } catch (const std::exception& e) {  // infer::Error (bad file) or an unknown family or task
    std::fprintf(stderr, "drive_policy: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
