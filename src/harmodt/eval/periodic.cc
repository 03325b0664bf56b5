// Periodic evaluation during training (see periodic.h).
#include "harmodt/eval/periodic.h"

#include <torch/torch.h>

#include "harmodt/eval/policy.h"
#include "harmodt/eval/results.h"

namespace harmodt::eval {

train::Trainer::EvalHook PeriodicEval(const data::Dataset& prompt_data, const EvalOptions& opt,
                                      const std::string& run_dir) {
  return [&prompt_data, opt, run_dir](train::Trainer& t) {
    torch::NoGradGuard ng;
    const EvalResult r = Evaluate(ViewOf(t), prompt_data, opt);
    AppendEvalHistory(run_dir, r);
    return r.SuiteMean("train");
  };
}

}  // namespace harmodt::eval
