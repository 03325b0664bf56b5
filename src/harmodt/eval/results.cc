// eval.json and eval_history.jsonl writers/readers (see results.h).
#include "harmodt/eval/results.h"

#include <cmath>
#include <fstream>

#include "harmodt/core/jsonl.h"

namespace harmodt::eval {
namespace {

nlohmann::json Num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

nlohmann::json TaskJson(const TaskResult& t) {
  nlohmann::json per_seed = nlohmann::json::array();
  for (double x : t.per_seed) per_seed.push_back(Num(x));
  nlohmann::json j = {{"name", t.name},
                      {"split", t.split},
                      {"conditioning", t.conditioning},
                      {"metric", Num(t.metric)},
                      {"success_rate", Num(t.success_rate)},
                      {"return_mean", Num(t.return_mean)},
                      {"return_std", Num(t.return_std)},
                      {"per_seed", per_seed},
                      {"episodes", t.episodes}};
  if (t.task_id >= 0) j["task_id"] = t.task_id;
  if (t.chosen >= 0) {  // eval.unseen_mask = prompt: the trained task chosen from the prompt episode
    j["chosen_task"] = t.chosen_name;
    j["chosen_index"] = t.chosen;
    j["prompt_loss"] = Num(t.prompt_losses.at(t.chosen));
    nlohmann::json losses = nlohmann::json::array();
    for (double x : t.prompt_losses) losses.push_back(Num(x));
    j["prompt_losses"] = losses;
  }
  return j;
}

// One record per episode, in evaluation order: which task, evaluation seed and episode, the seed
// given to the environment, and what the episode got.
nlohmann::json EpisodesJson(const EvalResult& r) {
  nlohmann::json out = nlohmann::json::array();
  for (const EpisodeResult& e : r.episodes)
    out.push_back({{"task", r.tasks.at(e.task).name},
                   {"seed", e.seed},
                   {"episode", e.episode},
                   {"env_seed", e.env_seed},
                   {"return", Num(e.ret)},
                   {"length", e.length},
                   {"success", e.success}});
  return out;
}

}  // namespace

nlohmann::json EvalJson(const EvalResult& r, const EvalOptions& opt, const std::string& run_dir,
                        const std::string& checkpoint) {
  nlohmann::json j;
  j["format"] = "harmodt-eval";
  j["version"] = kEvalJsonVersion;
  j["run"] = run_dir;
  j["method"] = r.method;
  j["family"] = r.family;
  j["quality"] = r.quality;
  j["checkpoint"] = checkpoint;
  j["step"] = r.step;
  j["split"] = r.split;
  j["metric"] = r.metric;
  j["episodes_per_seed"] = r.episodes_per_seed;
  j["seeds"] = r.seeds;
  nlohmann::json tasks = nlohmann::json::array();
  for (const auto& t : r.tasks) tasks.push_back(TaskJson(t));
  j["tasks"] = tasks;
  nlohmann::json suite = nlohmann::json::object();
  for (const char* s : {"train", "test", "all"}) {
    const double m = r.SuiteMean(s);
    if (std::isfinite(m)) suite[s] = {{"mean", m}, {"std_over_seeds", Num(r.SuiteStd(s))}};
  }
  j["suite"] = suite;
  j["episodes"] = EpisodesJson(r);
  if (opt.unseen_mask != "voted") j["unseen_mask"] = opt.unseen_mask;  // absent: voted (the default)
  j["voted_density"] = r.voted_density >= 0 ? nlohmann::json(r.voted_density) : nlohmann::json(nullptr);
  // The votes eq. 14 asks of an entry (--unseen-threshold, or --unseen-fraction x the trained tasks).
  j["voted_threshold"] = r.voted_density >= 0 ? nlohmann::json(r.voted_threshold) : nlohmann::json(nullptr);
  j["best_over_training"] = BestOverTraining(run_dir, r.split == "test" ? "test" : "train");
  j["timing"] = {{"wall_s", r.wall_s},
                 {"policy_steps", r.policy_steps},
                 {"policy_steps_per_s", r.wall_s > 0 ? r.policy_steps / r.wall_s : 0.0},
                 {"forwards", r.forwards},
                 {"engine", r.engine},
                 {"batched", opt.batched},
                 {"prompt_cache", opt.prompt_cache},
                 {"max_steps", opt.max_steps}};
  return j;
}

void AppendEvalHistory(const std::string& run_dir, const EvalResult& r) {
  nlohmann::json tasks = nlohmann::json::object();
  for (const auto& t : r.tasks) tasks[t.name] = Num(t.metric);
  const std::string split = r.split == "test" ? "test" : "train";
  nlohmann::json line = {{"step", r.step},
                         {"split", split},
                         {"metric", r.metric},
                         {"mean", Num(r.SuiteMean(split))},
                         {"std", Num(r.SuiteStd(split))},
                         {"tasks", tasks}};
  std::ofstream out(run_dir + "/eval_history.jsonl", std::ios::app);
  out << line.dump() << "\n";
}

nlohmann::json BestOverTraining(const std::string& run_dir, const std::string& split) {
  nlohmann::json best = nullptr;
  core::ForEachJsonLine(run_dir + "/eval_history.jsonl", [&](const nlohmann::json& j) {
    if (j.value("split", "") != split || !j.contains("mean") || !j["mean"].is_number()) return;
    if (best.is_null() || j["mean"].get<double>() > best["mean"].get<double>()) best = j;
  });
  if (!best.is_null()) best["source"] = "eval_history.jsonl";
  return best;
}

}  // namespace harmodt::eval
