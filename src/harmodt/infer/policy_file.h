// The exported policy file (.hdtp): one task's policy of a trained run, everything inference needs
// and nothing else (docs/export.md). No LibTorch, MuJoCo or HDF5 here: harmodt_infer reads it.
//
// Layout (little-endian):
//   bytes 0-7    magic "\x89HDTP\r\n\x1a" (a text-mode transfer or truncation breaks it)
//   bytes 8-11   format version (uint32, kVersion)
//   bytes 12-15  reserved (0)
//   bytes 16-23  header length J (uint64), bytes 24-31 data length N (uint64)
//   bytes 32-39  FNV-1a 64 checksum of the header and data bytes
//   J bytes      the header: JSON with the model shape, the policy settings and the array table
//   N bytes      the arrays (float32 values, int32 row/column indices), each at a 64-byte offset
// A 2-D weight whose masked entries fill whole rows or columns keeps only the other rows and
// columns (`rows`, `cols`: kept indices); every other array is stored dense.
#pragma once
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace harmodt::infer {

inline constexpr char kMagic[8] = {'\x89', 'H', 'D', 'T', 'P', '\r', '\n', '\x1a'};
inline constexpr uint32_t kVersion = 1;

// Every failure of harmodt_infer (a bad file, a wrong call), with a message naming the cause.
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A float32 array, row-major. For a 2-D weight [out, in], `rows` and `cols` list the kept rows and
// columns (empty = all) and `data` holds the kept block [rows or out, cols or in].
struct Array {
  std::vector<int64_t> shape;  // the full shape
  std::vector<float> data;
  std::vector<int32_t> rows, cols;
  int64_t KeptRows() const { return rows.empty() ? shape.at(0) : static_cast<int64_t>(rows.size()); }
  int64_t KeptCols() const { return cols.empty() ? shape.at(1) : static_cast<int64_t>(cols.size()); }
};

struct PolicyFile {
  // The model (model/config.h) and the environment's dims.
  int layers = 0, heads = 0, embed = 0, context = 0, prompt_length = 0, max_ep_len = 0;
  int obs_dim = 0, act_dim = 0, task_embed_dim = 0;
  std::string activation = "relu";
  bool return_conditioning = true;
  // The policy: where it comes from and how it is conditioned.
  std::string family, task, method, conditioning;  // conditioning: own-mask, voted-mask or dense
  std::string source;                              // the run's checkpoint file
  int64_t step = 0;
  int task_id = -1;       // MTDT task id (-1 when the method has none)
  int prompt_tokens = 0;  // Tp = 3 K* prompt tokens in the precomputed cache (0 without a prompt)
  double return_scale = 1, target_return = 0;
  std::vector<float> state_mean, state_std;  // empty = no normalisation
  double density = 1;                        // share of the body's entries the task's mask keeps
  // Arrays by name (docs/export.md lists them): the embeddings, the masked body theta * M_i, the
  // head, the prompt's keys and values per layer, and the task's embedding row (MTDT).
  std::map<std::string, Array> arrays;

  const Array& Get(const std::string& name) const;  // Error naming the array when absent
};

// The file's bytes.
std::string Serialize(const PolicyFile& p);
// Parses `bytes` (read from `name`, which errors name); Error on any malformed content.
PolicyFile Parse(const std::string& bytes, const std::string& name);
// Reads and parses a file; Error naming the file when it cannot be read or is malformed.
PolicyFile ReadPolicyFile(const std::string& path);

// Keeps only the rows and columns of a dense [out, in] matrix that hold a nonzero entry (exact:
// the dropped entries are all zero).
Array CompactMatrix(std::vector<float> dense, int64_t out, int64_t in);

}  // namespace harmodt::infer
