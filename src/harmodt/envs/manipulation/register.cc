// Registration of the manipulation suite: one single-task family `mt50/<name>` per implemented
// task and the suites mt5, mt10, mt30, mt50 (facts sheet orders). A suite lists only tasks that
// are implemented (see docs/manipulation.md for what is missing).
#include <memory>

#include "harmodt/envs/builtin.h"
#include "harmodt/envs/env.h"
#include "harmodt/envs/manipulation/catalog.h"
#include "harmodt/envs/manipulation/manip_env.h"

namespace harmodt::envs {
namespace {

// The scripted expert of a task as a Policy (stateless over the observation).
class ExpertPolicy : public Policy {
 public:
  explicit ExpertPolicy(std::unique_ptr<manip::Task> task) : task_(std::move(task)) {}
  std::vector<float> Act(const std::vector<float>& obs) override {
    auto a = task_->Expert(obs.data());
    return {a.begin(), a.end()};
  }

 private:
  std::unique_ptr<manip::Task> task_;
};

Family MakeFamily(const std::string& name, const std::string& description,
                  const std::vector<std::string>& names) {
  Family f;
  f.name = name;
  f.description = description;
  f.obs_dim = manip::kObsDim;
  f.act_dim = manip::kActDim;
  for (size_t i = 0; i < names.size(); ++i) {
    f.tasks.push_back({names[i], {}});
    f.train_tasks.push_back(static_cast<int>(i));
    f.test_tasks.push_back(static_cast<int>(i));
  }
  f.eval.horizon = manip::kHorizon;
  f.eval.target_return = 4500;
  f.eval.return_scale = 1000;
  f.eval.has_success = true;
  f.make = [names](int task) -> std::unique_ptr<Env> {
    return std::make_unique<manip::ManipEnv>(manip::MakeTask(names.at(task)), task);
  };
  f.expert = [names](int task) -> std::unique_ptr<Policy> {
    return std::make_unique<ExpertPolicy>(manip::MakeTask(names.at(task)));
  };
  return f;
}

// The implemented tasks of `order`, in that order.
std::vector<std::string> Implemented(const std::vector<std::string>& order) {
  std::vector<std::string> out;
  for (const auto& n : order) {
    if (manip::Catalog().count(n)) out.push_back(n);
  }
  return out;
}

}  // namespace

void RegisterManipulationFamilies() {
  const auto& paper = manip::PaperMt50Order();
  for (const auto& n : Implemented(paper)) {
    RegisterFamily(MakeFamily("mt50/" + n, "manipulation task " + n + " (random goals)", {n}));
  }
  auto first = [&](size_t k) { return Implemented({paper.begin(), paper.begin() + k}); };
  RegisterFamily(
      MakeFamily("mt10", "Meta-World MT10-style suite (random goals)", Implemented(manip::Mt10Tasks())));
  RegisterFamily(MakeFamily("mt5", "first 5 tasks of the paper's MT50 order", first(5)));
  RegisterFamily(MakeFamily("mt30", "first 30 tasks of the paper's MT50 order", first(30)));
  RegisterFamily(MakeFamily("mt50", "Meta-World MT50-style suite (random goals)", Implemented(paper)));
}

}  // namespace harmodt::envs
