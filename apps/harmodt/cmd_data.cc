// harmodt data: per-task statistics of a dataset file, import of the public npz layout, and
// re-sealing a file edited by another tool (schema and errors: docs/data-format.md).
#include <fmt/format.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/data/npz_import.h"

namespace harmodt::cli {
namespace {

nlohmann::json StatsJson(const data::Dataset& ds) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& t : ds.tasks) {
    const data::ReturnStats r = data::ComputeReturnStats(t);
    out[t.name] = {{"episodes", r.episodes},
                   {"transitions", r.transitions},
                   {"mean_return", r.mean_return},
                   {"max_return", r.max_return},
                   {"min_return", r.min_return},
                   {"success_share", r.success_share},
                   {"prompt_episodes", t.prompts.size()}};
  }
  return out;
}

void PrintStatsTable(const std::string& path, const data::Dataset& ds) {
  std::printf("%s\n",
              fmt::format("{}: family {}, collector {}, quality {}, seed {}, obs_dim {}, act_dim {}, "
                          "horizon {}, return_scale {}, target_return {}",
                          path, ds.family, ds.collector, ds.quality.empty() ? "-" : ds.quality, ds.seed,
                          ds.obs_dim, ds.act_dim, ds.horizon, ds.return_scale, ds.target_return)
                  .c_str());
  std::printf("%-28s %9s %12s %12s %12s %8s %8s\n", "task", "episodes", "transitions", "mean_return",
              "max_return", "success", "prompts");
  for (const auto& t : ds.tasks) {
    const data::ReturnStats r = data::ComputeReturnStats(t);
    std::printf("%-28s %9lld %12lld %12.2f %12.2f %8.3f %8zu\n", t.name.c_str(),
                static_cast<long long>(r.episodes), static_cast<long long>(r.transitions), r.mean_return,
                r.max_return, r.success_share, t.prompts.size());
  }
}

void AddStats(CLI::App* data) {
  auto* cmd =
      data->add_subcommand("stats", "per task: episodes, transitions, mean/max return, success share");
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto opt = std::make_shared<data::ReadHdf5Options>();
  cmd->add_option("file", *file, "dataset file (.h5)")->required();
  cmd->add_flag("--json", *json, "print one JSON object keyed by task name");
  cmd->add_flag("--allow-extreme-values", opt->allow_extreme_values,
                "read rewards and actions above 1e6 in magnitude (refused by default as corruption)");
  cmd->callback([file, json, opt] {
    const data::Dataset ds = data::ReadHdf5(*file, *opt);
    if (*json) {
      std::printf("%s\n", StatsJson(ds).dump(2).c_str());
    } else {
      PrintStatsTable(*file, ds);
    }
  });
}

void AddImportNpz(CLI::App* data) {
  auto* cmd =
      data->add_subcommand("import-npz", "import DIR/<task>/<i>.npz (one episode per file) into an .h5 file");
  auto dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto opt = std::make_shared<data::NpzImportOptions>();
  cmd->add_option("dir", *dir, "folder with one sub-folder per task")->required();
  cmd->add_option("--out", *out, "output dataset file (.h5), written atomically")->required();
  cmd->add_option("--family", opt->family, "env family recorded in the file")->capture_default_str();
  cmd->add_option("--quality", opt->quality, "data quality label (near-optimal, sub-optimal, expert)");
  cmd->add_option("--return-scale", opt->return_scale, "RTG scale of the suite (Meta-World 1000)")
      ->capture_default_str();
  cmd->add_option("--target-return", opt->target_return, "evaluation target return (Meta-World 4500)")
      ->capture_default_str();
  cmd->add_option("--horizon", opt->horizon, "max episode length; 0 = the longest episode")
      ->capture_default_str();
  cmd->callback([dir, out, opt] {
    const data::Dataset ds = data::ImportNpzDir(*dir, *opt);
    data::WriteHdf5(*out, ds);
    std::printf("imported %zu tasks, %lld transitions (obs_dim %d, act_dim %d) into %s\n", ds.tasks.size(),
                static_cast<long long>(ds.Transitions()), ds.obs_dim, ds.act_dim, out->c_str());
  });
}

void AddReseal(CLI::App* data) {
  auto* cmd = data->add_subcommand(
      "reseal", "validate a dataset edited by another tool (e.g. h5py) and rewrite it with a fresh checksum");
  auto file = std::make_shared<std::string>();
  auto opt = std::make_shared<data::ReadHdf5Options>();
  opt->verify_checksum = false;
  cmd->add_option("file", *file, "dataset file (.h5), rewritten atomically in place")->required();
  cmd->add_flag("--allow-extreme-values", opt->allow_extreme_values,
                "keep rewards and actions above 1e6 in magnitude (refused by default as corruption)");
  cmd->callback([file, opt] {
    const data::Dataset ds = data::ReadHdf5(*file, *opt);
    data::WriteHdf5(*file, ds);
    std::printf("resealed %s (%zu tasks, %lld transitions)\n", file->c_str(), ds.tasks.size(),
                static_cast<long long>(ds.Transitions()));
  });
}

}  // namespace

void AddDataCommand(CLI::App& app) {
  auto* data = app.add_subcommand("data", "dataset files: stats, import-npz, reseal");
  data->require_subcommand(1);
  AddStats(data);
  AddImportNpz(data);
  AddReseal(data);
}

}  // namespace harmodt::cli
