// The resolved configuration of a training run: groups model.*, masks.*, train.*, data.*, each a
// struct with defaults and one doc line per field (core/config.h derives JSON I/O, --set
// overrides and help from them). Written beside the run as DIR/config.json.
#pragma once
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "harmodt/core/config.h"
#include "harmodt/data/sampler.h"
#include "harmodt/model/config.h"

namespace harmodt::train {

struct MaskConfig {
  double sparsity = 0.2;        // S: share of masked-off entries per task (ERK init)
  int64_t interval = 5000;      // t_m: iterations between mask updates
  double eta_min = 0;           // alpha_t lower bound (entries changed per update)
  double eta_max = 100;         // alpha_t upper bound
  double lambda = 10;           // balance factor of the harmony score (eq. 11)
  double agreement_weight = 1;  // weight on the agreement term in the paper form
  std::string score = "paper";  // pruning-score form: paper | reference | normalized | rank (mask_updater.h)
  double gamma = 10;            // weight on the agreement term in the reference form
  std::string scope =
      "blocks";          // blocks (every block tensor + final LN) | block_weights (2-D block matrices)
  int grad_batches = 1;  // batches per task for the mask-update gradients
  double unseen_threshold = 25;  // eq. 14 vote threshold for unseen tasks
  int64_t harmony_every = 0;  // also log the averaged harmony score every n steps (0 = only at mask updates)

  template <class V>
  void Visit(V& v) {
    v("sparsity", sparsity, "S, share of inactive entries per task mask, in [0, 1)");
    v("interval", interval, "t_m, iterations between mask updates");
    v("eta_min", eta_min, "lower bound of alpha_t (entries changed per update)");
    v("eta_max", eta_max, "upper bound of alpha_t");
    v("lambda", lambda, "balance factor lambda between agreement and importance (eq. 11)");
    v("agreement_weight", agreement_weight, "weight on the agreement score in the paper form (paper: 1)");
    v("score", score,
      "pruning score: paper (A + lambda I, eq. 11), reference (gamma A + g_bar^2, the authors' code), "
      "normalized (z-scored A + lambda z-scored I) or rank (rank A + lambda rank I)");
    v("gamma", gamma, "weight on the agreement score in the reference form (the authors' code: 10)");
    v("scope", scope, "masked set: blocks (all block tensors + final LN) or block_weights");
    v("grad_batches", grad_batches, "batches per task for the mask-update gradients");
    v("unseen_threshold", unseen_threshold, "eq. 14 threshold: keep entries with more votes than this");
    v("harmony_every", harmony_every, "log the averaged harmony score every n steps (0 = at mask updates)");
  }
  void Validate() const;
};

struct TrainConfig {
  int64_t steps = 2000;  // E: total iterations (one task per iteration)
  int batch_size = 8;
  double lr = 1e-4;
  double weight_decay = 1e-4;
  int64_t warmup = 10000;                  // linear learning-rate warm-up steps
  double grad_clip = 0.25;                 // gradient-norm clip (0 = off)
  std::string task_order = "round_robin";  // round_robin | uniform
  int64_t seed = 0;
  int threads = 0;  // intra-op threads (0 = all cores)
  std::string device = "cpu";
  int64_t log_every = 100;
  int64_t checkpoint_every = 1000;
  int64_t eval_every = 0;  // online evaluation interval in steps (0 = off)
  int eval_episodes = 5;   // episodes per task for the periodic evaluation

  template <class V>
  void Visit(V& v) {
    v("steps", steps, "E, total training iterations");
    v("batch_size", batch_size, "segments per iteration (all from one task)");
    v("lr", lr, "AdamW learning rate");
    v("weight_decay", weight_decay, "AdamW decoupled weight decay");
    v("warmup", warmup, "linear warm-up steps");
    v("grad_clip", grad_clip, "gradient-norm clip (0 = off)");
    v("task_order", task_order, "round_robin or uniform task sampling per iteration");
    v("seed", seed, "run seed (init, masks, sampling, dropout)");
    v("threads", threads, "intra-op threads (0 = all cores)");
    v("device", device, "cpu or cuda");
    v("log_every", log_every, "metrics.jsonl and progress interval in steps");
    v("checkpoint_every", checkpoint_every, "checkpoint interval in steps");
    v("eval_every", eval_every, "online evaluation every n steps into eval_history.jsonl (0 = off)");
    v("eval_episodes", eval_episodes, "episodes per task (seed 0) for the periodic evaluation");
  }
  void Validate() const;
};

struct RunConfig {
  std::string method = "harmodt-f";  // harmodt-f | harmodt-m | harmodt-r | prompt-dt | mtdt
  std::string data = "synthetic";    // dataset file, or "synthetic"
  model::ModelConfig model;
  MaskConfig masks;
  TrainConfig train;
  data::SamplerConfig sampler;

  nlohmann::json ToJson();
  // Applies a config file's JSON (groups model, masks, train, data); UsageError naming bad keys.
  void ApplyJson(const nlohmann::json& j);
  // Applies "group.key=value" overrides; presets (model.preset) first, then the rest in order.
  void ApplyOverrides(const std::vector<std::string>& sets);
  void Validate() const;
  // Settings that are valid but silently waste a run (e.g. a warm-up longer than the run, or no
  // mask update before the end for HarmoDT-F/M), one sentence each naming the keys.
  std::vector<std::string> Warnings() const;
  // Every key with its doc and current value (for `harmodt train --help-config`).
  std::vector<core::FieldInfo> List();
};

}  // namespace harmodt::train
