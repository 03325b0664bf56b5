#include "harmodt/train/run_loader.h"

#include <torch/torch.h>

#include <filesystem>
#include <fstream>

#include "harmodt/core/error.h"
#include "harmodt/train/checkpoint.h"

namespace harmodt::train {

LoadedRun LoadRun(const std::string& path) {
  std::string file = path;
  if (std::filesystem::is_directory(path)) file = path + "/checkpoint";
  std::ifstream in(file, std::ios::binary);
  HARMODT_REQUIRE(in.good(), "cannot open checkpoint '{}' (is '{}' a run folder?)", file, path);
  CheckpointReader r{in, file};
  LoadedRun run;
  run.header = r.Header();
  try {
    run.cfg.ApplyJson(run.header.at("config"));
    for (const auto& t : run.header.at("tasks")) {
      run.task_names.push_back(t.at("name").get<std::string>());
      data::StateStats st;
      st.mean = t.at("state_mean").get<std::vector<float>>();
      st.std = t.at("state_std").get<std::vector<float>>();
      run.stats.push_back(std::move(st));
    }
  } catch (const nlohmann::json::exception& e) {
    core::FailUsage("checkpoint '{}': header is missing a key ({})", file, e.what());
  }
  run.method = ParseMethod(run.cfg.method);
  const int N = static_cast<int>(run.task_names.size());
  run.model = model::PromptDT(run.cfg.model, run.header.at("obs_dim").get<int>(),
                              run.header.at("act_dim").get<int>(), N);
  for (const auto& p : run.model->AllParams()) {
    torch::Tensor t = p.tensor;
    r.Tensor(p.name, t);
  }
  for (const char* prefix : {"adam.m.", "adam.v."}) {
    for (const auto& p : run.model->AllParams()) {
      torch::Tensor skip = torch::empty_like(p.tensor);
      r.Tensor(prefix + p.name, skip);
    }
  }
  if (run.method.masked) {
    run.set = std::make_unique<masks::MaskedParamSet>(run.model->BodyParams(), run.cfg.masks.scope);
    run.masks = masks::TaskMasks(N, run.set->layers());
    auto words = r.Words("masks");
    HARMODT_REQUIRE(words.size() == run.masks.bits().size(),
                    "checkpoint '{}': masks have {} words, expected {}", file, words.size(),
                    run.masks.bits().size());
    run.masks.mutable_bits() = std::move(words);
  }
  run.model->eval();
  return run;
}

}  // namespace harmodt::train
