#include "harmodt/train/trainer.h"

#include <torch/torch.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/progress.h"
#include "harmodt/core/rng.h"
#include "harmodt/masks/movement.h"
#include "harmodt/masks/schedule.h"
#include "harmodt/train/checkpoint.h"
#include "harmodt/train/torch_setup.h"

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

// Drops metrics lines written after `step` (an interrupted run resumes from its checkpoint).
void TruncateMetrics(const std::string& path, int64_t step) {
  std::ifstream in(path);
  if (!in) return;
  std::stringstream kept;
  std::string line;
  while (std::getline(in, line)) {
    try {
      auto j = nlohmann::json::parse(line);
      if (j.value("step", int64_t{0}) <= step) kept << line << "\n";
    } catch (const std::exception&) {
      // a torn last line from a crash: drop it
    }
  }
  in.close();
  core::WriteFileAtomic(path, [&](std::ostream& o) { o << kept.str(); });
}

}  // namespace

void Trainer::RequestStop() { g_stop = true; }

Trainer::Trainer(RunConfig cfg, const data::Dataset& ds)
    : cfg_(std::move(cfg)),
      method_(ParseMethod(cfg_.method)),
      ds_(ds),
      device_(ParseDevice(cfg_.train.device)) {
  cfg_.Validate();
  ConfigureTorch(cfg_.train.threads);
  // Method-specific conditioning: MTDT has no prompt and a task-ID embedding.
  if (!method_.prompt) cfg_.model.prompt_length = 0;
  if (method_.task_id && cfg_.model.task_embed_dim == 0) cfg_.model.task_embed_dim = 32;
  if (!method_.task_id) cfg_.model.task_embed_dim = 0;
  cfg_.model.return_conditioning = method_.returns;  // MTBC: no return-to-go
  cfg_.sampler.max_ep_len = cfg_.model.max_ep_len;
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
  opt_->ZeroGrad();
  if (set_) set_->ZeroGrad();
  loss.backward();
  // Only entries with M_i = 1 (and their Adam moments) change.
  opt_->Step(row, LearningRate(step_), cfg_.train.grad_clip);
  return loss.item<double>();
}

void Trainer::EnsureBank() {
  const int64_t n = set_ ? set_->size() : 0;
  const size_t want = static_cast<size_t>(sampler_->num_tasks()) * n;
  if (bank_.size() != want) bank_.assign(want, 0.0f);
}

double Trainer::TaskGradient(int task, const std::vector<data::Batch>& batches, bool masked, float* out) {
  // Gradients for mask updates and harmony are evaluated without dropout (eval mode).
  model_->eval();
  const int64_t n = set_->size();
  std::fill(out, out + n, 0.0f);
  std::vector<float> tmp(n);
  const uint64_t* row = masked ? masks_.row(task) : nullptr;
  double loss_sum = 0;
  for (const auto& b : batches) {
    const model::TensorBatch tb = ToTensors(b);
    opt_->ZeroGrad();
    set_->ZeroGrad();
    const std::vector<torch::Tensor>* override = row ? &set_->Bind(row) : nullptr;
    auto loss = model::PromptDTImpl::Loss(model_->Forward(tb, override), tb);
    loss.backward();
    loss_sum += loss.item<double>();
    if (row) {
      set_->Gather([&](int l) { return set_->Grad(l); }, row, tmp.data());  // g_bar_i = grad * M_i
    } else {
      set_->Gather([&](int l) { return set_->Param(l).grad(); }, nullptr, tmp.data());  // g_i = grad L(theta)
    }
    for (int64_t j = 0; j < n; ++j) out[j] += tmp[j] / static_cast<float>(batches.size());
  }
  opt_->ZeroGrad();
  set_->ZeroGrad();
  return loss_sum / static_cast<double>(batches.size());
}

masks::MaskUpdateStats Trainer::UpdateMasks(int64_t t, masks::HarmonyResult* harmony) {
  const int N = sampler_->num_tasks();
  const int64_t n = set_->size();
  EnsureBank();
  // One set of batches per task, shared by g_bar_i and g_i.
  std::vector<std::vector<data::Batch>> batches(N);
  for (int i = 0; i < N; ++i) {
    batches[i].resize(cfg_.masks.grad_batches);
    for (auto& b : batches[i]) sampler_->Sample(i, cfg_.train.batch_size, rng_, &b);
  }
  std::vector<double> loss(N);
  for (int i = 0; i < N; ++i)
    loss[i] = TaskGradient(i, batches[i], /*masked=*/true, &bank_[static_cast<size_t>(i) * n]);
  if (harmony) *harmony = masks::HarmonyScore(bank_.data(), N, n);
  std::vector<float> theta(n);
  set_->Gather([&](int l) { return set_->Param(l); }, nullptr, theta.data());

  masks::MaskUpdateConfig mc;
  mc.importance = method_.importance;
  mc.form = masks::ParseScoreForm(cfg_.masks.score);
  mc.lambda = cfg_.masks.lambda;
  mc.agreement_weight = cfg_.masks.agreement_weight;
  mc.gamma = cfg_.masks.gamma;
  masks::MaskUpdateInputs in;
  in.theta = theta.data();
  in.g_bar = bank_.data();
  in.loss = loss.data();
  std::vector<float> dense(set_->size());
  in.dense_grad = [&](int i) {
    TaskGradient(i, batches[i], /*masked=*/false, dense.data());
    return dense.data();
  };
  const int64_t alpha = masks::AlphaT(t, cfg_.train.steps, cfg_.masks.eta_min, cfg_.masks.eta_max);
  return masks::MaskUpdater(mc).Step(masks_, in, alpha);
}

masks::HarmonyResult Trainer::Harmony() {
  const int N = sampler_->num_tasks();
  if (!set_) {  // unmasked methods: score over the same body tensors
    set_ = std::make_unique<masks::MaskedParamSet>(model_->BodyParams(), cfg_.masks.scope);
  }
  EnsureBank();
  const int64_t n = set_->size();
  for (int i = 0; i < N; ++i) {
    std::vector<data::Batch> b(cfg_.masks.grad_batches);
    for (auto& x : b) sampler_->Sample(i, cfg_.train.batch_size, rng_, &x);
    TaskGradient(i, b, method_.masked, &bank_[static_cast<size_t>(i) * n]);
  }
  auto r = masks::HarmonyScore(bank_.data(), N, n);
  if (!method_.masked) set_.reset();
  return r;
}

nlohmann::json Trainer::MaskInterval(int64_t t) {
  nlohmann::json rec{{"step", t}};
  nlohmann::json per_task;
  auto mean_of = [](const auto& v) {
    double s = 0;
    for (auto x : v) s += static_cast<double>(x);
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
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
      rec["masks/a_part"] = mean_of(a);
      rec["masks/i_part"] = mean_of(i);
      rec["masks/agreement_share"] = mean_of(share);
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
    rec["masks/changed_since_init"] = mean_of(mv.changed_since_init);
    rec["masks/self_overlap"] = mean_of(mv.self_overlap);
    rec["masks/pairwise_overlap"] = mv.pairwise_overlap;
    rec["masks/random_overlap"] = mv.random_overlap;
    per_task["changed_since_init"] = mv.changed_since_init;
    per_task["self_overlap"] = mv.self_overlap;
  }
  rec["masks/per_task"] = per_task;
  return rec;
}

void Trainer::SaveCheckpoint(const std::string& path) {
  nlohmann::json h;
  h["config"] = cfg_.ToJson();
  h["step"] = step_;
  h["optimizer_step"] = opt_->step();
  std::ostringstream rs;
  rs << rng_;
  h["rng"] = rs.str();
  h["obs_dim"] = ds_.obs_dim;
  h["act_dim"] = ds_.act_dim;
  h["family"] = ds_.family;
  h["return_scale"] = ds_.return_scale;
  h["target_return"] = ds_.target_return;
  h["horizon"] = ds_.horizon;
  nlohmann::json tasks = nlohmann::json::array();
  for (int i = 0; i < sampler_->num_tasks(); ++i) {
    const auto& st = sampler_->stats(i);
    tasks.push_back({{"name", ds_.tasks[i].name}, {"state_mean", st.mean}, {"state_std", st.std}});
  }
  h["tasks"] = tasks;
  h["masked"] = method_.masked;
  core::WriteFileAtomic(path, [&](std::ostream& o) {
    CheckpointWriter w{o};
    w.Header(h);
    const auto& ps = opt_->params();
    for (size_t k = 0; k < ps.size(); ++k) w.Tensor(ps[k].name, ps[k].tensor);
    for (size_t k = 0; k < ps.size(); ++k) w.Tensor("adam.m." + ps[k].name, opt_->exp_avg()[k]);
    for (size_t k = 0; k < ps.size(); ++k) w.Tensor("adam.v." + ps[k].name, opt_->exp_avg_sq()[k]);
    if (method_.masked) w.Words("masks", masks_.bits());
  });
}

void Trainer::LoadCheckpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  HARMODT_REQUIRE(in.good(), "cannot open checkpoint '{}'", path);
  CheckpointReader r{in, path};
  const nlohmann::json h = r.Header();
  HARMODT_REQUIRE(h.value("obs_dim", -1) == ds_.obs_dim && h.value("act_dim", -1) == ds_.act_dim,
                  "checkpoint '{}' was trained on obs/act dims {}/{}, the dataset has {}/{}", path,
                  h.value("obs_dim", -1), h.value("act_dim", -1), ds_.obs_dim, ds_.act_dim);
  HARMODT_REQUIRE(h["config"].value("method", "") == cfg_.method, "checkpoint '{}' is a {} run, not {}", path,
                  h["config"].value("method", ""), cfg_.method);
  const auto& ps = opt_->params();
  for (size_t k = 0; k < ps.size(); ++k) {
    torch::Tensor t = ps[k].tensor;
    r.Tensor(ps[k].name, t);
  }
  for (size_t k = 0; k < ps.size(); ++k) r.Tensor("adam.m." + ps[k].name, opt_->exp_avg()[k]);
  for (size_t k = 0; k < ps.size(); ++k) r.Tensor("adam.v." + ps[k].name, opt_->exp_avg_sq()[k]);
  if (method_.masked) {
    auto words = r.Words("masks");
    HARMODT_REQUIRE(words.size() == masks_.bits().size(), "checkpoint '{}': masks have {} words, expected {}",
                    path, words.size(), masks_.bits().size());
    masks_.mutable_bits() = std::move(words);
  }
  step_ = h.at("step").get<int64_t>();
  opt_->set_step(h.at("optimizer_step").get<int64_t>());
  std::istringstream rs(h.at("rng").get<std::string>());
  rs >> rng_;
}

void Trainer::Run(const std::string& out_dir, bool show_progress, int64_t stop_at) {
  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  const std::string ckpt = out_dir + "/checkpoint", metrics_path = out_dir + "/metrics.jsonl";
  const std::string history_path = out_dir + "/eval_history.jsonl";
  if (fs::exists(ckpt)) {
    LoadCheckpoint(ckpt);
    TruncateMetrics(metrics_path, step_);
    TruncateMetrics(history_path, step_);
    std::fprintf(stderr, "resuming %s from step %lld\n", out_dir.c_str(), static_cast<long long>(step_));
  } else {
    std::remove(metrics_path.c_str());
    std::remove(history_path.c_str());
  }
  core::WriteFileAtomic(out_dir + "/config.json",
                        [&](std::ostream& o) { o << cfg_.ToJson().dump(2) << "\n"; });
  std::ofstream metrics(metrics_path, std::ios::app);
  const int64_t E = cfg_.train.steps;
  const int64_t until = (stop_at > 0 && stop_at < E) ? stop_at : E;
  std::optional<core::Progress> bar;  // none when show_progress is false (tests, --quiet)
  if (show_progress) bar.emplace("train " + cfg_.method, until);
  double loss_acc = 0;
  int64_t loss_n = 0;
  auto t_last = std::chrono::steady_clock::now();
  int64_t step_last = step_;
  g_stop = false;
  std::string eval_note;  // latest periodic evaluation, shown on the bar
  while (step_ < until && !g_stop) {
    const int task = NextTask();
    const double loss = TrainStep(task);
    loss_acc += loss, ++loss_n;
    const int64_t t = step_;
    if (t % cfg_.masks.interval == 0) {
      metrics << MaskInterval(t).dump() << "\n";
    } else if (cfg_.masks.harmony_every > 0 && t % cfg_.masks.harmony_every == 0) {
      metrics << nlohmann::json{{"step", t}, {"masks/harmony", Harmony().averaged}}.dump() << "\n";
    }
    const int64_t ev = cfg_.train.eval_every;
    if (eval_hook_ && ev > 0 && (t % ev == 0 || t == E)) {
      const double mean = eval_hook_(*this);
      metrics << nlohmann::json{{"step", t}, {"eval/mean", mean}}.dump() << "\n";
      eval_note = fmt::format(" eval {:.3f}", mean);
    }
    if (t % cfg_.train.log_every == 0 || t == until) {
      auto now = std::chrono::steady_clock::now();
      const double dt = std::chrono::duration<double>(now - t_last).count();
      const double ips = dt > 0 ? (t - step_last) / dt : 0;
      t_last = now, step_last = t;
      const double mean_loss = loss_acc / std::max<int64_t>(1, loss_n);
      metrics << nlohmann::json{{"step", t},
                                {"task", task},
                                {"train/loss", mean_loss},
                                {"train/lr", LearningRate(t)},
                                {"perf/it_per_s", ips}}
                     .dump()
              << "\n";
      metrics.flush();
      if (bar) bar->Update(t, fmt::format("loss {:.4f} lr {:.2e}{}", mean_loss, LearningRate(t), eval_note));
      loss_acc = 0, loss_n = 0;
    }
    if (t % cfg_.train.checkpoint_every == 0 && t < E) {
      metrics.flush();
      SaveCheckpoint(ckpt);
    }
  }
  metrics.flush();
  SaveCheckpoint(ckpt);
  if (bar) bar->Finish();
  if (g_stop)
    std::fprintf(stderr, "stopped at step %lld; checkpoint written, rerun to resume\n",
                 static_cast<long long>(step_));
}

}  // namespace harmodt::train
