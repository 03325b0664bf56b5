// Seeding and counter-based random numbers. Every random stream in harmodt is derived from a
// user seed plus a purpose tag, so runs are reproducible and independent streams do not overlap.
// Counter-based draws (Hash64) make parallel generation independent of the thread count and let
// a resumed run continue exactly from a step counter.
#pragma once
#include <cstdint>

namespace harmodt::core {

// SplitMix64 finaliser: a good 64-bit mix of x.
inline uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Derives a child seed from (seed, a, b): e.g. DeriveSeed(run_seed, kTagMasks, task).
inline uint64_t DeriveSeed(uint64_t seed, uint64_t a, uint64_t b = 0) {
  return Mix64(Mix64(Mix64(seed) ^ a) ^ (b * 0xD1B54A32D192ED03ull));
}

// Uniform float in [0, 1) from a 64-bit hash.
inline float HashToUnit(uint64_t h) { return static_cast<float>(h >> 40) * (1.0f / 16777216.0f); }

// Purpose tags for DeriveSeed.
enum SeedTag : uint64_t {
  kTagMasks = 1,
  kTagSampler = 2,
  kTagDropout = 3,
  kTagInit = 4,
  kTagSynthetic = 5,
  kTagEnv = 6,
  kTagEval = 7,
  kTagCollect = 8,
};

// The env seed of episode `episode` of family task `family_index` under evaluation seed `seed`
// (the evaluation protocol: eval/evaluator.h, eval::Policy users and Python rollouts share it).
inline uint64_t EvalEpisodeSeed(uint64_t seed, int family_index, int episode) {
  return DeriveSeed(DeriveSeed(seed, kTagEval, family_index), kTagEval, episode);
}

}  // namespace harmodt::core
