// The processes of one training job, over LibTorch's c10d (docs/distributed.md): a TCPStore at
// MASTER_ADDR:MASTER_PORT for the rendezvous and a Gloo process group for the collectives. With one
// process every collective is a no-op, so the trainer has one code path.
//
// Every collective has a timeout, and a failed one (a rank that died, a closed connection, a
// timeout) throws core::CommandFailed naming this rank, the collective and the cause, so a job
// ends with a message instead of hanging.
#pragma once
#include <torch/types.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace c10d {
class ProcessGroup;
class Store;
}  // namespace c10d

namespace harmodt::dist {

// Where this process sits in the job: the standard launcher variables.
struct Env {
  int rank = 0, world = 1;                // RANK, WORLD_SIZE
  int local_rank = 0, local_world = 1;    // LOCAL_RANK, LOCAL_WORLD_SIZE (default: WORLD_SIZE)
  std::string master_addr = "127.0.0.1";  // MASTER_ADDR
  int master_port = 29500;                // MASTER_PORT
  std::chrono::seconds timeout{120};      // HARMODT_DIST_TIMEOUT (seconds) for each collective
  bool launched = false;                  // RANK was set (a launcher started this process)
};
// Reads the variables; a malformed one is a UsageError naming it. Without RANK: one process.
Env FromEnvironment();

// The threads a rank takes for `threads` = 0 ("all cores"): the machine's cores over its ranks
// (LOCAL_WORLD_SIZE), at least 1. Any other value, or one process, is returned as it is.
int ThreadsPerRank(const Env& env, int threads);

// The shard [begin, end) of `count` items (tasks, episodes, slots) that rank `rank` of `world` takes:
// consecutive blocks, the first count % world ranks one item more.
struct Shard {
  int begin = 0, end = 0;
  int size() const { return end - begin; }
};
Shard ShardOf(int count, int rank, int world);

class Group {
 public:
  // One process (every collective returns at once).
  Group();
  // Joins the job described by `env` (rank 0 hosts the store). A taken port, an unreachable master
  // or a rendezvous that times out is a CommandFailed naming the address and the rank.
  explicit Group(const Env& env);
  ~Group();
  Group(const Group&) = delete;
  Group& operator=(const Group&) = delete;

  int rank() const { return rank_; }
  int world() const { return world_; }
  bool root() const { return rank_ == 0; }
  bool single() const { return world_ == 1; }
  Shard ShardOf(int count) const { return dist::ShardOf(count, rank_, world_); }

  // Sums the tensors over the ranks, in place (contiguous CPU tensors of one dtype each; float,
  // double or int64). `what` names the collective in errors ("gradients of step 12"). `timeout`
  // (0: the group's) is for collectives that wait for long work on another rank (an evaluation).
  void AllReduceSum(std::vector<torch::Tensor>& tensors, const std::string& what,
                    std::chrono::seconds timeout = std::chrono::seconds(0));
  void AllReduceSum(torch::Tensor t, const std::string& what,
                    std::chrono::seconds timeout = std::chrono::seconds(0));
  // Waits for every rank (the group's timeout).
  void Barrier(const std::string& what);

 private:
  [[noreturn]] void Failed(const std::string& what, const std::string& cause) const;

  int rank_ = 0, world_ = 1;
  std::chrono::seconds timeout_{120};
  std::string master_;
  c10::intrusive_ptr<c10d::Store> store_;
  c10::intrusive_ptr<c10d::ProcessGroup> pg_;
};

}  // namespace harmodt::dist
