#include "harmodt/train/trainer.h"

#include <fmt/ranges.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numeric>
#include <optional>
#include <sstream>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/folder_lock.h"
#include "harmodt/core/rng.h"
#include "harmodt/core/stats.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/masks/kernels.h"
#include "harmodt/masks/movement.h"
#include "harmodt/masks/schedule.h"
#include "harmodt/model/bf16_gemm.h"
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

Trainer::Trainer(run::RunConfig cfg, const data::Dataset& ds, dist::Group* group)
    : RunState(ds),
      cfg_(std::move(cfg)),
      method_(run::ParseMethod(cfg_.method)),
      group_(group ? group : &single_),
      device_(core::ParseDevice(cfg_.train.device)) {
  cfg_.Validate();
  HARMODT_REQUIRE(!method_.iql, "--method {}: trained by train::IqlTrainer (train/iql_trainer.h)",
                  cfg_.method);
  core::ConfigureTorch(cfg_.train.threads);
  method_.Apply(cfg_);
  const int N = static_cast<int>(ds_.tasks.size());
  const int B = cfg_.train.tasks_per_iter, W = group_->world();
  HARMODT_REQUIRE(B <= N, "train.tasks_per_iter = {} must be at most the number of tasks ({})", B, N);
  HARMODT_REQUIRE(B % W == 0,
                  "train.tasks_per_iter = {} must be a multiple of the number of ranks ({}): each rank takes "
                  "tasks_per_iter / ranks tasks of every iteration",
                  B, W);

  torch::manual_seed(core::DeriveSeed(cfg_.train.seed, core::kTagInit));
  model_ = model::PromptDT(cfg_.model, ds_.obs_dim, ds_.act_dim, N);
  model_->set_fused_blocks(cfg_.train.kernels == "fused");
  HARMODT_REQUIRE(
      cfg_.train.precision != "bf16" || model::HasBf16Products(),
      "train.precision = bf16: this CPU has no AVX512_BF16 (AMD Zen 4 and later have it; most Intel "
      "parts before Sapphire Rapids do not); use train.precision = fp32");
  model_->set_bf16_products(cfg_.train.precision == "bf16");
  model_->to(device_);
  sampler_ =
      std::make_unique<data::SegmentSampler>(ds_, cfg_.sampler, cfg_.model.context, cfg_.model.prompt_length);
  if (method_.masked) {
    set_ = std::make_unique<masks::MaskedParamSet>(model_->BodyParams(), cfg_.masks.scope);
    masks_ = masks::TaskMasks(N, set_->layers());
    masks_.InitErk(cfg_.masks.sparsity, static_cast<uint64_t>(cfg_.train.seed));
    masks_init_ = masks_;  // binary: movement is measured on the support
    if (method_.soft) {
      HARMODT_REQUIRE(group_->single(),
                      "--method harmodt-s trains on one rank only: its soft mask values are not exchanged "
                      "between ranks (docs/masks.md, \"Soft masks\")");
      masks_.MakeSoft();  // m_i = M_i: HarmoDT-R's ERK mask, exactly
    }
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

std::vector<int> Trainer::NextTasks(int B) {
  const int N = sampler_->num_tasks();
  std::vector<int> tasks(B);
  if (cfg_.train.task_order == "uniform") {  // B draws without replacement (B = 1: one uniform draw)
    std::vector<int> left(N);
    std::iota(left.begin(), left.end(), 0);
    for (int j = 0; j < B; ++j) {
      const int u = std::uniform_int_distribution<int>(0, N - 1 - j)(rng_);
      tasks[j] = left[u];
      left[u] = left[N - 1 - j];
    }
  } else {  // round robin: slot j of iteration t (step_, 0-based here) takes task (t * B + j) mod N
    for (int j = 0; j < B; ++j) tasks[j] = static_cast<int>((step_ * B + j) % N);
  }
  return tasks;
}

bool Trainer::StopRequested() const { return group_->single() ? g_stop.load() : stop_agreed_; }

double Trainer::LearningRate(int64_t t) const {
  if (cfg_.train.warmup <= 0) return cfg_.train.lr;
  return cfg_.train.lr * std::min(1.0, static_cast<double>(t) / static_cast<double>(cfg_.train.warmup));
}

double Trainer::Backward(int task, std::mt19937_64& rng, uint64_t dropout_seed) {
  sampler_->Sample(task, cfg_.train.batch_size, rng, &batch_);
  const model::TensorBatch tb = ToTensors(batch_);
  model_->train();
  model_->dropout().Begin(dropout_seed);
  const uint64_t* row = method_.masked ? masks_.row(task) : nullptr;
  // eq. 9: forward with theta * M_i; the gradient lands in the theta * M_i buffers.
  const std::vector<torch::Tensor>* override = row ? &set_->Bind(row, masks_.values(task)) : nullptr;
  auto loss = model::PromptDTImpl::Loss(model_->Forward(tb, override), tb);
  const double value = loss.item<double>();
  if (std::isfinite(value)) loss.backward();  // a non-finite loss stops the run before any update
  if (row && std::isfinite(value)) set_->ScaleBoundGrads();  // soft masks: grad * m_i (binary: nothing)
  return value;
}

double Trainer::SingleTaskStep(int task) {
  ++step_;
  opt_->ZeroGrad();
  if (set_) set_->ZeroGrad();
  const double value = Backward(task, rng_,
                                core::DeriveSeed(static_cast<uint64_t>(cfg_.train.seed), core::kTagDropout,
                                                 static_cast<uint64_t>(step_)));
  if (!std::isfinite(value)) Diverged("the loss is " + std::to_string(value));
  // Only entries with M_i = 1 (and their Adam moments) change; a non-finite norm changes nothing.
  const uint64_t* row = method_.masked ? masks_.row(task) : nullptr;
  const double norm = opt_->Step(row, LearningRate(step_), cfg_.train.grad_clip);
  if (!std::isfinite(norm)) Diverged("the gradient norm is " + std::to_string(norm));
  return value;
}

double Trainer::TrainIteration(const std::vector<int>& tasks) {
  const int B = static_cast<int>(tasks.size());
  if (B == 1 && group_->single()) return SingleTaskStep(tasks[0]);  // Algorithm 1 as written
  ++step_;
  const uint64_t seed = static_cast<uint64_t>(cfg_.train.seed), t = static_cast<uint64_t>(step_);
  opt_->ZeroGrad();
  if (set_) set_->ZeroGrad();
  const auto& params = opt_->params();
  const auto dense = [&](size_t k) {
    return !set_ || k >= static_cast<size_t>(set_->body_size()) || set_->layer_of(static_cast<int>(k)) < 0;
  };
  if (!flat_.defined()) {  // one buffer for everything the ranks sum: [masked sums | dense | flags]
    int64_t total = set_ ? set_->size() : 0;
    for (size_t k = 0; k < params.size(); ++k) total += dense(k) ? params[k].tensor.numel() + 1 : 0;
    flat_ = torch::zeros({total + 2}, params[0].tensor.options());
    if (set_)  // the masked layers lie in the set's order, at the set's offsets
      for (const auto& L : set_->layers())
        summed_.push_back(flat_.narrow(0, L.offset, L.numel).view(L.shape));
  }
  // Slot j of iteration t draws its batch and dropout from streams of (seed, t, j), so that the
  // rank computing it needs nothing from the others. This rank's slots: its shard of the B.
  const dist::Shard mine = group_->ShardOf(B);
  double loss_sum = 0;
  for (int j = mine.begin; j < mine.end; ++j) {
    std::mt19937_64 rng(core::DeriveSeed(core::DeriveSeed(seed, core::kTagSampler, t), j));
    loss_sum += Backward(tasks[j], rng, core::DeriveSeed(core::DeriveSeed(seed, core::kTagDropout, t), j));
    if (!set_) continue;  // dense tensors: autograd sums the slots' gradients in .grad
    const uint64_t* row = masks_.row(tasks[j]);
    torch::Tensor row_cache;
    for (size_t l = 0; l < summed_.size(); ++l) {  // summed_ += g_bar_j = grad * M_j
      const torch::Tensor g = set_->Grad(static_cast<int>(l));
      torch::Tensor& acc = summed_[l];
      const int64_t off = set_->layers()[l].offset;
      const bool first = j == mine.begin;
      if (!g.defined()) {
        if (first) acc.zero_();
      } else if (masks::UsesCpuKernels(g)) {
        first ? masks::ApplyMask(g, row, off, acc) : masks::AddMasked(g, row, off, acc);
      } else {
        const torch::Tensor part = g * set_->RowMask(static_cast<int>(l), row, row_cache);
        first ? acc.copy_(part) : acc.add_(part);
      }
    }
    set_->ZeroGrad();  // the next slot's backward writes its buffers fresh
  }
  double loss_total = loss_sum;
  if (!group_->single()) {
    // One all-reduce of one buffer (a collective per tensor would pay Gloo's latency dozens of
    // times): the masked sums (already in place), the dense gradients, for each dense tensor whether
    // this rank used it, the stop request and the loss (summed in float here).
    int64_t off = set_ ? set_->size() : 0;
    std::vector<std::pair<size_t, int64_t>> at;  // dense tensor k -> its offset in flat_
    for (size_t k = 0; k < params.size(); ++k) {
      if (!dense(k)) continue;
      const torch::Tensor g = params[k].tensor.grad();
      const int64_t n = params[k].tensor.numel();
      auto dst = flat_.narrow(0, off, n);
      g.defined() ? dst.copy_(g.reshape({-1})) : dst.zero_();
      at.emplace_back(k, off);
      off += n;
    }
    auto tail = flat_.narrow(0, off, static_cast<int64_t>(at.size()) + 2);
    std::vector<float> flags;
    for (const auto& [k, o] : at) flags.push_back(params[k].tensor.grad().defined() ? 1.0f : 0.0f);
    flags.push_back(g_stop.load() ? 1.0f : 0.0f);
    flags.push_back(static_cast<float>(loss_sum));
    tail.copy_(torch::from_blob(flags.data(), {static_cast<int64_t>(flags.size())}, torch::kFloat));
    group_->AllReduceSum(flat_, fmt::format("the gradients of step {}", step_));
    const torch::Tensor reduced = tail.to(torch::kCPU);
    const float* r = reduced.data_ptr<float>();
    for (size_t q = 0; q < at.size(); ++q) {
      torch::Tensor p = params[at[q].first].tensor;
      if (r[q] > 0)  // some rank used it: the sum, a view of the buffer, is its gradient
        p.mutable_grad() = flat_.narrow(0, at[q].second, p.numel()).view(p.sizes());
      else  // no rank used it: it stays untouched
        p.mutable_grad().reset();
    }
    stop_agreed_ = r[at.size()] > 0;
    loss_total = r[at.size() + 1];
  }
  const double loss = loss_total / B;
  if (!std::isfinite(loss)) Diverged("the loss is " + std::to_string(loss));
  double norm = 0;
  if (set_) {
    union_.assign(masks_.words_per_task(), 0);
    for (int task : tasks) {
      const uint64_t* row = masks_.row(task);
      for (size_t w = 0; w < union_.size(); ++w) union_[w] |= row[w];
    }
    norm = opt_->StepSummed(union_.data(), summed_, LearningRate(step_), cfg_.train.grad_clip);
  } else {
    norm = opt_->Step(nullptr, LearningRate(step_), cfg_.train.grad_clip);
  }
  if (!std::isfinite(norm)) Diverged("the gradient norm is " + std::to_string(norm));
  return loss;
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
    const std::vector<torch::Tensor>* override =
        row ? &set.Bind(row, masks_.soft() ? masks_.values(task) : nullptr) : nullptr;
    auto loss = model::PromptDTImpl::Loss(model_->Forward(tb, override), tb);
    loss.backward();
    if (row) set.ScaleBoundGrads();  // soft masks: g_bar_i = grad L(theta * m_i) * m_i
    loss_sum += loss.item<double>();
    if (row) {
      set.Gather([&](int l) { return set.Grad(l); }, row, tmp.data());  // g_bar_i = grad * M_i (* m_i)
    } else {
      set.Gather([&](int l) { return set.Param(l).grad(); }, nullptr, tmp.data());  // g_i = grad L(theta)
    }
    for (int64_t j = 0; j < n; ++j) out[j] += tmp[j] / static_cast<float>(batches.size());
  }
  opt_->ZeroGrad();
  set.ZeroGrad();
  return loss_sum / static_cast<double>(batches.size());
}

std::vector<float> Trainer::HarmonyGradient(const std::string& what) {
  const int64_t n = inputs_->size();
  auto acc = torch::zeros({n}, torch::kDouble);
  masks::AddRowSums(inputs_->bank(), inputs_->rows(), n, acc.data_ptr<double>());
  group_->AllReduceSum(acc, "g_hat of " + what);  // the shards' sums, in double
  return masks::MeanOfSums(acc.data_ptr<double>(), inputs_->num_tasks(), n);
}

masks::HarmonyResult Trainer::GatheredHarmony(const float* g_hat, const std::string& what) {
  const int N = inputs_->num_tasks();
  auto counts = torch::zeros({2 * N}, torch::kLong);  // agree[N], defined[N]; other shards' rows 0
  int64_t* agree = counts.data_ptr<int64_t>();
  masks::HarmonyCounts(inputs_->bank(), inputs_->rows(), inputs_->size(), g_hat, agree + inputs_->first(),
                       agree + N + inputs_->first());
  group_->AllReduceSum(counts, "the harmony score of " + what);
  return masks::HarmonyFromCounts(agree, agree + N, N, inputs_->size());
}

void Trainer::ExchangeMaskRows(const std::string& what) {
  if (group_->single()) return;
  const int N = masks_.num_tasks();
  const int64_t words = masks_.words_per_task();
  const dist::Shard mine = group_->ShardOf(N);
  // Each rank fills its own rows and zeros elsewhere, so the sum is every rank's rows, exactly.
  auto rows = torch::zeros({N * words}, torch::kLong);
  std::memcpy(rows.data_ptr<int64_t>() + mine.begin * words, masks_.row(mine.begin),
              static_cast<size_t>(mine.size() * words) * sizeof(uint64_t));
  group_->AllReduceSum(rows, "the mask rows of " + what);
  std::memcpy(masks_.mutable_bits().data(), rows.data_ptr<int64_t>(),
              static_cast<size_t>(N * words) * sizeof(uint64_t));
}

masks::MaskUpdateStats Trainer::UpdateMasks(int64_t t, masks::HarmonyResult* harmony) {
  const auto batches = GradientBatches();  // every rank draws every task's: one sampler stream
  const masks::UpdateInputsBuilder::TaskGradientFn grad = [&](int i, const uint64_t* row, float* out) {
    return TaskGradient(i, batches[i], row, out);
  };
  // This rank's shard of the tasks: g_bar_i and L_i, then g_hat from every shard (one all-reduce).
  const dist::Shard mine = group_->ShardOf(sampler_->num_tasks());
  inputs_->FillBank(&masks_, grad, mine.begin, mine.size());
  const std::string what = fmt::format("the mask update of step {}", t);
  const std::vector<float> g_hat = HarmonyGradient(what);
  if (harmony) *harmony = GatheredHarmony(g_hat.data(), what);
  const int64_t alpha = masks::AlphaT(t, cfg_.train.steps, cfg_.masks.eta_min, cfg_.masks.eta_max);
  masks::MaskUpdateStats st = masks::MaskUpdater(cfg_.masks.Update(method_.importance))
                                  .Step(masks_, inputs_->Inputs(grad, g_hat.data()), alpha);
  if (!group_->single() && alpha > 0) {  // the shards' rows and statistics to every rank
    ExchangeMaskRows(what);
    const int N = sampler_->num_tasks();
    auto changed = torch::from_blob(st.changed.data(), {N}, torch::kLong);
    auto diag = torch::zeros({3 * N}, torch::kDouble);
    for (size_t i = 0; i < st.diag.size(); ++i) {
      diag[i] = st.diag[i].a_part, diag[N + i] = st.diag[i].i_part,
      diag[2 * N + i] = st.diag[i].agreement_share;
    }
    std::vector<torch::Tensor> both{changed, diag};
    group_->AllReduceSum(both, "the statistics of " + what);
    for (size_t i = 0; i < st.diag.size(); ++i) {
      st.diag[i].a_part = diag[i].item<double>(), st.diag[i].i_part = diag[N + i].item<double>();
      st.diag[i].agreement_share = diag[2 * N + i].item<double>();
    }
  }
  return st;
}

masks::SoftUpdateStats Trainer::UpdateSoftMasks(int64_t t, masks::HarmonyResult* harmony) {
  const auto batches = GradientBatches();
  const masks::UpdateInputsBuilder::TaskGradientFn grad = [&](int i, const uint64_t* row, float* out) {
    return TaskGradient(i, batches[i], row, out);
  };
  inputs_->FillBank(&masks_, grad);  // one rank (the constructor refuses several)
  const std::string what = fmt::format("the mask update of step {}", t);
  const std::vector<float> g_hat = HarmonyGradient(what);
  if (harmony) *harmony = GatheredHarmony(g_hat.data(), what);
  masks::SoftUpdateStats st;
  // As alpha_t for HarmoDT-F: nothing moves at t = 0 and t = E.
  if (t <= 0 || t >= cfg_.train.steps) return st;
  masks::SoftUpdateConfig sc;
  sc.score = cfg_.masks.Update(method_.importance);
  sc.floor = cfg_.masks.soft_floor;
  return masks::SoftMaskUpdater(sc).Step(masks_, inputs_->Inputs(grad, g_hat.data()),
                                         cfg_.masks.SoftKappa(t, cfg_.train.steps));
}

masks::HarmonyResult Trainer::Harmony() {
  if (!set_ && !dense_set_) {  // unmasked methods: score the dense gradients over the same tensors
    dense_set_ = std::make_unique<masks::MaskedParamSet>(model_->BodyParams(), cfg_.masks.scope);
    inputs_ = std::make_unique<masks::UpdateInputsBuilder>(*dense_set_, sampler_->num_tasks());
  }
  const auto batches = GradientBatches();
  const dist::Shard mine = group_->ShardOf(sampler_->num_tasks());
  inputs_->FillBank(
      method_.masked ? &masks_ : nullptr,
      [&](int i, const uint64_t* row, float* out) { return TaskGradient(i, batches[i], row, out); },
      mine.begin, mine.size());
  const std::string what = fmt::format("the harmony score of step {}", step_);
  const std::vector<float> g_hat = HarmonyGradient(what);
  return GatheredHarmony(g_hat.data(), what);
}

nlohmann::json Trainer::MaskInterval(int64_t t) {
  nlohmann::json rec{{"step", t}};
  nlohmann::json per_task;
  masks::HarmonyResult hr;
  if (method_.soft) {
    const auto st = UpdateSoftMasks(t, &hr);
    if (!st.task.empty()) {
      std::vector<double> conflicting, removed, recovered, fence;
      for (const auto& s : st.task) {
        conflicting.push_back(static_cast<double>(s.conflicting));
        removed.push_back(static_cast<double>(s.removed));
        recovered.push_back(static_cast<double>(s.recovered));
        fence.push_back(s.fence);
      }
      rec["masks/kappa"] = st.kappa;
      rec["masks/conflicting"] = core::Mean(conflicting);
      rec["masks/removed"] = core::Mean(removed);
      rec["masks/recovered"] = core::Mean(recovered);
      per_task["conflicting"] = conflicting;
      per_task["removed"] = removed;
      per_task["recovered"] = recovered;
      per_task["fence"] = fence;
    }
    std::vector<double> density, soft_share, support;
    for (int i = 0; i < masks_.num_tasks(); ++i) {
      density.push_back(masks_.SoftDensity(i));
      support.push_back(masks_.Density(i));
      soft_share.push_back(static_cast<double>(masks_.SoftCount(i)) / static_cast<double>(masks_.size()));
    }
    rec["masks/soft_density"] = core::Mean(density);
    rec["masks/soft_share"] = core::Mean(soft_share);
    per_task["soft_density"] = density;
    per_task["support_density"] = support;
    per_task["soft_share"] = soft_share;
  } else if (method_.update_masks) {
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
  if (method_.masked && group_->root()) {  // only rank 0 writes the record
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

void Trainer::HeaderExtras(run::Checkpoint& c) const {
  c.optimizer_step = opt_->step();
  c.masked = method_.masked;
  if (method_.masked) c.mask_layers = masks_.layers();
}

void Trainer::Resumed(const run::Checkpoint& c) { opt_->set_step(c.optimizer_step); }

run::Snapshot Trainer::Snapshot() { return run::SnapshotOf(Header(), model_.get(), set_.get(), &masks_); }

run::CheckpointTensors Trainer::Tensors() {
  run::CheckpointTensors t{opt_->params(), &opt_->exp_avg(), &opt_->exp_avg_sq()};
  if (method_.masked) t.masks = &masks_.mutable_bits();
  if (masks_.soft()) t.mask_values = &masks_.mutable_values();
  return t;
}

void Trainer::Run(const std::string& out_dir, bool show_progress, int64_t stop_at) {
  // Several ranks: every rank trains (the same parameters and masks, docs/distributed.md); rank 0
  // alone holds the folder, writes the logs and checkpoints and evaluates.
  const bool root = group_->root();
  const RunFiles files(out_dir);
  std::optional<core::FolderLock> lock;
  if (root) {
    lock.emplace(out_dir);  // one trainer per run folder
    core::RemoveStaleTemporaries(out_dir);
  }
  if (std::ifstream(files.checkpoint).good()) {
    LoadCheckpoint(files.checkpoint);
    if (root) {
      files.TruncateAfter(step_);
      std::fprintf(stderr, "resuming %s from step %lld\n", out_dir.c_str(), static_cast<long long>(step_));
    }
  } else if (root) {
    files.RemoveLogs();
  }
  if (root) core::WriteFileAtomic(files.config, [&](std::ostream& o) { o << cfg_.ToJson().dump(2) << "\n"; });
  const int64_t E = cfg_.train.steps;
  const int64_t until = (stop_at > 0 && stop_at < E) ? stop_at : E;
  const int B = cfg_.train.tasks_per_iter;
  // Other ranks log nothing (an empty path) and draw no bar.
  MetricsLog log(root ? files.metrics : "", root && show_progress ? "train " + cfg_.method : "", until, step_,
                 B);
  const auto due = [](int64_t t, int64_t every) { return every > 0 && t % every == 0; };
  g_stop = false;
  stop_agreed_ = false;
  group_->Barrier("the start of training");       // every rank has loaded the same state
  while (step_ < until && !StopRequested()) {     // Algorithm 1, training stage
    const std::vector<int> tasks = NextTasks(B);  // the task(s) of this iteration
    log.AddLoss(TrainIteration(tasks));  // theta <- AdamW on grad L_i(theta * M_i), inside M_i (eq. 9)
    const int64_t t = step_;
    log.Step(t);
    // The evaluation comes before this step's mask update: it measures the masks the weights were
    // trained with, not masks changed a moment ago (HarmoDT-F with the normalized score loses about
    // 0.2 of MT50 success right after an update, results/mt50-study/README.md). Neither reads nor
    // draws from the other's state, so the order does not change training.
    if (eval_hook_ && cfg_.train.eval_every > 0 && (due(t, cfg_.train.eval_every) || t == E)) {
      const double score = eval_hook_(Snapshot());  // every rank (the CLI's hook shards the episodes)
      if (root) {
        log.Eval(t, score);
        KeepIfBest(t, score, files.best_checkpoint);  // checkpoint.best: the best evaluation's weights
      }
    }
    if (due(t, cfg_.masks.interval))  // Algorithm 2 (HarmoDT-F/M), harmony and diagnostics (all)
      log.Write(MaskInterval(t));
    else if (due(t, cfg_.masks.harmony_every))
      log.Write({{"step", t}, {"masks/harmony", Harmony().averaged}});
    if (due(t, cfg_.train.log_every) || t == until) log.Train(t, tasks[0], LearningRate(t));
    if (root && due(t, cfg_.train.checkpoint_every) && t < E) {
      log.Flush();
      SaveCheckpoint(files.checkpoint);
    }
  }
  log.Flush();
  if (root) SaveCheckpoint(files.checkpoint);
  log.Finish();
  if (StopRequested() && root)
    std::fprintf(stderr, "stopped at step %lld; checkpoint written, rerun to resume\n",
                 static_cast<long long>(step_));
}

}  // namespace harmodt::train
