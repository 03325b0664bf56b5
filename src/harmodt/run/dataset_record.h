// Where a run's dataset is: training records its absolute path, size and CRC-32 in DIR/dataset.json,
// and inference tools find it from any working folder, beside the run first (a moved run folder
// with its dataset), then at the recorded path, each candidate checked against the recorded content.
#pragma once
#include <cstdint>
#include <string>

namespace harmodt::run {

constexpr const char* kDatasetRecordFile = "dataset.json";

struct DatasetRecord {
  std::string given;  // the dataset as the run's config names it (RunConfig::data)
  std::string path;   // its absolute path when training started
  uint64_t bytes = 0;
  uint32_t crc32 = 0;  // of the whole file
};

// The record of file `data` (size and CRC-32 of its content); UsageError naming it when unreadable.
DatasetRecord DescribeDataset(const std::string& data);

// Writes DIR/dataset.json for dataset `data` ("synthetic": nothing) unless DIR holds a checkpoint
// trained on another dataset and `dataset_may_change` is false (the trainer then refuses the
// resume, and the record of the data the weights were trained on must stay).
void RecordDataset(const std::string& run_dir, const std::string& data, bool dataset_may_change);

// The dataset file for the run at `run_path` (a run folder or one of its checkpoint files) whose
// config names `data`: `override_path` when given (UsageError naming `flag` if it does not exist),
// else the first of DIR/<name>, DIR/../<name>, the recorded absolute path and `data` itself whose
// content matches DIR/dataset.json (any existing one for runs without a record, `data` first).
// UsageError naming the run, every place looked at and `flag` when none fits; also for synthetic.
std::string FindRunDataset(const std::string& run_path, const std::string& data,
                           const std::string& override_path, const std::string& flag = "--prompt-data");

}  // namespace harmodt::run
