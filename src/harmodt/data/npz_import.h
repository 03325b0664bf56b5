// Import of the public offline-data layout DIR/<task>/<i>.npz (one episode per file, as in the
// paper's Meta-World data) into a Dataset. Schema and rules: docs/data-format.md, "npz import".
#pragma once
#include <cstdint>
#include <string>

#include "harmodt/data/dataset.h"
#include "harmodt/data/npz_reader.h"

namespace harmodt::data {

// The family recorded when none is given or inferred (`harmodt eval` cannot run it).
inline constexpr const char* kImportFamily = "npz-import";

struct NpzImportOptions {
  std::string family = kImportFamily;  // env family recorded in the file
  std::string quality;                 // free text ("near-optimal", ...), may be empty
  double return_scale = 1;             // RTG scale of the suite (Meta-World: 1000)
  double target_return = 0;            // evaluation target return (Meta-World: 4500)
  int horizon = 0;                     // max episode length; 0 = the longest imported episode
  // Memory the arrays of one episode file may take while it is read (8 bytes a value, npz_reader.h);
  // a larger file is refused before anything is allocated.
  uint64_t memory_cap = kDefaultNpzMemoryCap;
};

// Reads one episode from an .npz file. Keys: observations [T, S], actions [T, A] (or [T]),
// rewards [T], terminals or dones [T]; optional truncations or timeouts [T], success [T].
// `task` only names the episode in errors. UsageError naming file, task and key on any problem.
Episode ReadNpzEpisode(const std::string& path, const std::string& task,
                       uint64_t memory_cap = kDefaultNpzMemoryCap);

// Imports every task folder of `dir` (name order) and its <i>.npz files (numeric order of i). An
// episode path that is not a regular file (a FIFO, a device, a dangling or looping symlink) is
// refused before it is opened; running out of memory is a UsageError naming the folder and file.
Dataset ImportNpzDir(const std::string& dir, const NpzImportOptions& options);

}  // namespace harmodt::data
