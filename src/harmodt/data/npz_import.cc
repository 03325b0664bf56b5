// DIR/<task>/<i>.npz -> Dataset: folder scan, numeric episode order, key mapping and checks.
#include "harmodt/data/npz_import.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <new>

#include "harmodt/core/error.h"
#include "harmodt/data/npz_reader.h"
#include "harmodt/data/text_check.h"

namespace harmodt::data {
namespace {

namespace fs = std::filesystem;
using Arrays = std::map<std::string, NpyArray>;

constexpr char kLayoutHint[] = "expected DIR/<task>/<i>.npz, one episode per file (docs/data-format.md)";

struct Ctx {
  const std::string& path;
  const std::string& task;
  [[noreturn]] void Fail(const std::string& key, const std::string& problem) const {
    core::FailUsage("'{}': task '{}', key '{}': {} (hint: {})", path, task, key, problem, kLayoutHint);
  }
};

// The first of `keys` present in `a`, or nullptr.
const NpyArray* Find(const Arrays& a, std::initializer_list<const char*> keys, std::string* found) {
  for (const char* k : keys) {
    auto it = a.find(k);
    if (it != a.end()) {
      *found = k;
      return &it->second;
    }
  }
  return nullptr;
}

// Checks `x` is [T] or [T, 1] (or, for `matrix`, [T, C] / [T] as C = 1) and returns C.
int64_t CheckRows(const Ctx& c, const std::string& key, const NpyArray& x, int64_t T, bool matrix) {
  const auto& s = x.shape;
  const bool rows_ok = !s.empty() && s[0] == T && s.size() <= 2;
  if (!rows_ok || (!matrix && s.size() == 2 && s[1] != 1) || (s.size() == 2 && s[1] < 1)) {
    std::vector<std::string> d;
    for (auto v : s) d.push_back(std::to_string(v));
    c.Fail(key, fmt::format("has shape ({}), expected {} rows{}", fmt::join(d, ", "), T,
                            matrix ? "" : " of one value"));
  }
  return s.size() == 2 ? s[1] : 1;
}

std::vector<float> ToFloats(const Ctx& c, const std::string& key, const NpyArray& x) {
  std::vector<float> v(x.values.size());
  for (size_t i = 0; i < v.size(); ++i) {
    v[i] = static_cast<float>(x.values[i]);
    if (!std::isfinite(v[i]))
      c.Fail(key, fmt::format("value {} at element {} is not a finite float32", x.values[i], i));
  }
  return v;
}

std::vector<uint8_t> ToFlags(const Ctx& c, const std::string& key, const NpyArray& x) {
  std::vector<uint8_t> v(x.values.size());
  for (size_t i = 0; i < v.size(); ++i) {
    if (x.values[i] != 0 && x.values[i] != 1)
      c.Fail(key, fmt::format("value {} at row {} is not 0 or 1", x.values[i], i));
    v[i] = x.values[i] == 1;
  }
  return v;
}

// Optional flag array (first present of `keys`), all zeros when absent.
std::vector<uint8_t> OptionalFlags(const Ctx& c, const Arrays& a, std::initializer_list<const char*> keys,
                                   int64_t T, bool* present) {
  std::string key;
  const NpyArray* x = Find(a, keys, &key);
  *present = x != nullptr;
  if (!x) return std::vector<uint8_t>(static_cast<size_t>(T), 0);
  CheckRows(c, key, *x, T, false);
  return ToFlags(c, key, *x);
}

// Refuses an episode path that is not a regular file (after symlinks), from stat, without opening
// it: the open of a FIFO waits for a writer and a device such as /dev/zero never ends.
void RequireRegularFile(const fs::path& p, const std::string& task) {
  std::error_code ec;
  const fs::file_status st = fs::status(p, ec);
  HARMODT_REQUIRE(!ec, "'{}': task '{}': cannot read the episode file: {}", p.string(), task, ec.message());
  if (fs::is_regular_file(st)) return;
  const char* kind = fs::is_fifo(st)             ? "a FIFO"
                     : fs::is_character_file(st) ? "a character device"
                     : fs::is_block_file(st)     ? "a block device"
                     : fs::is_socket(st)         ? "a socket"
                     : fs::is_directory(st)      ? "a directory"
                                                 : "not a regular file";
  core::FailUsage("'{}': task '{}': the episode file is {}, so it is not read (hint: {})", p.string(), task,
                  kind, kLayoutHint);
}

struct EpisodeFile {
  uint64_t number;
  std::string path;
};

// The <i>.npz files of one task folder, in numeric order of i.
std::vector<EpisodeFile> ListEpisodes(const fs::path& dir, const std::string& task) {
  std::vector<EpisodeFile> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() != ".npz") continue;
    RequireRegularFile(entry.path(), task);
    const std::string stem = entry.path().stem().string();
    const bool numeric =
        !stem.empty() && stem.size() <= 18 &&
        std::all_of(stem.begin(), stem.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
    HARMODT_REQUIRE(numeric, "'{}': task '{}': episode file name is not <i>.npz with a number i (hint: {})",
                    entry.path().string(), task, kLayoutHint);
    files.push_back({std::stoull(stem), entry.path().string()});
  }
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.number < b.number; });
  for (size_t i = 1; i < files.size(); ++i)
    HARMODT_REQUIRE(files[i].number != files[i - 1].number, "'{}' and '{}': the same episode number twice",
                    files[i - 1].path, files[i].path);
  HARMODT_REQUIRE(!ec, "'{}': cannot list: {}", dir.string(), ec.message());
  HARMODT_REQUIRE(!files.empty(), "'{}': task '{}' has no <i>.npz episode files (hint: {})", dir.string(),
                  task, kLayoutHint);
  return files;
}

// Task folders of `dir` (hidden ones skipped), in name order.
std::vector<fs::path> ListTasks(const std::string& dir) {
  std::error_code ec;
  HARMODT_REQUIRE(fs::is_directory(dir, ec), "'{}': not a directory (hint: {})", dir, kLayoutHint);
  std::vector<fs::path> tasks;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    if (entry.is_directory()) tasks.push_back(entry.path());
    HARMODT_REQUIRE(entry.path().extension() != ".npz",
                    "'{}': an .npz file directly in DIR; episodes belong in one folder per task (hint: {})",
                    entry.path().string(), kLayoutHint);
  }
  HARMODT_REQUIRE(!ec, "'{}': cannot list: {}", dir, ec.message());
  std::sort(tasks.begin(), tasks.end());
  HARMODT_REQUIRE(!tasks.empty(), "'{}': no task folders (hint: {})", dir, kLayoutHint);
  return tasks;
}

}  // namespace

Episode ReadNpzEpisode(const std::string& path, const std::string& task, uint64_t memory_cap) {
  const Arrays a = ReadNpz(path, memory_cap);
  const Ctx c{path, task};
  std::string key;
  const NpyArray* obs = Find(a, {"observations"}, &key);
  if (!obs) c.Fail("observations", "missing");
  if (obs->shape.size() != 2 || obs->shape[0] < 1 || obs->shape[1] < 1)
    c.Fail("observations", "must be a non-empty [T, obs_dim] array");
  const int64_t T = obs->shape[0];
  const NpyArray* act = Find(a, {"actions"}, &key);
  if (!act) c.Fail("actions", "missing");
  CheckRows(c, "actions", *act, T, true);
  const NpyArray* rew = Find(a, {"rewards"}, &key);
  if (!rew) c.Fail("rewards", "missing");
  CheckRows(c, "rewards", *rew, T, false);
  const NpyArray* term = Find(a, {"terminals", "dones"}, &key);
  if (!term) c.Fail("terminals", "missing (neither 'terminals' nor 'dones' is present)");
  CheckRows(c, key, *term, T, false);

  Episode e;
  e.length = static_cast<int>(T);
  e.obs = ToFloats(c, "observations", *obs);
  e.actions = ToFloats(c, "actions", *act);
  e.rewards = ToFloats(c, "rewards", *rew);
  e.terminals = ToFlags(c, key, *term);
  bool has_trunc = false, has_succ = false;
  e.truncations = OptionalFlags(c, a, {"truncations", "timeouts"}, T, &has_trunc);
  e.success = OptionalFlags(c, a, {"success", "successes"}, T, &has_succ);
  // Without truncation flags, an episode that stops without a terminal was cut by the time limit.
  if (!has_trunc && !e.terminals.back()) e.truncations.back() = 1;
  const ExtremeValue x = FindExtremeValue(e, act->shape.size() == 2 ? static_cast<int>(act->shape[1]) : 1);
  if (x.found) c.Fail(x.key, x.Describe() + " (corrupted, or in other units?)");
  return e;
}

// ReadNpzEpisode, with memory running out (the dataset so far plus this file) named as such.
static Episode ReadEpisodeOrFail(const std::string& path, const std::string& task, uint64_t cap,
                                 const Dataset& so_far) {
  try {
    return ReadNpzEpisode(path, task, cap);
  } catch (const std::bad_alloc&) {
    core::FailUsage(
        "'{}': task '{}': out of memory reading this episode, with {} transitions imported before "
        "it (hint: free memory, or import fewer tasks into one file)",
        path, task, so_far.Transitions());
  }
}

static Dataset ImportDir(const std::string& dir, const NpzImportOptions& opt) {
  HARMODT_REQUIRE(opt.return_scale > 0, "--return-scale must be positive (got {})", opt.return_scale);
  HARMODT_REQUIRE(opt.horizon >= 0, "--horizon must not be negative (got {})", opt.horizon);
  HARMODT_REQUIRE(opt.memory_cap > 0, "--max-episode-mb must be positive");
  Dataset ds;
  ds.family = opt.family;
  ds.collector = "npz-import";
  ds.quality = opt.quality;
  ds.return_scale = opt.return_scale;
  ds.target_return = opt.target_return;
  int longest = 0;
  for (const fs::path& tdir : ListTasks(dir)) {
    TaskData t;
    t.name = tdir.filename().string();
    for (const EpisodeFile& f : ListEpisodes(tdir, t.name)) {
      Episode e = ReadEpisodeOrFail(f.path, t.name, opt.memory_cap, ds);
      const int S = static_cast<int>(e.obs.size() / e.length),
                A = static_cast<int>(e.actions.size() / e.length);
      if (ds.obs_dim == 0) ds.obs_dim = S, ds.act_dim = A;
      HARMODT_REQUIRE(
          S == ds.obs_dim && A == ds.act_dim,
          "'{}': task '{}', key 'observations'/'actions': dims {} / {} differ from the first episode's "
          "{} / {} (hint: all tasks of a suite share obs and action dims)",
          f.path, t.name, S, A, ds.obs_dim, ds.act_dim);
      HARMODT_REQUIRE(opt.horizon == 0 || e.length <= opt.horizon,
                      "'{}': task '{}': episode has {} steps, more than --horizon {}", f.path, t.name,
                      e.length, opt.horizon);
      longest = std::max(longest, e.length);
      t.episodes.push_back(std::move(e));
    }
    ds.tasks.push_back(std::move(t));
  }
  ds.horizon = opt.horizon > 0 ? opt.horizon : longest;
  ds.Validate(dir);
  return ds;
}

Dataset ImportNpzDir(const std::string& dir, const NpzImportOptions& opt) {
  try {
    return ImportDir(dir, opt);
  } catch (const fs::filesystem_error& e) {
    core::FailUsage("'{}': cannot read: {} (hint: {})", dir, Printable(e.what()), kLayoutHint);
  } catch (const std::bad_alloc&) {
    core::FailUsage(
        "'{}': out of memory while importing (hint: free memory, or import fewer tasks into one "
        "file)",
        dir);
  }
}

}  // namespace harmodt::data
