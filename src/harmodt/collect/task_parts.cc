// Per-task checkpoints of a collection run (resume after an interruption) and the report's JSON.
// A part is three files written atomically; the JSON goes last and marks the part complete.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "harmodt/collect/collect_internal.h"
#include "harmodt/core/atomic_file.h"
#include "harmodt/core/config.h"
#include "harmodt/data/hdf5_io.h"

namespace harmodt::collect {

namespace {
nlohmann::json SliceJson(const SliceStats& s) {
  return {{"episodes", s.episodes},         {"transitions", s.transitions}, {"mean_return", s.mean_return},
          {"success_rate", s.success_rate}, {"min_return", s.min_return},   {"max_return", s.max_return}};
}
SliceStats SliceFromJson(const nlohmann::json& j) {
  SliceStats s{j.at("episodes").get<int64_t>(), j.at("transitions").get<int64_t>(),
               j.at("mean_return").get<double>(), j.at("success_rate").get<double>()};
  s.min_return = j.value("min_return", s.mean_return);  // parts written before the return range
  s.max_return = j.value("max_return", s.mean_return);
  return s;
}
}  // namespace

nlohmann::json ToJson(const TaskReport& r) {
  return {{"task", r.task},
          {"first_half", SliceJson(r.first_half)},
          {"second_half", SliceJson(r.second_half)},
          {"final_policy", SliceJson(r.final_policy)},
          {"final_terms", r.final_terms},
          {"env_steps", r.env_steps},
          {"updates", r.updates},
          {"seconds", r.seconds}};
}

TaskReport TaskReportFromJson(const nlohmann::json& j) {
  TaskReport r;
  r.task = j.at("task").get<std::string>();
  r.first_half = SliceFromJson(j.at("first_half"));
  r.second_half = SliceFromJson(j.at("second_half"));
  r.final_policy = SliceFromJson(j.at("final_policy"));
  r.final_terms = j.at("final_terms").get<std::map<std::string, double>>();
  r.env_steps = j.at("env_steps").get<int64_t>();
  r.updates = j.at("updates").get<int64_t>();
  r.seconds = j.at("seconds").get<double>();
  return r;
}

namespace internal {

namespace {
// A one-task dataset holding `episodes` and the task's prompts.
data::Dataset PartDataset(const envs::Family& family, const TaskCollection& c,
                          std::vector<data::Episode> episodes) {
  data::Dataset ds;
  ds.family = family.name;
  ds.obs_dim = family.obs_dim;
  ds.act_dim = family.act_dim;
  ds.collector = "collect-part";
  ds.horizon = family.eval.horizon;
  ds.return_scale = family.eval.return_scale;
  ds.target_return = family.eval.target_return;
  data::TaskData t;
  t.name = c.run.name;
  t.params = c.run.params;
  t.episodes = std::move(episodes);
  t.prompts = c.run.prompts;
  ds.tasks.push_back(std::move(t));
  return ds;
}
std::string PartPath(const std::string& dir, const std::string& task, const char* ext) {
  return (std::filesystem::path(dir) / (task + ext)).string();
}
}  // namespace

nlohmann::json Fingerprint(const envs::Family& family, CollectorKind kind, const CollectConfig& cfg) {
  CollectConfig c = cfg;  // copy: Visit needs non-const access
  return {{"family", family.name},
          {"collector", CollectorName(kind)},
          {"seed", cfg.seed},
          {"episodes_per_task", cfg.episodes_per_task},
          {"transitions_per_task", cfg.transitions_per_task},
          {"expert_episodes", cfg.expert_episodes},
          {"prompt_episodes", cfg.prompt_episodes},
          {"num_envs", cfg.num_envs},
          {"device", cfg.device},
          {"sac", core::GroupToJson(c.sac)},
          {"curriculum", core::GroupToJson(c.curriculum)}};
}

void SavePart(const std::string& dir, const envs::Family& family, const TaskCollection& c,
              const nlohmann::json& fingerprint) {
  std::filesystem::create_directories(dir);
  const std::string& name = c.run.name;
  data::WriteHdf5(PartPath(dir, name, ".run.h5"), PartDataset(family, c, c.run.episodes));
  if (!c.expert.empty()) data::WriteHdf5(PartPath(dir, name, ".expert.h5"), PartDataset(family, c, c.expert));
  nlohmann::json j = {
      {"fingerprint", fingerprint}, {"report", ToJson(c.report)}, {"expert", !c.expert.empty()}};
  core::WriteFileAtomic(PartPath(dir, name, ".json"), [&](std::ostream& os) { os << j.dump(2) << '\n'; });
}

bool LoadPart(const std::string& dir, const envs::Family& family, int task, const nlohmann::json& fingerprint,
              TaskCollection* out) {
  const std::string& name = family.tasks.at(task).name;
  std::ifstream in(PartPath(dir, name, ".json"));
  if (!in) return false;
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.contains("fingerprint") || j["fingerprint"] != fingerprint) return false;
  data::Dataset run = data::ReadHdf5(PartPath(dir, name, ".run.h5"));
  out->run = std::move(run.tasks.at(0));
  if (j.value("expert", false))
    out->expert = data::ReadHdf5(PartPath(dir, name, ".expert.h5")).tasks.at(0).episodes;
  out->report = TaskReportFromJson(j.at("report"));
  return true;
}

std::string PartCurvePath(const std::string& dir, const std::string& task) {
  return PartPath(dir, task, ".curve.jsonl");
}

void WriteCurve(const std::string& dir, const envs::Family& family, const std::vector<int>& tasks,
                const std::string& path) {
  std::map<std::string, std::string> old;  // task -> its lines in the existing file
  {
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);) {
      const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
      if (j.is_object()) old[j.value("task", "")] += line + '\n';
    }
  }
  std::ostringstream all;
  for (int t : tasks) {
    const std::string& name = family.tasks.at(t).name;
    std::ifstream in(PartCurvePath(dir, name));
    if (in)
      all << in.rdbuf();
    else if (old.count(name))
      all << old[name];
  }
  core::WriteFileAtomic(path, [&](std::ostream& o) { o << all.str(); });
}

}  // namespace internal
}  // namespace harmodt::collect
