#include "harmodt/train/trainer.h"

#include <fmt/ranges.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <sstream>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/folder_lock.h"
#include "harmodt/core/rng.h"
#include "harmodt/core/stats.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/masks/movement.h"
#include "harmodt/masks/schedule.h"
#include "harmodt/run/checkpoint.h"
#include "harmodt/run/loader.h"
#include "harmodt/train/metrics_log.h"

namespace harmodt::train {
namespace {

std::atomic<bool> g_stop{false};

torch::Tensor Wrap(std::vector<float>& v, std::vector<int64_t> shape, torch::Device dev) {
  auto t = torch::from_blob(v.data(), shape, torch::kFloat);
  return dev.is_cpu() ? t : t.to(dev);
}
torch::Tensor WrapLong(std::vector<int64_t>& v, std::vector<int64_t> shape, torch::Device dev) {
  auto t = torch::from_blob(v.data(), shape, torch::kLong);
  return dev.is_cpu() ? t : t.to(dev);
}

}  // namespace

void Trainer::RequestStop() { g_stop = true; }

Trainer::Trainer(run::RunConfig cfg, const data::Dataset& ds)
    : cfg_(std::move(cfg)),
      method_(run::ParseMethod(cfg_.method)),
      ds_(ds),
      device_(core::ParseDevice(cfg_.train.device)) {
  cfg_.Validate();
  core::ConfigureTorch(cfg_.train.threads);
  method_.Apply(cfg_);
  const int N = static_cast<int>(ds_.tasks.size());

  torch::manual_seed(core::DeriveSeed(cfg_.train.seed, core::kTagInit));
  model_ = model::PromptDT(cfg_.model, ds_.obs_dim, ds_.act_dim, N);
  model_->to(device_);
  sampler_ =
      std::make_unique<data::SegmentSampler>(ds_, cfg_.sampler, cfg_.model.context, cfg_.model.prompt_length);
  if (method_.masked) {
    set_ = std::make_unique<masks::MaskedParamSet>(model_->BodyParams(), cfg_.masks.scope);
    masks_ = masks::TaskMasks(N, set_->layers());
    masks_.InitErk(cfg_.masks.sparsity, static_cast<uint64_t>(cfg_.train.seed));
    masks_init_ = masks_;
    inputs_ = std::make_unique<masks::UpdateInputsBuilder>(*set_, N);
  }
  masks::MaskedAdamW::Options o;
  o.weight_decay = cfg_.train.weight_decay;
  opt_ = std::make_unique<masks::MaskedAdamW>(model_->AllParams(), set_.get(), o);
  rng_.seed(core::DeriveSeed(cfg_.train.seed, core::kTagSampler));
}

model::TensorBatch Trainer::ToTensors(const data::Batch& cb) const {
  auto& b = const_cast<data::Batch&>(cb);  // from_blob needs non-const pointers; nothing writes through them
  const int64_t B = b.B, K = b.K, P = b.P, S = b.S, A = b.A;
  model::TensorBatch t;
  t.states = Wrap(b.states, {B, K, S}, device_);
  t.actions = Wrap(b.actions, {B, K, A}, device_);
  t.rtg = Wrap(b.rtg, {B, K, 1}, device_);
  t.mask = Wrap(b.mask, {B, K}, device_);
  t.timesteps = WrapLong(b.timesteps, {B, K}, device_);
  t.task_ids = WrapLong(b.task_ids, {B}, device_);
  if (P > 0) {
    t.prompt_states = Wrap(b.prompt_states, {B, P, S}, device_);
    t.prompt_actions = Wrap(b.prompt_actions, {B, P, A}, device_);
    t.prompt_rtg = Wrap(b.prompt_rtg, {B, P, 1}, device_);
    t.prompt_mask = Wrap(b.prompt_mask, {B, P}, device_);
    t.prompt_timesteps = WrapLong(b.prompt_timesteps, {B, P}, device_);
  }
  return t;
}

int Trainer::NextTask() {
  const int N = sampler_->num_tasks();
  if (cfg_.train.task_order == "uniform") return std::uniform_int_distribution<int>(0, N - 1)(rng_);
  return static_cast<int>((step_) % N);  // round robin: task = iter % N (step_ is the 0-based iteration here)
}

double Trainer::LearningRate(int64_t t) const {
  if (cfg_.train.warmup <= 0) return cfg_.train.lr;
  return cfg_.train.lr * std::min(1.0, static_cast<double>(t) / static_cast<double>(cfg_.train.warmup));
}

double Trainer::TrainStep(int task) {
  ++step_;
  sampler_->Sample(task, cfg_.train.batch_size, rng_, &batch_);
  const model::TensorBatch tb = ToTensors(batch_);
  model_->train();
  model_->dropout().Begin(core::DeriveSeed(static_cast<uint64_t>(cfg_.train.seed), core::kTagDropout,
                                           static_cast<uint64_t>(step_)));
  const uint64_t* row = method_.masked ? masks_.row(task) : nullptr;
  // eq. 9: forward with theta * M_i; the gradient lands in the theta * M_i buffers.
  const std::vector<torch::Tensor>* override = row ? &set_->Bind(row) : nullptr;
  auto loss = model::PromptDTImpl::Loss(model_->Forward(tb, override), tb);
  const double value = loss.item<double>();
  if (!std::isfinite(value)) Diverged("the loss is " + std::to_string(value));
  opt_->ZeroGrad();
  if (set_) set_->ZeroGrad();
  loss.backward();
  // Only entries with M_i = 1 (and their Adam moments) change; a non-finite norm changes nothing.
  const double norm = opt_->Step(row, LearningRate(step_), cfg_.train.grad_clip);
  if (!std::isfinite(norm)) Diverged("the gradient norm is " + std::to_string(norm));
  return value;
}

void Trainer::Diverged(const std::string& what) const {
  const std::string kept = saved_step_ < 0 ? "no checkpoint was written yet"
                                           : fmt::format("its checkpoint of step {} is kept", saved_step_);
  throw core::CommandFailed(fmt::format(
      "training diverged at step {}: {}. Nothing of this step was applied or saved; {}. Resume with a lower "
      "learning rate: --set train.lr=X --allow-change train.lr",
      step_, what, kept));
}

std::vector<std::vector<data::Batch>> Trainer::GradientBatches() {
  std::vector<std::vector<data::Batch>> batches(sampler_->num_tasks());
  for (int i = 0; i < sampler_->num_tasks(); ++i) {
    batches[i].resize(cfg_.masks.grad_batches);
    for (auto& b : batches[i]) sampler_->Sample(i, cfg_.train.batch_size, rng_, &b);
  }
  return batches;
}

double Trainer::TaskGradient(int task, const std::vector<data::Batch>& batches, const uint64_t* row,
                             float* out) {
  masks::MaskedParamSet& set = set_ ? *set_ : *dense_set_;
  // Gradients for mask updates and harmony are evaluated without dropout (eval mode).
  model_->eval();
  const int64_t n = set.size();
  std::fill(out, out + n, 0.0f);
  std::vector<float> tmp(n);
  double loss_sum = 0;
  for (const auto& b : batches) {
    const model::TensorBatch tb = ToTensors(b);
    opt_->ZeroGrad();
    set.ZeroGrad();
    const std::vector<torch::Tensor>* override = row ? &set.Bind(row) : nullptr;
    auto loss = model::PromptDTImpl::Loss(model_->Forward(tb, override), tb);
    loss.backward();
    loss_sum += loss.item<double>();
    if (row) {
      set.Gather([&](int l) { return set.Grad(l); }, row, tmp.data());  // g_bar_i = grad * M_i
    } else {
      set.Gather([&](int l) { return set.Param(l).grad(); }, nullptr, tmp.data());  // g_i = grad L(theta)
    }
    for (int64_t j = 0; j < n; ++j) out[j] += tmp[j] / static_cast<float>(batches.size());
  }
  opt_->ZeroGrad();
  set.ZeroGrad();
  return loss_sum / static_cast<double>(batches.size());
}

masks::MaskUpdateStats Trainer::UpdateMasks(int64_t t, masks::HarmonyResult* harmony) {
  const auto batches = GradientBatches();
  const masks::UpdateInputsBuilder::TaskGradientFn grad = [&](int i, const uint64_t* row, float* out) {
    return TaskGradient(i, batches[i], row, out);
  };
  inputs_->FillBank(&masks_, grad);  // g_bar_i and L_i for every task
  if (harmony) *harmony = masks::HarmonyScore(inputs_->bank(), inputs_->num_tasks(), inputs_->size());
  const int64_t alpha = masks::AlphaT(t, cfg_.train.steps, cfg_.masks.eta_min, cfg_.masks.eta_max);
  return masks::MaskUpdater(cfg_.masks.Update(method_.importance)).Step(masks_, inputs_->Inputs(grad), alpha);
}

masks::HarmonyResult Trainer::Harmony() {
  if (!set_ && !dense_set_) {  // unmasked methods: score the dense gradients over the same tensors
    dense_set_ = std::make_unique<masks::MaskedParamSet>(model_->BodyParams(), cfg_.masks.scope);
    inputs_ = std::make_unique<masks::UpdateInputsBuilder>(*dense_set_, sampler_->num_tasks());
  }
  const auto batches = GradientBatches();
  inputs_->FillBank(method_.masked ? &masks_ : nullptr, [&](int i, const uint64_t* row, float* out) {
    return TaskGradient(i, batches[i], row, out);
  });
  return masks::HarmonyScore(inputs_->bank(), inputs_->num_tasks(), inputs_->size());
}

nlohmann::json Trainer::MaskInterval(int64_t t) {
  nlohmann::json rec{{"step", t}};
  nlohmann::json per_task;
  masks::HarmonyResult hr;
  if (method_.update_masks) {
    const auto st = UpdateMasks(t, &hr);
    int64_t changed = 0;
    for (auto c : st.changed) changed += c;
    rec["masks/alpha"] = st.alpha;
    rec["masks/changed"] = changed;
    // At alpha_t = 0 (t = 0 and t = E) nothing is selected, so there are no diagnostics to log.
    if (!st.diag.empty() && st.alpha > 0) {
      std::vector<double> a, i, share;
      for (const auto& d : st.diag)
        a.push_back(d.a_part), i.push_back(d.i_part), share.push_back(d.agreement_share);
      rec["masks/a_part"] = core::Mean(a);
      rec["masks/i_part"] = core::Mean(i);
      rec["masks/agreement_share"] = core::Mean(share);
      per_task["a_part"] = a, per_task["i_part"] = i, per_task["agreement_share"] = share;
    }
  } else {
    hr = Harmony();
  }
  rec["masks/harmony"] = hr.averaged;
  per_task["harmony"] = hr.per_task;
  if (method_.masked) {
    const auto mv = masks::MeasureMovement(masks_, masks_init_);
    rec["masks/density"] = masks_.Density(0);
    rec["masks/changed_since_init"] = core::Mean(mv.changed_since_init);
    rec["masks/self_overlap"] = core::Mean(mv.self_overlap);
    rec["masks/pairwise_overlap"] = mv.pairwise_overlap;
    rec["masks/random_overlap"] = mv.random_overlap;
    per_task["changed_since_init"] = mv.changed_since_init;
    per_task["self_overlap"] = mv.self_overlap;
  }
  rec["masks/per_task"] = per_task;
  return rec;
}

run::Checkpoint Trainer::Header() const {
  run::Checkpoint c;
  c.cfg = cfg_;
  c.step = step_;
  c.optimizer_step = opt_->step();
  std::ostringstream rs;
  rs << rng_;
  c.rng = rs.str();
  c.obs_dim = ds_.obs_dim, c.act_dim = ds_.act_dim;
  c.family = ds_.family;
  c.return_scale = ds_.return_scale, c.target_return = ds_.target_return;
  c.horizon = ds_.horizon;
  for (int i = 0; i < sampler_->num_tasks(); ++i) {
    c.task_names.push_back(ds_.tasks[i].name);
    c.stats.push_back(sampler_->stats(i));
  }
  c.masked = method_.masked;
  if (method_.masked) c.mask_layers = masks_.layers();
  c.best_step = best_step_, c.best_score = best_score_;
  return c;
}

run::Snapshot Trainer::Snapshot() { return run::SnapshotOf(Header(), model_.get(), set_.get(), &masks_); }

void Trainer::SaveCheckpoint(const std::string& path) {
  Header().Save(path, {opt_->params(), &opt_->exp_avg(), &opt_->exp_avg_sq(), &masks_.mutable_bits()});
  saved_step_ = step_;
}

void Trainer::KeepIfBest(int64_t t, double score, const std::string& path) {
  if (best_step_ >= 0 && !(score > best_score_)) return;  // ties keep the earlier one
  best_step_ = t, best_score_ = score;
  Header().Save(path, {opt_->params(), &opt_->exp_avg(), &opt_->exp_avg_sq(), &masks_.mutable_bits()});
}

void Trainer::LoadCheckpoint(const std::string& path) {
  const run::Checkpoint c = run::Checkpoint::ReadHeader(path);
  HARMODT_REQUIRE(c.obs_dim == ds_.obs_dim && c.act_dim == ds_.act_dim,
                  "checkpoint '{}' was trained on obs/act dims {}/{}, the dataset has {}/{}", path, c.obs_dim,
                  c.act_dim, ds_.obs_dim, ds_.act_dim);
  HARMODT_REQUIRE(c.cfg.method == cfg_.method, "checkpoint '{}' is a {} run, not {}", path, c.cfg.method,
                  cfg_.method);
  std::vector<std::string> refused;
  for (const std::string& k : run::ChangedKeys(c.cfg, cfg_)) {
    const std::string key = k.substr(0, k.find(' '));
    if (!run::IsOperationalKey(key) &&
        std::find(allowed_changes_.begin(), allowed_changes_.end(), key) == allowed_changes_.end())
      refused.push_back(k);
  }
  HARMODT_REQUIRE(refused.empty(),
                  "checkpoint '{}' was trained with other settings: {}. Resuming would mix them; use another "
                  "--out, or name the keys to change with --allow-change (e.g. --allow-change train.steps)",
                  path, fmt::format("{}", fmt::join(refused, ", ")));
  c.LoadTensors(path, {opt_->params(), &opt_->exp_avg(), &opt_->exp_avg_sq(),
                       method_.masked ? &masks_.mutable_bits() : nullptr});
  step_ = saved_step_ = c.step;
  best_step_ = c.best_step, best_score_ = c.best_score;
  opt_->set_step(c.optimizer_step);
  std::istringstream rs(c.rng);
  rs >> rng_;
}

void Trainer::Run(const std::string& out_dir, bool show_progress, int64_t stop_at) {
  const RunFiles files(out_dir);
  const core::FolderLock lock(out_dir);  // one trainer per run folder
  core::RemoveStaleTemporaries(out_dir);
  if (std::ifstream(files.checkpoint).good()) {
    LoadCheckpoint(files.checkpoint);
    files.TruncateAfter(step_);
    std::fprintf(stderr, "resuming %s from step %lld\n", out_dir.c_str(), static_cast<long long>(step_));
  } else {
    files.RemoveLogs();
  }
  core::WriteFileAtomic(files.config, [&](std::ostream& o) { o << cfg_.ToJson().dump(2) << "\n"; });
  const int64_t E = cfg_.train.steps;
  const int64_t until = (stop_at > 0 && stop_at < E) ? stop_at : E;
  MetricsLog log(files.metrics, show_progress ? "train " + cfg_.method : "", until, step_);
  const auto due = [](int64_t t, int64_t every) { return every > 0 && t % every == 0; };
  g_stop = false;
  while (step_ < until && !g_stop) {  // Algorithm 1, training stage
    const int task = NextTask();      // the task of this iteration
    log.AddLoss(TrainStep(task));     // theta <- AdamW on grad L_i(theta * M_i), inside M_i (eq. 9)
    const int64_t t = step_;
    if (due(t, cfg_.masks.interval))  // Algorithm 2 (HarmoDT-F/M), harmony and diagnostics (all)
      log.Write(MaskInterval(t));
    else if (due(t, cfg_.masks.harmony_every))
      log.Write({{"step", t}, {"masks/harmony", Harmony().averaged}});
    if (eval_hook_ && cfg_.train.eval_every > 0 && (due(t, cfg_.train.eval_every) || t == E)) {
      const double score = eval_hook_(Snapshot());
      log.Eval(t, score);
      KeepIfBest(t, score, files.best_checkpoint);  // checkpoint.best: the best evaluation's weights
    }
    if (due(t, cfg_.train.log_every) || t == until) log.Train(t, task, LearningRate(t));
    if (due(t, cfg_.train.checkpoint_every) && t < E) {
      log.Flush();
      SaveCheckpoint(files.checkpoint);
    }
  }
  log.Flush();
  SaveCheckpoint(files.checkpoint);
  log.Finish();
  if (g_stop)
    std::fprintf(stderr, "stopped at step %lld; checkpoint written, rerun to resume\n",
                 static_cast<long long>(step_));
}

}  // namespace harmodt::train
