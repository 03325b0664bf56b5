// harmodt data: per-task statistics of a dataset file, import of the public npz layout, and
// re-sealing a file edited by another tool (schema and errors: docs/data-format.md).
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.h"
#include "harmodt/core/error.h"
#include "harmodt/core/text.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/data/npz_import.h"
#include "harmodt/data/sampler.h"
#include "harmodt/envs/env.h"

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

}  // namespace

void WarnActionsOutsideSpace(const std::string& file, const data::Dataset& ds) {
  const envs::Family* f = envs::TryFindFamily(ds.family);
  if (f == nullptr || f->act_dim != ds.act_dim || !f->make) return;
  const envs::Box box = f->make(f->train_tasks.empty() ? 0 : f->train_tasks.front())->ActionSpace();
  const data::ActionsOutside x = data::CountActionsOutside(ds, box.low, box.high);
  if (x.count == 0) return;
  std::fprintf(stderr, "%s\n",
               fmt::format("warning: {}: {} of {} action values lie outside the action space of {} "
                           "(dim {}: [{:g}, {:g}]); the farthest is {:g} (task {}, dim {}). A policy "
                           "squashed into the box cannot imitate them: were the actions clipped "
                           "before the environment?",
                           file, x.count, x.values, f->name, x.column, box.low[x.column], box.high[x.column],
                           x.worst, x.task, x.column)
                   .c_str());
}

namespace {

void AddAllowZeroChunks(CLI::App* cmd, data::ReadHdf5Options* opt) {
  cmd->add_flag("--allow-zero-chunks", opt->allow_zero_chunks,
                "a file without a verified checksum: accept chunks of observations that are all zeros among "
                "non-zero rows (refused by default as a damaged chunk index)");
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
  AddAllowZeroChunks(cmd, opt.get());
  cmd->callback([file, json, opt] {
    const data::Dataset ds = data::ReadHdf5(*file, *opt);
    WarnActionsOutsideSpace(*file, ds);
    if (*json) {
      std::printf("%s\n", StatsJson(ds).dump(2).c_str());
    } else {
      PrintStatsTable(*file, ds);
    }
  });
}

// The family recorded by `data import-npz`: --family when given (a known family must have every
// task and the dims; an unknown one is kept with a warning), else the family inferred from the task
// names, else kImportFamily with a warning, since `eval` needs a family with environments.
std::string ResolveImportFamily(const std::string& dir, const std::string& given, const data::Dataset& ds) {
  std::vector<std::string> names;
  for (const auto& t : ds.tasks) names.push_back(t.name);
  if (!given.empty()) {
    const envs::Family* f = envs::TryFindFamily(given);
    if (f == nullptr) {
      std::fprintf(stderr,
                   "warning: --family '%s' is not one of harmodt's environment families: the dataset "
                   "trains, but `harmodt eval` cannot run it (families: harmodt envs list)\n",
                   given.c_str());
      return given;
    }
    HARMODT_REQUIRE(f->obs_dim == ds.obs_dim && f->act_dim == ds.act_dim,
                    "--family {}: its tasks have obs_dim {} and act_dim {}, the episodes in '{}' {} and {}",
                    given, f->obs_dim, f->act_dim, dir, ds.obs_dim, ds.act_dim);
    for (const auto& n : names)
      HARMODT_REQUIRE(
          std::any_of(f->tasks.begin(), f->tasks.end(), [&](const auto& t) { return t.name == n; }),
          "--family {}: it has no task '{}' (task folder '{}/{}'); its first task is '{}' "
          "(all: harmodt envs list --json)",
          given, n, dir, n, f->tasks.front().name);
    return given;
  }
  if (const envs::Family* f = envs::InferFamily(names, ds.obs_dim, ds.act_dim)) {
    std::printf("family %s: inferred from the %zu task names (--family to choose another)\n", f->name.c_str(),
                names.size());
    return f->name;
  }
  std::fprintf(stderr,
               "warning: no environment family has tasks named like the folders in '%s' (e.g. '%s') with "
               "obs_dim %d and act_dim %d; recorded family '%s': the dataset trains, but `harmodt eval` "
               "cannot run it. Pass --family NAME to record another (families: harmodt envs list)\n",
               dir.c_str(), names.front().c_str(), ds.obs_dim, ds.act_dim, data::kImportFamily);
  return data::kImportFamily;
}

void AddImportNpz(CLI::App* data) {
  auto* cmd =
      data->add_subcommand("import-npz", "import DIR/<task>/<i>.npz (one episode per file) into an .h5 file");
  auto dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto opt = std::make_shared<data::NpzImportOptions>();
  opt->family.clear();  // not given: inferred (ResolveImportFamily)
  cmd->add_option("dir", *dir, "folder with one sub-folder per task")->required();
  cmd->add_option("--out", *out, "output dataset file (.h5), written atomically")->required();
  cmd->add_option("--family", opt->family,
                  "environment family the tasks belong to (e.g. mt50), which `eval` needs; default: inferred "
                  "from the task names and dims");
  cmd->add_option("--quality", opt->quality, "data quality label (near-optimal, sub-optimal, expert)");
  cmd->add_option("--return-scale", opt->return_scale, "RTG scale of the suite (Meta-World 1000)")
      ->capture_default_str();
  cmd->add_option("--target-return", opt->target_return, "evaluation target return (Meta-World 4500)")
      ->capture_default_str();
  cmd->add_option("--horizon", opt->horizon, "max episode length; 0 = the longest episode")
      ->capture_default_str();
  auto cap_mb = std::make_shared<int64_t>(static_cast<int64_t>(opt->memory_cap >> 20));
  cmd->add_option(
         "--max-episode-mb", *cap_mb,
         "memory cap for the arrays of one episode file while it is read (8 bytes a value); a larger "
         "file is refused before anything is allocated")
      ->capture_default_str()
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 30));
  cmd->callback([dir, out, opt, cap_mb] {
    opt->memory_cap = static_cast<uint64_t>(*cap_mb) << 20;
    data::Dataset ds = data::ImportNpzDir(*dir, *opt);
    ds.family = ResolveImportFamily(*dir, opt->family, ds);
    data::WriteHdf5(*out, ds);
    std::printf("imported %zu tasks, %lld transitions (obs_dim %d, act_dim %d, family %s) into %s\n",
                ds.tasks.size(), static_cast<long long>(ds.Transitions()), ds.obs_dim, ds.act_dim,
                ds.family.c_str(), out->c_str());
    std::printf(
        "note: training holds out each task's %d best-return episodes as prompts (sampler.prompt_holdout) "
        "and does not train on them\n",
        data::SamplerConfig{}.prompt_holdout);
  });
}

// What `reseal` checked of a file it cannot verify byte for byte, and what it could not check.
std::string ResealNote(const data::ReadHdf5Report& r) {
  std::string zeros;
  if (r.zero_chunks_allowed > 0)
    zeros = fmt::format(" {} all-zero chunks of observations were kept (--allow-zero-chunks).",
                        r.zero_chunks_allowed);
  return fmt::format(
      "checked: the schema, shapes and types, finite values, 0/1 flags, episode offsets, value bounds, "
      "metadata text, {} of {} chunked datasets stored, and no chunk of observations all zeros among "
      "non-zero rows.{} Not verifiable without the old checksum: a value changed within those bounds (a "
      "flipped mantissa bit), and a damaged chunk index that points at another valid chunk; the new "
      "checksum seals the data as read.",
      core::Count(r.chunks_checked, "chunk"), r.chunked_datasets, zeros);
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
  AddAllowZeroChunks(cmd, opt.get());
  cmd->callback([file, opt] {
    data::ReadHdf5Report report;
    const data::Dataset ds = data::ReadHdf5(*file, *opt, &report);
    data::WriteHdf5(*file, ds);
    std::printf("resealed %s (%zu tasks, %lld transitions)\n", file->c_str(), ds.tasks.size(),
                static_cast<long long>(ds.Transitions()));
    std::printf("%s\n", ResealNote(report).c_str());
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
