// One episode of a MuJoCo environment task rendered to a GIF, MP4 or PNG, acted by a learned
// policy (an exported .hdtp file, or a run's policy exported in memory, acting through harmodt_infer)
// or by a learning-free one (random, zero, expert). `harmodt envs render` and `harmodt eval
// --render-dir` use it.
#pragma once
#include <cstdint>
#include <string>

#include "harmodt/infer/policy_file.h"

namespace harmodt::eval {

struct RenderOptions {
  std::string out;         // .gif or .mp4 (through ffmpeg), or .png (the last frame)
  std::string frames_dir;  // when set, also every frame as DIR/frame_NNNN.png
  uint64_t seed = 0;       // the episode seed
  int width = 480, height = 320;
  int steps = 0;       // at most this many steps; 0 = the whole episode
  bool quiet = false;  // no progress bar
  bool print = true;   // the summary line on stdout
};

struct Rendered {
  int steps = 0;
  double ret = 0;
  bool success = false;
};

// Renders one episode of task `task` of `family` to o.out and, with o.print, prints its steps,
// return and success. Acts with `learned` when set, else with the learning-free `policy`. A bad
// output name or size, or a family that is not a MuJoCo one, is a UsageError naming the flag
// (--out, --width/--height, --env).
Rendered RenderEpisode(const std::string& family, int task, const std::string& policy,
                       const infer::PolicyFile* learned, const RenderOptions& o);

}  // namespace harmodt::eval
