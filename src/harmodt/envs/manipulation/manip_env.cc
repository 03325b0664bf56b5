// ManipEnv implementation: scene composition, reset (hand placement, task placement, settling),
// mocap/gripper action, observation and reward.
#include "harmodt/envs/manipulation/manip_env.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <mutex>
#include <regex>
#include <stdexcept>

#include "harmodt/core/assets.h"

namespace harmodt::envs::manip {
namespace {

constexpr double kActionScale = 0.01;  // metres of mocap motion per unit action
constexpr int kSettleSteps = 50;       // physics steps with the gripper open after placement

// Children of the root <mujoco ...> element of `xml`.
std::string MujocoChildren(const std::string& xml, const std::string& rel) {
  size_t open = xml.find("<mujoco");
  size_t start = open == std::string::npos ? open : xml.find('>', open);
  size_t end = xml.rfind("</mujoco>");
  if (start == std::string::npos || end == std::string::npos || end < start) {
    throw std::runtime_error("scene piece " + rel + " has no <mujoco> root element");
  }
  return xml.substr(start + 1, end - start - 1);
}

std::string Expand(const std::string& xml, int depth) {
  if (depth > 8) throw std::runtime_error("scene includes nest deeper than 8 levels");
  static const std::regex kInclude(R"re(<include\s+file="([^"]+)"\s*/>)re");
  std::string out;
  auto begin = std::sregex_iterator(xml.begin(), xml.end(), kInclude);
  size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    out.append(xml, last, it->position() - last);
    std::string rel = (*it)[1];
    out += Expand(MujocoChildren(core::ReadAsset(rel), rel), depth + 1);
    last = it->position() + it->length();
  }
  out.append(xml, last, std::string::npos);
  return out;
}

}  // namespace

const std::string& ComposeScene(const std::string& rel) {
  static std::mutex mu;
  static std::map<std::string, std::string> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(rel);
  if (it == cache.end()) it = cache.emplace(rel, Expand(core::ReadAsset(rel), 0)).first;
  return it->second;
}

int BodyId(const mjModel* m, const char* name) {
  int id = mj_name2id(m, mjOBJ_BODY, name);
  if (id < 0) throw std::runtime_error(std::string("manipulation scene has no body '") + name + "'");
  return id;
}
int SiteId(const mjModel* m, const char* name) {
  int id = mj_name2id(m, mjOBJ_SITE, name);
  if (id < 0) throw std::runtime_error(std::string("manipulation scene has no site '") + name + "'");
  return id;
}
int JointId(const mjModel* m, const char* name) {
  int id = mj_name2id(m, mjOBJ_JOINT, name);
  if (id < 0) throw std::runtime_error(std::string("manipulation scene has no joint '") + name + "'");
  return id;
}
int GeomId(const mjModel* m, const char* name) {
  int id = mj_name2id(m, mjOBJ_GEOM, name);
  if (id < 0) throw std::runtime_error(std::string("manipulation scene has no geom '") + name + "'");
  return id;
}

void WriteBodySlot(const SimView& s, int body, float* slot) {
  for (int i = 0; i < 3; ++i) slot[i] = static_cast<float>(s.d->xpos[3 * body + i]);
  for (int i = 0; i < 4; ++i) slot[3 + i] = static_cast<float>(s.d->xquat[4 * body + i]);
}

void WriteSiteSlot(const SimView& s, int site, float* slot) {
  int body = s.m->site_bodyid[site];
  for (int i = 0; i < 3; ++i) slot[i] = static_cast<float>(s.d->site_xpos[3 * site + i]);
  for (int i = 0; i < 4; ++i) slot[3 + i] = static_cast<float>(s.d->xquat[4 * body + i]);
}

void SetFreeJoint(const mjModel* m, mjData* d, int joint, const Vec3& pos) {
  mjtNum* q = d->qpos + m->jnt_qposadr[joint];
  pos.CopyTo(q);
  q[3] = 1, q[4] = q[5] = q[6] = 0;
  std::fill_n(d->qvel + m->jnt_dofadr[joint], 6, 0.0);
}

void SetJoint(const mjModel* m, mjData* d, int joint, double q) {
  d->qpos[m->jnt_qposadr[joint]] = q;
  d->qvel[m->jnt_dofadr[joint]] = 0;
}

namespace {
mujoco::MjEnvConfig MakeConfig(const Task& task) {
  mujoco::MjEnvConfig c;
  c.xml = ComposeScene(task.Scene());
  c.frame_skip = 5;
  c.max_episode_steps = kHorizon;
  c.obs_dim = kObsDim;
  c.action_space.dim = kActDim;
  c.action_space.low.assign(kActDim, -1.0f);
  c.action_space.high.assign(kActDim, 1.0f);
  return c;
}
}  // namespace

ManipEnv::ManipEnv(std::unique_ptr<manip::Task> task, int task_index)
    : MjEnv(MakeConfig(*task)), task_(std::move(task)), box_(task_->Box()) {
  MjEnv::SetTask(task_index);
  mjModel* mm = m();
  hand_joint_ = JointId(mm, "hand_root");
  r_close_ = mj_name2id(mm, mjOBJ_ACTUATOR, "r_close");
  l_close_ = mj_name2id(mm, mjOBJ_ACTUATOR, "l_close");
  r_site_ = SiteId(mm, "rightEndEffector");
  l_site_ = SiteId(mm, "leftEndEffector");
  tcp_site_ = SiteId(mm, "tcp");
  goal_site_ = SiteId(mm, "goal");
  // Weld data (MuJoCo 2.2.2, 11 slots): anchor 3 | relpos 3 | relquat 4 | torquescale 1. Set
  // explicitly so the hand origin coincides with the mocap (no compiler-filled qpos0 offset).
  int weld = mj_name2id(mm, mjOBJ_EQUALITY, "hand_weld");
  if (weld < 0 || r_close_ < 0 || l_close_ < 0)
    throw std::runtime_error("scene lacks the hand weld/actuators");
  const mjtNum weld_data[mjNEQDATA] = {0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1};
  std::copy_n(weld_data, mjNEQDATA, mm->eq_data + mjNEQDATA * weld);
  task_->Bind(mm);
}

void ManipEnv::SetTask(int task) {
  if (task != Task()) throw std::logic_error("ManipEnv: each manipulation env holds one task's scene");
}

void ManipEnv::ResetModel() {
  mjModel* mm = m();
  mjData* dd = d();
  Vec3 hand = task_->HandInit();
  SetFreeJoint(mm, dd, hand_joint_, hand);
  hand.CopyTo(dd->mocap_pos);
  dd->mocap_quat[0] = 1, dd->mocap_quat[1] = dd->mocap_quat[2] = dd->mocap_quat[3] = 0;
  task_->Place(mm, dd, rng());
  task_->Goal().CopyTo(mm->site_pos + 3 * goal_site_);
  dd->ctrl[r_close_] = -1.0, dd->ctrl[l_close_] = 1.0;  // open
  mj_forward(mm, dd);
  for (int k = 0; k < kSettleSteps; ++k) mj_step(mm, dd);
  mj_forward(mm, dd);
  task_->Begin(View());
  CurrentFrame(prev_.data());
}

void ManipEnv::BeforeStep() { CurrentFrame(prev_.data()); }

void ManipEnv::ApplyAction(const float* a) {
  mjData* dd = d();
  const double lo[3] = {box_.lo.x, box_.lo.y, box_.lo.z}, hi[3] = {box_.hi.x, box_.hi.y, box_.hi.z};
  for (int i = 0; i < 3; ++i) {
    dd->mocap_pos[i] = std::clamp(dd->mocap_pos[i] + kActionScale * a[i], lo[i], hi[i]);
  }
  dd->ctrl[r_close_] = a[3];
  dd->ctrl[l_close_] = -a[3];
}

void ManipEnv::CurrentFrame(float* f) const {
  const mjData* dd = data();
  for (int i = 0; i < 3; ++i) f[kHand + i] = static_cast<float>(dd->site_xpos[3 * tcp_site_ + i]);
  double gap = Dist(Vec3::From(dd->site_xpos + 3 * r_site_), Vec3::From(dd->site_xpos + 3 * l_site_));
  f[kGrip] = static_cast<float>(std::clamp(gap / 0.1, 0.0, 1.0));
  std::fill(f + kObj1, f + kFrame, 0.0f);
  task_->Objects(View(), f + kObj1);
}

void ManipEnv::Observe(float* obs) const {
  CurrentFrame(obs);
  std::copy(prev_.begin(), prev_.end(), obs + kFrame);
  Vec3 g = task_->Goal();
  obs[kGoal] = static_cast<float>(g.x), obs[kGoal + 1] = static_cast<float>(g.y);
  obs[kGoal + 2] = static_cast<float>(g.z);
}

std::array<float, kObsDim> ManipEnv::ObserveNow() const {
  std::array<float, kObsDim> o{};
  Observe(o.data());
  return o;
}

TaskEval ManipEnv::EvaluateNow() const {
  float frame[kFrame];
  CurrentFrame(frame);
  return task_->Evaluate(View(), frame);
}

void ManipEnv::ComputeReward(const float* action, StepResult* out) {
  TaskEval e = EvaluateNow();
  out->reward = e.reward;
  out->info.success = e.success;
  auto& t = out->info.terms;
  t["success"] = e.success ? 1.0 : 0.0;
  t["near_object"] = e.near_object;
  t["grasp_success"] = e.grasp_success;
  t["obj_to_target"] = e.obj_to_target;
}

}  // namespace harmodt::envs::manip
