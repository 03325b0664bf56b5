// harmodt._core, the LibTorch-free part of the Python package `harmodt` (pybind11; the package is
// python/harmodt/__init__.py): environment instances (RawEnv, RawVectorEnv, which python/harmodt/envs.py
// gives the Gymnasium API), the family registry, datasets to and from numpy, and exported policies
// (harmodt_infer). It links harmodt_base and harmodt_infer only; harmodt._nn holds the LibTorch part. Docs:
// docs/python.md.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "act.h"
#include "harmodt/core/error.h"
#include "harmodt/core/rng.h"
#include "harmodt/data/dataset.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/envs/env.h"
#include "harmodt/envs/mujoco/mj_env.h"
#include "harmodt/envs/render/renderer.h"
#include "harmodt/envs/vector_env.h"
#include "harmodt/infer/policy.h"

namespace py = pybind11;
using namespace harmodt;

namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// A flat box of floats, as gymnasium.spaces.Box: shape, low, high, dtype.
struct Space {
  std::vector<int64_t> shape;
  FloatArray low, high;
};

Space SpaceOf(const envs::Box& b) {
  Space s;
  s.shape = {b.dim};
  s.low = FloatArray(b.dim, b.low.data());
  s.high = FloatArray(b.dim, b.high.data());
  return s;
}

FloatArray Copy(const float* p, std::vector<py::ssize_t> shape) {
  FloatArray a(shape);
  std::copy_n(p, a.size(), a.mutable_data());
  return a;
}

// "mt50/drawer-open", "cheetah-vel/vel-03", or a family and a task given apart: the family and the
// task index. UsageError naming the argument.
std::pair<const envs::Family*, int> Resolve(const std::string& id, const std::optional<std::string>& task) {
  const envs::Family* f = envs::TryFindFamily(id);
  std::optional<std::string> t = task;
  if (f == nullptr && id.find('/') != std::string::npos) {  // family/task
    f = &envs::FindFamily(id.substr(0, id.find('/')));
    const std::string named = id.substr(id.find('/') + 1);
    HARMODT_REQUIRE(!task || *task == named, "env='{}' names task '{}', but task='{}'", id, named, *task);
    t = named;
  }
  if (f == nullptr) f = &envs::FindFamily(id);  // UsageError listing the families
  if (t) return {f, f->TaskIndex(*t)};
  HARMODT_REQUIRE(f->tasks.size() == 1, "environment '{}' has {} tasks: pass task=NAME (e.g. task='{}')", id,
                  f->tasks.size(), f->tasks.front().name);
  return {f, 0};
}

py::dict InfoOf(const envs::StepInfo& info) {
  py::dict d;
  for (const auto& [k, v] : info.terms) d[k.c_str()] = v;  // reward terms by name
  d["success"] = info.success;                             // a bool, over any term of that name
  if (!info.warning.empty()) d["warning"] = info.warning;
  return d;
}

std::string ShapeText(const FloatArray& a) {
  std::string s;
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return "(" + s + (a.ndim() == 1 ? ",)" : ")");
}

// One environment instance, seeded per episode by the caller: harmodt.Env (python/harmodt/envs.py)
// adds the Gymnasium API (spaces, np_random, seeding, render_mode) on top.
class RawEnv {
 public:
  RawEnv(const std::string& id, std::optional<std::string> task, int width, int height)
      : width_(width), height_(height) {
    auto [f, t] = Resolve(id, task);
    family_ = f, task_ = t;
    env_ = f->make(t);
    obs_space_ = SpaceOf(env_->ObservationSpace());
    act_space_ = SpaceOf(env_->ActionSpace());
  }

  FloatArray Reset(uint64_t seed) {
    std::vector<float> o;
    {
      py::gil_scoped_release nogil;
      o = env_->Reset(seed);
    }
    started_ = true;
    return Copy(o.data(), {static_cast<py::ssize_t>(o.size())});
  }

  py::tuple Step(const FloatArray& action) {
    HARMODT_REQUIRE(started_, "step() before reset()");
    HARMODT_REQUIRE(action.ndim() == 1 && action.shape(0) == act_space_.shape[0],
                    "action: expected shape ({},), got shape {}", act_space_.shape[0], ShapeText(action));
    std::vector<float> a(action.data(), action.data() + action.size());
    envs::StepResult r;
    {
      py::gil_scoped_release nogil;
      r = env_->Step(a);
    }
    return py::make_tuple(Copy(r.obs.data(), {static_cast<py::ssize_t>(r.obs.size())}), r.reward,
                          r.terminated, r.truncated, InfoOf(r.info));
  }

  // The current state as an RGB image [height, width, 3] (MuJoCo environments).
  py::array_t<uint8_t> Render() {
    auto* mj = MuJoCo();
    if (!renderer_) {
      envs::render::RenderConfig rc;
      rc.width = width_, rc.height = height_;
      renderer_ = std::make_unique<envs::render::Renderer>(mj->model(), rc);
    }
    envs::render::Frame fr;
    {
      py::gil_scoped_release nogil;
      fr = renderer_->Render(mj->data());
    }
    py::array_t<uint8_t> img({fr.height, fr.width, 3});
    std::copy(fr.rgb.begin(), fr.rgb.end(), img.mutable_data());
    return img;
  }

  void Close() { renderer_.reset(); }  // frees the GL context; the environment stays usable
  double control_dt() { return MuJoCo()->control_dt(); }
  const Space& observation_space() const { return obs_space_; }
  const Space& action_space() const { return act_space_; }
  std::string task() const { return family_->tasks[task_].name; }
  std::string family() const { return family_->name; }
  int max_episode_steps() const { return env_->MaxEpisodeSteps(); }

 private:
  envs::mujoco::MjEnv* MuJoCo() {
    auto* mj = dynamic_cast<envs::mujoco::MjEnv*>(env_.get());
    HARMODT_REQUIRE(mj != nullptr, "'{}' is not a MuJoCo environment and cannot be rendered", family_->name);
    return mj;
  }

  const envs::Family* family_ = nullptr;
  int task_ = 0;
  std::unique_ptr<envs::Env> env_;
  std::unique_ptr<envs::render::Renderer> renderer_;
  Space obs_space_, act_space_;
  int width_, height_;
  bool started_ = false;
};

// N instances stepped together on a thread pool (envs::VectorEnv, no auto reset), with numpy
// batches: step() copies the actions in and the observations out once. harmodt.VectorEnv
// (python/harmodt/envs.py) adds the seeding and Gymnasium's autoreset modes on top.
class RawVectorEnv {
 public:
  RawVectorEnv(const std::string& id, std::vector<std::string> tasks, int threads) {
    HARMODT_REQUIRE(!tasks.empty(), "VectorEnv: no tasks");
    const envs::Family* f = &envs::FindFamily(id);
    std::vector<int> ids;
    for (const auto& t : tasks) ids.push_back(f->TaskIndex(t));
    envs::VectorEnvConfig vc;
    vc.num_threads = std::max(1, threads);
    vc.auto_reset = false;
    venv_ = envs::VectorEnv::Make(*f, ids, vc);
    N_ = venv_->size(), S_ = venv_->obs_dim(), A_ = venv_->act_dim();
  }

  FloatArray ResetAll(const std::vector<uint64_t>& seeds) {
    HARMODT_REQUIRE(static_cast<int>(seeds.size()) == N_, "VectorEnv: {} seeds for {} instances",
                    seeds.size(), N_);
    {
      py::gil_scoped_release nogil;
      venv_->Reset(seeds);
    }
    started_ = true;
    return Copy(venv_->observations(), {N_, S_});
  }

  FloatArray ResetOne(int i, uint64_t seed) {
    HARMODT_REQUIRE(i >= 0 && i < N_, "VectorEnv: no instance {}", i);
    venv_->ResetOne(i, seed);
    return Copy(venv_->observations() + size_t(i) * S_, {S_});
  }

  // Steps the instances inside an episode (finished ones get reward 0, no flags and info None).
  py::tuple Step(const FloatArray& actions) {
    HARMODT_REQUIRE(started_, "step() before reset()");
    HARMODT_REQUIRE(actions.ndim() == 2 && actions.shape(0) == N_ && actions.shape(1) == A_,
                    "actions: expected shape ({}, {}), got shape {}", N_, A_, ShapeText(actions));
    std::copy_n(actions.data(), size_t(N_) * A_, venv_->actions());
    const std::vector<uint8_t> was_active = venv_->active();
    {
      py::gil_scoped_release nogil;
      venv_->Step();
    }
    py::array_t<double> rew(N_);
    py::array_t<bool> term(N_), trunc(N_);
    py::list infos;
    for (int i = 0; i < N_; ++i) {
      rew.mutable_at(i) = venv_->rewards()[i];
      term.mutable_at(i) = venv_->terminated()[i] != 0;
      trunc.mutable_at(i) = venv_->truncated()[i] != 0;
      infos.append(was_active[i] ? py::object(InfoOf(venv_->info(i))) : py::object(py::none()));
    }
    return py::make_tuple(Copy(venv_->observations(), {N_, S_}), rew, term, trunc, infos);
  }

  int num_envs() const { return N_; }

 private:
  std::unique_ptr<envs::VectorEnv> venv_;
  int N_ = 0, S_ = 0, A_ = 0;
  bool started_ = false;
};

py::dict FamilyDict(const envs::Family& f) {
  py::dict d;
  d["name"] = f.name;
  d["description"] = f.description;
  d["obs_dim"] = f.obs_dim;
  d["act_dim"] = f.act_dim;
  std::vector<std::string> tasks, train, test;
  for (const auto& t : f.tasks) tasks.push_back(t.name);
  for (int i : f.train_tasks) train.push_back(f.tasks[i].name);
  for (int i : f.test_tasks) test.push_back(f.tasks[i].name);
  d["tasks"] = tasks;
  d["train_tasks"] = train;
  d["test_tasks"] = test;
  d["horizon"] = f.eval.horizon;
  d["return_scale"] = f.eval.return_scale;
  d["target_return"] = f.eval.target_return;
  d["has_success"] = f.eval.has_success;
  d["has_expert"] = static_cast<bool>(f.expert);
  return d;
}

// Datasets <-> {"family": ..., ..., "tasks": {name: {"params": {...}, "episodes": [...],
// "prompts": [...]}}}, each episode a dict of numpy arrays (docs/python.md).
py::dict EpisodeDict(const data::Episode& e, int S, int A) {
  const py::ssize_t T = e.length;
  py::dict d;
  d["observations"] = Copy(e.obs.data(), {T, S});
  d["actions"] = Copy(e.actions.data(), {T, A});
  d["rewards"] = Copy(e.rewards.data(), {T});
  for (const auto& [key, v] : {std::pair{"terminals", &e.terminals}, std::pair{"truncations", &e.truncations},
                               std::pair{"success", &e.success}}) {
    py::array_t<bool> a(T);
    for (py::ssize_t t = 0; t < T; ++t) a.mutable_at(t) = (*v)[t] != 0;
    d[key] = a;
  }
  return d;
}

py::dict ReadDataset(const std::string& path) {
  data::Dataset ds;
  {
    py::gil_scoped_release nogil;
    ds = data::ReadHdf5(path);
  }
  py::dict d;
  d["family"] = ds.family, d["obs_dim"] = ds.obs_dim, d["act_dim"] = ds.act_dim;
  d["collector"] = ds.collector, d["quality"] = ds.quality, d["seed"] = ds.seed;
  d["horizon"] = ds.horizon, d["return_scale"] = ds.return_scale, d["target_return"] = ds.target_return;
  py::dict tasks;
  for (const auto& t : ds.tasks) {
    py::dict td;
    td["params"] = t.params;
    py::list eps, prompts;
    for (const auto& e : t.episodes) eps.append(EpisodeDict(e, ds.obs_dim, ds.act_dim));
    for (const auto& e : t.prompts) prompts.append(EpisodeDict(e, ds.obs_dim, ds.act_dim));
    td["episodes"] = eps;
    td["prompts"] = prompts;
    tasks[t.name.c_str()] = td;
  }
  d["tasks"] = tasks;
  return d;
}

std::vector<float> Floats(const py::dict& ep, const char* key, const std::string& where, py::ssize_t T,
                          py::ssize_t width) {
  HARMODT_REQUIRE(ep.contains(key), "{}: key '{}' is missing", where, key);
  FloatArray a = py::cast<FloatArray>(ep[key]);
  HARMODT_REQUIRE(a.size() == T * width, "{}: key '{}' has {} values, expected {} x {}", where, key, a.size(),
                  T, width);
  return std::vector<float>(a.data(), a.data() + a.size());
}

std::vector<uint8_t> Flags(const py::dict& ep, const char* key, const std::string& where, py::ssize_t T) {
  std::vector<uint8_t> out(T, 0);
  if (!ep.contains(key)) return out;  // optional flags: zeros
  auto a = py::cast<py::array_t<bool, py::array::c_style | py::array::forcecast>>(ep[key]);
  HARMODT_REQUIRE(a.size() == T, "{}: key '{}' has {} values, expected {}", where, key, a.size(), T);
  for (py::ssize_t t = 0; t < T; ++t) out[t] = a.data()[t] ? 1 : 0;
  return out;
}

data::Episode EpisodeFrom(const py::handle& h, const std::string& where, int S, int A) {
  HARMODT_REQUIRE(py::isinstance<py::dict>(h), "{}: an episode must be a dict of arrays", where);
  const py::dict ep = py::reinterpret_borrow<py::dict>(h);
  HARMODT_REQUIRE(ep.contains("observations"), "{}: key 'observations' is missing", where);
  const FloatArray obs = py::cast<FloatArray>(ep["observations"]);
  HARMODT_REQUIRE(obs.ndim() == 2 && obs.shape(1) == S, "{}: key 'observations' must be [T, {}]", where, S);
  const py::ssize_t T = obs.shape(0);
  data::Episode e;
  e.length = static_cast<int>(T);
  e.obs = Floats(ep, "observations", where, T, S);
  e.actions = Floats(ep, "actions", where, T, A);
  e.rewards = Floats(ep, "rewards", where, T, 1);
  e.terminals = Flags(ep, "terminals", where, T);
  e.truncations = Flags(ep, "truncations", where, T);
  e.success = Flags(ep, "success", where, T);
  return e;
}

// Writes a dataset dict (the layout ReadDataset returns) to `path`, with the checks of the CLI
// (Dataset::Validate); ValueError naming the task, episode and key on bad input.
void WriteDataset(const std::string& path, const py::dict& d) {
  data::Dataset ds;
  const auto get = [&](const char* k) {
    HARMODT_REQUIRE(d.contains(k), "dataset: key '{}' is missing", k);
    return d[k];
  };
  ds.family = py::cast<std::string>(get("family"));
  ds.obs_dim = py::cast<int>(get("obs_dim"));
  ds.act_dim = py::cast<int>(get("act_dim"));
  ds.collector = d.contains("collector") ? py::cast<std::string>(d["collector"]) : "python";
  ds.quality = d.contains("quality") ? py::cast<std::string>(d["quality"]) : "";
  ds.seed = d.contains("seed") ? py::cast<uint64_t>(d["seed"]) : 0;
  ds.return_scale = d.contains("return_scale") ? py::cast<double>(d["return_scale"]) : 1.0;
  ds.target_return = d.contains("target_return") ? py::cast<double>(d["target_return"]) : 0.0;
  HARMODT_REQUIRE(ds.obs_dim > 0 && ds.act_dim > 0, "dataset: obs_dim and act_dim must be positive");
  int longest = 0;
  for (auto item : py::cast<py::dict>(get("tasks"))) {
    data::TaskData t;
    t.name = py::cast<std::string>(item.first);
    const py::dict td = py::cast<py::dict>(item.second);
    if (td.contains("params")) t.params = py::cast<std::map<std::string, double>>(td["params"]);
    HARMODT_REQUIRE(td.contains("episodes"), "dataset: task '{}' has no key 'episodes'", t.name);
    int k = 0;
    for (auto e : py::cast<py::list>(td["episodes"]))
      t.episodes.push_back(
          EpisodeFrom(e, fmt::format("task '{}', episode {}", t.name, k++), ds.obs_dim, ds.act_dim));
    k = 0;
    if (td.contains("prompts"))
      for (auto e : py::cast<py::list>(td["prompts"]))
        t.prompts.push_back(
            EpisodeFrom(e, fmt::format("task '{}', prompt {}", t.name, k++), ds.obs_dim, ds.act_dim));
    for (const auto* eps : {&t.episodes, &t.prompts})  // the horizon bounds prompts too (Validate)
      for (const auto& e : *eps) longest = std::max(longest, e.length);
    ds.tasks.push_back(std::move(t));
  }
  ds.horizon = d.contains("horizon") ? py::cast<int>(d["horizon"]) : longest;
  ds.Validate(path);
  for (const auto& t : ds.tasks)
    for (const auto* eps : {&t.episodes, &t.prompts})
      for (const auto& e : *eps) {
        const data::ExtremeValue x = data::FindExtremeValue(e, ds.act_dim);
        HARMODT_REQUIRE(!x.found, "{}: task '{}', key '{}': {}", path, t.name, x.key, x.Describe());
      }
  py::gil_scoped_release nogil;
  data::WriteHdf5(path, ds);
}

// harmodt_infer's errors (a bad file, a bad call) as UsageError (ValueError), with their message.
template <class F>
auto Guard(F&& f) {
  try {
    return f();
  } catch (const infer::Error& e) {
    throw core::UsageError(e.what());
  }
}

// An exported policy (.hdtp) in harmodt_infer, stateful: act(obs) for one episode ([S] -> [A]) or
// a batch ([B, S] -> [B, A]).
class PyExportedPolicy {
 public:
  PyExportedPolicy(const std::string& path, int batch) : p_(Load(path, batch)) {}

  void Reset(std::optional<int> batch) {
    Guard([&] { p_.Reset(batch ? *batch : 0); });
  }

  FloatArray Act(const FloatArray& obs, const py::object& reward) { return python::Act(p_, obs, reward); }

  const infer::PolicyFile& file() const { return p_.file(); }
  int batch() const { return p_.batch(); }
  int steps() const { return p_.steps(); }

 private:
  static infer::Policy Load(const std::string& path, int batch) {
    return Guard([&] { return infer::Policy::Load(path, batch); });
  }
  infer::Policy p_;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "harmodt: HarmoDT environments, datasets and exported policies from Python (docs/python.md)";
  py::register_exception<core::UsageError>(m, "UsageError", PyExc_ValueError);

  py::class_<PyExportedPolicy>(m, "ExportedPolicy",
                               "an exported policy (.hdtp) in harmodt_infer, no LibTorch")
      .def(py::init<const std::string&, int>(), py::arg("path"), py::arg("batch") = 1)
      .def("reset", &PyExportedPolicy::Reset, py::arg("batch") = py::none())
      .def("act", &PyExportedPolicy::Act, py::arg("obs"), py::arg("reward") = py::none())
      .def_property_readonly("batch", &PyExportedPolicy::batch)
      .def_property_readonly("steps", &PyExportedPolicy::steps)
      .def_property_readonly("conditioning", [](const PyExportedPolicy& p) { return p.file().conditioning; })
      .def_property_readonly("task", [](const PyExportedPolicy& p) { return p.file().task; })
      .def_property_readonly("family", [](const PyExportedPolicy& p) { return p.file().family; })
      .def_property_readonly("method", [](const PyExportedPolicy& p) { return p.file().method; });
  m.def("eval_episode_seed", &core::EvalEpisodeSeed, py::arg("seed"), py::arg("task_index"),
        py::arg("episode"),
        "the env seed the evaluator gives episode `episode` of family task `task_index` under seed `seed`");

  py::class_<Space>(m, "RawBox", "a flat box of float32 values: shape, low, high")
      .def_property_readonly("shape", [](const Space& s) { return py::tuple(py::cast(s.shape)); })
      .def_readonly("low", &Space::low)
      .def_readonly("high", &Space::high);

  py::class_<RawEnv>(m, "RawEnv", "one environment instance; harmodt.Env adds the Gymnasium API")
      .def(py::init<const std::string&, std::optional<std::string>, int, int>(), py::arg("env"),
           py::arg("task") = py::none(), py::arg("width") = 480, py::arg("height") = 320)
      .def("reset", &RawEnv::Reset, py::arg("seed"), "start an episode from `seed`; returns obs")
      .def("step", &RawEnv::Step, py::arg("action"), "returns (obs, reward, terminated, truncated, info)")
      .def("render", &RawEnv::Render, "the current state as an RGB array [height, width, 3]")
      .def("close", &RawEnv::Close)
      .def_property_readonly("control_dt", &RawEnv::control_dt)
      .def_property_readonly("observation_space", &RawEnv::observation_space)
      .def_property_readonly("action_space", &RawEnv::action_space)
      .def_property_readonly("task", &RawEnv::task)
      .def_property_readonly("family", &RawEnv::family)
      .def_property_readonly("max_episode_steps", &RawEnv::max_episode_steps);

  py::class_<RawVectorEnv>(m, "RawVectorEnv", "N instances stepped together; harmodt.VectorEnv wraps it")
      .def(py::init<const std::string&, std::vector<std::string>, int>(), py::arg("env"), py::arg("tasks"),
           py::arg("threads") = 1)
      .def("reset_all", &RawVectorEnv::ResetAll, py::arg("seeds"))
      .def("reset_one", &RawVectorEnv::ResetOne, py::arg("index"), py::arg("seed"))
      .def("step", &RawVectorEnv::Step, py::arg("actions"))
      .def_property_readonly("num_envs", &RawVectorEnv::num_envs);

  m.def(
      "families",
      [] {
        py::list l;
        for (const auto& f : envs::Families()) l.append(f.name);
        return l;
      },
      "the names of every environment family");
  m.def(
      "family", [](const std::string& name) { return FamilyDict(envs::FindFamily(name)); }, py::arg("name"),
      "a family's dims, tasks, train/test splits and evaluation constants");
  m.def("read_dataset", &ReadDataset, py::arg("path"), "a harmodt .h5 file as dicts of numpy arrays");
  m.def("write_dataset", &WriteDataset, py::arg("path"), py::arg("dataset"),
        "write a dataset dict (the layout of read_dataset) to an .h5 file, with the CLI's checks");
}
