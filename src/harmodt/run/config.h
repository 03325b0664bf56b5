// The resolved configuration of a training run: groups model.*, masks.*, train.*, data.*, each a
// struct with defaults and one doc line per field (core/config.h derives JSON I/O, --set
// overrides and help from them). Written beside the run as DIR/config.json.
#pragma once
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <set>
#include <string>
#include <vector>

#include "harmodt/core/config.h"
#include "harmodt/data/sampler.h"
#include "harmodt/iql/config.h"
#include "harmodt/masks/config.h"
#include "harmodt/model/config.h"

namespace harmodt::run {

struct TrainConfig {
  int64_t steps = 2000;
  int batch_size = 8;
  double lr = 1e-4;
  double weight_decay = 1e-4;
  int64_t warmup = 10000;
  double grad_clip = 0.25;
  std::string task_order = "round_robin";
  int tasks_per_iter = 1;
  int64_t seed = 0;
  int threads = 0;
  std::string device = "cpu";
  int64_t log_every = 100;
  int64_t checkpoint_every = 1000;
  int64_t eval_every = 0;
  int eval_episodes = 5;
  std::string kernels = "fused";
  std::string precision = "fp32";

  template <class V>
  void Visit(V& v) {
    v("steps", steps, "E, total training iterations");
    v("batch_size", batch_size, "segments per iteration (all from one task)");
    v("lr", lr, "AdamW learning rate");
    v("weight_decay", weight_decay, "AdamW decoupled weight decay");
    v("warmup", warmup, "linear warm-up steps (default for `harmodt train`: train.steps / 10)");
    v("grad_clip", grad_clip, "gradient-norm clip (0 = off)");
    v("task_order", task_order, "round_robin or uniform task sampling per iteration");
    v("tasks_per_iter", tasks_per_iter,
      "B, different tasks per iteration: their masked gradients are summed into one step "
      "(docs/distributed.md)");
    v("seed", seed, "run seed (init, masks, sampling, dropout)");
    v("threads", threads, "intra-op threads (0 = all cores)");
    v("device", device, "cpu or cuda");
    v("log_every", log_every, "metrics.jsonl and progress interval in steps");
    v("checkpoint_every", checkpoint_every, "checkpoint interval in steps");
    v("eval_every", eval_every, "online evaluation every n steps into eval_history.jsonl (0 = off)");
    v("eval_episodes", eval_episodes, "episodes per task (seed 0) for the periodic evaluation");
    v("kernels", kernels,
      "the CPU step's transformer blocks: fused (forward and backward each one pass per half batch, "
      "docs/architecture.md) or libtorch (LibTorch's ops: the reference, and always on CUDA)");
    v("precision", precision,
      "the fused blocks' linear products: fp32, or bf16 (bf16 operands, fp32 sums; fp32 weights and Adam "
      "moments; needs AVX512_BF16 and train.kernels = fused; docs/performance.md)");
  }
  void Validate() const;
};

struct RunConfig {
  std::string method = "harmodt-f";  // harmodt-f | harmodt-m | harmodt-r | harmodt-s | prompt-dt | mtdt |
                                     // mtbc | mtiql (run/method.h)
  std::string data = "synthetic";    // dataset file, or "synthetic"
  model::ModelConfig model;
  masks::MaskConfig masks;
  TrainConfig train;
  data::SamplerConfig sampler;
  iql::IqlConfig iql;  // --method mtiql only (docs/mtiql.md); other methods refuse iql.* keys

  // The groups as JSON; the iql group only for --method mtiql (the other methods' files stay as they were).
  nlohmann::json ToJson();
  // Applies a config file's JSON (groups model, masks, train, data); UsageError naming bad keys.
  void ApplyJson(const nlohmann::json& j);
  // Applies a JSON config file; UsageError naming `flag`, the file and the bad key.
  void ApplyFile(const std::string& path, const std::string& flag = "--config");
  // Applies "group.key=value" overrides; presets (model.preset) first, then the rest in order.
  void ApplyOverrides(const std::vector<std::string>& sets);
  // The "group.key" names a config file (ApplyJson, ApplyFile) or an override set.
  std::set<std::string> given;
  // Makes the schedule fit the run's length (`harmodt train`, harmodt.train): train.warmup and
  // masks.interval, when not given, become train.steps / 10 (at least 1 for the interval), so the
  // learning rate reaches train.lr and HarmoDT-F/M update their masks about ten times. A resumed
  // run (`resumed`, its checkpoint's config) keeps its own values instead. The paper's 10000 and
  // 5000 (of 1e6 iterations) are given explicitly (docs/training.md).
  void FollowSteps(const RunConfig* resumed = nullptr);
  void Validate() const;
  // Settings that are valid but silently waste a run (e.g. a warm-up longer than the run, or no
  // mask update before the end for HarmoDT-F/M), one sentence each naming the keys.
  std::vector<std::string> Warnings() const;
  // Every key with its doc and current value (for `harmodt train --help-config`).
  std::vector<core::FieldInfo> List();
};

// The keys whose values differ between `a` and `b`, as "group.key (A -> B)" in key order ("method"
// and "dataset" are keys of their own).
std::vector<std::string> ChangedKeys(const RunConfig& a, const RunConfig& b);
// Keys a resumed run may change without being asked: how often to log, checkpoint and evaluate, and
// the thread count; never what the weights are trained towards.
bool IsOperationalKey(const std::string& key);

}  // namespace harmodt::run
