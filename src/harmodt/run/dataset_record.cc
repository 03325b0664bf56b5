// DIR/dataset.json: the run's dataset by absolute path and content, and finding it again from any
// working folder (dataset_record.h).
#include "harmodt/run/dataset_record.h"

#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/run/checkpoint.h"

namespace harmodt::run {
namespace fs = std::filesystem;
namespace {

uint32_t FileCrc32(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  HARMODT_REQUIRE(in.good(), "dataset '{}': cannot open it", path);
  std::vector<char> buf(1 << 20);
  uLong c = crc32(0L, Z_NULL, 0);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize got = in.gcount();
    if (got > 0) c = crc32(c, reinterpret_cast<const Bytef*>(buf.data()), static_cast<uInt>(got));
  }
  HARMODT_REQUIRE(in.eof(), "dataset '{}': read error", path);
  return static_cast<uint32_t>(c);
}

// The folder of a run given as a folder or as one of its checkpoint files.
fs::path RunDir(const std::string& run_path) {
  const fs::path p = fs::absolute(run_path).lexically_normal();
  return fs::is_directory(p) ? p : p.parent_path();
}

std::optional<DatasetRecord> ReadRecord(const fs::path& dir) {
  const fs::path file = dir / kDatasetRecordFile;
  if (!fs::exists(file)) return std::nullopt;  // a run trained before runs recorded their dataset
  std::ifstream in(file);
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    DatasetRecord r;
    r.given = j.at("given").get<std::string>();
    r.path = j.at("path").get<std::string>();
    r.bytes = j.at("bytes").get<uint64_t>();
    r.crc32 = static_cast<uint32_t>(std::stoul(j.at("crc32").get<std::string>(), nullptr, 16));
    return r;
  } catch (const std::exception& e) {
    core::FailUsage("'{}': not a dataset record ({}); delete it and pass --prompt-data FILE", file.string(),
                    e.what());
  }
}

bool SameContent(const std::string& file, const DatasetRecord& r) {
  std::error_code ec;
  const uint64_t n = fs::file_size(file, ec);
  return !ec && n == r.bytes && FileCrc32(file) == r.crc32;
}

// The candidate files in the order they are tried, each once.
std::vector<std::string> Candidates(const fs::path& dir, const std::string& data,
                                    const std::optional<DatasetRecord>& rec) {
  const fs::path name = fs::path(data).filename();
  std::vector<std::string> c;
  if (!rec) c.push_back(data);  // an unrecorded run: its config's path, as before
  c.push_back((dir / name).string());
  c.push_back((dir.parent_path() / name).string());
  if (rec) c.insert(c.end(), {rec->path, data});
  std::vector<std::string> unique;
  for (const auto& p : c) {
    const std::string key = fs::absolute(p).lexically_normal().string();
    bool seen = false;
    for (const auto& u : unique) seen = seen || fs::absolute(u).lexically_normal().string() == key;
    if (!seen) unique.push_back(p);
  }
  return unique;
}

}  // namespace

DatasetRecord DescribeDataset(const std::string& data) {
  HARMODT_REQUIRE(fs::is_regular_file(data), "dataset '{}': no such file", data);
  DatasetRecord r;
  r.given = data;
  r.path = fs::absolute(data).lexically_normal().string();
  r.bytes = fs::file_size(data);
  r.crc32 = FileCrc32(data);
  return r;
}

void RecordDataset(const std::string& run_dir, const std::string& data, bool dataset_may_change) {
  if (data == "synthetic") return;
  const std::string ckpt = run_dir + "/checkpoint";
  if (!dataset_may_change && fs::exists(ckpt) && Checkpoint::ReadHeader(ckpt).cfg.data != data) return;
  const DatasetRecord r = DescribeDataset(data);
  nlohmann::json j = {
      {"given", r.given}, {"path", r.path}, {"bytes", r.bytes}, {"crc32", fmt::format("{:08x}", r.crc32)}};
  fs::create_directories(run_dir);
  core::WriteFileAtomic(run_dir + "/" + kDatasetRecordFile, [&](std::ostream& o) { o << j.dump(2) << "\n"; });
}

std::string FindRunDataset(const std::string& run_path, const std::string& data,
                           const std::string& override_path, const std::string& flag) {
  if (!override_path.empty()) {
    HARMODT_REQUIRE(fs::is_regular_file(override_path), "{}{}'{}': no such file", flag,
                    flag.back() == '=' ? "" : " ", override_path);
    return override_path;
  }
  const fs::path dir = RunDir(run_path);
  HARMODT_REQUIRE(data != "synthetic", "run '{}' was trained on synthetic data, which has no environment",
                  run_path);
  const std::optional<DatasetRecord> rec = ReadRecord(dir);
  std::string looked;
  for (const std::string& c : Candidates(dir, data, rec)) {
    const bool exists = fs::is_regular_file(c);
    if (exists && (!rec || SameContent(c, *rec))) return c;
    looked += fmt::format("{}{} ({})", looked.empty() ? "" : ", ", c, exists ? "other content" : "missing");
  }
  core::FailUsage("run '{}': cannot find its dataset '{}'{}; looked at {}; HINT: pass {}{}FILE", run_path,
                  data, rec ? fmt::format(" ({} bytes, crc32 {:08x})", rec->bytes, rec->crc32) : "", looked,
                  flag,
                  flag.back() == '=' ? "" : " ");  // "--prompt-data FILE", "prompt_data=FILE"
}

}  // namespace harmodt::run
