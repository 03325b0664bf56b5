// Checkpoint file format: magic "HARMODT-CKPT", format version, a JSON header (config, step, RNG
// state, normalisation, dims), then named float32 tensors and the packed task masks. Written
// atomically; reading checks magic, version, names and shapes and names the file on any error.
#pragma once
#include <torch/types.h>

#include <cstdint>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace harmodt::train {

constexpr uint32_t kCheckpointVersion = 1;

struct CheckpointWriter {
  std::ostream& out;
  void Header(const nlohmann::json& header);
  void Tensor(const std::string& name, const torch::Tensor& t);
  void Words(const std::string& name, const std::vector<uint64_t>& words);
};

struct CheckpointReader {
  std::istream& in;
  std::string path;  // for messages
  nlohmann::json Header();
  // Reads the next tensor into `dst` (same name and shape required).
  void Tensor(const std::string& name, torch::Tensor& dst);
  std::vector<uint64_t> Words(const std::string& name);
};

// Reads only the JSON header of a checkpoint (for eval, masks and report tools).
nlohmann::json ReadCheckpointHeader(const std::string& path);

}  // namespace harmodt::train
