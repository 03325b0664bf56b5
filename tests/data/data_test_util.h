// Shared helpers of the data tests: temporary folders, a seeded random Dataset, exact comparison,
// running Debian's python3 (with h5py and numpy) and checking UsageError messages.
#pragma once
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cfloat>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "harmodt/core/error.h"
#include "harmodt/data/dataset.h"

namespace harmodt::data::testing {

// A fresh folder under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = std::filesystem::temp_directory_path() /
            ("harmodt_data_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline Episode RandomEpisode(std::mt19937_64& rng, int T, int S, int A) {
  std::normal_distribution<float> n(0.f, 1.f);
  Episode e;
  e.length = T;
  for (int i = 0; i < T * S; ++i) e.obs.push_back(n(rng));
  for (int i = 0; i < T * A; ++i) e.actions.push_back(n(rng));
  for (int i = 0; i < T; ++i) e.rewards.push_back(n(rng));
  e.terminals.assign(T, 0);
  e.truncations.assign(T, 0);
  e.success.assign(T, 0);
  for (int i = 0; i < T; ++i) e.success[i] = (rng() % 3) == 0;
  if (rng() % 2)
    e.terminals[T - 1] = 1;
  else
    e.truncations[T - 1] = 1;
  return e;
}

// Three tasks (names not in alphabetical order), params, prompts on one task, edge-case floats.
inline Dataset MakeDataset(uint64_t seed, int S = 4, int A = 2) {
  std::mt19937_64 rng(seed);
  Dataset ds;
  ds.family = "cheetah-vel";
  ds.obs_dim = S;
  ds.act_dim = A;
  ds.collector = "sac";
  ds.quality = "near-optimal";
  ds.seed = 0xFEDCBA9876543210ull;
  ds.horizon = 20;
  ds.return_scale = 500;
  ds.target_return = -12.5;
  for (const char* name : {"vel-2.5", "vel-0.5", "goal_7"}) {
    TaskData t;
    t.name = name;
    t.params["goal_velocity"] = 0.1 * static_cast<double>(rng() % 30);
    t.params["dir"] = -1;
    const int n = 2 + static_cast<int>(rng() % 4);
    for (int i = 0; i < n; ++i)
      t.episodes.push_back(RandomEpisode(rng, 1 + static_cast<int>(rng() % 20), S, A));
    ds.tasks.push_back(std::move(t));
  }
  ds.tasks[1].prompts.push_back(RandomEpisode(rng, 7, S, A));
  ds.tasks[1].prompts.push_back(RandomEpisode(rng, 3, S, A));
  float* o = ds.tasks[0].episodes[0].obs.data();
  o[0] = -0.0f;
  o[1] = 1e-40f;  // denormal
  o[2] = FLT_MAX;
  o[3] = -FLT_MAX;
  return ds;
}

inline bool SameFloats(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

inline void ExpectSameEpisode(const Episode& a, const Episode& b) {
  EXPECT_EQ(a.length, b.length);
  EXPECT_TRUE(SameFloats(a.obs, b.obs));
  EXPECT_TRUE(SameFloats(a.actions, b.actions));
  EXPECT_TRUE(SameFloats(a.rewards, b.rewards));
  EXPECT_EQ(a.terminals, b.terminals);
  EXPECT_EQ(a.truncations, b.truncations);
  EXPECT_EQ(a.success, b.success);
}

// Bit-exact equality of every field.
inline void ExpectSameDataset(const Dataset& a, const Dataset& b) {
  EXPECT_EQ(a.family, b.family);
  EXPECT_EQ(a.obs_dim, b.obs_dim);
  EXPECT_EQ(a.act_dim, b.act_dim);
  EXPECT_EQ(a.collector, b.collector);
  EXPECT_EQ(a.quality, b.quality);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.horizon, b.horizon);
  EXPECT_EQ(a.return_scale, b.return_scale);
  EXPECT_EQ(a.target_return, b.target_return);
  EXPECT_EQ(a.format_version, b.format_version);
  ASSERT_EQ(a.tasks.size(), b.tasks.size());
  for (size_t t = 0; t < a.tasks.size(); ++t) {
    EXPECT_EQ(a.tasks[t].name, b.tasks[t].name);
    EXPECT_EQ(a.tasks[t].params, b.tasks[t].params);
    ASSERT_EQ(a.tasks[t].episodes.size(), b.tasks[t].episodes.size());
    ASSERT_EQ(a.tasks[t].prompts.size(), b.tasks[t].prompts.size());
    for (size_t i = 0; i < a.tasks[t].episodes.size(); ++i)
      ExpectSameEpisode(a.tasks[t].episodes[i], b.tasks[t].episodes[i]);
    for (size_t i = 0; i < a.tasks[t].prompts.size(); ++i)
      ExpectSameEpisode(a.tasks[t].prompts[i], b.tasks[t].prompts[i]);
  }
}

// Runs a shell command; returns its exit status (-1 if it did not exit normally).
inline int Run(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// A two-task dataset written by h5py itself, as a user's own writer would (string attributes, bool
// enums, a chunked gzip dataset, no checksum header); argv[1] is the output file.
inline constexpr char kH5pyWriteScript[] = R"PY(
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "w")
f.attrs.update(format="harmodt-dataset", format_version=1, family="mt-demo", obs_dim=3, act_dim=1,
               collector="h5py", quality="", seed=9, horizon=4, return_scale=1000.0, target_return=4500)
f.attrs["num_tasks"] = 2
for idx, name in enumerate(["push", "reach"]):
    g = f.create_group("tasks/" + name)
    g.attrs["name"] = name; g.attrs["index"] = 1 - idx; g.attrs["goal_x"] = 0.25 * idx
    e = g.create_group("episodes")
    n = 6
    e["observations"] = (np.arange(n * 3, dtype=np.float64).reshape(n, 3) / 4 + idx)
    e["actions"] = np.full((n, 1), -0.5, dtype=np.float32)
    e["rewards"] = np.arange(n, dtype=np.float32)
    e["terminals"] = np.array([0, 0, 1, 0, 0, 0], dtype=bool)
    e["truncations"] = np.array([0, 0, 0, 0, 0, 1], dtype=np.int64)
    e["success"] = np.array([0, 1, 1, 0, 0, 0], dtype=bool)
    e.create_dataset("episode_offsets", data=np.array([0, 3, 6]), compression="gzip")
)PY";

// Runs `script` with Debian's python3 (which has h5py and numpy) and extra arguments.
inline int RunPython(const TempDir& dir, const std::string& script, const std::string& args = "") {
  const std::string path = dir.File("script.py");
  std::ofstream(path) << script;
  return Run("/usr/bin/python3 " + path + " " + args);
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

inline void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// Expects `fn` to throw core::UsageError whose message contains every one of `parts`.
inline void ExpectUsageError(const std::function<void()>& fn, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "expected a UsageError";
  } catch (const core::UsageError& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

}  // namespace harmodt::data::testing
