// HDF5 dataset files (schema in docs/data-format.md): one file per suite, a group per task.
// Reading validates everything and fails with a UsageError naming the file, task and key.
// Writing is atomic (temporary file + rename).
#pragma once
#include <string>

#include "harmodt/data/dataset.h"

namespace harmodt::data {

// Writes `ds` to `path` atomically (validates first), sealed with a checksum (hdf5_checksum.h).
void WriteHdf5(const std::string& path, const Dataset& ds);

struct WriteHdf5Options {
  // Off: no user block and no checksum, in libhdf5's default (earliest) format, like a file h5py
  // writes (for interop and robustness tests).
  bool seal = true;
};
void WriteHdf5(const std::string& path, const Dataset& ds, const WriteHdf5Options& options);

// Reads and validates a dataset file; UsageError (file, task, key, hint) on any problem.
Dataset ReadHdf5(const std::string& path);

struct ReadHdf5Options {
  // Check the user-block CRC-32 (hdf5_checksum.h) when the file carries one. Off only to repair
  // (`harmodt data reseal`) a file that another tool edited; the content is validated either way.
  bool verify_checksum = true;
  // A file without a verified checksum (h5py's, or verify_checksum off) is read in a child process
  // first (core/isolated.h); it is refused as corrupt if libhdf5 crashes there or takes longer than
  // this. 0: 5 s plus 1 s per 5 MB.
  double unsealed_time_limit_s = 0;
  // Read rewards and actions above kMaxValueMagnitude (dataset.h) instead of refusing them.
  bool allow_extreme_values = false;
  // A file without a verified checksum gets a plausibility check (docs/data-format.md, "Files
  // without a checksum"): every chunk of a chunked dataset must be stored, and a chunk of
  // observations that is all exact zeros among non-zero rows is refused as a damaged chunk index,
  // unless this is set (the zeros are real).
  bool allow_zero_chunks = false;
};

// What a read could check of a file's bytes.
struct ReadHdf5Report {
  bool checksum_verified = false;  // the harmodt CRC-32 matched, so the bytes are as harmodt wrote them
  // Without a verified checksum: chunked datasets and chunks checked to be stored, and observation
  // chunks checked not to be spurious zeros.
  int64_t chunked_datasets = 0, chunks_checked = 0, zero_chunks_allowed = 0;
};
Dataset ReadHdf5(const std::string& path, const ReadHdf5Options& options, ReadHdf5Report* report = nullptr);

}  // namespace harmodt::data
