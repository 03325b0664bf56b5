#include "harmodt/report/collection.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/config.h"
#include "harmodt/core/error.h"
#include "harmodt/report/plot.h"

namespace harmodt::report {

namespace {

// The final policies of the curve's tasks from the collection's report beside it, if there is one.
void ReadFinalPolicies(const std::string& curve_path, CollectionCurves* c) {
  const std::string suffix = ".curve.jsonl";
  if (curve_path.size() <= suffix.size() ||
      curve_path.compare(curve_path.size() - suffix.size(), suffix.size(), suffix) != 0)
    return;
  const std::string path = curve_path.substr(0, curve_path.size() - suffix.size()) + ".report.json";
  if (!std::filesystem::exists(path)) return;
  const nlohmann::json j = core::ReadJsonFile(path, "--collection's report");
  HARMODT_REQUIRE(j.is_object() && j.contains("tasks") && j["tasks"].is_object(),
                  "'{}': expected a collection report (a JSON object with \"tasks\"), the report of '{}'",
                  path, curve_path);
  c->report = path;
  for (const std::string& t : c->tasks) {
    if (!j["tasks"].contains(t)) continue;
    const nlohmann::json& r = j["tasks"][t];
    HARMODT_REQUIRE(r.is_object() && r.contains("final_policy") && r["final_policy"].is_object() &&
                        r["final_policy"].contains("mean_return") &&
                        r["final_policy"]["mean_return"].is_number(),
                    "'{}': task {} has no final_policy.mean_return", path, t);
    const nlohmann::json& fin = r["final_policy"];
    FinalPolicy f;
    if (fin.contains("episodes") && fin["episodes"].is_number()) f.episodes = fin["episodes"].get<int>();
    f.mean_return = fin["mean_return"].get<double>();
    if (r.contains("final_terms") && r["final_terms"].is_object())
      for (const auto& [k, v] : r["final_terms"].items())
        if (v.is_number()) f.terms[k] = v.get<double>();
    c->final_policy[t] = std::move(f);
  }
}

// A markdown table: one row per task of `values`, in `tasks` order; first the `lead` columns
// (headers, and each task's cells), then one column per key of `values` ("-" where a task lacks it).
using Lead = std::pair<std::vector<std::string>, std::map<std::string, std::vector<std::string>>>;
std::string TermTable(const std::vector<std::string>& tasks,
                      const std::map<std::string, std::map<std::string, double>>& values, const Lead& lead) {
  std::set<std::string> keys;
  for (const auto& [t, m] : values)
    for (const auto& [k, v] : m) keys.insert(k);
  std::string md = "| task |", rule = "|---|";
  for (const auto& h : lead.first) md += " " + h + " |", rule += "---|";
  for (const auto& k : keys) md += " " + k + " |", rule += "---|";
  md += "\n" + rule + "\n";
  for (const std::string& t : tasks) {
    const auto row = values.find(t);
    if (row == values.end()) continue;
    md += "| " + t + " |";
    if (!lead.first.empty())
      for (const auto& cell : lead.second.at(t)) md += " " + cell + " |";
    for (const auto& k : keys) {
      const auto it = row->second.find(k);
      md += it == row->second.end() ? " - |" : fmt::format(" {:.3f} |", it->second);
    }
    md += "\n";
  }
  return md;
}

}  // namespace

CollectionCurves ReadCollectionCurves(const std::string& path) {
  std::ifstream in(path);
  HARMODT_REQUIRE(in.good(), "cannot open '{}' (a SAC collection's FILE.h5.curve.jsonl)", path);
  CollectionCurves c;
  c.source = path;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    HARMODT_REQUIRE(j.is_object() && j.contains("task") && j["task"].is_string() && j.contains("env_steps") &&
                        j["env_steps"].is_number() && j.contains("charts/episode_return") &&
                        j["charts/episode_return"].is_number(),
                    "'{}' line {}: expected a JSON object with task, env_steps and charts/episode_return",
                    path, n);
    const std::string task = j["task"];
    if (!c.returns.count(task)) c.tasks.push_back(task);
    c.returns[task].emplace_back(j["env_steps"].get<double>(), j["charts/episode_return"].get<double>());
    std::map<std::string, double> terms;
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key().rfind("terms/", 0) == 0 && it.value().is_number())
        terms[it.key().substr(6)] = it.value().get<double>();
    c.terms[task].push_back(std::move(terms));
  }
  HARMODT_REQUIRE(!c.tasks.empty(), "'{}' holds no episode", path);
  ReadFinalPolicies(path, &c);
  return c;
}

Series MeanOverTasks(const CollectionCurves& c, int bins) {
  HARMODT_REQUIRE(bins >= 1, "MeanOverTasks: bins must be >= 1");
  double xmax = 0;
  for (const auto& [t, curve] : c.returns)
    for (const auto& [x, y] : curve) xmax = std::max(xmax, x);
  const double width = xmax > 0 ? xmax / bins : 1;
  Series s(fmt::format("mean of {} tasks, band min-max", c.tasks.size()));
  for (int b = 0; b < bins; ++b) {
    std::vector<double> per_task;
    for (const auto& t : c.tasks) {
      double sum = 0;
      int n = 0;
      for (const auto& [x, y] : c.returns.at(t)) {
        // Bin b holds (b w, (b + 1) w]; the first bin also holds x = 0.
        const int bx = x <= 0 ? 0 : std::min(bins - 1, static_cast<int>(std::ceil(x / width)) - 1);
        if (bx == b) sum += y, ++n;
      }
      if (n > 0) per_task.push_back(sum / n);
    }
    if (per_task.empty()) continue;
    double mean = 0;
    for (double v : per_task) mean += v;
    s.points.emplace_back((b + 1) * width, mean / per_task.size());
    s.lo.push_back(*std::min_element(per_task.begin(), per_task.end()));
    s.hi.push_back(*std::max_element(per_task.begin(), per_task.end()));
  }
  return s;
}

std::vector<TaskSummary> SummarizeTasks(const CollectionCurves& c) {
  std::vector<TaskSummary> out;
  for (const auto& t : c.tasks) {
    const Curve& r = c.returns.at(t);
    TaskSummary s;
    s.task = t;
    s.episodes = static_cast<int>(r.size());
    s.first = r.front().second;
    s.env_steps = r.back().first;
    const size_t tail = (r.size() + 9) / 10;  // the last 10%, rounded up
    for (size_t i = r.size() - tail; i < r.size(); ++i) s.last += r[i].second / tail;
    s.best = r.front().second;
    for (const auto& [x, y] : r) s.best = std::max(s.best, y);
    std::map<std::string, int> count;
    const auto& terms = c.terms.at(t);
    for (size_t i = terms.size() - tail; i < terms.size(); ++i)
      for (const auto& [k, v] : terms[i]) s.last_terms[k] += v, ++count[k];
    for (auto& [k, v] : s.last_terms) v /= count[k];
    out.push_back(s);
  }
  return out;
}

std::string WriteCollectionReport(const CollectionCurves& c, const std::string& out_dir,
                                  const std::string& name) {
  std::filesystem::create_directories(out_dir);
  LinePlot p(fmt::format("SAC learning curves: {}", std::filesystem::path(c.source).filename().string()),
             "environment steps per task", "episode return");
  p.series.push_back(MeanOverTasks(c, 20));
  std::string err;
  HARMODT_REQUIRE(PlotLines(p, out_dir, name, &err), "the learning-curve figure of '{}' failed: {}", c.source,
                  err);
  std::string md = fmt::format("# SAC learning curves: {}\n\n![{}]({}.png)\n\n", c.source, p.title, name);
  md +=
      "Per task: the first episode's return, the mean of the last 10% of its episodes, the best episode.\n\n";
  md += "| task | episodes | env steps | first | last 10% | best |\n|---|---|---|---|---|---|\n";
  const std::vector<TaskSummary> tasks = SummarizeTasks(c);
  std::map<std::string, std::map<std::string, double>> last_terms;
  bool any_terms = false;
  for (const TaskSummary& s : tasks) {
    md += fmt::format("| {} | {} | {:.0f} | {:.2f} | {:.2f} | {:.2f} |\n", s.task, s.episodes, s.env_steps,
                      s.first, s.last, s.best);
    last_terms[s.task] = s.last_terms;
    any_terms = any_terms || !s.last_terms.empty();
  }
  if (any_terms) {
    md +=
        "\nPer task: each reward term (the curve's `terms/KEY`, a per-step mean over the episode), "
        "averaged over the last 10% of its episodes.\n\n";
    md += TermTable(c.tasks, last_terms, {});
  }
  if (!c.final_policy.empty()) {
    std::map<std::string, std::map<std::string, double>> final_terms;
    Lead lead{{"episodes", "mean return"}, {}};
    for (const auto& [t, f] : c.final_policy) {
      final_terms[t] = f.terms;
      lead.second[t] = {std::to_string(f.episodes), fmt::format("{:.2f}", f.mean_return)};
    }
    md += fmt::format(
        "\nPer task: the final policy (its deterministic episodes after the run, from `{}`): the mean "
        "return, and each reward term's per-step mean over their steps.\n\n",
        c.report);
    md += TermTable(c.tasks, final_terms, lead);
  }
  const std::string path = out_dir + "/" + name + ".md";
  core::WriteFileAtomic(path, [&](std::ostream& o) { o << md; });
  return path;
}

}  // namespace harmodt::report
