#include "harmodt/data/dataset.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "harmodt/core/error.h"
#include "harmodt/data/text_check.h"

namespace harmodt::data {

double Episode::Return() const {
  double r = 0;
  for (float x : rewards) r += x;
  return r;
}

bool Episode::AnySuccess() const {
  return std::any_of(success.begin(), success.end(), [](uint8_t s) { return s != 0; });
}

int64_t TaskData::Transitions() const {
  int64_t n = 0;
  for (const auto& e : episodes) n += e.length;
  return n;
}

int64_t Dataset::Transitions() const {
  int64_t n = 0;
  for (const auto& t : tasks) n += t.Transitions();
  return n;
}

int Dataset::TaskIndex(const std::string& name) const {
  for (size_t i = 0; i < tasks.size(); ++i)
    if (tasks[i].name == name) return static_cast<int>(i);
  return -1;
}

static void ValidateEpisode(const std::string& origin, const std::string& task, const char* set, size_t idx,
                            const Episode& e, int S, int A, int horizon) {
  const auto where = [&](const char* key) {
    return fmt::format("'{}': task '{}', {}[{}], key '{}'", origin, task, set, idx, key);
  };
  HARMODT_REQUIRE(e.length > 0, "{}: empty episode", where("length"));
  HARMODT_REQUIRE(horizon == 0 || e.length <= horizon,
                  "{}: the episode has {} steps, more than the dataset's horizon {} (hint: the horizon "
                  "attribute is wrong, or episodes were joined; a horizon must be at least the longest "
                  "episode)",
                  where("length"), e.length, horizon);
  const size_t T = static_cast<size_t>(e.length);
  HARMODT_REQUIRE(e.obs.size() == T * S, "{}: has {} values, expected {} x {}", where("observations"),
                  e.obs.size(), T, S);
  HARMODT_REQUIRE(e.actions.size() == T * A, "{}: has {} values, expected {} x {}", where("actions"),
                  e.actions.size(), T, A);
  HARMODT_REQUIRE(e.rewards.size() == T, "{}: has {} values, expected {}", where("rewards"), e.rewards.size(),
                  T);
  HARMODT_REQUIRE(e.terminals.size() == T, "{}: has {} values, expected {}", where("terminals"),
                  e.terminals.size(), T);
  HARMODT_REQUIRE(e.truncations.size() == T, "{}: has {} values, expected {}", where("truncations"),
                  e.truncations.size(), T);
  HARMODT_REQUIRE(e.success.size() == T, "{}: has {} values, expected {}", where("success"), e.success.size(),
                  T);
  auto finite = [](const std::vector<float>& v) {
    return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
  };
  HARMODT_REQUIRE(finite(e.obs), "{}: contains NaN or Inf", where("observations"));
  HARMODT_REQUIRE(finite(e.actions), "{}: contains NaN or Inf", where("actions"));
  HARMODT_REQUIRE(finite(e.rewards), "{}: contains NaN or Inf", where("rewards"));
}

ExtremeValue FindExtremeValue(const Episode& e, int act_dim) {
  ExtremeValue x;
  const auto scan = [&](const char* key, const std::vector<float>& v, int width) {
    for (size_t i = 0; i < v.size() && !x.found; ++i)
      if (std::fabs(v[i]) > kMaxValueMagnitude) {
        x = {true, key, static_cast<int64_t>(i / width), static_cast<int>(i % width), v[i]};
      }
  };
  scan("rewards", e.rewards, 1);
  scan("actions", e.actions, std::max(act_dim, 1));
  return x;
}

ActionsOutside CountActionsOutside(const Dataset& ds, const std::vector<float>& low,
                                   const std::vector<float>& high) {
  HARMODT_REQUIRE(low.size() == size_t(ds.act_dim) && high.size() == size_t(ds.act_dim),
                  "action box has {} / {} bounds for act_dim {}", low.size(), high.size(), ds.act_dim);
  ActionsOutside r;
  double worst_by = 0;  // how far the worst value lies outside
  const auto scan = [&](const std::string& task, const Episode& e) {
    for (size_t i = 0; i < e.actions.size(); ++i) {
      const int c = static_cast<int>(i % ds.act_dim);
      const double a = e.actions[i], by = std::max(low[c] - a, a - high[c]);
      if (by <= 0) continue;
      ++r.count;
      if (by > worst_by) worst_by = by, r.worst = a, r.task = task, r.column = c;
    }
    r.values += static_cast<int64_t>(e.actions.size());
  };
  for (const TaskData& t : ds.tasks) {
    for (const Episode& e : t.episodes) scan(t.name, e);
    for (const Episode& e : t.prompts) scan(t.name, e);
  }
  return r;
}

std::string ExtremeValue::Describe() const {
  return fmt::format(
      "|value| {:g} at step {}{} is above {:g}, which no environment produces", std::fabs(value), step,
      std::string(key) == "actions" ? fmt::format(", column {}", column) : "", kMaxValueMagnitude);
}

// Refuses a label or name that is not short UTF-8 text (corrupted metadata, or another encoding).
static void ValidateText(const std::string& origin, const std::string& what, const std::string& text) {
  const std::string problem = TextProblem(text, kMaxNameBytes);
  HARMODT_REQUIRE(problem.empty(),
                  "'{}': {} '{}' is not valid text: {} (hint: the file's metadata is damaged, or its writer "
                  "used another encoding; names and labels are UTF-8 without control characters)",
                  origin, what, Printable(text.substr(0, 64)), problem);
}

static void ValidateMetadata(const std::string& origin, const Dataset& ds) {
  ValidateText(origin, "family", ds.family);
  ValidateText(origin, "collector", ds.collector);
  ValidateText(origin, "quality", ds.quality);
  HARMODT_REQUIRE(ds.horizon >= 0, "'{}': horizon must not be negative (got {})", origin, ds.horizon);
  HARMODT_REQUIRE(std::isfinite(ds.return_scale) && ds.return_scale > 0,
                  "'{}': return_scale must be positive and finite (got {})", origin, ds.return_scale);
  HARMODT_REQUIRE(std::isfinite(ds.target_return), "'{}': target_return must be finite (got {})", origin,
                  ds.target_return);
  for (const auto& t : ds.tasks) {
    ValidateText(origin, "task name", t.name);
    for (const auto& [k, v] : t.params) {
      ValidateText(origin, fmt::format("task '{}': parameter name", Printable(t.name)), k);
      HARMODT_REQUIRE(std::isfinite(v),
                      "'{}': task '{}': parameter '{}' is {}, not a finite number (hint: the file's metadata "
                      "is damaged; a task parameter such as a goal velocity is a finite number)",
                      origin, t.name, k, v);
    }
  }
}

void Dataset::Validate(const std::string& origin) const {
  HARMODT_REQUIRE(format_version == kFormatVersion, "'{}': unknown format version {} (this build reads {})",
                  origin, format_version, kFormatVersion);
  HARMODT_REQUIRE(obs_dim > 0 && act_dim > 0, "'{}': obs_dim and act_dim must be positive (got {}, {})",
                  origin, obs_dim, act_dim);
  HARMODT_REQUIRE(!tasks.empty(), "'{}': the dataset has no tasks", origin);
  ValidateMetadata(origin, *this);
  for (const auto& t : tasks) {
    HARMODT_REQUIRE(!t.episodes.empty(), "'{}': task '{}' has no episodes", origin, t.name);
    for (size_t i = 0; i < t.episodes.size(); ++i)
      ValidateEpisode(origin, t.name, "episodes", i, t.episodes[i], obs_dim, act_dim, horizon);
    for (size_t i = 0; i < t.prompts.size(); ++i)
      ValidateEpisode(origin, t.name, "prompts", i, t.prompts[i], obs_dim, act_dim, horizon);
  }
}

std::string LongEpisodeWarning(const std::string& origin, const Dataset& ds, int max_ep_len) {
  int64_t longer = 0, episodes = 0;
  int longest = 0;
  for (const auto& t : ds.tasks)
    for (const auto* set : {&t.episodes, &t.prompts})
      for (const Episode& e : *set) {
        longer += e.length > max_ep_len;
        ++episodes;
        longest = std::max(longest, e.length);
      }
  if (longer == 0) return "";
  return fmt::format(
      "{}: {} of {} episodes are longer than model.max_ep_len {} (the longest has {} steps): their timesteps "
      "from {} on share one embedding row (set model.max_ep_len={} to give each its own)",
      origin, longer, episodes, max_ep_len, longest, max_ep_len - 1, longest);
}

static StateStats StatsOver(const Dataset& ds, int first, int last) {
  const int S = ds.obs_dim;
  std::vector<double> sum(S, 0.0), sq(S, 0.0);
  int64_t n = 0;
  for (int t = first; t < last; ++t) {
    for (const auto& e : ds.tasks[t].episodes) {
      for (int k = 0; k < e.length; ++k) {
        const float* o = &e.obs[static_cast<size_t>(k) * S];
        for (int d = 0; d < S; ++d) {
          sum[d] += o[d];
          sq[d] += static_cast<double>(o[d]) * o[d];
        }
      }
      n += e.length;
    }
  }
  StateStats st;
  st.mean.resize(S);
  st.std.resize(S);
  for (int d = 0; d < S; ++d) {
    double m = n ? sum[d] / n : 0.0;
    double var = n ? std::max(0.0, sq[d] / n - m * m) : 0.0;
    st.mean[d] = static_cast<float>(m);
    st.std[d] = static_cast<float>(std::sqrt(var) + 1e-6);
  }
  return st;
}

StateStats ComputeStateStats(const Dataset& ds, int task) { return StatsOver(ds, task, task + 1); }
StateStats ComputeGlobalStateStats(const Dataset& ds) {
  return StatsOver(ds, 0, static_cast<int>(ds.tasks.size()));
}

ReturnStats ComputeReturnStats(const TaskData& task) {
  ReturnStats r;
  r.episodes = static_cast<int64_t>(task.episodes.size());
  if (task.episodes.empty()) return r;
  r.max_return = -std::numeric_limits<double>::infinity();
  r.min_return = std::numeric_limits<double>::infinity();
  int64_t succ = 0;
  for (const auto& e : task.episodes) {
    double ret = e.Return();
    r.mean_return += ret;
    r.max_return = std::max(r.max_return, ret);
    r.min_return = std::min(r.min_return, ret);
    r.transitions += e.length;
    succ += e.AnySuccess() ? 1 : 0;
  }
  r.mean_return /= static_cast<double>(r.episodes);
  r.success_share = static_cast<double>(succ) / static_cast<double>(r.episodes);
  return r;
}

}  // namespace harmodt::data
