// eval.json (one evaluation of a run's final checkpoint) and eval_history.jsonl (periodic
// evaluations during training, one line each), and best-over-training read from the history.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "harmodt/eval/evaluator.h"

namespace harmodt::eval {

constexpr int kEvalJsonVersion = 1;

// The eval.json object; `checkpoint` says which weights were evaluated ("final"). Besides the
// per-task and suite figures it lists every episode: {task, seed, episode, env_seed, return, length,
// success}, in evaluation order.
nlohmann::json EvalJson(const EvalResult& r, const EvalOptions& opt, const std::string& run_dir,
                        const std::string& checkpoint = "final");
// Appends one line {step, split, metric, mean, std, tasks{name: metric}} to DIR/eval_history.jsonl.
void AppendEvalHistory(const std::string& run_dir, const EvalResult& r);
// The history line with the highest suite mean for `split`, with "source"; null when none exist.
nlohmann::json BestOverTraining(const std::string& run_dir, const std::string& split);

}  // namespace harmodt::eval
