#include "harmodt/iql/config.h"

namespace harmodt::iql {

void IqlConfig::Validate() const {
  HARMODT_REQUIRE(expectile > 0 && expectile < 1, "iql.expectile must be in (0, 1) (got {})", expectile);
  HARMODT_REQUIRE(beta >= 0, "iql.beta must be >= 0 (got {})", beta);
  HARMODT_REQUIRE(discount >= 0 && discount <= 1, "iql.discount must be in [0, 1] (got {})", discount);
  HARMODT_REQUIRE(polyak > 0 && polyak <= 1, "iql.polyak must be in (0, 1] (got {})", polyak);
  HARMODT_REQUIRE(max_weight > 0, "iql.max_weight must be > 0 (got {})", max_weight);
  HARMODT_REQUIRE(batch_size >= 1, "iql.batch_size must be >= 1 (got {})", batch_size);
  HARMODT_REQUIRE(actor_lr > 0 && critic_lr > 0 && value_lr > 0,
                  "iql.actor_lr, iql.critic_lr and iql.value_lr must be > 0");
  HARMODT_REQUIRE(actor_schedule == "cosine" || actor_schedule == "constant",
                  "iql.actor_schedule '{}': expected cosine or constant", actor_schedule);
  HARMODT_REQUIRE(hidden >= 0, "iql.hidden must be >= 0 (got {})", hidden);
  HARMODT_REQUIRE(hidden_layers >= 1 && hidden_layers <= 8, "iql.hidden_layers must be in [1, 8] (got {})",
                  hidden_layers);
  HARMODT_REQUIRE(reward_norm == "per_task" || reward_norm == "global" || reward_norm == "none",
                  "iql.reward_norm '{}': expected per_task, global or none", reward_norm);
}

}  // namespace harmodt::iql
