// harmodt._core, the LibTorch-free part of the Python package `harmodt` (pybind11; the package is
// python/harmodt/__init__.py): environments with the Gymnasium API (Env, VectorEnv, make), the
// family registry, datasets to and from numpy, and exported policies (harmodt_infer). It links
// harmodt_base and harmodt_infer only; harmodt._nn holds the LibTorch part. Docs: docs/python.md.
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

// "mt50/drawer-open", or a family and a task given apart: the family and the task index.
std::pair<const envs::Family*, int> Resolve(const std::string& id, const std::optional<std::string>& task) {
  const envs::Family* f = &envs::FindFamily(id);  // UsageError listing the families
  if (task) return {f, f->TaskIndex(*task)};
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

// One environment, Gymnasium style. reset(seed) starts an episode from that seed; reset() with no
// seed takes the next seed of the stream started by make(seed=...), so a seeded make gives the same
// episodes every time.
class PyEnv {
 public:
  PyEnv(const std::string& id, std::optional<std::string> task, uint64_t seed, int width, int height)
      : seed_(seed), width_(width), height_(height) {
    auto [f, t] = Resolve(id, task);
    family_ = f, task_ = t;
    env_ = f->make(t);
    obs_space_ = SpaceOf(env_->ObservationSpace());
    act_space_ = SpaceOf(env_->ActionSpace());
  }

  py::tuple Reset(std::optional<uint64_t> seed) {
    const uint64_t s = seed ? *seed : core::DeriveSeed(seed_, core::kTagEnv, episode_);
    ++episode_;
    std::vector<float> o;
    {
      py::gil_scoped_release nogil;
      o = env_->Reset(s);
    }
    started_ = true;
    py::dict info;
    info["seed"] = s;
    return py::make_tuple(Copy(o.data(), {static_cast<py::ssize_t>(o.size())}), info);
  }

  py::tuple Step(const FloatArray& action) {
    HARMODT_REQUIRE(started_, "step() before reset()");
    HARMODT_REQUIRE(action.ndim() == 1 && action.shape(0) == act_space_.shape[0],
                    "action: expected shape ({},), got {} dims", act_space_.shape[0], action.ndim());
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
    auto* mj = dynamic_cast<envs::mujoco::MjEnv*>(env_.get());
    HARMODT_REQUIRE(mj != nullptr, "'{}' is not a MuJoCo environment and cannot be rendered", family_->name);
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

  const Space& observation_space() const { return obs_space_; }
  const Space& action_space() const { return act_space_; }
  std::string task() const { return family_->tasks[task_].name; }
  std::string family() const { return family_->name; }
  int max_episode_steps() const { return env_->MaxEpisodeSteps(); }

 private:
  const envs::Family* family_ = nullptr;
  int task_ = 0;
  std::unique_ptr<envs::Env> env_;
  std::unique_ptr<envs::render::Renderer> renderer_;
  Space obs_space_, act_space_;
  uint64_t seed_ = 0, episode_ = 0;
  int width_, height_;
  bool started_ = false;
};

// N instances stepped together on a thread pool (envs::VectorEnv), with numpy batches: step()
// copies the actions in and the observations out once. Finished instances reset themselves
// (auto reset); the observation returned for them is the new episode's first one, and
// infos["final_observation"] holds the last one, as in Gymnasium's vector API.
class PyVectorEnv {
 public:
  PyVectorEnv(const std::string& id, std::vector<std::string> tasks, int num_envs, uint64_t seed, int threads)
      : seed_(seed) {
    const envs::Family* f = &envs::FindFamily(id);
    std::vector<int> ids;
    if (tasks.empty())
      ids.assign(num_envs > 0 ? num_envs : 1, 0);
    else
      for (const auto& t : tasks) ids.push_back(f->TaskIndex(t));
    HARMODT_REQUIRE(!tasks.empty() || f->tasks.size() == 1,
                    "environment '{}' has {} tasks: pass tasks=[...] (one entry per instance)", id,
                    f->tasks.size());
    envs::VectorEnvConfig vc;
    vc.num_threads = std::max(1, threads);
    vc.auto_reset = true;
    venv_ = envs::VectorEnv::Make(*f, ids, vc);
    N_ = venv_->size(), S_ = venv_->obs_dim(), A_ = venv_->act_dim();
    obs_space_ = SpaceOf(venv_->env(0).ObservationSpace());
    act_space_ = SpaceOf(venv_->env(0).ActionSpace());
  }

  py::tuple Reset(std::optional<uint64_t> seed) {
    const uint64_t base = seed ? *seed : core::DeriveSeed(seed_, core::kTagEnv, resets_);
    ++resets_;
    std::vector<uint64_t> seeds(N_);
    for (int i = 0; i < N_; ++i) seeds[i] = core::DeriveSeed(base, core::kTagEnv, 1000000 + i);
    {
      py::gil_scoped_release nogil;
      venv_->Reset(seeds);
    }
    started_ = true;
    py::dict info;
    info["seeds"] = seeds;
    return py::make_tuple(Copy(venv_->observations(), {N_, S_}), info);
  }

  py::tuple Step(const FloatArray& actions) {
    HARMODT_REQUIRE(started_, "step() before reset()");
    HARMODT_REQUIRE(actions.ndim() == 2 && actions.shape(0) == N_ && actions.shape(1) == A_,
                    "actions: expected shape ({}, {})", N_, A_);
    std::copy_n(actions.data(), size_t(N_) * A_, venv_->actions());
    {
      py::gil_scoped_release nogil;
      venv_->Step();
    }
    py::array_t<double> rew(N_);
    py::array_t<bool> term(N_), trunc(N_), succ(N_);
    for (int i = 0; i < N_; ++i) {
      rew.mutable_at(i) = venv_->rewards()[i];
      term.mutable_at(i) = venv_->terminated()[i] != 0;
      trunc.mutable_at(i) = venv_->truncated()[i] != 0;
      succ.mutable_at(i) = venv_->info(i).success;
    }
    py::dict infos;
    infos["success"] = succ;
    infos["final_observation"] = Copy(venv_->final_observations(), {N_, S_});
    return py::make_tuple(Copy(venv_->observations(), {N_, S_}), rew, term, trunc, infos);
  }

  int num_envs() const { return N_; }
  const Space& observation_space() const { return obs_space_; }
  const Space& action_space() const { return act_space_; }

 private:
  std::unique_ptr<envs::VectorEnv> venv_;
  Space obs_space_, act_space_;
  int N_ = 0, S_ = 0, A_ = 0;
  uint64_t seed_ = 0, resets_ = 0;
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
    for (const auto& e : t.episodes) longest = std::max(longest, e.length);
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

  py::class_<Space>(m, "Box", "a flat box of float32 values, as gymnasium.spaces.Box")
      .def_property_readonly("shape", [](const Space& s) { return py::tuple(py::cast(s.shape)); })
      .def_readonly("low", &Space::low)
      .def_readonly("high", &Space::high)
      .def_property_readonly("dtype", [](const Space&) { return py::dtype::of<float>(); })
      .def("__repr__", [](const Space& s) { return fmt::format("Box(shape=({},), float32)", s.shape[0]); });

  py::class_<PyEnv>(m, "Env", "one environment with the Gymnasium API")
      .def("reset", &PyEnv::Reset, py::arg("seed") = py::none(),
           "start an episode; returns (obs, info). Without a seed, the next seed of make()'s stream")
      .def("step", &PyEnv::Step, py::arg("action"),
           "returns (obs, reward, terminated, truncated, info); info['success'] is the task's success")
      .def("render", &PyEnv::Render, "the current state as an RGB array [height, width, 3]")
      .def_property_readonly("observation_space", &PyEnv::observation_space)
      .def_property_readonly("action_space", &PyEnv::action_space)
      .def_property_readonly("task", &PyEnv::task)
      .def_property_readonly("family", &PyEnv::family)
      .def_property_readonly("max_episode_steps", &PyEnv::max_episode_steps);

  py::class_<PyVectorEnv>(m, "VectorEnv", "N environments stepped together with numpy batches")
      .def(py::init<const std::string&, std::vector<std::string>, int, uint64_t, int>(), py::arg("env"),
           py::arg("tasks") = std::vector<std::string>{}, py::arg("num_envs") = 1, py::arg("seed") = 0,
           py::arg("threads") = 1,
           "tasks: one task name per instance (or num_envs instances of a one-task environment)")
      .def("reset", &PyVectorEnv::Reset, py::arg("seed") = py::none(), "returns (obs [N, S], info)")
      .def("step", &PyVectorEnv::Step, py::arg("actions"),
           "actions [N, A]; returns (obs, rewards, terminated, truncated, infos) with arrays of N")
      .def_property_readonly("num_envs", &PyVectorEnv::num_envs)
      .def_property_readonly("observation_space", &PyVectorEnv::observation_space)
      .def_property_readonly("action_space", &PyVectorEnv::action_space);

  m.def(
      "make",
      [](const std::string& id, std::optional<std::string> task, uint64_t seed, int width, int height) {
        return std::make_unique<PyEnv>(id, std::move(task), seed, width, height);
      },
      py::arg("env"), py::arg("task") = py::none(), py::arg("seed") = 0, py::arg("width") = 480,
      py::arg("height") = 320,
      "make('mt50/drawer-open', seed=0) or make('cheetah-vel', task='vel-03'); width/height: render()");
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
