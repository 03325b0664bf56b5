#include "harmodt/train/checkpoint.h"

#include <fmt/ranges.h>
#include <torch/torch.h>

#include <fstream>
#include <istream>
#include <ostream>

#include "harmodt/core/error.h"

namespace harmodt::train {
namespace {

constexpr char kMagic[] = "HARMODT-CKPT";

void WriteU64(std::ostream& o, uint64_t v) { o.write(reinterpret_cast<const char*>(&v), sizeof v); }
void WriteStr(std::ostream& o, const std::string& s) {
  WriteU64(o, s.size());
  o.write(s.data(), static_cast<std::streamsize>(s.size()));
}

uint64_t ReadU64(std::istream& i, const std::string& path) {
  uint64_t v = 0;
  i.read(reinterpret_cast<char*>(&v), sizeof v);
  HARMODT_REQUIRE(i.good(), "checkpoint '{}' is truncated", path);
  return v;
}
std::string ReadStr(std::istream& i, const std::string& path, uint64_t max_len = 1ull << 30) {
  uint64_t n = ReadU64(i, path);
  HARMODT_REQUIRE(n <= max_len, "checkpoint '{}' is corrupt (string of {} bytes)", path, n);
  std::string s(n, '\0');
  i.read(s.data(), static_cast<std::streamsize>(n));
  HARMODT_REQUIRE(i.good(), "checkpoint '{}' is truncated", path);
  return s;
}

}  // namespace

void CheckpointWriter::Header(const nlohmann::json& header) {
  out.write(kMagic, sizeof kMagic - 1);
  uint32_t v = kCheckpointVersion;
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
  WriteStr(out, header.dump());
}

void CheckpointWriter::Tensor(const std::string& name, const torch::Tensor& t) {
  auto c = t.detach().to(torch::kCPU).to(torch::kFloat).contiguous();
  WriteStr(out, name);
  WriteU64(out, static_cast<uint64_t>(c.dim()));
  for (int64_t d : c.sizes()) WriteU64(out, static_cast<uint64_t>(d));
  out.write(reinterpret_cast<const char*>(c.data_ptr<float>()),
            static_cast<std::streamsize>(c.numel() * sizeof(float)));
}

void CheckpointWriter::Words(const std::string& name, const std::vector<uint64_t>& words) {
  WriteStr(out, name);
  WriteU64(out, words.size());
  out.write(reinterpret_cast<const char*>(words.data()), static_cast<std::streamsize>(words.size() * 8));
}

nlohmann::json CheckpointReader::Header() {
  char magic[sizeof kMagic - 1];
  in.read(magic, sizeof magic);
  HARMODT_REQUIRE(in.good() && std::string(magic, sizeof magic) == kMagic,
                  "'{}' is not a harmodt checkpoint (bad magic)", path);
  uint32_t v = 0;
  in.read(reinterpret_cast<char*>(&v), sizeof v);
  HARMODT_REQUIRE(in.good() && v == kCheckpointVersion,
                  "checkpoint '{}': unknown format version {} (this build reads {})", path, v,
                  kCheckpointVersion);
  try {
    return nlohmann::json::parse(ReadStr(in, path));
  } catch (const nlohmann::json::exception& e) {
    core::FailUsage("checkpoint '{}': corrupt header ({})", path, e.what());
  }
}

void CheckpointReader::Tensor(const std::string& name, torch::Tensor& dst) {
  const std::string got = ReadStr(in, path, 4096);
  HARMODT_REQUIRE(got == name, "checkpoint '{}': expected tensor '{}', found '{}' (different model config?)",
                  path, name, got);
  const uint64_t nd = ReadU64(in, path);
  HARMODT_REQUIRE(nd <= 8, "checkpoint '{}': tensor '{}' is corrupt", path, name);
  std::vector<int64_t> shape(nd);
  for (auto& d : shape) d = static_cast<int64_t>(ReadU64(in, path));
  HARMODT_REQUIRE(
      shape == dst.sizes().vec(), "checkpoint '{}': tensor '{}' has shape {}, the model expects {}", path,
      name, fmt::format("{}", fmt::join(shape, "x")), fmt::format("{}", fmt::join(dst.sizes().vec(), "x")));
  auto tmp = torch::empty(shape, torch::kFloat);
  in.read(reinterpret_cast<char*>(tmp.data_ptr<float>()),
          static_cast<std::streamsize>(tmp.numel() * sizeof(float)));
  HARMODT_REQUIRE(in.good(), "checkpoint '{}' is truncated (in tensor '{}')", path, name);
  torch::NoGradGuard ng;
  dst.copy_(tmp);
}

std::vector<uint64_t> CheckpointReader::Words(const std::string& name) {
  const std::string got = ReadStr(in, path, 4096);
  HARMODT_REQUIRE(got == name, "checkpoint '{}': expected '{}', found '{}'", path, name, got);
  const uint64_t n = ReadU64(in, path);
  HARMODT_REQUIRE(n <= (1ull << 34), "checkpoint '{}': '{}' is corrupt", path, name);
  std::vector<uint64_t> w(n);
  in.read(reinterpret_cast<char*>(w.data()), static_cast<std::streamsize>(n * 8));
  HARMODT_REQUIRE(in.good(), "checkpoint '{}' is truncated (in '{}')", path, name);
  return w;
}

nlohmann::json ReadCheckpointHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  HARMODT_REQUIRE(in.good(), "cannot open checkpoint '{}'", path);
  CheckpointReader r{in, path};
  return r.Header();
}

}  // namespace harmodt::train
