#include "harmodt/run/loader.h"

#include <torch/torch.h>

#include <filesystem>

#include "harmodt/core/error.h"

namespace harmodt::run {

LoadedRun LoadRun(const std::string& path) {
  const std::string file = CheckpointFile(path);
  HARMODT_REQUIRE(std::filesystem::exists(file), "cannot open checkpoint '{}' (is '{}' a run folder?)", file,
                  path);
  LoadedRun run;
  run.header = Checkpoint::ReadHeader(file);
  run.method = ParseMethod(run.header.cfg.method);
  const int N = static_cast<int>(run.header.task_names.size());
  run.model = model::PromptDT(run.header.cfg.model, run.header.obs_dim, run.header.act_dim, N);
  CheckpointTensors t;
  t.params = run.model->AllParams();
  if (run.method.masked) {
    run.set = std::make_unique<masks::MaskedParamSet>(run.model->BodyParams(), run.header.cfg.masks.scope);
    run.masks = masks::TaskMasks(N, run.set->layers());
    t.masks = &run.masks.mutable_bits();
  }
  run.header.LoadTensors(file, t);
  run.model->eval();
  return run;
}

run::Snapshot LoadedRun::Snapshot() {
  run::Snapshot s;
  s.model = model.get();
  s.set = set.get();
  s.masks = method.masked ? &masks : nullptr;
  s.method = method;
  s.cfg = header.cfg;
  s.task_names = header.task_names;
  s.stats = header.stats;
  s.family = header.family;
  s.return_scale = header.return_scale;
  s.target_return = header.target_return;
  s.step = header.step;
  return s;
}

masks::TaskMasks LoadMasks(const std::string& path, Checkpoint* header) {
  const std::string file = CheckpointFile(path);
  Checkpoint h = Checkpoint::ReadHeader(file);
  masks::TaskMasks m;
  if (!h.masked) {
  } else if (!h.mask_layers.empty()) {
    m = h.ReadMasks(file);
  } else {
    m = std::move(LoadRun(path).masks);
  }
  if (header) *header = std::move(h);
  return m;
}

}  // namespace harmodt::run
