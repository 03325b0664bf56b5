// The iql.* settings of --method mtiql (docs/mtiql.md): IQL's losses and its locomotion settings
// (Kostrikov et al., ICLR 2022, and the authors' code) where HarmoDT's paper is silent.
#pragma once
#include <string>

#include "harmodt/core/error.h"

namespace harmodt::iql {

struct IqlConfig {
  double expectile = 0.7;
  double beta = 3.0;
  double discount = 0.99;
  double polyak = 0.005;
  double max_weight = 100.0;
  int batch_size = 256;
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;
  double value_lr = 3e-4;
  std::string actor_schedule = "cosine";
  int hidden = 0;
  int hidden_layers = 2;
  std::string reward_norm = "per_task";

  template <class V>
  void Visit(V& v) {
    v("expectile", expectile, "tau of the expectile value loss |tau - 1(u<0)| u^2");
    v("beta", beta, "inverse temperature of the advantage weights exp(beta (Q - V))");
    v("discount", discount, "gamma of the TD target r + gamma (1 - done) V(s')");
    v("polyak", polyak, "rate of the target critics' Polyak average");
    v("max_weight", max_weight, "clip of the advantage weights");
    v("batch_size", batch_size, "transitions per iteration (all from one task)");
    v("actor_lr", actor_lr, "Adam learning rate of the actor (start of its schedule)");
    v("critic_lr", critic_lr, "Adam learning rate of the two Q networks");
    v("value_lr", value_lr, "Adam learning rate of the value network");
    v("actor_schedule", actor_schedule,
      "actor learning rate: cosine (decays to 0 at train.steps) or constant");
    v("hidden", hidden,
      "hidden width of every network (0 = the width whose total parameter count matches MTBC's at the run's "
      "model.* settings)");
    v("hidden_layers", hidden_layers, "hidden layers of every network");
    v("reward_norm", reward_norm,
      "per_task (IQL's locomotion rule per task: r * 1000 / (max - min episode return)), global (the rule "
      "over all tasks' episodes) or none");
  }
  // UsageError naming the first bad key.
  void Validate() const;
};

}  // namespace harmodt::iql
