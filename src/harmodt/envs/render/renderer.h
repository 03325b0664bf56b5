// Headless rendering of MuJoCo envs: an EGL surfaceless (Mesa) OpenGL context + MuJoCo's mjr
// renderer into an offscreen buffer, PNG frames (libpng) and GIF/MP4 (the Debian ffmpeg tool).
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "harmodt/envs/env.h"
#include "harmodt/envs/mujoco/mj_env.h"

namespace harmodt::envs::render {

struct RenderConfig {
  int width = 480;   // pixels
  int height = 320;  // pixels
  // "auto": "follow" for manipulation scenes (a body named "hand"), else the model camera "track".
  // "follow": a free camera looking at the midpoint of the hand and the task's moving objects
  // (bodies with joints, other than the gripper), from the front left and closer the nearer they
  // are, so the gripper and a small object stay in view. Any other name: that model camera; a free
  // camera on the model centre if absent.
  std::string camera = "auto";
};

// An RGB frame, rows top to bottom: pixels [height, width, 3].
struct Frame {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
};

class Renderer {
 public:
  // Creates the GL context and the MuJoCo scene for model `m` (copied). Throws std::runtime_error
  // with a hint when no EGL display can be opened.
  Renderer(const mjModel* m, RenderConfig config);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders the state in `d` (a data of the model given at construction).
  Frame Render(const mjData* d);

 private:
  struct Impl;
  Impl* impl_;
};

// Writes `frame` as an 8-bit RGB PNG. Throws std::runtime_error naming the path.
void WritePng(const std::string& path, const Frame& frame);
// Encodes `frames` at `fps` with ffmpeg; the container follows the extension (.gif or .mp4).
void EncodeVideo(const std::string& path, const std::vector<Frame>& frames, double fps);

// One rendered episode: the reset frame and one frame per step.
struct Recording {
  std::vector<Frame> frames;
  double ret = 0;        // episode return
  bool success = false;  // info.success at any step
  int steps = 0;
};

// Rolls out one episode of `env` (task already set) with `policy` from `seed`, rendering the
// reset state and every step, for at most `max_steps` steps (0: the episode's horizon).
// `on_step(t, r)` after step t with its result, when set (progress; a learned policy's reward).
Recording RecordEpisode(mujoco::MjEnv& env, Policy& policy, uint64_t seed, const RenderConfig& config,
                        int max_steps = 0, const std::function<void(int, const StepResult&)>& on_step = {});

}  // namespace harmodt::envs::render
