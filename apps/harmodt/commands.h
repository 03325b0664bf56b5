// The subcommands of the harmodt CLI; each lives in its own file and adds itself to the app.
// A command's callback throws core::UsageError on bad input (exit code 2) and CommandFailed when
// work it started failed (exit code 1, or the code it carries).
#pragma once
#include <CLI/CLI.hpp>
#include <stdexcept>
#include <string>

namespace harmodt::cli {

// A command ran and failed (e.g. a child process of `harmodt sweep`): not a bug, not bad input.
class CommandFailed : public std::runtime_error {
 public:
  explicit CommandFailed(const std::string& msg, int code = 1) : std::runtime_error(msg), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

void AddTrainCommand(CLI::App& app);    // cmd_train.cc
void AddMasksCommand(CLI::App& app);    // cmd_masks.cc
void AddCollectCommand(CLI::App& app);  // cmd_collect.cc
void AddDataCommand(CLI::App& app);     // cmd_data.cc
void AddEnvsCommand(CLI::App& app);     // cmd_envs.cc
void AddEvalCommand(CLI::App& app);     // cmd_eval.cc
void AddReportCommand(CLI::App& app);   // cmd_report.cc
void AddSweepCommand(CLI::App& app);    // cmd_sweep.cc
}  // namespace harmodt::cli
