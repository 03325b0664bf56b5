// The manipulation task interface: a task = a scene + a random-vector sampler + reward + success
// + a scripted expert. ManipEnv (manip_env.h) owns the simulation and calls these hooks.
#pragma once
#include <mujoco/mujoco.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>

#include "harmodt/envs/mujoco/mj_env.h"

namespace harmodt::envs::manip {

// Observation layout (39 floats), as in the facts sheet.
constexpr int kObsDim = 39;
constexpr int kActDim = 4;
constexpr int kHand = 0;    // [0:3] tcp position
constexpr int kGrip = 3;    // [3] finger distance / 0.1, clipped to [0, 1]
constexpr int kObj1 = 4;    // [4:7] object 1 position, [7:11] its quaternion
constexpr int kObj2 = 11;   // [11:14] object 2 position, [14:18] its quaternion
constexpr int kFrame = 18;  // size of one frame; [18:36] is the previous frame
constexpr int kGoal = 36;   // [36:39] goal position
constexpr int kHorizon = 500;

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3() = default;
  Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
  static Vec3 From(const mjtNum* p) { return {p[0], p[1], p[2]}; }
  static Vec3 From(const float* p) { return {p[0], p[1], p[2]}; }
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  double Norm() const { return std::sqrt(x * x + y * y + z * z); }
  double NormXY() const { return std::sqrt(x * x + y * y); }
  void CopyTo(mjtNum* p) const { p[0] = x, p[1] = y, p[2] = z; }
};
inline double Dist(const Vec3& a, const Vec3& b) { return (a - b).Norm(); }
inline double DistXY(const Vec3& a, const Vec3& b) { return (a - b).NormXY(); }

// Draws a point uniformly from the box [lo, hi] (x, then y, then z).
inline Vec3 UniformBox(mujoco::EnvRng& rng, const Vec3& lo, const Vec3& hi) {
  double x = rng.Uniform(lo.x, hi.x), y = rng.Uniform(lo.y, hi.y);
  return {x, y, rng.Uniform(lo.z, hi.z)};
}

// Reward and success of one step (info terms of the facts sheet).
struct TaskEval {
  double reward = 0;
  bool success = false;
  double near_object = 0;    // tcp within a few cm of the object / handle
  double grasp_success = 0;  // object held (or handle engaged)
  double obj_to_target = 0;  // the distance the success threshold is applied to
};

// Read-only view of the simulation passed to task hooks.
struct SimView {
  const mjModel* m;
  const mjData* d;
  int tcp;  // site id of the tcp
  Vec3 Site(int id) const { return Vec3::From(d->site_xpos + 3 * id); }
  Vec3 Body(int id) const { return Vec3::From(d->xpos + 3 * id); }
  Vec3 Tcp() const { return Site(tcp); }  // end-effector centre between the pads
  double Qpos(int joint) const { return d->qpos[m->jnt_qposadr[joint]]; }
};

// Hand-target box of the mocap (facts: typically (-0.5, 0.40, 0.05) .. (0.5, 1.0, 0.5)).
struct HandBox {
  Vec3 lo{-0.5, 0.40, 0.05}, hi{0.5, 1.0, 0.5};
};

class Task {
 public:
  virtual ~Task() = default;
  // Asset path of the scene MJCF (under assets/).
  virtual std::string Scene() const = 0;
  // Initial mocap (hand) position.
  virtual Vec3 HandInit() const { return {0, 0.6, 0.2}; }
  virtual HandBox Box() const { return {}; }
  // Looks up body/site/joint ids once the model is compiled (throws when one is missing); may
  // adjust the env's own model copy (e.g. a joint spring).
  virtual void Bind(mjModel* m) = 0;
  // Draws this episode's random vector and places fixtures (model body_pos) and objects (qpos).
  virtual void Place(mjModel* m, mjData* d, mujoco::EnvRng& rng) = 0;
  // Called after settling: records initial distances used as reward margins.
  virtual void Begin(const SimView& s) {}
  // Fills the two object slots, 14 floats: pos1, quat1, pos2, quat2 (unused slot = zeros).
  virtual void Objects(const SimView& s, float* slots) const = 0;
  // Goal position visible at obs[36:39].
  Vec3 Goal() const { return goal_; }
  // Reward/success of the state; `frame` [18] is the current observation frame (tcp, gripper,
  // object slots).
  virtual TaskEval Evaluate(const SimView& s, const float* frame) const = 0;
  // Scripted expert: a stateless function of the observation, returns 4 actions in [-1, 1].
  virtual std::array<float, 4> Expert(const float* obs) const = 0;

 protected:
  Vec3 goal_;
};

// Ids of named things, throwing std::runtime_error naming the scene object when absent.
int BodyId(const mjModel* m, const char* name);
int SiteId(const mjModel* m, const char* name);
int JointId(const mjModel* m, const char* name);
int GeomId(const mjModel* m, const char* name);
// Writes a body's world pos + quat into a 7-float obs slot.
void WriteBodySlot(const SimView& s, int body, float* slot);
// Writes a site's position and its body's quaternion into a 7-float obs slot.
void WriteSiteSlot(const SimView& s, int site, float* slot);
// Sets the qpos of a free joint (pos, quat = identity) and zeroes its velocity.
void SetFreeJoint(const mjModel* m, mjData* d, int joint, const Vec3& pos);
void SetJoint(const mjModel* m, mjData* d, int joint, double q);

}  // namespace harmodt::envs::manip
