// harmodt: command-line entry point. Thin: parses flags, dispatches to a subcommand, and maps
// errors to exit codes (0 ok, 2 bad input, 1 failed work or internal error).
#include <cstdio>
#include <exception>

#include "commands.h"
#include "harmodt/core/error.h"
#include "harmodt/core/threads.h"

int main(int argc, char** argv) {
  harmodt::core::ConfigureMalloc();
  CLI::App app{"harmodt: Harmony Multi-Task Decision Transformer (HarmoDT) for offline multi-task RL"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "harmodt 0.1.0");
  harmodt::cli::AddTrainCommand(app);
  harmodt::cli::AddMasksCommand(app);
  harmodt::cli::AddCollectCommand(app);
  harmodt::cli::AddDataCommand(app);
  harmodt::cli::AddEnvsCommand(app);
  harmodt::cli::AddEvalCommand(app);
  harmodt::cli::AddReportCommand(app);
  harmodt::cli::AddSweepCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const harmodt::core::UsageError& e) {
    std::fprintf(stderr, "harmodt: error: %s\n", e.what());
    return 2;
  } catch (const harmodt::core::CommandFailed& e) {
    std::fprintf(stderr, "harmodt: error: %s\n", e.what());
    return e.code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "harmodt: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
