// The subcommands of the harmodt CLI; each lives in its own file and adds itself to the app.
// A command's callback throws core::UsageError on bad input (exit code 2) and core::CommandFailed
// when work it started failed (exit code 1, or the code it carries).
#pragma once
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace harmodt::data {
struct Dataset;
}
namespace harmodt::infer {
struct PolicyFile;
}

namespace harmodt::cli {

// Ranges every numeric flag is checked against (exit 2 naming the flag): a thread count beyond a
// few hundred or a run beyond 1e12 steps is a typo, not a plan.
inline const CLI::Range kThreads(0, 1024);                           // 0 = all cores
inline const CLI::Range kCount(int64_t{1}, int64_t{1000000000000});  // steps, episodes, runs
inline const CLI::Range kCountOrZero(int64_t{0}, int64_t{1000000000000});
inline const CLI::Range kSeed(int64_t{0}, int64_t{4611686018427387903});

void AddTrainCommand(CLI::App& app);    // cmd_train.cc
void AddMasksCommand(CLI::App& app);    // cmd_masks.cc
void AddCollectCommand(CLI::App& app);  // cmd_collect.cc
void AddDataCommand(CLI::App& app);     // cmd_data.cc
void AddEnvsCommand(CLI::App& app);     // cmd_envs.cc
void AddEvalCommand(CLI::App& app);     // cmd_eval.cc
void AddReportCommand(CLI::App& app);   // cmd_report.cc
void AddSweepCommand(CLI::App& app);    // cmd_sweep.cc
void AddExportCommand(CLI::App& app);   // cmd_export.cc
void AddStudyCommand(CLI::App& app);    // cmd_study.cc
void AddProvenanceCommand(CLI::App& app);  // cmd_study.cc

// The checkpoint `which` ("final": DIR/checkpoint, "best": DIR/checkpoint.best) of run folder
// `dir`, for --checkpoint; UsageError when it is neither or the best one was never written.
std::string CheckpointPath(const std::string& dir, const std::string& which);

// A learned policy for rendering: an exported .hdtp file (its task must be `task` when given), or
// the policy of `task` of a run folder exported in memory (cmd_export.cc).
infer::PolicyFile LearnedPolicyFile(const std::string& policy, const std::string& task,
                                    const std::string& prompt_data = "");

// Renders one episode to o.out (.gif, .mp4 or .png) and prints its steps, return and success
// (cmd_envs.cc): with `learned` when set, else the learning-free `policy` (random, zero, expert).
struct RenderOptions {
  std::string out, frames_dir;
  uint64_t seed = 0;
  int width = 480, height = 320, steps = 0;
  bool quiet = false;  // no progress bar
  bool print = true;   // the summary line on stdout
};
struct Rendered {
  int steps = 0;
  double ret = 0;
  bool success = false;
};
Rendered RenderEpisode(const std::string& family, int task, const std::string& policy,
                       const infer::PolicyFile* learned, const RenderOptions& o);

// Warns on stderr when actions of `ds` (read from `file`) lie outside its family's action space
// (nothing when the family is not one of harmodt's). Used by `data stats` and `train` (cmd_data.cc).
void WarnActionsOutsideSpace(const std::string& file, const data::Dataset& ds);
}  // namespace harmodt::cli
