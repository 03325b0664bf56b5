// harmodt envs list | check | render: inspect the environment families, roll out learning-free
// policies (random, zero, expert) and render an episode to a GIF/MP4 or PNG frames (eval/render.h).
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "harmodt/core/error.h"
#include "harmodt/core/threads.h"
#include "harmodt/envs/check.h"
#include "harmodt/envs/env.h"
#include "harmodt/envs/policies.h"
#include "harmodt/eval/render.h"

namespace harmodt::cli {
namespace {

using envs::Family;
using json = nlohmann::json;

// `--env` names a family ("cheetah-vel") or one task of it ("cheetah-vel/vel-03", "cheetah-vel/3").
struct EnvSelection {
  const Family* family = nullptr;
  std::vector<int> tasks;
};

// A task given by name or index; UsageError naming `flag`.
int ParseTask(const Family& f, const std::string& text, const char* flag) {
  bool digits =
      !text.empty() && text.size() <= 6 && text.find_first_not_of("0123456789") == std::string::npos;
  if (digits) {
    int t = std::stoi(text);
    HARMODT_REQUIRE(t < static_cast<int>(f.tasks.size()),
                    "{}: task {} out of range (family '{}' has {} tasks)", flag, t, f.name, f.tasks.size());
    return t;
  }
  for (size_t i = 0; i < f.tasks.size(); ++i) {
    if (f.tasks[i].name == text) return static_cast<int>(i);
  }
  core::FailUsage("{}: family '{}' has no task '{}' (try `harmodt envs list`)", flag, f.name, text);
}

EnvSelection SelectEnv(const std::string& spec, const std::string& split) {
  EnvSelection sel;
  sel.family = envs::TryFindFamily(spec);
  if (sel.family == nullptr) {
    size_t slash = spec.rfind('/');
    if (slash != std::string::npos) sel.family = envs::TryFindFamily(spec.substr(0, slash));
    if (sel.family == nullptr) {
      core::FailUsage("--env: unknown environment '{}' (known: {})", spec, envs::FamilyNames());
    }
    sel.tasks = {ParseTask(*sel.family, spec.substr(slash + 1), "--env")};
    return sel;
  }
  if (split == "train") {
    sel.tasks = sel.family->train_tasks;
  } else if (split == "test") {
    sel.tasks = sel.family->test_tasks;
  } else {
    HARMODT_REQUIRE(split == "all", "--tasks: expected all, train or test (got '{}')", split);
    for (size_t i = 0; i < sel.family->tasks.size(); ++i) sel.tasks.push_back(static_cast<int>(i));
  }
  return sel;
}

json FamilyJson(const Family& f) {
  json tasks = json::array();
  for (const auto& t : f.tasks) tasks.push_back({{"name", t.name}, {"params", t.params}});
  return {{"description", f.description},
          {"obs_dim", f.obs_dim},
          {"act_dim", f.act_dim},
          {"horizon", f.eval.horizon},
          {"num_tasks", f.tasks.size()},
          {"train_tasks", f.train_tasks},
          {"test_tasks", f.test_tasks},
          {"has_success", f.eval.has_success},
          {"has_expert", static_cast<bool>(f.expert)},
          {"target_return", f.eval.target_return},
          {"return_scale", f.eval.return_scale},
          {"tasks", tasks}};
}

void RunList(bool as_json) {
  if (as_json) {
    json out = json::object();
    for (const Family& f : envs::Families()) out[f.name] = FamilyJson(f);
    std::cout << out.dump(2) << "\n";
    return;
  }
  fmt::print("{:<26} {:>4} {:>4} {:>6} {:>5} {:>7}  {}\n", "family", "obs", "act", "tasks", "test", "horizon",
             "description");
  for (const Family& f : envs::Families()) {
    fmt::print("{:<26} {:>4} {:>4} {:>6} {:>5} {:>7}  {}\n", f.name, f.obs_dim, f.act_dim, f.tasks.size(),
               f.test_tasks.size(), f.eval.horizon, f.description);
  }
}

void RunCheck(const std::string& spec, const std::string& split, const envs::CheckConfig& cfg, bool as_json) {
  EnvSelection sel = SelectEnv(spec, split);
  const Family& f = *sel.family;
  json out = json::object();
  if (!as_json) {
    fmt::print("{} ({} tasks, policy {}, {} episodes each, {} threads)\n", f.name, sel.tasks.size(),
               cfg.policy, cfg.episodes, cfg.threads);
    fmt::print("{:<24} {:>10} {:>9} {:>8} {:>7} {:>5} {:>10}\n", "task", "return", "std", "success", "length",
               "warn", "steps/s");
  }
  for (int t : sel.tasks) {
    envs::CheckStats s = envs::CheckTask(f, t, cfg);
    const std::string& name = f.tasks[t].name;
    std::string success = f.eval.has_success ? fmt::format("{:.2f}", s.success_rate) : "-";
    if (as_json) {
      out[name] = {{"task", t},
                   {"episodes", s.episodes},
                   {"mean_return", s.mean_return},
                   {"std_return", s.std_return},
                   {"success_rate", f.eval.has_success ? json(s.success_rate) : json(nullptr)},
                   {"mean_length", s.mean_length},
                   {"warnings", s.warnings},
                   {"steps_per_s", s.steps_per_s}};
    } else {
      fmt::print("{:<24} {:>10.2f} {:>9.2f} {:>8} {:>7.1f} {:>5} {:>10.0f}\n", name, s.mean_return,
                 s.std_return, success, s.mean_length, s.warnings, s.steps_per_s);
    }
  }
  if (as_json) std::cout << out.dump(2) << "\n";
}

struct RenderArgs : eval::RenderOptions {
  std::string env, task, policy = "random", prompt_data;
};

bool IsLearned(const std::string& policy) {
  return std::filesystem::is_directory(policy) || std::filesystem::path(policy).extension() == ".hdtp";
}

void RunRender(const RenderArgs& a) {
  if (IsLearned(a.policy)) {  // the family and task come from the policy
    HARMODT_REQUIRE(std::filesystem::is_directory(a.policy) ? !a.task.empty() : true,
                    "--policy {}: a run folder needs --task NAME (a trained task, or an unseen test task)",
                    a.policy);
    const infer::PolicyFile pf = LearnedPolicyFile(a.policy, a.task, a.prompt_data);
    const std::string base = pf.family.substr(0, pf.family.find('/'));
    const Family& f = envs::FindFamily(base);
    HARMODT_REQUIRE(a.env.empty() || a.env == base || a.env == base + "/" + pf.task,
                    "--env '{}': the policy acts in {}/{}", a.env, base, pf.task);
    fmt::print("{} policy ({}, step {}) on {}/{}\n", pf.method, pf.conditioning, pf.step, base, pf.task);
    eval::RenderEpisode(base, f.TaskIndex(pf.task), "", &pf, a);
    return;
  }
  HARMODT_REQUIRE(!a.env.empty(), "--env is required (or --policy RUN_DIR|FILE.hdtp with --task)");
  EnvSelection sel = SelectEnv(a.env, "all");
  const Family& f = *sel.family;
  int task = sel.tasks.size() == 1 ? sel.tasks[0] : -1;
  if (!a.task.empty()) task = ParseTask(f, a.task, "--task");
  HARMODT_REQUIRE(task >= 0, "--task is required for family '{}' ({} tasks)", f.name, f.tasks.size());
  eval::RenderEpisode(f.name, task, a.policy, nullptr, a);
}

}  // namespace

void AddEnvsCommand(CLI::App& app) {
  CLI::App* envs_cmd = app.add_subcommand("envs", "List, check and render the environment families");
  envs_cmd->require_subcommand(1);

  CLI::App* list = envs_cmd->add_subcommand("list", "Families, tasks, dims and train/test splits");
  auto list_json = std::make_shared<bool>(false);
  list->add_flag("--json", *list_json, "Print one JSON object keyed by family name");
  list->callback([list_json] { RunList(*list_json); });

  CLI::App* check = envs_cmd->add_subcommand("check", "Roll out a learning-free policy on each task");
  auto spec = std::make_shared<std::string>();
  auto split = std::make_shared<std::string>("all");
  auto cfg = std::make_shared<envs::CheckConfig>();
  auto check_json = std::make_shared<bool>(false);
  check->add_option("--env", *spec, "Family (cheetah-vel) or one task (cheetah-vel/vel-03)")->required();
  check->add_option("--policy", cfg->policy, "random | zero | expert")->capture_default_str();
  check->add_option("--episodes", cfg->episodes, "Episodes per task")->capture_default_str();
  cfg->threads = 0;  // 0 = all cores, as train and eval
  check->add_option("--threads", cfg->threads, "threads stepping the environments (0 = all cores)")
      ->capture_default_str()
      ->check(kThreads);
  check->add_option("--seed", cfg->seed, "Seed of the episode seeds")->capture_default_str();
  check->add_option("--tasks", *split, "all | train | test (when --env is a family)")->capture_default_str();
  check->add_flag("--json", *check_json, "Print one JSON object keyed by task name");
  check->callback([=] {
    envs::CheckConfig c = *cfg;
    if (c.threads == 0) c.threads = core::HardwareThreads();
    RunCheck(*spec, *split, c, *check_json);
  });

  CLI::App* render = envs_cmd->add_subcommand("render", "Render one episode to a GIF, MP4 or PNG");
  auto ra = std::make_shared<RenderArgs>();
  render->add_option("--env", ra->env, "Family or family/task (not needed with a learned --policy)");
  render->add_option("--task", ra->task, "Task index or name");
  render
      ->add_option(
          "--policy", ra->policy,
          "random | zero | expert, or a learned policy: a run folder (with --task) or an exported .hdtp")
      ->capture_default_str();
  render->add_option("--prompt-data", ra->prompt_data,
                     "with a run folder --policy: dataset holding the prompt episodes (default: the run's)");
  render->add_option("--out", ra->out, "Output file: .gif or .mp4 (ffmpeg), .png (last frame)")->required();
  render->add_option("--frames-dir", ra->frames_dir, "Also write every frame as PNG into this folder");
  render->add_option("--seed", ra->seed, "Episode seed")->capture_default_str();
  render->add_option("--width", ra->width, "Frame width (pixels)")->capture_default_str();
  render->add_option("--height", ra->height, "Frame height (pixels)")->capture_default_str();
  render->add_option("--steps", ra->steps, "Render at most this many steps (0: the whole episode)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  render->add_flag("--quiet", ra->quiet, "no progress bar");
  render->callback([ra] { RunRender(*ra); });
}

}  // namespace harmodt::cli
