// The subcommands of the harmodt CLI; each lives in its own file and adds itself to the app.
// A command's callback throws core::UsageError on bad input (exit code 2) and core::CommandFailed
// when work it started failed (exit code 1, or the code it carries).
#pragma once
#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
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
// A whole number in [lo, hi]: "--steps: 'abc' is not a whole number", "--steps: 0 is outside 1 to
// 1000000000000" (CLI11's Range would call both "not in range").
inline CLI::Validator WholeNumber(int64_t lo, int64_t hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        errno = 0;
        char* end = nullptr;
        const long long v = std::strtoll(s.c_str(), &end, 10);
        if (s.empty() || end == s.c_str() || *end != '\0' || errno == ERANGE)
          return "'" + s + "' is not a whole number";
        if (v < lo || v > hi)
          return std::to_string(v) + " is outside " + std::to_string(lo) + " to " + std::to_string(hi);
        return std::string();
      },
      "INT in [" + std::to_string(lo) + " - " + std::to_string(hi) + "]");
}
inline const CLI::Validator kThreads = WholeNumber(0, 1024);         // 0 = all cores
inline const CLI::Validator kCount = WholeNumber(1, 1000000000000);  // steps, episodes, runs
inline const CLI::Validator kCountOrZero = WholeNumber(0, 1000000000000);
inline const CLI::Validator kSeed = WholeNumber(0, 4611686018427387903);

void AddTrainCommand(CLI::App& app);       // cmd_train.cc
void AddMasksCommand(CLI::App& app);       // cmd_masks.cc
void AddCollectCommand(CLI::App& app);     // cmd_collect.cc
void AddDataCommand(CLI::App& app);        // cmd_data.cc
void AddEnvsCommand(CLI::App& app);        // cmd_envs.cc
void AddEvalCommand(CLI::App& app);        // cmd_eval.cc
void AddReportCommand(CLI::App& app);      // cmd_report.cc
void AddSweepCommand(CLI::App& app);       // cmd_sweep.cc
void AddExportCommand(CLI::App& app);      // cmd_export.cc
void AddStudyCommand(CLI::App& app);       // cmd_study.cc
void AddProvenanceCommand(CLI::App& app);  // cmd_study.cc

// The checkpoint `which` ("final": DIR/checkpoint, "best": DIR/checkpoint.best) of run folder
// `dir`, for --checkpoint; UsageError when it is neither or the best one was never written.
std::string CheckpointPath(const std::string& dir, const std::string& which);

// A learned policy for rendering: an exported .hdtp file (its task must be `task` when given), or
// the policy of `task` of a run folder exported in memory (cmd_export.cc).
infer::PolicyFile LearnedPolicyFile(const std::string& policy, const std::string& task,
                                    const std::string& prompt_data = "");

// Warns on stderr when actions of `ds` (read from `file`) lie outside its family's action space
// (nothing when the family is not one of harmodt's). Used by `data stats` and `train` (cmd_data.cc).
void WarnActionsOutsideSpace(const std::string& file, const data::Dataset& ds);
}  // namespace harmodt::cli
