// harmodt: command-line entry point. Thin: parses flags, dispatches to a subcommand, and maps
// errors to exit codes (0 ok, 2 bad input, 1 failed work or internal error).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "commands.h"
#include "harmodt/core/error.h"
#include "harmodt/core/threads.h"

namespace {

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// "unknown command 'trian' (did you mean 'train'?)" for a first argument that is no subcommand.
bool RejectUnknownCommand(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return false;
  const std::string given = argv[1];
  std::vector<std::string> names;
  for (const CLI::App* c : app.get_subcommands([](const CLI::App*) { return true; }))
    names.push_back(c->get_name());
  if (std::find(names.begin(), names.end(), given) != names.end()) return false;
  std::string best, list;
  size_t best_d = 3;  // suggest only close names
  for (const auto& n : names) {
    list += (list.empty() ? "" : ", ") + n;
    const size_t d = EditDistance(given, n);
    if (d < best_d) best_d = d, best = n;
  }
  std::fprintf(stderr, "harmodt: error: unknown command '%s'%s; commands: %s (harmodt --help)\n",
               given.c_str(), best.empty() ? "" : (" (did you mean '" + best + "'?)").c_str(), list.c_str());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  // The commands that run OpenMP work get the passive wait policy unless the user chose one
  // (core/threads.h: two runs sharing the cores would otherwise slow each other down 5-8x).
  // A study's runs inherit its policy, and its provenance and `provenance` record the one they use.
  const std::vector<std::string> heavy = {"train", "eval",  "collect",   "sweep",
                                          "masks", "study", "provenance"};
  if (argc >= 2 && std::find(heavy.begin(), heavy.end(), argv[1]) != heavy.end())
    harmodt::core::UsePassiveOpenMpWait(argv);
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
  harmodt::cli::AddExportCommand(app);
  harmodt::cli::AddStudyCommand(app);
  harmodt::cli::AddProvenanceCommand(app);
  if (RejectUnknownCommand(app, argc, argv)) return 2;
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
