#include "harmodt/eval/render.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>

#include "harmodt/core/error.h"
#include "harmodt/core/progress.h"
#include "harmodt/envs/env.h"
#include "harmodt/envs/mujoco/mj_env.h"
#include "harmodt/envs/policies.h"
#include "harmodt/envs/render/renderer.h"
#include "harmodt/infer/policy.h"

namespace harmodt::eval {
namespace {

using envs::Family;

// A learned policy (an exported .hdtp, or a run's policy exported in memory) as an envs::Policy:
// it keeps the reward of its previous action for the return-to-go (RecordEpisode's on_step).
class LearnedPolicy : public envs::Policy {
 public:
  explicit LearnedPolicy(infer::PolicyFile f) : p_(std::move(f)) {}
  void Reset(uint64_t) override { p_.Reset(1), reward_ = 0; }
  std::vector<float> Act(const std::vector<float>& obs) override {
    std::vector<float> a(p_.act_dim());
    p_.Act(obs.data(), &reward_, a.data());
    return a;
  }
  void SetReward(double r) { reward_ = r; }

 private:
  infer::Policy p_;
  double reward_ = 0;
};

}  // namespace

Rendered RenderEpisode(const std::string& family, int task, const std::string& policy,
                       const infer::PolicyFile* learned, const RenderOptions& o) {
  const Family& f = envs::FindFamily(family);
  std::string ext = std::filesystem::path(o.out).extension().string();
  HARMODT_REQUIRE(ext == ".gif" || ext == ".mp4" || ext == ".png",
                  "--out: expected a .gif, .mp4 or .png file (got '{}')", o.out);
  HARMODT_REQUIRE(o.width >= 16 && o.height >= 16 && o.width <= 4096 && o.height <= 4096,
                  "--width/--height must be in [16, 4096]");
  std::unique_ptr<envs::Env> env = f.make(task);
  auto* mj = dynamic_cast<envs::mujoco::MjEnv*>(env.get());
  HARMODT_REQUIRE(mj != nullptr, "--env: '{}' is not a MuJoCo environment and cannot be rendered", f.name);
  std::unique_ptr<envs::Policy> pol;
  LearnedPolicy* lp = nullptr;
  if (learned) {
    auto p = std::make_unique<LearnedPolicy>(*learned);
    lp = p.get();
    pol = std::move(p);
  } else {
    pol = envs::MakePolicy(f, task, policy, env->ActionSpace());
  }
  envs::render::RenderConfig rc;
  rc.width = o.width;
  rc.height = o.height;
  const int horizon = o.steps > 0 ? std::min(o.steps, env->MaxEpisodeSteps()) : env->MaxEpisodeSteps();
  std::optional<core::Progress> bar;  // rendering is about 10 ms a frame: a 500-step episode takes seconds
  if (!o.quiet) bar.emplace("render " + f.tasks[task].name, horizon);
  double ret = 0;
  const auto rec =
      envs::render::RecordEpisode(*mj, *pol, o.seed, rc, o.steps, [&](int t, const envs::StepResult& r) {
        if (lp) lp->SetReward(r.reward);
        ret += r.reward;
        if (bar) bar->Update(t + 1, fmt::format("return {:.1f}{}", ret, r.info.success ? ", success" : ""));
      });
  if (bar) bar->Finish();
  const auto& frames = rec.frames;
  if (!o.frames_dir.empty()) {
    std::filesystem::create_directories(o.frames_dir);
    for (size_t i = 0; i < frames.size(); ++i) {
      envs::render::WritePng(fmt::format("{}/frame_{:04d}.png", o.frames_dir, i), frames[i]);
    }
  }
  if (ext == ".png") {
    envs::render::WritePng(o.out, frames.back());
  } else {
    if (!o.quiet) fmt::print(stderr, "encoding {} frames into {}\n", frames.size(), o.out);
    envs::render::EncodeVideo(o.out, frames, 1.0 / mj->control_dt());
  }
  const std::string name = f.tasks.size() == 1 ? f.name : f.name + "/" + f.tasks[task].name;  // mt50/reach
  if (o.print)
    fmt::print("{}: {} steps, return {:.2f}{} -> {}\n", name, rec.steps, rec.ret,
               f.eval.has_success ? (rec.success ? ", success" : ", no success") : "", o.out);
  return {rec.steps, rec.ret, rec.success};
}

}  // namespace harmodt::eval
