// Reading run folders for the report (see runs.h).
#include "harmodt/report/runs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <tuple>

#include "harmodt/core/error.h"
#include "harmodt/core/jsonl.h"

namespace harmodt::report {
namespace {

nlohmann::json ReadJson(const std::string& path, bool required) {
  std::ifstream in(path);
  if (!in) {
    HARMODT_REQUIRE(!required, "cannot open '{}' (is its folder a training run?)", path);
    return nullptr;
  }
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  HARMODT_REQUIRE(!j.is_discarded(), "'{}' is not valid JSON", path);
  return j;
}

// "near-optimal" / "sub-optimal" guessed from a dataset path when eval.json does not say.
std::string QualityFromPath(const std::string& p) {
  if (p.find("sub") != std::string::npos) return "sub-optimal";
  if (p.find("near") != std::string::npos) return "near-optimal";
  return "";
}

// Sets r's evaluation to DIR/file (none when `file` is empty) and the suite and quality it gives,
// else the ones the dataset path gives.
void ReadEvaluation(const std::string& file, RunInfo* r) {
  r->eval = file.empty() ? nlohmann::json(nullptr) : ReadJson(r->dir + "/" + file, true);
  r->eval_file = file;
  r->suite = r->has_eval() ? r->eval.value("family", "") : "";
  if (r->suite.empty()) r->suite = std::filesystem::path(r->data).stem().string();
  r->quality = r->has_eval() ? r->eval.value("quality", "") : "";
  if (r->quality.empty()) r->quality = QualityFromPath(r->data);
  if (r->quality.empty()) r->quality = "-";
}

}  // namespace

double RunInfo::SuiteMean(const std::string& split) const {
  if (!has_eval() || !eval.contains("suite") || !eval["suite"].contains(split)) return std::nan("");
  const auto& m = eval["suite"][split]["mean"];
  return m.is_number() ? m.get<double>() : std::nan("");
}

bool RunInfo::EvalUnfinished() const {
  return has_eval() && planned_steps > 0 && eval.value("checkpoint", "final") == "final" &&
         eval.value("step", int64_t{0}) < planned_steps;
}

double RunInfo::BestMean() const {
  if (!has_eval() || !eval.contains("best_over_training") || !eval["best_over_training"].is_object())
    return std::nan("");
  const auto& m = eval["best_over_training"]["mean"];
  return m.is_number() ? m.get<double>() : std::nan("");
}

std::map<std::string, double> RunInfo::TaskMetrics(const std::string& split) const {
  std::map<std::string, double> out;
  if (!has_eval() || !eval.contains("tasks") || !eval["tasks"].is_array()) return out;
  for (const auto& t : eval["tasks"])
    if (t.is_object() && t.value("split", "") == split && t.contains("metric") && t["metric"].is_number())
      out[t.value("name", "?")] = t["metric"].get<double>();
  return out;
}

std::string EvaluationName(Evaluation e) {
  switch (e) {
    case Evaluation::kFinal:
      return "final";
    case Evaluation::kBest:
      return "best periodic";
    case Evaluation::kLate:
      return "last " + std::to_string(kLateEvaluations) + " periodic";
  }
  return "?";
}

std::map<std::string, double> RunInfo::TaskValues(Evaluation e, const std::string& split) const {
  if (e == Evaluation::kFinal) return TaskMetrics(split);
  std::map<std::string, double> m;
  if (split != "train") return m;  // periodic evaluations cover the training tasks
  if (e == Evaluation::kBest) {
    if (has_eval() && eval.contains("best_over_training") && eval["best_over_training"].is_object() &&
        eval["best_over_training"].contains("tasks"))
      for (auto it = eval["best_over_training"]["tasks"].begin();
           it != eval["best_over_training"]["tasks"].end(); ++it)
        if (it.value().is_number()) m[it.key()] = it.value().get<double>();
    return m;
  }
  const size_t k = kLateEvaluations;
  if (history_tasks.size() < k) return m;
  const auto last = history_tasks.end() - k;
  for (const auto& [task, v] : *last) {
    double sum = 0;
    bool all = true;
    for (auto h = last; h != history_tasks.end() && all; ++h) {
      const auto it = h->find(task);
      all = it != h->end();
      if (all) sum += it->second;
    }
    if (all) m[task] = sum / k;
  }
  return m;
}

double RunInfo::Mean(Evaluation e, const std::string& split) const {
  if (e == Evaluation::kFinal) return SuiteMean(split);
  if (e == Evaluation::kBest) return split == "train" ? BestMean() : std::nan("");
  const auto v = TaskValues(e, split);
  if (v.empty()) return std::nan("");
  double sum = 0;
  for (const auto& [t, x] : v) sum += x;
  return sum / v.size();
}

std::string RunInfo::PromptChoice() const {
  if (!has_eval() || !eval.contains("tasks") || !eval["tasks"].is_array()) return "";
  for (const auto& t : eval["tasks"]) {
    const std::string c = t.is_object() ? t.value("conditioning", "") : "";
    if (c == "prompt-mask" || c == "prompt-id") return c;
  }
  return "";
}

bool RunInfo::GoalOracle() const {
  if ((method != "mtdt" && method != "mtbc" && method != "mtiql") || !has_eval() || !PromptChoice().empty())
    return false;
  // A test task that was also trained on (cheetah-dir's two directions) uses its own id: split "train".
  for (const auto& t : eval.value("tasks", nlohmann::json::array()))
    if (t.is_object() && t.value("split", "train") == "test") return true;
  return false;
}

std::string RunInfo::Label() const {
  std::string extra = variant;
  // On unseen tasks MTDT is given the id of the training task nearest by the true goal, which no
  // other method is told: an oracle, and named so in every table and figure. An id or mask chosen
  // from the unseen task's prompt episode (eval.unseen_mask = prompt) reads no goal: named as such.
  const std::string chosen = PromptChoice();
  if (GoalOracle())
    extra += (extra.empty() ? "" : ", ") + std::string("oracle: nearest task by true goal");
  else if (!chosen.empty())
    extra += (extra.empty() ? "" : ", ") +
             std::string(chosen == "prompt-id" ? "prompt-chosen id" : "prompt-chosen mask");
  if (!sweep_point.empty()) extra += (extra.empty() ? "" : ", ") + PointLabel();
  return extra.empty() ? method : method + " [" + extra + "]";
}

std::string RunInfo::PointLabel() const {
  std::string s;
  for (const auto& [k, v] : sweep_point) s += (s.empty() ? "" : ", ") + k + "=" + v;
  return s;
}

void UniqueRunNames(std::vector<RunInfo>& runs) {
  // The last `depth` folders of a run's path (its name's own parts counted), joined by '/'.
  auto tail = [](const RunInfo& r, size_t depth) {
    std::vector<std::string> parts;
    for (const auto& p : std::filesystem::path(r.dir).lexically_normal())
      if (!p.empty() && p != "/" && p != ".") parts.push_back(p.string());
    std::string t;
    for (size_t i = parts.size() > depth ? parts.size() - depth : 0; i < parts.size(); ++i)
      t += (t.empty() ? "" : "/") + parts[i];
    return t;
  };
  // Runs of one name in different suites or qualities are told apart by those already.
  std::map<std::tuple<std::string, std::string, std::string>, std::vector<size_t>> by_name;
  for (size_t i = 0; i < runs.size(); ++i)
    by_name[{runs[i].name, runs[i].suite, runs[i].quality}].push_back(i);
  for (const auto& [key, group] : by_name) {
    if (group.size() < 2) continue;
    const std::string& name = std::get<0>(key);
    // Start from as many folders as the name already spans (a sweep run's "method/point/s0"). Runs of
    // one folder (several evaluations of it, or one read as two suites) share their path, so the
    // names are unique once the folders are told apart.
    std::set<std::string> folders;
    for (size_t i : group) folders.insert(std::filesystem::path(runs[i].dir).lexically_normal().string());
    if (folders.size() < 2) continue;
    bool unique = false;
    size_t depth = static_cast<size_t>(std::count(name.begin(), name.end(), '/')) + 2;
    for (; depth < 64 && !unique; ++depth) {
      std::set<std::string> seen;
      for (size_t i : group) seen.insert(tail(runs[i], depth));
      unique = seen.size() == folders.size();
    }
    if (unique)
      for (size_t i : group) runs[i].name = tail(runs[i], depth - 1);
  }
}

std::string SweepValueText(const nlohmann::json& v) {
  return v.is_string() ? v.get<std::string>() : v.dump();
}

std::string SettingText(const nlohmann::json& v) {
  if (v.is_number_float()) {
    const double x = v.get<double>();
    if (std::isfinite(x) && x == std::floor(x) && std::abs(x) < 1e15)
      return std::to_string(static_cast<int64_t>(x));
  }
  return SweepValueText(v);
}

namespace {
void Flatten(const nlohmann::json& j, const std::string& prefix, std::map<std::string, std::string>* out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string k = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it.value().is_object())
      Flatten(it.value(), k, out);
    else
      (*out)[k] = SettingText(it.value());
  }
}
}  // namespace

RunInfo LoadRunInfo(const std::string& dir, const std::vector<std::string>& eval_files) {
  RunInfo r;
  r.dir = dir;
  std::filesystem::path norm = std::filesystem::path(dir).lexically_normal();
  if (norm.filename().empty()) norm = norm.parent_path();  // "run/" -> "run"
  r.name = norm.filename().string();
  const nlohmann::json cfg = ReadJson(dir + "/config.json", true);
  HARMODT_REQUIRE(cfg.is_object(), "'{}/config.json' is not a JSON object", dir);
  r.method = cfg.value("method", "?");
  Flatten(cfg, "", &r.settings);
  // The dataset path is "dataset" (the "data" group holds the sampler settings).
  std::string data;
  for (const char* k : {"dataset", "data"})
    if (data.empty() && cfg.contains(k) && cfg[k].is_string()) data = cfg[k].get<std::string>();
  r.masked = r.method.rfind("harmodt", 0) == 0;
  if (cfg.contains("masks")) r.sparsity = cfg["masks"].value("sparsity", 0.0);
  if (cfg.contains("masks") && r.masked) {
    std::string score = "paper";
    if (r.method == "harmodt-f" || r.method == "harmodt-m" || r.method == "harmodt-s")
      score = cfg["masks"].value("score", "paper");
    const std::string scope = cfg["masks"].value("scope", "blocks");
    if (score != "paper") r.variant = "score=" + score;
    if (scope != "blocks") r.variant += (r.variant.empty() ? "" : ", ") + std::string("scope=") + scope;
  }
  if (cfg.contains("train")) {
    r.seed = cfg["train"].value("seed", int64_t{0});
    r.planned_steps = cfg["train"].value("steps", int64_t{0});
  }
  if (cfg.contains("model")) r.preset = cfg["model"].value("preset", "");
  if (std::filesystem::exists(dir + "/provenance.json")) {
    const nlohmann::json prov = ReadJson(dir + "/provenance.json", false);
    if (prov.is_object() && prov.contains("segments") && prov["segments"].is_array())
      for (const auto& seg : prov["segments"])
        if (seg.is_object() && seg.contains("fingerprint") && seg["fingerprint"].is_string() &&
            std::find(r.fingerprints.begin(), r.fingerprints.end(), seg["fingerprint"]) ==
                r.fingerprints.end())
          r.fingerprints.push_back(seg["fingerprint"].get<std::string>());
  }
  r.data = data;
  for (const auto& f : eval_files)
    if (std::filesystem::exists(dir + "/" + f)) {
      ReadEvaluation(f, &r);
      break;
    }
  if (!r.has_eval()) ReadEvaluation("", &r);
  const nlohmann::json sp = ReadJson(dir + "/sweep_point.json", false);
  if (!sp.is_null()) {
    HARMODT_REQUIRE(sp.is_object() && sp.contains("point") && sp["point"].is_object(),
                    "'{}/sweep_point.json': expected {{\"sweep\": DIR, \"point\": {{KEY: VALUE, ...}}}}",
                    dir);
    r.sweep = sp.value("sweep", "");
    for (auto it = sp["point"].begin(); it != sp["point"].end(); ++it)
      r.sweep_point[it.key()] = SweepValueText(it.value());
    if (sp.contains("grid") && sp["grid"].is_object())
      for (auto it = sp["grid"].begin(); it != sp["grid"].end(); ++it)
        if (it.value().is_array())
          for (const auto& v : it.value()) r.sweep_grid[it.key()].push_back(SweepValueText(v));
    const std::string point = norm.parent_path().filename().string();
    const std::string method = norm.parent_path().parent_path().filename().string();
    if (!r.sweep_point.empty() && !point.empty() && !method.empty())
      r.name = method + "/" + point + "/" + r.name;
  }
  core::ForEachJsonLine(dir + "/metrics.jsonl", [&](const nlohmann::json& j) {
    const double step = j.value("step", 0.0);
    if (j.contains("train/loss") && j["train/loss"].is_number())
      r.loss.push_back({step, j["train/loss"].get<double>()});
    if (j.contains("masks/harmony") && j["masks/harmony"].is_number())
      r.harmony.push_back({step, j["masks/harmony"].get<double>()});
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key().rfind("masks/", 0) == 0 && it.key() != "masks/harmony" && it.value().is_number())
        r.mask_metrics[it.key()].push_back({step, it.value().get<double>()});
    if (j.contains("masks/per_task") && j["masks/per_task"].is_object()) {
      const nlohmann::json& pt = j["masks/per_task"];
      const auto numbers = [&](const char* k, std::vector<double>* out) {
        if (!pt.contains(k) || !pt[k].is_array()) return;
        out->clear();
        for (const auto& v : pt[k])
          if (v.is_number()) out->push_back(v.get<double>());
      };
      numbers("soft_density", &r.soft_density);
      numbers("soft_share", &r.soft_share);
      numbers("support_density", &r.support_density);
    }
  });
  core::ForEachJsonLine(dir + "/eval_history.jsonl", [&](const nlohmann::json& j) {
    if (j.value("split", "") != "train") return;
    if (j["mean"].is_number()) r.eval_curve.push_back({j.value("step", 0.0), j["mean"].get<double>()});
    std::map<std::string, double> tasks;
    if (j.contains("tasks") && j["tasks"].is_object())
      for (auto it = j["tasks"].begin(); it != j["tasks"].end(); ++it)
        if (it.value().is_number()) tasks[it.key()] = it.value().get<double>();
    r.history_tasks.push_back(std::move(tasks));
  });
  return r;
}

std::vector<RunInfo> LoadRunEvaluations(const std::string& dir, const std::vector<std::string>& eval_files) {
  const RunInfo first = LoadRunInfo(dir, {});
  std::vector<RunInfo> out;
  std::map<std::string, std::string> file_of;  // row label -> the file that gave it
  for (const auto& f : eval_files) {
    if (!std::filesystem::exists(dir + "/" + f)) continue;
    RunInfo r = first;
    ReadEvaluation(f, &r);
    r.repeat = !out.empty();
    const auto [it, fresh] = file_of.emplace(r.Label(), f);
    HARMODT_REQUIRE(fresh,
                    "--eval-each: '{}/{}' and '{}' give the same row ('{}'), which would pair with itself; "
                    "report them separately",
                    dir, it->second, f, r.Label());
    out.push_back(std::move(r));
  }
  if (out.empty()) out.push_back(first);
  return out;
}

double Jaccard(const std::vector<uint64_t>& a, const std::vector<uint64_t>& b) {
  int64_t in = 0, un = 0;
  for (size_t k = 0; k < a.size() && k < b.size(); ++k) {
    in += __builtin_popcountll(a[k] & b[k]);
    un += __builtin_popcountll(a[k] | b[k]);
  }
  return un ? static_cast<double>(in) / un : 1.0;
}

int64_t Hamming(const std::vector<uint64_t>& a, const std::vector<uint64_t>& b) {
  int64_t d = 0;
  for (size_t k = 0; k < a.size() && k < b.size(); ++k) d += __builtin_popcountll(a[k] ^ b[k]);
  return d;
}

}  // namespace harmodt::report
