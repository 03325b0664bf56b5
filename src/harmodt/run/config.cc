// The run configuration: its JSON form, --set overrides, validation, warnings and the defaults that
// follow the run's length.
#include "harmodt/run/config.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "harmodt/masks/mask_updater.h"
#include "harmodt/run/method.h"

namespace harmodt::run {

std::vector<std::string> RunConfig::Warnings() const {
  std::vector<std::string> w;
  if (train.warmup > train.steps)
    w.push_back(fmt::format(
        "train.warmup {} is longer than train.steps {}: the learning rate never reaches train.lr (it ends at "
        "{:.2e}); set train.warmup to about a tenth of the run",
        train.warmup, train.steps,
        train.lr * static_cast<double>(train.steps) / static_cast<double>(train.warmup)));
  const MethodSpec m = ParseMethod(method);
  if (m.iql) {  // the transformer's optimiser and the masks are not MTIQL's (docs/mtiql.md)
    std::vector<std::string> unread;
    for (const std::string& k : given)
      if (k.rfind("masks.", 0) == 0 || k == "train.batch_size" || k == "train.lr" ||
          k == "train.weight_decay" || k == "train.warmup" || k == "train.grad_clip")
        unread.push_back(k);
    if (!unread.empty())
      w.push_back(fmt::format("mtiql does not read {}: its settings are iql.* (docs/mtiql.md)",
                              fmt::join(unread, ", ")));
  }
  if (m.update_masks && masks.interval > train.steps)
    w.push_back(
        fmt::format("masks.interval {} is longer than train.steps {}: {} never updates its masks and equals "
                    "harmodt-r; set "
                    "masks.interval so that several updates happen",
                    masks.interval, train.steps, method));
  return w;
}

void TrainConfig::Validate() const {
  HARMODT_REQUIRE(steps >= 1, "train.steps must be >= 1 (got {})", steps);
  HARMODT_REQUIRE(batch_size >= 1, "train.batch_size must be >= 1 (got {})", batch_size);
  HARMODT_REQUIRE(lr > 0, "train.lr must be > 0 (got {})", lr);
  HARMODT_REQUIRE(weight_decay >= 0, "train.weight_decay must be >= 0");
  HARMODT_REQUIRE(warmup >= 0, "train.warmup must be >= 0");
  HARMODT_REQUIRE(grad_clip >= 0, "train.grad_clip must be >= 0");
  HARMODT_REQUIRE(task_order == "round_robin" || task_order == "uniform",
                  "train.task_order '{}': expected round_robin or uniform", task_order);
  HARMODT_REQUIRE(tasks_per_iter >= 1, "train.tasks_per_iter must be >= 1 (got {})", tasks_per_iter);
  HARMODT_REQUIRE(seed >= 0, "train.seed must be >= 0");
  HARMODT_REQUIRE(kernels == "fused" || kernels == "libtorch",
                  "train.kernels '{}': expected fused or libtorch", kernels);
  HARMODT_REQUIRE(precision == "fp32" || precision == "bf16", "train.precision '{}': expected fp32 or bf16",
                  precision);
  HARMODT_REQUIRE(
      precision == "fp32" || (kernels == "fused" && device == "cpu"),
      "train.precision = bf16 is a mode of the fused CPU blocks: it needs train.kernels = fused and "
      "train.device = cpu (got {} and {})",
      kernels, device);
  HARMODT_REQUIRE(threads >= 0, "train.threads must be >= 0");
  HARMODT_REQUIRE(log_every >= 1 && checkpoint_every >= 1,
                  "train.log_every and train.checkpoint_every must be >= 1");
  HARMODT_REQUIRE(eval_every >= 0, "train.eval_every must be >= 0 (got {})", eval_every);
  HARMODT_REQUIRE(eval_episodes >= 1, "train.eval_episodes must be >= 1 (got {})", eval_episodes);
}

nlohmann::json RunConfig::ToJson() {
  nlohmann::json j;
  j["method"] = method;
  j["dataset"] = data;
  j["model"] = core::GroupToJson(model);
  j["masks"] = core::GroupToJson(masks);
  j["train"] = core::GroupToJson(train);
  j["data"] = core::GroupToJson(sampler);
  if (method == "mtiql") j["iql"] = core::GroupToJson(iql);
  return j;
}

std::vector<std::string> ChangedKeys(const RunConfig& a, const RunConfig& b) {
  const nlohmann::json ja = RunConfig(a).ToJson(), jb = RunConfig(b).ToJson();
  std::vector<std::string> out;
  for (auto it = ja.begin(); it != ja.end(); ++it) {
    const nlohmann::json other = jb.contains(it.key()) ? jb.at(it.key()) : nlohmann::json();
    if (!it.value().is_object() || !other.is_object()) {
      if (it.value() != other)
        out.push_back(it.key() + " (" + it.value().dump() + " -> " + other.dump() + ")");
      continue;
    }
    for (auto f = it.value().begin(); f != it.value().end(); ++f)
      if (f.value() != other.at(f.key()))
        out.push_back(it.key() + "." + f.key() + " (" + f.value().dump() + " -> " + other.at(f.key()).dump() +
                      ")");
  }
  return out;
}

bool IsOperationalKey(const std::string& key) {
  for (const char* k : {"train.log_every", "train.checkpoint_every", "train.eval_every",
                        "train.eval_episodes", "train.threads"})
    if (key == k) return true;
  return false;
}

void RunConfig::ApplyJson(const nlohmann::json& j) {
  HARMODT_REQUIRE(j.is_object(), "config: the top level must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (it.value().is_object())
      for (auto f = it.value().begin(); f != it.value().end(); ++f) given.insert(k + "." + f.key());
    if (k == "method")
      method = it.value().get<std::string>();
    else if (k == "dataset")
      data = it.value().get<std::string>();
    else if (k == "model") {
      if (it.value().contains("preset")) model.ApplyPreset(it.value()["preset"].get<std::string>());
      core::GroupFromJson("model", it.value(), model);
    } else if (k == "masks")
      core::GroupFromJson("masks", it.value(), masks);
    else if (k == "train")
      core::GroupFromJson("train", it.value(), train);
    else if (k == "data")
      core::GroupFromJson("data", it.value(), sampler);
    else if (k == "iql")
      core::GroupFromJson("iql", it.value(), iql);
    else
      core::FailUsage(
          "unknown config key '{}' (groups: method, data, model, masks, train, data_sampler, iql)", k);
  }
}

void RunConfig::ApplyFile(const std::string& path, const std::string& flag) {
  const nlohmann::json j = core::ReadJsonFile(path, flag);
  try {
    ApplyJson(j);
  } catch (const core::UsageError& e) {
    core::FailUsage("{} '{}': {}", flag, path, e.what());
  } catch (const nlohmann::json::exception& e) {
    core::FailUsage("{} '{}': a value has the wrong type ({})", flag, path, e.what());
  }
}

void RunConfig::ApplyOverrides(const std::vector<std::string>& sets) {
  std::vector<core::Override> parsed;
  for (const auto& s : sets) parsed.push_back(core::ParseOverride(s));
  for (const auto& o : parsed)
    if (o.group == "model" && o.name == "preset") model.ApplyPreset(o.value);
  for (const auto& o : parsed) {
    given.insert(o.group + "." + o.name);
    if (o.group == "model" && o.name == "preset") continue;
    bool ok = false;
    if (o.group == "model")
      ok = core::GroupSet("model", model, o.name, o.value);
    else if (o.group == "masks")
      ok = core::GroupSet("masks", masks, o.name, o.value);
    else if (o.group == "train")
      ok = core::GroupSet("train", train, o.name, o.value);
    else if (o.group == "data")
      ok = core::GroupSet("data", sampler, o.name, o.value);
    else if (o.group == "iql")
      ok = core::GroupSet("iql", iql, o.name, o.value);
    HARMODT_REQUIRE(ok, "--set {}.{}: unknown config key (see `harmodt train --help-config`)", o.group,
                    o.name);
  }
}

void RunConfig::FollowSteps(const RunConfig* resumed) {
  if (!given.count("train.warmup")) train.warmup = resumed ? resumed->train.warmup : train.steps / 10;
  if (!given.count("masks.interval"))
    masks.interval = resumed ? resumed->masks.interval : std::max<int64_t>(1, train.steps / 10);
}

void RunConfig::Validate() const {
  const MethodSpec m = ParseMethod(method);
  model.Validate();
  masks.Validate();
  train.Validate();
  sampler.Validate();
  iql.Validate();
  if (!m.iql)
    for (const std::string& k : given)
      HARMODT_REQUIRE(k.rfind("iql.", 0) != 0, "{}: the iql.* keys are settings of --method mtiql, not {}", k,
                      method);
  if (m.iql) {
    HARMODT_REQUIRE(
        train.tasks_per_iter == 1,
        "train.tasks_per_iter = {}: mtiql trains one task per iteration on one process (set it to 1, "
        "no --nproc)",
        train.tasks_per_iter);
    HARMODT_REQUIRE(train.device == "cpu", "train.device '{}': mtiql trains on the cpu", train.device);
    HARMODT_REQUIRE(
        train.precision == "fp32",
        "train.precision = {}: mtiql's networks are LibTorch MLPs without the fused blocks; it trains "
        "in fp32",
        train.precision);
  }
}

std::vector<core::FieldInfo> RunConfig::List() {
  std::vector<core::FieldInfo> out;
  core::GroupList("model", model, out);
  core::GroupList("masks", masks, out);
  core::GroupList("train", train, out);
  core::GroupList("data", sampler, out);
  core::GroupList("iql", iql, out);
  return out;
}

}  // namespace harmodt::run
