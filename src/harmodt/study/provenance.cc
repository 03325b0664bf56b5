// Build facts from the generated build_info.cc, machine facts from /proc/cpuinfo, and the numerics
// fingerprint: two short trainings driven through the trainer's own iteration and mask interval.
#include "harmodt/study/provenance.h"

#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "harmodt/core/error.h"
#include "harmodt/core/threads.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/data/synthetic.h"
#include "harmodt/train/trainer.h"

// cmake/build_info.cmake writes these at build time (the commit of the tree the binary came from).
extern const char* const kHarmodtGitCommit;
extern const bool kHarmodtGitDirty;
extern const char* const kHarmodtBuildType;

namespace harmodt::study {
namespace {

constexpr uint64_t kFnvOffset = 1469598103934665603ull, kFnvPrime = 1099511628211ull;

void Fnv(uint64_t& h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * kFnvPrime;
}

std::string Hex(uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// The value of the first "key : value" line of /proc/cpuinfo with this key ("" when absent).
std::string CpuInfo(const std::string& key) {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string k = line.substr(0, colon);
    while (!k.empty() && (k.back() == ' ' || k.back() == '\t')) k.pop_back();
    if (k == key) return colon + 2 <= line.size() ? line.substr(colon + 2) : "";
  }
  return "";
}

// The parameters and masks of one short training, hashed into `h`.
void HashTraining(uint64_t& h, const std::string& method, int threads) {
  run::RunConfig c;
  c.method = method;
  c.model.ApplyPreset("small");
  c.train.steps = 20;
  c.train.batch_size = 8;
  c.train.warmup = 5;
  c.train.lr = 3e-4;
  c.train.threads = threads;
  c.train.seed = 0;
  c.masks.interval = 10;
  c.masks.eta_max = 100;
  c.Validate();
  data::SyntheticConfig sc;
  sc.tasks = 4;
  const data::Dataset ds = data::MakeSyntheticDataset(sc);
  train::Trainer trainer(c, ds);
  while (trainer.step() < c.train.steps) {
    trainer.TrainStep(trainer.NextTask());
    if (trainer.step() % c.masks.interval == 0) trainer.MaskInterval(trainer.step());
  }
  for (const auto& p : trainer.model()->parameters()) {
    const torch::Tensor t = p.detach().to(torch::kCPU).contiguous();
    Fnv(h, t.data_ptr(), static_cast<size_t>(t.numel()) * t.element_size());
  }
  if (trainer.masked_set()) {
    const auto& bits = trainer.task_masks().bits();
    Fnv(h, bits.data(), bits.size() * sizeof(uint64_t));
  }
}

}  // namespace

nlohmann::ordered_json BuildInfo() {
  nlohmann::ordered_json j;
  j["commit"] = kHarmodtGitCommit;
  j["dirty"] = kHarmodtGitDirty;
  j["build_type"] = kHarmodtBuildType;
#if defined(__clang__)
  j["compiler"] = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  j["compiler"] = std::string("GCC ") + __VERSION__;
#else
  j["compiler"] = "unknown";
#endif
  return j;
}

nlohmann::ordered_json MachineInfo() {
  nlohmann::ordered_json j;
  char host[256] = {0};
  ::gethostname(host, sizeof(host) - 1);
  j["host"] = host;
  j["cpu_model"] = CpuInfo("model name");
  j["cpu_flags"] = CpuInfo("flags");
  j["cores"] = std::thread::hardware_concurrency();
  return j;
}

std::string NumericsFingerprint(int threads) {
  uint64_t h = kFnvOffset;
  HashTraining(h, "harmodt-f", threads);
  HashTraining(h, "mtbc", threads);
  return Hex(h);
}

nlohmann::ordered_json Provenance(int threads, bool fingerprint) {
  nlohmann::ordered_json j;
  j["build"] = BuildInfo();
  j["machine"] = MachineInfo();
  j["blas"] = core::BlasCore();
  j["threads"] = threads;
  j["omp_wait_policy"] = core::OpenMpWaitPolicy();
  if (fingerprint) j["fingerprint"] = NumericsFingerprint(threads);
  return j;
}

std::string FileHash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  HARMODT_REQUIRE(in.good(), "'{}': cannot read the file to hash it", path);
  uint64_t h = kFnvOffset;
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    Fnv(h, buf.data(), static_cast<size_t>(in.gcount()));
  }
  return Hex(h);
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace harmodt::study
