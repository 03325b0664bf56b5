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

// Warns on stderr when actions of `ds` (read from `file`) lie outside its family's action space
// (nothing when the family is not one of harmodt's). Used by `data stats` and `train` (cmd_data.cc).
void WarnActionsOutsideSpace(const std::string& file, const data::Dataset& ds);
}  // namespace harmodt::cli
