// ManipEnv: one manipulation task on the shared MuJoCo base (mujoco::MjEnv): mocap hand control
// (1 cm per unit action, clipped to the hand box), two-finger gripper, the 39-float observation
// (facts sheet layout) and the task's reward/success. Also: the scene loader (MJCF pieces).
#pragma once
#include <array>
#include <memory>
#include <string>

#include "harmodt/envs/manipulation/task.h"
#include "harmodt/envs/mujoco/mj_env.h"

namespace harmodt::envs::manip {

// The MJCF text of scene asset `rel` with every <include file="..."/> replaced by the children of
// the included asset's <mujoco> element (recursively); cached per asset.
const std::string& ComposeScene(const std::string& rel);

class ManipEnv : public mujoco::MjEnv {
 public:
  // `task_index` is the index of this task in its family (what Task()/SetTask() report).
  ManipEnv(std::unique_ptr<manip::Task> task, int task_index);

  // One scene per task: SetTask accepts only this env's own index (throws std::logic_error).
  void SetTask(int task) override;
  const manip::Task& task() const { return *task_; }
  // Reward/success of the current state (tests: call mj_forward after editing the state).
  TaskEval EvaluateNow() const;
  // The observation of the current state (the previous frame is the last step's).
  std::array<float, kObsDim> ObserveNow() const;
  Vec3 MocapPos() const { return Vec3::From(data()->mocap_pos); }

 protected:
  void ResetModel() override;
  void BeforeStep() override;
  void ApplyAction(const float* action) override;
  void Observe(float* obs) const override;
  void ComputeReward(const float* action, StepResult* out) override;

 private:
  SimView View() const { return {model(), data(), tcp_site_}; }
  void CurrentFrame(float* frame) const;  // [18]: tcp, gripper, two object slots

  std::unique_ptr<manip::Task> task_;
  HandBox box_;
  int hand_joint_, r_close_, l_close_, r_site_, l_site_, tcp_site_, goal_site_;
  std::array<float, kFrame> prev_{};  // [18] frame before the current step
};

}  // namespace harmodt::envs::manip
