#include "harmodt/train/run_state.h"

#include <sstream>

namespace harmodt::train {

run::Checkpoint RunState::Header() const {
  run::Checkpoint c;
  c.cfg = config();
  c.step = step_;
  std::ostringstream rs;
  rs << rng_;
  c.rng = rs.str();
  c.obs_dim = ds_.obs_dim, c.act_dim = ds_.act_dim;
  c.family = ds_.family;
  c.return_scale = ds_.return_scale, c.target_return = ds_.target_return;
  c.horizon = ds_.horizon;
  const data::SegmentSampler& s = segments();
  for (int i = 0; i < s.num_tasks(); ++i) {
    c.task_names.push_back(ds_.tasks[i].name);
    c.stats.push_back(s.stats(i));
  }
  c.best_step = best_step_, c.best_score = best_score_;
  HeaderExtras(c);
  return c;
}

void RunState::SaveCheckpoint(const std::string& path) {
  Header().Save(path, Tensors());
  saved_step_ = step_;
}

void RunState::LoadCheckpoint(const std::string& path) {
  const run::Checkpoint c = run::Checkpoint::ReadHeader(path);
  c.RequireResumable(path, config(), ds_.obs_dim, ds_.act_dim, allowed_changes_);
  c.LoadTensors(path, Tensors());
  step_ = saved_step_ = c.step;
  best_step_ = c.best_step, best_score_ = c.best_score;
  std::istringstream rs(c.rng);
  rs >> rng_;
  Resumed(c);
}

void RunState::KeepIfBest(int64_t t, double score, const std::string& path) {
  if (best_step_ >= 0 && !(score > best_score_)) return;  // ties keep the earlier one
  best_step_ = t, best_score_ = score;
  Header().Save(path, Tensors());
}

}  // namespace harmodt::train
