// Headless rendering: a non-blank frame of each model, PNG and GIF files with valid headers.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "harmodt/envs/env.h"
#include "harmodt/envs/mujoco/mj_env.h"
#include "harmodt/envs/render/renderer.h"

namespace harmodt::envs::render {
namespace {

std::string Head(const std::string& path, size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string s(n, '\0');
  in.read(s.data(), n);
  return s;
}

TEST(Render, FramesShowTheModelAndFilesAreValid) {
  auto tmp = std::filesystem::temp_directory_path() / "harmodt_render_test";
  std::filesystem::create_directories(tmp);
  for (const char* name : {"cheetah-vel", "ant-dir"}) {
    auto env = FindFamily(name).make(0);
    auto* mj = dynamic_cast<mujoco::MjEnv*>(env.get());
    ASSERT_NE(mj, nullptr);
    env->Reset(0);
    Renderer renderer(mj->model(), {/*width=*/96, /*height=*/64});
    Frame a = renderer.Render(mj->data());
    ASSERT_EQ(a.rgb.size(), size_t(96 * 64 * 3));
    // Not blank: many distinct pixel values (robot, floor checker, sky).
    std::set<int> values(a.rgb.begin(), a.rgb.end());
    EXPECT_GT(values.size(), 20u) << name;
    for (int t = 0; t < 5; ++t) env->Step(std::vector<float>(env->ActionSpace().dim, 1.0f));
    Frame b = renderer.Render(mj->data());
    EXPECT_NE(a.rgb, b.rgb) << name << ": the robot moved";
    std::string png = (tmp / (std::string(name) + ".png")).string();
    WritePng(png, a);
    EXPECT_EQ(Head(png, 8), "\x89PNG\r\n\x1a\n");
    std::string gif = (tmp / (std::string(name) + ".gif")).string();
    EncodeVideo(gif, {a, b, a}, 20.0);
    EXPECT_EQ(Head(gif, 6), "GIF89a");
  }
  std::filesystem::remove_all(tmp);
}

}  // namespace
}  // namespace harmodt::envs::render
