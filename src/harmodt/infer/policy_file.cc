#include "harmodt/infer/policy_file.h"

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace harmodt::infer {
namespace {

static_assert(sizeof(float) == 4, "float32 expected");
constexpr size_t kPrefix = 40;  // magic, version, reserved, header length, data length, checksum
constexpr size_t kAlign = 64;

uint64_t Fnv1a(const char* p, size_t n, uint64_t h = 1469598103934665603ull) {
  for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(p[i])) * 1099511628211ull;
  return h;
}

template <class T>
void Put(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}
template <class T>
T Get(const std::string& s, size_t at) {
  T v;
  std::memcpy(&v, s.data() + at, sizeof(T));
  return v;
}

[[noreturn]] void Fail(const std::string& name, const std::string& why) {
  throw Error("policy file '" + name + "': " + why);
}

// Appends `n` values at a 64-byte offset of `data`; returns {offset, count}.
template <class T>
nlohmann::json Append(std::string& data, const std::vector<T>& v) {
  data.resize((data.size() + kAlign - 1) / kAlign * kAlign, '\0');
  const size_t off = data.size();
  data.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  return {{"offset", off}, {"count", v.size()}};
}

template <class T>
std::vector<T> Extract(const std::string& data, const nlohmann::json& j, const std::string& name,
                       const std::string& what) {
  if (!j.is_object() || !j.contains("offset") || !j.contains("count") || !j["offset"].is_number_unsigned() ||
      !j["count"].is_number_unsigned())
    Fail(name, what + " needs unsigned 'offset' and 'count'");
  const uint64_t off = j["offset"], n = j["count"];
  if (off % kAlign != 0) Fail(name, what + " is not at a 64-byte offset");
  if (off > data.size() || n > (data.size() - off) / sizeof(T))
    Fail(name, what + " lies outside the data section (" + std::to_string(n) + " values at " +
                   std::to_string(off) + ", section of " + std::to_string(data.size()) + " bytes)");
  std::vector<T> v(n);
  if (n) std::memcpy(v.data(), data.data() + off, n * sizeof(T));
  return v;
}

void CheckIndices(const std::vector<int32_t>& ix, int64_t size, const std::string& name,
                  const std::string& what) {
  for (size_t i = 0; i < ix.size(); ++i)
    if (ix[i] < 0 || ix[i] >= size || (i > 0 && ix[i] <= ix[i - 1]))
      Fail(name, what + " must be increasing indices below " + std::to_string(size));
}

}  // namespace

const Array& PolicyFile::Get(const std::string& name) const {
  auto it = arrays.find(name);
  if (it == arrays.end()) throw Error("policy file has no array '" + name + "'");
  return it->second;
}

std::string Serialize(const PolicyFile& p) {
  nlohmann::json h;
  h["format"] = "harmodt-policy";
  h["model"] = {{"layers", p.layers},
                {"heads", p.heads},
                {"embed", p.embed},
                {"context", p.context},
                {"prompt_length", p.prompt_length},
                {"max_ep_len", p.max_ep_len},
                {"obs_dim", p.obs_dim},
                {"act_dim", p.act_dim},
                {"task_embed_dim", p.task_embed_dim},
                {"activation", p.activation},
                {"return_conditioning", p.return_conditioning}};
  h["policy"] = {{"family", p.family},
                 {"task", p.task},
                 {"method", p.method},
                 {"conditioning", p.conditioning},
                 {"source", p.source},
                 {"step", p.step},
                 {"task_id", p.task_id},
                 {"prompt_tokens", p.prompt_tokens},
                 {"return_scale", p.return_scale},
                 {"target_return", p.target_return},
                 {"density", p.density}};
  std::string data;
  h["state_mean"] = Append(data, p.state_mean);
  h["state_std"] = Append(data, p.state_std);
  nlohmann::json arrays = nlohmann::json::object();
  for (const auto& [name, a] : p.arrays) {
    nlohmann::json e = {{"shape", a.shape}, {"values", Append(data, a.data)}};
    if (!a.rows.empty()) e["rows"] = Append(data, a.rows);
    if (!a.cols.empty()) e["cols"] = Append(data, a.cols);
    arrays[name] = e;
  }
  h["arrays"] = arrays;
  const std::string header = h.dump();
  std::string out(kMagic, sizeof(kMagic));
  Put<uint32_t>(out, kVersion);
  Put<uint32_t>(out, 0);
  Put<uint64_t>(out, header.size());
  Put<uint64_t>(out, data.size());
  Put<uint64_t>(out, Fnv1a(data.data(), data.size(), Fnv1a(header.data(), header.size())));
  return out + header + data;
}

PolicyFile Parse(const std::string& bytes, const std::string& name) {
  if (bytes.size() < kPrefix || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    Fail(name,
         "not a harmodt policy (.hdtp) file: the magic bytes are missing; HINT: write one with "
         "`harmodt export RUN --task T --out FILE`");
  const uint32_t version = Get<uint32_t>(bytes, 8);
  if (version != kVersion)
    Fail(name, "format version " + std::to_string(version) + ", this harmodt_infer reads version " +
                   std::to_string(kVersion) + "; HINT: export the policy again with this harmodt");
  const uint64_t J = Get<uint64_t>(bytes, 16), N = Get<uint64_t>(bytes, 24);
  if (J > bytes.size() - kPrefix || N != bytes.size() - kPrefix - J)
    Fail(name, "truncated or padded: the header says " + std::to_string(kPrefix + J + N) +
                   " bytes, the file has " + std::to_string(bytes.size()));
  const std::string header = bytes.substr(kPrefix, J), data = bytes.substr(kPrefix + J);
  if (Get<uint64_t>(bytes, 32) != Fnv1a(data.data(), data.size(), Fnv1a(header.data(), header.size())))
    Fail(name, "checksum mismatch: the file is corrupt");
  nlohmann::json h;
  try {
    h = nlohmann::json::parse(header);
  } catch (const nlohmann::json::exception& e) {
    Fail(name, std::string("the header is not valid JSON: ") + e.what());
  }
  PolicyFile p;
  try {
    const auto& m = h.at("model");
    p.layers = m.at("layers"), p.heads = m.at("heads"), p.embed = m.at("embed");
    p.context = m.at("context"), p.prompt_length = m.at("prompt_length"), p.max_ep_len = m.at("max_ep_len");
    p.obs_dim = m.at("obs_dim"), p.act_dim = m.at("act_dim"), p.task_embed_dim = m.at("task_embed_dim");
    p.activation = m.at("activation"), p.return_conditioning = m.at("return_conditioning");
    const auto& q = h.at("policy");
    p.family = q.at("family"), p.task = q.at("task"), p.method = q.at("method");
    p.conditioning = q.at("conditioning"), p.source = q.at("source"), p.step = q.at("step");
    p.task_id = q.at("task_id"), p.prompt_tokens = q.at("prompt_tokens");
    p.return_scale = q.at("return_scale"), p.target_return = q.at("target_return");
    p.density = q.at("density");
    p.state_mean = Extract<float>(data, h.at("state_mean"), name, "state_mean");
    p.state_std = Extract<float>(data, h.at("state_std"), name, "state_std");
    for (const auto& [key, e] : h.at("arrays").items()) {
      Array a;
      a.shape = e.at("shape").get<std::vector<int64_t>>();
      const std::string what = "array '" + key + "'";
      a.data = Extract<float>(data, e.at("values"), name, what);
      if (e.contains("rows")) a.rows = Extract<int32_t>(data, e["rows"], name, what + " rows");
      if (e.contains("cols")) a.cols = Extract<int32_t>(data, e["cols"], name, what + " cols");
      int64_t n = 1;
      for (int64_t d : a.shape) {
        if (d < 0) Fail(name, what + " has a negative dimension");
        n *= d;
      }
      if (!a.rows.empty() || !a.cols.empty()) {
        if (a.shape.size() != 2) Fail(name, what + " keeps rows or columns but is not 2-D");
        CheckIndices(a.rows, a.shape[0], name, what + " rows");
        CheckIndices(a.cols, a.shape[1], name, what + " cols");
        n = a.KeptRows() * a.KeptCols();
      }
      if (static_cast<int64_t>(a.data.size()) != n)
        Fail(name, what + " has " + std::to_string(a.data.size()) + " values, its shape needs " +
                       std::to_string(n));
      p.arrays[key] = std::move(a);
    }
  } catch (const nlohmann::json::exception& e) {
    Fail(name, std::string("the header lacks a field or has a wrong type: ") + e.what());
  }
  if (p.state_mean.size() != p.state_std.size() ||
      (!p.state_mean.empty() && static_cast<int>(p.state_mean.size()) != p.obs_dim))
    Fail(name, "state_mean and state_std must both be empty or hold obs_dim values");
  return p;
}

PolicyFile ReadPolicyFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("policy file '" + path + "': cannot be opened");
  std::ostringstream s;
  s << in.rdbuf();
  return Parse(s.str(), path);
}

Array CompactMatrix(std::vector<float> dense, int64_t out, int64_t in) {
  std::vector<uint8_t> row_used(out, 0), col_used(in, 0);
  for (int64_t r = 0; r < out; ++r)
    for (int64_t c = 0; c < in; ++c)
      if (dense[r * in + c] != 0.0f) row_used[r] = col_used[c] = 1;
  Array a;
  a.shape = {out, in};
  std::vector<int32_t> rows, cols;
  for (int64_t r = 0; r < out; ++r)
    if (row_used[r]) rows.push_back(static_cast<int32_t>(r));
  for (int64_t c = 0; c < in; ++c)
    if (col_used[c]) cols.push_back(static_cast<int32_t>(c));
  if (static_cast<int64_t>(rows.size()) == out && static_cast<int64_t>(cols.size()) == in) {
    a.data = std::move(dense);  // nothing to drop: stored dense
    return a;
  }
  if (rows.empty()) rows.push_back(0), cols.assign(1, 0);  // an all-zero matrix keeps one zero entry
  if (cols.empty()) cols.push_back(0);
  if (static_cast<int64_t>(rows.size()) < out) a.rows = rows;
  if (static_cast<int64_t>(cols.size()) < in) a.cols = cols;
  a.data.reserve(rows.size() * cols.size());
  for (int32_t r : rows)
    for (int32_t c : cols) a.data.push_back(dense[r * in + c]);
  return a;
}

}  // namespace harmodt::infer
