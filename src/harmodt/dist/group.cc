#ifndef USE_C10D_GLOO  // TorchConfig defines it when LibTorch has Gloo; the header guards on it
#define USE_C10D_GLOO 1
#endif
#include "harmodt/dist/group.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <thread>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "harmodt/core/error.h"

namespace harmodt::dist {
namespace {

// The integer value of environment variable `name`, or `fallback` when unset; UsageError naming it
// when malformed or outside [lo, hi].
int64_t EnvInt(const char* name, int64_t fallback, int64_t lo, int64_t hi) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const long long x = std::strtoll(v, &end, 10);
  HARMODT_REQUIRE(end != v && *end == '\0' && x >= lo && x <= hi,
                  "environment variable {}='{}': expected an integer in [{}, {}]", name, v, lo, hi);
  return x;
}

// The first line of an exception message (c10::Error appends a C++ backtrace).
std::string FirstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

Env FromEnvironment() {
  Env e;
  e.launched = std::getenv("RANK") != nullptr;
  e.world = static_cast<int>(EnvInt("WORLD_SIZE", 1, 1, 1 << 16));
  e.rank = static_cast<int>(EnvInt("RANK", 0, 0, e.world - 1));
  e.local_world = static_cast<int>(EnvInt("LOCAL_WORLD_SIZE", e.world, 1, e.world));
  e.local_rank = static_cast<int>(EnvInt("LOCAL_RANK", e.rank % e.local_world, 0, e.local_world - 1));
  if (const char* a = std::getenv("MASTER_ADDR"); a != nullptr && *a != '\0') e.master_addr = a;
  e.master_port = static_cast<int>(EnvInt("MASTER_PORT", e.master_port, 1, 65535));
  e.timeout = std::chrono::seconds(EnvInt("HARMODT_DIST_TIMEOUT", e.timeout.count(), 1, 7 * 24 * 3600));
  return e;
}

int ThreadsPerRank(const Env& env, int threads) {
  if (threads != 0 || env.world == 1) return threads;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / env.local_world);
}

Shard ShardOf(int count, int rank, int world) {
  const int base = count / world, extra = count % world;
  Shard s;
  s.begin = rank * base + std::min(rank, extra);
  s.end = s.begin + base + (rank < extra ? 1 : 0);
  return s;
}

Group::Group() = default;
Group::~Group() = default;

Group::Group(const Env& env) : rank_(env.rank), world_(env.world), timeout_(env.timeout) {
  master_ = fmt::format("{}:{}", env.master_addr, env.master_port);
  if (world_ == 1) return;
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(timeout_);
  try {
    c10d::TCPStoreOptions so;
    so.port = static_cast<uint16_t>(env.master_port);
    so.isServer = rank_ == 0;
    so.numWorkers = static_cast<size_t>(world_);
    so.waitWorkers = true;
    so.timeout = ms;
    store_ = c10::make_intrusive<c10d::TCPStore>(env.master_addr, so);
  } catch (const std::exception& e) {
    const std::string cause = FirstLine(e.what());
    if (rank_ == 0)
      throw core::CommandFailed(fmt::format(
          "rank 0: cannot host the rendezvous at {} (MASTER_ADDR, MASTER_PORT): {}. If the port is taken, "
          "set MASTER_PORT to a free one",
          master_, cause));
    throw core::CommandFailed(fmt::format("rank {}: cannot reach the rendezvous at {} within {} s: {}", rank_,
                                          master_, timeout_.count(), cause));
  }
  try {
    auto opts = c10d::ProcessGroupGloo::Options::create(ms);
    if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME"); ifname != nullptr && *ifname != '\0')
      opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    else if (env.master_addr == "127.0.0.1" || env.master_addr == "localhost")
      opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    else
      opts->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    opts->threads = 1;
    pg_ = c10::make_intrusive<c10d::ProcessGroupGloo>(store_, rank_, world_, opts);
  } catch (const std::exception& e) {
    Failed("joining the Gloo group", FirstLine(e.what()));
  }
}

void Group::Failed(const std::string& what, const std::string& cause) const {
  throw core::CommandFailed(fmt::format(
      "rank {} of {}: {} failed: {}. Another rank probably stopped (its own message names the cause) or "
      "did not answer within {} s (HARMODT_DIST_TIMEOUT)",
      rank_, world_, what, cause, timeout_.count()));
}

void Group::AllReduceSum(std::vector<torch::Tensor>& tensors, const std::string& what,
                         std::chrono::seconds timeout) {
  if (world_ == 1 || tensors.empty()) return;
  try {
    // One collective per tensor: Gloo's allreduce takes one tensor per device. Each is in flight at
    // once and waited for in order.
    c10d::AllreduceOptions o;
    o.timeout =
        std::chrono::duration_cast<std::chrono::milliseconds>(timeout.count() > 0 ? timeout : timeout_);
    std::vector<c10::intrusive_ptr<c10d::Work>> work;
    work.reserve(tensors.size());
    for (auto& t : tensors) {
      std::vector<at::Tensor> one{t};
      work.push_back(pg_->allreduce(one, o));
    }
    for (auto& w : work) w->wait();
  } catch (const std::exception& e) {
    Failed("the all-reduce of " + what, FirstLine(e.what()));
  }
}

void Group::AllReduceSum(torch::Tensor t, const std::string& what, std::chrono::seconds timeout) {
  std::vector<torch::Tensor> v{std::move(t)};
  AllReduceSum(v, what, timeout);
}

void Group::Barrier(const std::string& what) {
  if (world_ == 1) return;
  try {
    c10d::BarrierOptions o;
    o.timeout = std::chrono::duration_cast<std::chrono::milliseconds>(timeout_);
    pg_->barrier(o)->wait();
  } catch (const std::exception& e) {
    Failed("the barrier of " + what, FirstLine(e.what()));
  }
}

}  // namespace harmodt::dist
