// `harmodt envs list/check/render` end to end: JSON output, exit code 2 on bad flags or names.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace {

// The harmodt binary: $HARMODT_BIN (set by ctest), else next to this test program.
std::string Binary() {
  if (const char* b = std::getenv("HARMODT_BIN")) return b;
  return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / "harmodt").string();
}

struct Result {
  int rc;
  std::string out;
};

Result RunCli(const std::string& args) {
  std::string cmd = Binary() + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  Result r{-1, ""};
  if (p == nullptr) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(EnvsCli, ListJson) {
  ASSERT_TRUE(std::filesystem::exists(Binary())) << Binary();
  Result r = RunCli("envs list --json");
  ASSERT_EQ(r.rc, 0);
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["cheetah-vel"]["num_tasks"], 40);
  EXPECT_EQ(j["ant-dir"]["obs_dim"], 27);
  EXPECT_EQ(j["ant-dir"]["test_tasks"], nlohmann::json({6, 17, 23, 30, 41}));
  EXPECT_EQ(j["cheetah-dir"]["tasks"][1]["name"], "backward");
}

TEST(EnvsCli, CheckJsonIsKeyedByTask) {
  Result r = RunCli("envs check --env cheetah-dir --policy zero --episodes 2 --threads 2 --json");
  ASSERT_EQ(r.rc, 0) << r.out;
  auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("forward") && j.contains("backward"));
  EXPECT_EQ(j["forward"]["episodes"], 2);
  EXPECT_DOUBLE_EQ(j["forward"]["mean_length"].get<double>(), 200.0);
  EXPECT_TRUE(j["forward"]["success_rate"].is_null()) << "locomotion has no success metric";
  EXPECT_GT(j["forward"]["steps_per_s"].get<double>(), 0.0);
  // A single task by name; the same seed gives the same numbers.
  Result one = RunCli("envs check --env cheetah-dir/forward --policy zero --episodes 2 --json");
  ASSERT_EQ(one.rc, 0);
  auto k = nlohmann::json::parse(one.out);
  EXPECT_EQ(k.size(), 1u);
  EXPECT_EQ(k["forward"]["mean_return"], j["forward"]["mean_return"]);
}

TEST(EnvsCli, BadInputExitsWithTwo) {
  EXPECT_EQ(RunCli("envs check --env no-such-env --episodes 1").rc, 2);
  EXPECT_EQ(RunCli("envs check --env cheetah-vel/vel-99 --episodes 1").rc, 2);
  EXPECT_EQ(RunCli("envs check --env cheetah-dir --policy nonsense --episodes 1").rc, 2);
  EXPECT_EQ(RunCli("envs check --env cheetah-dir --episodes 0").rc, 2);
  EXPECT_EQ(RunCli("envs check --env cheetah-dir --threads -1 --episodes 1").rc, 2);
  EXPECT_EQ(RunCli("envs check --env cheetah-dir --threads 5000 --episodes 1").rc, 2);
  EXPECT_EQ(RunCli("envs check --env ant-dir --policy expert --episodes 1").rc, 2) << "ant-dir has no expert";
  EXPECT_EQ(RunCli("envs check --episodes 1").rc, 2) << "--env is required";
  EXPECT_EQ(RunCli("envs check --env cheetah-dir --bogus-flag").rc, 2);
  EXPECT_EQ(RunCli("envs render --env cheetah-vel --policy zero --out x.gif").rc, 2) << "--task missing";
  EXPECT_EQ(RunCli("envs render --env cheetah-vel --task 3 --out x.avi").rc, 2);
}

TEST(EnvsCli, RenderWritesPngAndSaysStepsReturnAndSuccess) {
  const auto out =
      std::filesystem::temp_directory_path() / ("harmodt_cli_render_" + std::to_string(getpid()) + ".png");
  std::filesystem::remove(out);
  Result r =
      RunCli("envs render --env cheetah-vel --task 3 --policy zero --width 64 --height 48 --steps 7 --out " +
             out.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_GT(std::filesystem::file_size(out), 100u);
  EXPECT_NE(r.out.find("cheetah-vel/vel-03: 7 steps, return "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("success"), std::string::npos) << "cheetah-vel has no success metric: " << r.out;
  r = RunCli(
      "envs render --env mt10 --task reach --policy zero --width 32 --height 32 --steps 2 --quiet --out " +
      out.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find(": 2 steps, return "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", no success"), std::string::npos) << r.out;
  EXPECT_EQ(RunCli("envs render --env mt10 --task reach --steps -1 --out " + out.string()).rc, 2);
  std::filesystem::remove(out);
}

}  // namespace
