// MjEnv base mechanics on an inline model: a full constraint buffer ends the episode with a
// warning instead of going on with dropped constraints.
#include "harmodt/envs/mujoco/mj_env.h"

#include <gtest/gtest.h>

namespace harmodt::envs::mujoco {
namespace {

// A box dropped onto a plane; `njmax` constraint rows.
class DropEnv : public MjEnv {
 public:
  explicit DropEnv(int njmax) : MjEnv(Config(njmax)) {}

 private:
  static MjEnvConfig Config(int njmax) {
    MjEnvConfig c;
    c.xml = "<mujoco><size njmax=\"" + std::to_string(njmax) +
            "\" nconmax=\"20\"/><worldbody><geom type=\"plane\" size=\"1 1 .1\"/>"
            "<body pos=\"0 0 .05\"><freejoint/><geom type=\"box\" size=\".1 .1 .1\"/></body></worldbody>"
            "<actuator/></mujoco>";
    c.obs_dim = 1;
    c.action_space.dim = 1;
    c.action_space.low = {-1};
    c.action_space.high = {1};
    return c;
  }
  void ResetModel() override {}
  void Observe(float* obs) const override { obs[0] = static_cast<float>(data()->qpos[2]); }
  void ComputeReward(const float*, StepResult* out) override { out->reward = 0; }
};

TEST(MjEnv, FullConstraintBufferEndsEpisodeWithWarning) {
  DropEnv small(2);  // the resting box needs 4 contacts x 4 pyramid rows
  small.Reset(0);
  StepResult r;
  for (int t = 0; t < 20 && !r.terminated; ++t) r = small.Step({0.0f});
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.warning, "contact or constraint buffer full (raise nconmax/njmax in the model)");

  DropEnv roomy(200);  // the same scene with room: no warning
  roomy.Reset(0);
  for (int t = 0; t < 20; ++t) {
    r = roomy.Step({0.0f});
    ASSERT_FALSE(r.terminated);
    EXPECT_EQ(r.info.warning, "");
  }
  EXPECT_GT(roomy.data()->maxuse_efc, 2);
}

}  // namespace
}  // namespace harmodt::envs::mujoco
