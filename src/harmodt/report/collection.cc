#include "harmodt/report/collection.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/report/plot.h"

namespace harmodt::report {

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
  std::set<std::string> keys;
  for (const TaskSummary& s : tasks) {
    md += fmt::format("| {} | {} | {:.0f} | {:.2f} | {:.2f} | {:.2f} |\n", s.task, s.episodes, s.env_steps,
                      s.first, s.last, s.best);
    for (const auto& [k, v] : s.last_terms) keys.insert(k);
  }
  if (!keys.empty()) {
    md +=
        "\nPer task: each reward term (the curve's `terms/KEY`, a per-step mean over the episode), "
        "averaged over the last 10% of its episodes.\n\n| task |";
    for (const auto& k : keys) md += " " + k + " |";
    md += "\n|---|";
    for (size_t i = 0; i < keys.size(); ++i) md += "---|";
    md += "\n";
    for (const TaskSummary& s : tasks) {
      md += "| " + s.task + " |";
      for (const auto& k : keys) {
        const auto it = s.last_terms.find(k);
        md += it == s.last_terms.end() ? " - |" : fmt::format(" {:.3f} |", it->second);
      }
      md += "\n";
    }
  }
  const std::string path = out_dir + "/" + name + ".md";
  core::WriteFileAtomic(path, [&](std::ostream& o) { o << md; });
  return path;
}

}  // namespace harmodt::report
