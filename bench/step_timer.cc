// step_timer: the training timings that need no Google Benchmark, for the core-only build on a GPU
// machine (scripts/gpu_check.sh): ms per iteration, masked (HarmoDT-F) and dense (Prompt-DT), and
// seconds per mask update with N tasks, on a device. One JSON line per figure (min and median over
// the repeats, after warm-up iterations), so the numbers land in a log as they are.
//
//   step_timer [--device cpu|cuda] [--preset paper|small|tiny] [--iters 20] [--tasks 50] [--updates 2]
//
// The setting of bench/train_bench.cc (bench/train_setup.h).
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "harmodt/core/threads.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/train/trainer.h"
#include "train_setup.h"

namespace {

using harmodt::train::Trainer;

harmodt::run::RunConfig Config(const std::string& preset, const std::string& method,
                               const std::string& device) {
  harmodt::run::RunConfig c = harmodt::bench::TimedRunConfig(preset, method);
  c.train.device = device;
  return c;
}

void Sync(const std::string& device) {
  if (device == "cuda") torch::zeros({1}, torch::Device(device)).cpu();  // waits for the queue
}

void Report(const char* what, const std::string& preset, const std::string& device, std::vector<double> s,
            const char* unit, double scale) {
  std::sort(s.begin(), s.end());
  std::printf(
      "{\"what\": \"%s\", \"preset\": \"%s\", \"device\": \"%s\", \"min_%s\": %.4f, \"median_%s\": %.4f, "
      "\"n\": %zu}\n",
      what, preset.c_str(), device.c_str(), unit, s.front() * scale, unit, s[s.size() / 2] * scale, s.size());
  std::fflush(stdout);
}

double Seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  harmodt::core::UsePassiveOpenMpWait(argv);  // core/threads.h: robust beside a busy process
  std::string device = "cpu", preset = "paper";
  int iters = 20, tasks = 50, updates = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--device")
      device = v;
    else if (k == "--preset")
      preset = v;
    else if (k == "--iters")
      iters = std::max(1, std::atoi(v.c_str()));
    else if (k == "--tasks")
      tasks = std::max(1, std::atoi(v.c_str()));
    else if (k == "--updates")
      updates = std::max(0, std::atoi(v.c_str()));
    else {
      std::fprintf(stderr, "step_timer: unknown flag '%s'\n", k.c_str());
      return 2;
    }
  }
  harmodt::core::ConfigureTorch(0);
  const harmodt::data::Dataset five = harmodt::bench::MetaWorldShapedTasks(5);
  for (const char* method : {"harmodt-f", "prompt-dt"}) {  // masked and dense iteration
    Trainer tr(Config(preset, method, device), five);
    for (int i = 0; i < 3; ++i) tr.TrainStep(i % 5);  // warm-up: allocator, caches, kernels
    Sync(device);
    std::vector<double> s;
    for (int i = 0; i < iters; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      tr.TrainStep(i % 5);
      Sync(device);
      s.push_back(Seconds(t0));
    }
    Report(std::strcmp(method, "harmodt-f") == 0 ? "iteration_masked" : "iteration_dense", preset, device, s,
           "ms", 1e3);
  }
  if (updates > 0) {  // Algorithm 2 over N tasks at alpha_t = eta_max (gradient passes + selection)
    const harmodt::data::Dataset many = harmodt::bench::MetaWorldShapedTasks(tasks);
    Trainer tr(Config(preset, "harmodt-f", device), many);
    std::vector<double> s;
    for (int i = 0; i < updates; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      tr.UpdateMasks(/*t=*/500000);
      Sync(device);
      s.push_back(Seconds(t0));
    }
    Report(("mask_update_N" + std::to_string(tasks)).c_str(), preset, device, s, "s", 1.0);
  }
  return 0;
}
