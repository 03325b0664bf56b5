// harmodt._nn: the part of the Python module that needs LibTorch (harmodt_nn), imported on first
// use by harmodt.Policy.load(run_dir), harmodt.train and harmodt.evaluate (python/harmodt/__init__.py):
// the LibTorch policy of a run (eval/policy.h), training (train::Trainer) and evaluation
// (eval::Evaluate), each the library code the CLI calls, with the GIL released while it runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <torch/torch.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "act.h"
#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/data/synthetic.h"
#include "harmodt/eval/conditioning.h"
#include "harmodt/eval/evaluator.h"
#include "harmodt/eval/export.h"
#include "harmodt/eval/periodic.h"
#include "harmodt/eval/policy.h"
#include "harmodt/eval/prompt_choice.h"
#include "harmodt/eval/results.h"
#include "harmodt/run/checkpoint.h"
#include "harmodt/run/dataset_record.h"
#include "harmodt/run/loader.h"
#include "harmodt/train/iql_trainer.h"
#include "harmodt/train/trainer.h"

namespace py = pybind11;
using namespace harmodt;

namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

nlohmann::json ToJson(const py::object& o) {
  return nlohmann::json::parse(py::module_::import("json").attr("dumps")(o).cast<std::string>());
}
py::object FromJson(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

std::string RunPath(const std::string& dir, const std::string& checkpoint) {
  HARMODT_REQUIRE(checkpoint == "final" || checkpoint == "best", "checkpoint='{}': expected final or best",
                  checkpoint);
  return checkpoint == "best" ? dir + "/checkpoint.best" : dir;
}

// A run's policy for one task, stateful (eval::Policy): act(obs) for one episode ([S] -> [A]) or a
// batch ([B, S] -> [B, A], B = batch).
class TorchPolicy {
 public:
  TorchPolicy(const std::string& dir, const std::string& task, int batch,
              std::optional<std::string> prompt_data, std::optional<double> unseen_fraction,
              const std::string& checkpoint, const std::string& unseen_mask)
      : run_(run::LoadRun(RunPath(dir, checkpoint))) {
    eval::CheckUnseenMask(unseen_mask);
    core::ConfigureTorch(1);
    view_ = run_.Snapshot();
    if (unseen_fraction)
      view_.cfg.masks.unseen_threshold = *unseen_fraction * static_cast<double>(run_.task_names().size());
    eval::SelectTask(view_, eval::FamilyOf(view_.family), task);  // a mistyped task before any data error
    ds_ = data::ReadHdf5(run::FindRunDataset(dir, run_.cfg().data, prompt_data.value_or(""), "prompt_data="));
    run::RequireTransformer(view_, "Policy.load");
    run_.model->eval();
    policy_ = std::make_unique<eval::Policy>(view_, ds_, task, batch, unseen_mask);
  }

  void Reset(std::optional<int> batch) {
    py::gil_scoped_release nogil;
    policy_->Reset(batch ? *batch : 0);
  }

  FloatArray Act(const FloatArray& obs, const py::object& reward) {
    return python::Act(*policy_, obs, reward);
  }

  int batch() const { return policy_->batch(); }
  int steps() const { return policy_->steps(); }
  std::string conditioning() const { return policy_->conditioning().conditioning; }
  // The prompt-chosen trained task (unseen_mask="prompt"), else None.
  std::optional<std::string> chosen_task() const {
    const int c = policy_->conditioning().chosen;
    return c >= 0 ? std::optional<std::string>(view_.task_names[c]) : std::nullopt;
  }
  std::string task() const { return policy_->conditioning().name; }
  std::string family() const { return view_.family; }
  std::string method() const { return view_.method.name; }

 private:
  run::LoadedRun run_;
  run::Snapshot view_;
  data::Dataset ds_;
  std::unique_ptr<eval::Policy> policy_;
};

// harmodt.train: the config groups as a dict (as in a config.json), then the arguments; returns `out`.
std::string Train(const py::dict& config, const std::string& data, const std::string& out,
                  std::optional<int64_t> steps, std::optional<int64_t> seed, int threads, bool progress) {
  run::RunConfig cfg;
  cfg.ApplyJson(ToJson(config));
  cfg.data = data;
  if (steps) cfg.train.steps = *steps;
  if (seed) cfg.train.seed = *seed;
  cfg.train.threads = threads;
  const std::string ckpt = out + "/checkpoint";
  std::unique_ptr<run::RunConfig> resumed;
  if (std::filesystem::exists(ckpt))
    resumed = std::make_unique<run::RunConfig>(run::Checkpoint::ReadHeader(ckpt).cfg);
  cfg.FollowSteps(resumed.get());
  cfg.Validate();
  py::gil_scoped_release nogil;
  const data::Dataset ds = data == "synthetic" ? data::MakeSyntheticDataset({}) : data::ReadHdf5(data);
  const auto train = [&](auto& trainer) {  // train::Trainer, or train::IqlTrainer for mtiql
    run::RecordDataset(out, data, false);
    if (cfg.train.eval_every > 0) {
      eval::EvalOptions opt;
      opt.episodes = cfg.train.eval_episodes;
      opt.threads = std::max(1, threads);
      trainer.SetEvalHook(eval::PeriodicEval(ds, opt, out));
    }
    trainer.Run(out, progress);
  };
  if (run::ParseMethod(cfg.method).iql) {
    train::IqlTrainer trainer(cfg, ds);
    train(trainer);
  } else {
    train::Trainer trainer(cfg, ds);
    train(trainer);
  }
  return out;
}

// harmodt.evaluate: eval.json's object for the run (written to DIR/eval.json as the CLI does when
// write=True).
py::object Evaluate(const std::string& dir, int episodes, std::vector<uint64_t> seeds,
                    const std::string& split, int max_steps, int threads,
                    std::optional<std::string> prompt_data, std::optional<double> unseen_fraction,
                    const std::string& checkpoint, bool write, const std::string& engine,
                    const std::string& unseen_mask) {
  nlohmann::json j;
  {
    py::gil_scoped_release nogil;
    run::LoadedRun run = run::LoadRun(RunPath(dir, checkpoint));
    run::Snapshot view = run.Snapshot();
    if (unseen_fraction)
      view.cfg.masks.unseen_threshold = *unseen_fraction * static_cast<double>(run.task_names().size());
    eval::EvalOptions opt;
    opt.episodes = episodes, opt.seeds = seeds, opt.split = split, opt.max_steps = max_steps;
    opt.threads = core::ConfigureTorch(threads);
    opt.engine = engine;  // eval.engine: packed, libtorch or auto
    eval::CheckUnseenMask(unseen_mask);
    opt.unseen_mask = unseen_mask;  // eval.unseen_mask: voted or prompt
    const data::Dataset ds =
        data::ReadHdf5(run::FindRunDataset(dir, run.cfg().data, prompt_data.value_or(""), "prompt_data="));
    const eval::EvalResult r = eval::Evaluate(view, ds, opt);
    j = eval::EvalJson(r, opt, dir, checkpoint);
    if (write)
      core::WriteFileAtomic(dir + (checkpoint == "best" ? "/eval_best.json" : "/eval.json"),
                            [&](std::ostream& o) { o << j.dump(2) << "\n"; });
  }
  return FromJson(j);
}

// harmodt.export: as `harmodt export` (apps/harmodt/cmd_export.cc); returns the file's path.
std::string Export(const std::string& dir, const std::string& task, const std::string& out,
                   std::optional<std::string> prompt_data, std::optional<double> unseen_fraction,
                   const std::string& checkpoint, const std::string& unseen_mask) {
  py::gil_scoped_release nogil;
  eval::CheckUnseenMask(unseen_mask);
  core::ConfigureTorch(1);
  const std::string path = RunPath(dir, checkpoint);
  run::LoadedRun run = run::LoadRun(path);
  run::Snapshot view = run.Snapshot();
  if (unseen_fraction)
    view.cfg.masks.unseen_threshold = *unseen_fraction * static_cast<double>(run.task_names().size());
  eval::SelectTask(view, eval::FamilyOf(view.family), task);  // a mistyped task before any data error
  const data::Dataset ds =
      data::ReadHdf5(run::FindRunDataset(dir, run.cfg().data, prompt_data.value_or(""), "prompt_data="));
  const std::string bytes = infer::Serialize(eval::ExportPolicy(view, ds, task, path, unseen_mask));
  core::WriteFileAtomic(out, [&](std::ostream& o) { o.write(bytes.data(), bytes.size()); });
  return out;
}

// A library message in Python's words: the CLI flags it names become the argument names.
std::string PythonNames(std::string m) {
  static const std::pair<const char*, const char*> kNames[] = {
      {"--task '", "task='"},
      {"--prompt-data ", "prompt_data="},
      {"--checkpoint ", "checkpoint="},
      {"--unseen-fraction ", "unseen_fraction="},
      {"--split ", "split="},
      {"--episodes ", "episodes="},
      {"--unseen-mask (eval.unseen_mask) '", "unseen_mask='"},
      {"--unseen-mask ", "unseen_mask="}};
  for (const auto& [flag, arg] : kNames)
    for (size_t at; (at = m.find(flag)) != std::string::npos;) m.replace(at, std::strlen(flag), arg);
  return m;
}

}  // namespace

PYBIND11_MODULE(_nn, m) {
  m.doc() = "harmodt's LibTorch part: run policies, training and evaluation (docs/python.md)";
  // Bad input raises harmodt.UsageError (a ValueError), the one class of harmodt._core.
  static py::object usage = py::module_::import("harmodt._core").attr("UsageError");
  py::register_local_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const core::UsageError& e) {
      PyErr_SetString(usage.ptr(), PythonNames(e.what()).c_str());
    } catch (const core::CommandFailed& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });
  py::class_<TorchPolicy>(m, "TorchPolicy")
      .def(py::init<const std::string&, const std::string&, int, std::optional<std::string>,
                    std::optional<double>, const std::string&, const std::string&>(),
           py::arg("run_dir"), py::arg("task"), py::arg("batch") = 1, py::arg("prompt_data") = py::none(),
           py::arg("unseen_fraction") = py::none(), py::arg("checkpoint") = "final",
           py::arg("unseen_mask") = "voted")
      .def("reset", &TorchPolicy::Reset, py::arg("batch") = py::none())
      .def("act", &TorchPolicy::Act, py::arg("obs"), py::arg("reward") = py::none())
      .def_property_readonly("batch", &TorchPolicy::batch)
      .def_property_readonly("steps", &TorchPolicy::steps)
      .def_property_readonly("conditioning", &TorchPolicy::conditioning)
      .def_property_readonly("chosen_task", &TorchPolicy::chosen_task)
      .def_property_readonly("task", &TorchPolicy::task)
      .def_property_readonly("family", &TorchPolicy::family)
      .def_property_readonly("method", &TorchPolicy::method);
  m.def("train", &Train, py::arg("config"), py::arg("data"), py::arg("out"), py::arg("steps") = py::none(),
        py::arg("seed") = py::none(), py::arg("threads") = 1, py::arg("progress") = false);
  m.def("export", &Export, py::arg("run_dir"), py::arg("task"), py::arg("out"),
        py::arg("prompt_data") = py::none(), py::arg("unseen_fraction") = py::none(),
        py::arg("checkpoint") = "final", py::arg("unseen_mask") = "voted");
  m.def("evaluate", &Evaluate, py::arg("run_dir"), py::arg("episodes") = 10,
        py::arg("seeds") = std::vector<uint64_t>{0}, py::arg("split") = "train", py::arg("max_steps") = 0,
        py::arg("threads") = 1, py::arg("prompt_data") = py::none(), py::arg("unseen_fraction") = py::none(),
        py::arg("checkpoint") = "final", py::arg("write") = false, py::arg("engine") = "auto",
        py::arg("unseen_mask") = "voted");
}
