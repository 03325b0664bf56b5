// Periodic evaluation during training (see periodic.h).
#include "harmodt/eval/periodic.h"

#include <torch/torch.h>

#include "harmodt/dist/group.h"
#include "harmodt/eval/results.h"

namespace harmodt::eval {

std::function<double(const run::Snapshot&)> PeriodicEval(const data::Dataset& prompt_data,
                                                         const EvalOptions& opt, const std::string& run_dir) {
  return [&prompt_data, opt, run_dir](const run::Snapshot& s) {
    torch::NoGradGuard ng;
    const EvalResult r = Evaluate(s, prompt_data, opt);  // on several ranks: sharded, then gathered
    if (opt.group == nullptr || opt.group->root()) AppendEvalHistory(run_dir, r);
    return r.SuiteMean("train");
  };
}

}  // namespace harmodt::eval
