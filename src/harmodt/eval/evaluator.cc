// The evaluator: task selection (train / unseen test tasks), seeded rows, waves of rows stepping
// through one VectorEnv, one batched forward per mask group per step, and aggregation.
#include "harmodt/eval/evaluator.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <optional>

#include "harmodt/core/config.h"
#include "harmodt/core/error.h"
#include "harmodt/core/progress.h"
#include "harmodt/core/rng.h"
#include "harmodt/core/stats.h"
#include "harmodt/dist/group.h"
#include "harmodt/envs/vector_env.h"
#include "harmodt/eval/conditioning.h"
#include "harmodt/eval/export.h"
#include "harmodt/eval/prompt_choice.h"
#include "harmodt/infer/policy.h"
#include "harmodt/iql/agent.h"

namespace harmodt::eval {
namespace {

using Job = TaskConditioning;

// One episode: a (task, seed, episode) triple and its derived env seed.
struct Row {
  int job = 0, episode = 0;
  uint64_t seed = 0, env_seed = 0;
};

torch::Tensor FromVec(std::vector<float>& x, std::vector<int64_t> shape) {
  return torch::from_blob(x.data(), shape, torch::kFloat);
}
torch::Tensor FromVec(std::vector<int64_t>& x, std::vector<int64_t> shape) {
  return torch::from_blob(x.data(), shape, torch::kLong);
}

// A mask group's weights: theta * M_g for LibTorch (empty: theta) and, for the packed engine, the
// same body packed (ExportModel, infer::Model).
struct GroupBody {
  std::vector<torch::Tensor> body;
  std::shared_ptr<const infer::Model> packed;
};

// Runs a set of rows to the end of their episodes together.
class Wave {
 public:
  Wave(const run::Snapshot& v, const envs::Family& f, const std::vector<Job>& jobs,
       const std::vector<Row>& rows, const EvalOptions& opt, double target,
       const std::map<int, GroupBody>& bodies)
      : v_(v),
        jobs_(jobs),
        rows_(rows),
        opt_(opt),
        R_(static_cast<int>(rows.size())),
        S_(f.obs_dim),
        A_(f.act_dim),
        K_(v.cfg.model.context),
        P_(v.cfg.model.prompt_length),
        target_(target) {
    H_ = opt.max_steps > 0 ? opt.max_steps : f.eval.horizon;
    std::vector<int> tasks;
    std::vector<uint64_t> seeds;
    for (const Row& r : rows) tasks.push_back(jobs[r.job].family_index), seeds.push_back(r.env_seed);
    envs::VectorEnvConfig vc;
    vc.num_threads = std::max(1, std::min(opt.threads, R_));
    vc.auto_reset = false;
    env_ = envs::VectorEnv::Make(f, tasks, vc);
    env_->Reset(seeds);
    s_hist_.assign(size_t(R_) * (H_ + 1) * S_, 0.0f);
    a_hist_.assign(size_t(R_) * (H_ + 1) * A_, 0.0f);
    rtg_hist_.assign(size_t(R_) * (H_ + 1), static_cast<float>(target / v.return_scale));
    for (int i = 0; i < R_; ++i) Normalise(i, 0);
    MakeSegments(bodies);
  }

  // `on_step(t)` after every step t (for the progress bar), when set.
  void Run(std::vector<EpisodeResult>* out, int64_t* policy_steps, int64_t* forwards,
           const std::function<void(int)>& on_step = {}) {
    res_.assign(R_, {});
    for (int i = 0; i < R_; ++i) {
      res_[i].task = rows_[i].job, res_[i].seed = rows_[i].seed;
      res_[i].episode = rows_[i].episode, res_[i].env_seed = rows_[i].env_seed;
    }
    std::vector<uint8_t> live(R_, 1);
    for (int t = 0; t < H_ && std::count(live.begin(), live.end(), 1) > 0; ++t) {
      *forwards += Decide(t);
      for (int i = 0; i < R_; ++i) *policy_steps += live[i];
      env_->Step();
      Record(t, live);
      if (on_step) on_step(t);
    }
    out->insert(out->end(), res_.begin(), res_.end());
  }

 private:
  struct Segment {  // contiguous rows sharing one body (mask group)
    int start = 0, count = 0;
    const std::vector<torch::Tensor>* body = nullptr;  // theta * M_g, or null for theta
    model::TensorBatch prompt;                         // [count, P, .]
    model::KVCache cache;
    std::unique_ptr<infer::Policy> packed;  // the packed engine's rows (then prompt and cache are unused)
  };

  void Normalise(int i, int t) {
    const float* o = env_->observations() + size_t(i) * S_;
    float* d = &s_hist_[(size_t(i) * (H_ + 1) + t) * S_];
    const auto& st = jobs_[rows_[i].job].stats;
    for (int k = 0; k < S_; ++k) d[k] = st.mean.empty() ? o[k] : (o[k] - st.mean[k]) / st.std[k];
  }

  // Segments: runs of rows with one mask group, cut at kSegmentRows rows, so a dense method's wave
  // of 100-500 rows also runs as several forwards side by side (Decide). The cut does not depend
  // on the thread count, so neither do the results.
  static constexpr int kSegmentRows = 50;

  void MakeSegments(const std::map<int, GroupBody>& bodies) {
    for (int i = 0; i < R_;) {
      const int g = jobs_[rows_[i].job].group;
      int e = i;
      while (e < R_ && e - i < kSegmentRows && jobs_[rows_[e].job].group == g) ++e;
      const GroupBody& gb = bodies.at(g);
      Segment s;
      s.start = i, s.count = e - i, s.body = gb.body.empty() ? nullptr : &gb.body;  // null: theta
      if (gb.packed) {
        s.packed = PackedRows(gb, i, e);
      } else {
        if (P_ > 0) s.prompt = PromptTensors(i, e);
        if (opt_.prompt_cache && P_ > 0) s.cache = v_.model->EncodePrompt(s.prompt, s.body);
      }
      segs_.push_back(std::move(s));
      i = e;
    }
  }

  // The packed engine's policy for rows [b, e) of one mask group: the group's packed model, and
  // each row's task conditioning (prompt keys and values, statistics, MTDT row) made once per task.
  std::unique_ptr<infer::Policy> PackedRows(const GroupBody& gb, int b, int e) {
    std::vector<std::shared_ptr<const infer::Conditioning>> rows;
    for (int i = b; i < e; ++i) {
      std::shared_ptr<const infer::Conditioning>& c = conditioning_[rows_[i].job];
      if (!c) {
        Job job = jobs_[rows_[i].job];  // a copy: the exporter wraps its prompt vectors
        infer::PolicyFile task = ExportHeader(v_);
        ExportTask(v_, job, gb.body, &task);
        c = std::make_shared<const infer::Conditioning>(task, *gb.packed);
      }
      rows.push_back(c);
    }
    auto p = std::make_unique<infer::Policy>(gb.packed, std::move(rows));
    p->set_target_return(target_);
    p->Reset();
    return p;
  }

  model::TensorBatch PromptTensors(int b, int e) {
    const int n = e - b;
    std::vector<float> ps, pa, pr, pm;
    std::vector<int64_t> pt;
    for (int i = b; i < e; ++i) {
      const Job& j = jobs_[rows_[i].job];
      ps.insert(ps.end(), j.p_states.begin(), j.p_states.end());
      pa.insert(pa.end(), j.p_actions.begin(), j.p_actions.end());
      pr.insert(pr.end(), j.p_rtg.begin(), j.p_rtg.end());
      pm.insert(pm.end(), j.p_mask.begin(), j.p_mask.end());
      pt.insert(pt.end(), j.p_time.begin(), j.p_time.end());
    }
    model::TensorBatch tb;
    tb.prompt_states = FromVec(ps, {n, P_, S_}).clone();
    tb.prompt_actions = FromVec(pa, {n, P_, A_}).clone();
    tb.prompt_rtg = FromVec(pr, {n, P_, 1}).clone();
    tb.prompt_mask = FromVec(pm, {n, P_}).clone();
    tb.prompt_timesteps = FromVec(pt, {n, P_}).clone();
    return tb;
  }

  // Context of the last L steps (L = min(t + 1, K), or K left-padded) into the batch buffers.
  int BuildContext(int t) {
    const bool pad = opt_.pad_context && !opt_.prompt_cache;
    const int L = pad ? K_ : std::min(t + 1, K_);
    states_.assign(size_t(R_) * L * S_, 0.0f);
    actions_.assign(size_t(R_) * L * A_, -10.0f);
    rtg_.assign(size_t(R_) * L, 0.0f);
    mask_.assign(size_t(R_) * L, 0.0f);
    time_.assign(size_t(R_) * L, 0);
    ids_.assign(R_, 0);
    for (int i = 0; i < R_; ++i) {
      ids_[i] = jobs_[rows_[i].job].task_id;
      for (int k = 0; k < L; ++k) {
        const int tau = t - L + 1 + k;
        if (tau < 0) continue;  // left padding
        const size_t h = size_t(i) * (H_ + 1) + tau, o = size_t(i) * L + k;
        std::copy_n(&s_hist_[h * S_], S_, &states_[o * S_]);
        if (tau < t)
          std::copy_n(&a_hist_[h * A_], A_, &actions_[o * A_]);
        else
          std::fill_n(&actions_[o * A_], A_, 0.0f);  // a_t is not known yet (never attended to)
        rtg_[o] = rtg_hist_[h];
        time_[o] = std::min(tau, v_.cfg.model.max_ep_len - 1);
        mask_[o] = 1.0f;
      }
    }
    return L;
  }

  // One batched forward per segment; writes the actions into the VectorEnv. Returns forwards.
  // Several segments (mask groups, cut at kSegmentRows) run side by side, one thread each: inside
  // the parallel region LibTorch and OpenBLAS run single-threaded, so no OpenMP barrier splits each
  // small op across threads (measured in docs/eval.md, "Speed"), and a segment's result does not
  // depend on the thread count. A single segment uses the intra-op threads instead.
  int Decide(int t) {
    if (v_.iql) return DecideMarkov(t);
    if (segs_.front().packed) return DecidePacked(t);
    const int L = BuildContext(t);
    auto st = FromVec(states_, {R_, L, S_}), ac = FromVec(actions_, {R_, L, A_});
    auto rt = FromVec(rtg_, {R_, L, 1}), mk = FromVec(mask_, {R_, L});
    auto tm = FromVec(time_, {R_, L}), id = FromVec(ids_, {R_});
    const auto act = [&](const Segment& s) {
      model::TensorBatch b = s.prompt;
      b.states = st.narrow(0, s.start, s.count), b.actions = ac.narrow(0, s.start, s.count);
      b.rtg = rt.narrow(0, s.start, s.count), b.mask = mk.narrow(0, s.start, s.count);
      b.timesteps = tm.narrow(0, s.start, s.count), b.task_ids = id.narrow(0, s.start, s.count);
      const model::KVCache* c = opt_.prompt_cache ? (P_ > 0 ? &s.cache : &no_prompt_) : nullptr;
      torch::Tensor a = v_.model->ActLast(b, c, s.body).contiguous();  // [count, A]
      std::copy_n(a.data_ptr<float>(), size_t(s.count) * A_, env_->actions() + size_t(s.start) * A_);
    };
    return ActOnSegments(t, act);
  }

  // Runs `act` on every segment, side by side when there are several (one thread each, grad mode
  // off per thread), then records the actions in the history. Returns the forwards (one per segment).
  template <typename Act>
  int ActOnSegments(int t, const Act& act) {
    const int n = static_cast<int>(segs_.size()), workers = std::min(opt_.threads, n);
    if (workers <= 1) {
      for (Segment& s : segs_) act(s);
    } else {
      std::exception_ptr error;
#pragma omp parallel for num_threads(workers) schedule(dynamic, 1)
      for (int k = 0; k < n; ++k) {
        try {
          torch::NoGradGuard ng;  // grad mode is per thread
          act(segs_[k]);
        } catch (...) {
#pragma omp critical(harmodt_eval_error)
          if (!error) error = std::current_exception();
        }
      }
      if (error) std::rethrow_exception(error);
    }
    for (int i = 0; i < R_; ++i)
      std::copy_n(env_->actions() + size_t(i) * A_, A_, &a_hist_[(size_t(i) * (H_ + 1) + t) * A_]);
    return n;
  }

  // Decide for a Markovian actor (MTIQL's, v_.iql): each segment's rows act from their current
  // normalised states and task ids.
  int DecideMarkov(int t) {
    states_.resize(size_t(R_) * S_);
    ids_.resize(R_);
    for (int i = 0; i < R_; ++i) {
      std::copy_n(&s_hist_[(size_t(i) * (H_ + 1) + t) * S_], S_, &states_[size_t(i) * S_]);
      ids_[i] = jobs_[rows_[i].job].task_id;
    }
    auto st = FromVec(states_, {R_, S_});
    auto id = FromVec(ids_, {R_});
    const auto act = [&](const Segment& s) {
      torch::Tensor a =
          v_.iql->Act(st.narrow(0, s.start, s.count), id.narrow(0, s.start, s.count)).contiguous();
      std::copy_n(a.data_ptr<float>(), size_t(s.count) * A_, env_->actions() + size_t(s.start) * A_);
    };
    return ActOnSegments(t, act);
  }

  // Decide on the packed engine: each segment's policy keeps its own window of the rows' raw
  // observations and rewards (the previous step's; none before the first).
  int DecidePacked(int t) {
    const auto act = [&](Segment& s) {
      const double* rew = t == 0 ? nullptr : env_->rewards().data() + s.start;
      s.packed->Act(env_->observations() + size_t(s.start) * S_, rew, env_->actions() + size_t(s.start) * A_);
    };
    return ActOnSegments(t, act);
  }

  void Record(int t, std::vector<uint8_t>& live) {
    for (int i = 0; i < R_; ++i) {
      if (!live[i]) continue;
      EpisodeResult& r = res_[i];
      const double rew = env_->rewards()[i];
      r.ret += rew, ++r.length;
      r.success = r.success || env_->info(i).success;
      const float* a = &a_hist_[(size_t(i) * (H_ + 1) + t) * A_];
      if (opt_.record_actions) r.actions.insert(r.actions.end(), a, a + A_);
      const size_t h = size_t(i) * (H_ + 1) + t;
      rtg_hist_[h + 1] =
          static_cast<float>(rtg_hist_[h] - rew / v_.return_scale);  // RTG decreases by r/scale
      if (env_->terminated()[i] || env_->truncated()[i] || t + 1 >= H_)
        live[i] = 0;
      else
        Normalise(i, t + 1);
    }
  }

  const run::Snapshot& v_;
  const std::vector<Job>& jobs_;
  const std::vector<Row>& rows_;
  const EvalOptions& opt_;
  int R_, S_, A_, K_, P_, H_ = 0;
  double target_;
  std::unique_ptr<envs::VectorEnv> env_;
  std::vector<Segment> segs_;
  std::map<int, std::shared_ptr<const infer::Conditioning>> conditioning_;  // per job (packed engine)
  const model::KVCache no_prompt_{};                                        // MTDT: no prompt tokens
  std::vector<EpisodeResult> res_;
  std::vector<float> s_hist_, a_hist_, rtg_hist_;     // [R, H+1, S] [R, H+1, A] [R, H+1]
  std::vector<float> states_, actions_, rtg_, mask_;  // [R, L, S] [R, L, A] [R, L] [R, L]
  std::vector<int64_t> time_, ids_;                   // [R, L] [R]
};

using core::Mean;
using core::Std;

// Every rank's episodes (rows [first, first + r->episodes.size()) of `rows` here) to every rank, in
// row order, as one process would have them: one all-reduce, zeros outside each rank's share.
void GatherEpisodes(dist::Group& group, const std::vector<Row>& rows, size_t first, EvalResult* r) {
  const int64_t n = static_cast<int64_t>(rows.size());
  auto d = torch::zeros({3 * n + 2}, torch::kDouble);  // ret, success, length per row; steps, forwards
  double* p = d.data_ptr<double>();
  for (size_t i = 0; i < r->episodes.size(); ++i) {
    const EpisodeResult& e = r->episodes[i];
    p[3 * (first + i)] = e.ret, p[3 * (first + i) + 1] = e.success, p[3 * (first + i) + 2] = e.length;
  }
  p[3 * n] = static_cast<double>(r->policy_steps), p[3 * n + 1] = static_cast<double>(r->forwards);
  // The ranks' shares may take minutes apart: the gather waits up to a day, not the step's timeout.
  group.AllReduceSum(d, fmt::format("the evaluation's {} episodes", n), std::chrono::hours(24));
  r->episodes.assign(rows.size(), EpisodeResult{});
  for (int64_t i = 0; i < n; ++i) {
    EpisodeResult& e = r->episodes[i];
    e.task = rows[i].job, e.seed = rows[i].seed, e.episode = rows[i].episode, e.env_seed = rows[i].env_seed;
    e.ret = p[3 * i], e.success = p[3 * i + 1] > 0.5, e.length = static_cast<int>(p[3 * i + 2]);
  }
  r->policy_steps = static_cast<int64_t>(p[3 * n]), r->forwards = static_cast<int64_t>(p[3 * n + 1]);
}

void Aggregate(const std::vector<Job>& jobs, bool success_metric, EvalResult* r) {
  for (size_t k = 0; k < jobs.size(); ++k) {
    TaskResult& t = r->tasks[k];
    std::vector<double> rets, succ;
    std::map<uint64_t, std::vector<double>> by_seed;
    for (const auto& e : r->episodes) {
      if (e.task != static_cast<int>(k)) continue;
      rets.push_back(e.ret), succ.push_back(e.success ? 1.0 : 0.0);
      by_seed[e.seed].push_back(success_metric ? (e.success ? 1.0 : 0.0) : e.ret);
    }
    t.episodes = static_cast<int>(rets.size());
    t.return_mean = Mean(rets), t.return_std = Std(rets), t.success_rate = Mean(succ);
    t.metric = success_metric ? t.success_rate : t.return_mean;
    for (uint64_t s : r->seeds) t.per_seed.push_back(Mean(by_seed[s]));
  }
}

}  // namespace

void EvalOptions::Validate() const {
  HARMODT_REQUIRE(split == "train" || split == "test" || split == "all",
                  "--split '{}': expected train, test or all", split);
  HARMODT_REQUIRE(episodes >= 1, "--episodes must be >= 1 (got {})", episodes);
  HARMODT_REQUIRE(!seeds.empty(), "--seeds: give at least one seed");
  HARMODT_REQUIRE(max_steps >= 0, "--max-steps must be >= 0");
  HARMODT_REQUIRE(wave_tasks >= 1, "--wave-tasks must be >= 1");
  HARMODT_REQUIRE(engine == "auto" || engine == "packed" || engine == "libtorch",
                  "--engine (eval.engine) '{}': expected packed, libtorch or auto", engine);
  HARMODT_REQUIRE(engine != "packed" || (prompt_cache && !pad_context),
                  "--engine (eval.engine) packed caches the prompt: it needs eval.prompt_cache=true "
                  "and eval.pad_context=false (or the libtorch engine)");
  CheckUnseenMask(unseen_mask);
}

std::string EvalOptions::ResolvedEngine() const {
  if (engine != "auto") return engine;
  const bool fast = infer::AutoGemmKernel() == infer::GemmKernel::kAvx512;
  return fast && prompt_cache && !pad_context ? "packed" : "libtorch";
}

void ApplyEvalFile(const std::string& path, const std::string& flag, EvalOptions& opt,
                   masks::MaskConfig& masks) {
  const nlohmann::json j = core::ReadJsonFile(path, flag);
  try {
    HARMODT_REQUIRE(j.is_object(), "the top level must be a JSON object");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it.key() == "eval") {
        core::GroupFromJson("eval", it.value(), opt);
      } else if (it.key() == "masks") {
        HARMODT_REQUIRE(it.value().is_object(), "config group 'masks' must be an object");
        for (auto m = it.value().begin(); m != it.value().end(); ++m)
          HARMODT_REQUIRE(m.key() == "unseen_threshold",
                          "masks.{} cannot change at evaluation (only masks.unseen_threshold can)", m.key());
        core::GroupFromJson("masks", it.value(), masks);
      } else {
        core::FailUsage("unknown config group '{}' (groups: eval, masks)", it.key());
      }
    }
  } catch (const core::UsageError& e) {
    core::FailUsage("{} '{}': {}", flag, path, e.what());
  }
}

void ApplyEvalOverrides(const std::vector<std::string>& sets, EvalOptions& opt, masks::MaskConfig& masks) {
  for (const auto& s : sets) {
    const core::Override o = core::ParseOverride(s);
    if (o.group == "masks") {
      HARMODT_REQUIRE(o.name == "unseen_threshold",
                      "--set {}: masks.{} cannot change at evaluation (only masks.unseen_threshold can)", s,
                      o.name);
      core::GroupSet("masks", masks, o.name, o.value);
      continue;
    }
    HARMODT_REQUIRE(o.group == "eval" && core::GroupSet("eval", opt, o.name, o.value),
                    "--set {}: unknown key '{}.{}' (groups: eval, masks.unseen_threshold)", s, o.group,
                    o.name);
  }
}

double EvalResult::SuiteMean(const std::string& s) const {
  std::vector<double> m;
  for (const auto& t : tasks)
    if (s == "all" || t.split == s) m.push_back(t.metric);
  return Mean(m);
}

double EvalResult::SuiteStd(const std::string& s) const {
  std::vector<double> per_seed;
  for (size_t k = 0; k < seeds.size(); ++k) {
    std::vector<double> m;
    for (const auto& t : tasks)
      if (s == "all" || t.split == s) m.push_back(t.per_seed[k]);
    if (!m.empty()) per_seed.push_back(Mean(m));
  }
  return Std(per_seed);
}

EvalResult Evaluate(const run::Snapshot& v, const data::Dataset& prompt_data, const EvalOptions& opt) {
  opt.Validate();
  const auto t0 = std::chrono::steady_clock::now();
  torch::NoGradGuard ng;
  HARMODT_REQUIRE(v.model != nullptr || v.iql != nullptr, "evaluation: the run's snapshot holds no policy");
  const bool was_training = v.model && v.model->is_training();
  if (v.model) v.model->eval();
  const envs::Family& f = FamilyOf(v.family);
  std::vector<Job> jobs = SelectTasks(v, f, opt.split);
  PreparePrompts(v, prompt_data, jobs);
  if (opt.unseen_mask == "prompt") ChooseFromPrompts(v, prompt_data, jobs);
  EvalResult r;
  r.family = v.family, r.method = v.method.name, r.split = opt.split, r.step = v.step;
  r.quality = prompt_data.quality;
  r.metric = f.eval.has_success ? "success" : "return";
  r.episodes_per_seed = opt.episodes, r.seeds = opt.seeds;
  r.engine = opt.ResolvedEngine();
  if (v.iql) {  // the MLP actor runs on LibTorch; the packed engine holds the transformer
    HARMODT_REQUIRE(opt.engine != "packed",
                    "--engine (eval.engine) packed: an {} run's actor runs on libtorch only", v.method.name);
    r.engine = "libtorch";
  }
  const bool packed = r.engine == "packed";
  for (const Job& j : jobs) {
    TaskResult t;
    t.name = j.name, t.family_index = j.family_index, t.split = j.split, t.conditioning = j.conditioning;
    t.task_id = v.method.task_id ? j.task_id : -1;
    t.chosen = j.chosen, t.prompt_losses = j.prompt_losses;
    if (j.chosen >= 0) t.chosen_name = v.task_names[j.chosen];
    r.tasks.push_back(t);
  }

  // eq. 14 voted mask for unseen tasks (one shared mask group).
  std::vector<uint64_t> voted;
  const bool any_unseen = std::any_of(jobs.begin(), jobs.end(), [](const Job& j) { return j.group < 0; });
  if (v.method.masked && any_unseen) {
    voted = VotedMask(v, &r.voted_density);
    r.voted_threshold = v.cfg.masks.unseen_threshold;
  }
  // The body of mask group g: theta * M_g (trained task g; theta * m_g for soft masks), theta * M_vote
  // (g = -1) or theta.
  auto body_of = [&](int g) {
    const uint64_t* row = !v.method.masked ? nullptr : g >= 0 ? v.masks->row(g) : voted.data();
    GroupBody b;
    if (v.set) b.body = v.set->Masked(row, v.method.masked && g >= 0 ? v.masks->values(g) : nullptr);
    if (packed) b.packed = std::make_shared<const infer::Model>(ExportModel(v, b.body));
    return b;
  };

  std::vector<Row> all_rows;
  for (size_t k = 0; k < jobs.size(); ++k)
    for (uint64_t s : opt.seeds)
      for (int e = 0; e < opt.episodes; ++e) {
        all_rows.push_back({static_cast<int>(k), e, s, core::EvalEpisodeSeed(s, jobs[k].family_index, e)});
      }
  const double target = opt.override_target ? opt.target_return : v.target_return;
  const int horizon = opt.max_steps > 0 ? opt.max_steps : f.eval.horizon;
  // This rank's consecutive share of the episodes (all of them on one process).
  const bool sharded = opt.group != nullptr && !opt.group->single();
  const dist::Shard mine = sharded ? opt.group->ShardOf(static_cast<int>(all_rows.size()))
                                   : dist::Shard{0, static_cast<int>(all_rows.size())};
  const size_t first = static_cast<size_t>(mine.begin), last = static_cast<size_t>(mine.end);
  std::optional<core::Progress> bar;  // in env-step budget (rows x horizon), so the ETA holds
  if (opt.progress && (!sharded || opt.group->root()))
    bar.emplace("eval " + v.method.name, static_cast<int64_t>(last - first) * horizon);
  std::map<int, GroupBody> bodies;  // per mask group of the current wave
  // Waves: `wave_tasks` tasks at a time (batched) or a single episode (one at a time).
  for (size_t b = first; b < last;) {
    size_t e = b + 1;
    if (opt.batched)
      while (e < last && all_rows[e].job < all_rows[b].job + opt.wave_tasks) ++e;
    std::vector<Row> rows(all_rows.begin() + b, all_rows.begin() + e);
    // Bodies of this wave's groups only, each made (and packed) once per evaluation: a trained
    // task's group leaves for good when a wave lacks it; the voted mask (-1) stays.
    std::map<int, GroupBody> kept;
    if (bodies.count(-1)) kept[-1] = std::move(bodies[-1]);
    for (const Row& row : rows) {
      const int g = jobs[row.job].group;
      if (kept.count(g)) continue;
      auto it = bodies.find(g);
      kept[g] = it != bodies.end() ? std::move(it->second) : body_of(g);
    }
    bodies = std::move(kept);
    const int64_t before = static_cast<int64_t>(b - first) * horizon, n = static_cast<int64_t>(rows.size());
    const auto on_step = [&](int t) {
      // Episodes finish together at the end of their wave, so the text says how far the running ones are.
      bar->Update(before + n * (t + 1), fmt::format("{} of {} episodes done, {} at step {} of {}",
                                                    r.episodes.size(), last - first, n, t + 1, horizon));
    };
    Wave(v, f, jobs, rows, opt, target, bodies)
        .Run(&r.episodes, &r.policy_steps, &r.forwards, bar ? std::function<void(int)>(on_step) : nullptr);
    b = e;
  }
  if (bar) bar->Finish();
  if (sharded) GatherEpisodes(*opt.group, all_rows, first, &r);
  Aggregate(jobs, f.eval.has_success, &r);
  if (was_training) v.model->train();  // only the transformer has a training mode
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace harmodt::eval
