// The subcommands of the harmodt CLI; each lives in its own file and adds itself to the app.
// A command's callback throws core::UsageError on bad input (exit code 2) and core::CommandFailed
// when work it started failed (exit code 1, or the code it carries).
#pragma once
#include <CLI/CLI.hpp>

namespace harmodt::cli {

void AddTrainCommand(CLI::App& app);    // cmd_train.cc
void AddMasksCommand(CLI::App& app);    // cmd_masks.cc
void AddCollectCommand(CLI::App& app);  // cmd_collect.cc
void AddDataCommand(CLI::App& app);     // cmd_data.cc
void AddEnvsCommand(CLI::App& app);     // cmd_envs.cc
void AddEvalCommand(CLI::App& app);     // cmd_eval.cc
void AddReportCommand(CLI::App& app);   // cmd_report.cc
void AddSweepCommand(CLI::App& app);    // cmd_sweep.cc
}  // namespace harmodt::cli
