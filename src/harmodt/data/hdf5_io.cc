// HDF5 dataset files: the schema of docs/data-format.md written and read with the libhdf5 C API.
// Episodes of a task are stored concatenated ([N, S] observations, ...) with episode_offsets [E+1].
#include "harmodt/data/hdf5_io.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <new>
#include <set>
#include <stdexcept>

#include "harmodt/core/atomic_file.h"
#include "harmodt/core/error.h"
#include "harmodt/core/isolated.h"
#include "harmodt/data/h5_util.h"
#include "harmodt/data/hdf5_checksum.h"

namespace harmodt::data {
namespace {

using h5::Handle;
using h5::Where;

constexpr char kFormat[] = "harmodt-dataset";
constexpr char kSchemaHint[] = "the file does not follow docs/data-format.md";
const std::set<std::string> kReservedTaskAttrs = {"name", "index"};
// Time limit of the isolated read of an unsealed file: a base plus a (slow) read rate.
constexpr double kUnsealedBaseSeconds = 5;
constexpr double kUnsealedBytesPerSecond = 5e6;

// ================================================================ writing

void CheckWritable(const std::string& path, const Dataset& ds) {
  ds.Validate(path);
  std::set<std::string> names;
  for (const auto& t : ds.tasks) {
    HARMODT_REQUIRE(!t.name.empty() && t.name != "." && t.name.find('/') == std::string::npos,
                    "'{}': task name '{}' cannot be an HDF5 group name (empty, '.' or contains '/')", path,
                    t.name);
    HARMODT_REQUIRE(names.insert(t.name).second, "'{}': task '{}' appears twice", path, t.name);
    for (const auto& [k, v] : t.params)  // (finite values: ds.Validate)
      HARMODT_REQUIRE(!k.empty() && !kReservedTaskAttrs.count(k),
                      "'{}': task '{}': parameter name '{}' is empty or reserved (name, index)", path, t.name,
                      k);
  }
}

void WriteFileAttrs(hid_t file, const Dataset& ds, const Where& w) {
  h5::WriteStringAttr(file, "format", kFormat, w);
  h5::WriteInt64Attr(file, "format_version", kFormatVersion, w);
  h5::WriteStringAttr(file, "family", ds.family, w);
  h5::WriteInt64Attr(file, "obs_dim", ds.obs_dim, w);
  h5::WriteInt64Attr(file, "act_dim", ds.act_dim, w);
  h5::WriteStringAttr(file, "collector", ds.collector, w);
  h5::WriteStringAttr(file, "quality", ds.quality, w);
  h5::WriteUint64Attr(file, "seed", ds.seed, w);
  h5::WriteInt64Attr(file, "horizon", ds.horizon, w);
  h5::WriteDoubleAttr(file, "return_scale", ds.return_scale, w);
  h5::WriteDoubleAttr(file, "target_return", ds.target_return, w);
  h5::WriteInt64Attr(file, "num_tasks", static_cast<int64_t>(ds.tasks.size()), w);
}

Handle CreateGroup(hid_t parent, const std::string& name, const Where& w) {
  // No times in the object header, as for the datasets (h5::CreateDataset).
  Handle gcpl(h5::CheckId(H5Pcreate(H5P_GROUP_CREATE), w, "property list"));
  h5::Check(H5Pset_obj_track_times(gcpl.get(), false), w, "group");
  return Handle(
      h5::CheckId(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), w, "group"));
}

// Writes one episode set (training episodes or prompts) as group `name` of `parent`.
void WriteEpisodeSet(hid_t parent, const std::string& name, const std::vector<Episode>& eps, int S, int A,
                     const Where& w) {
  Handle g = CreateGroup(parent, name, w);
  hsize_t N = 0;
  std::vector<int64_t> offsets = {0};
  for (const auto& e : eps) offsets.push_back(offsets.back() + e.length);
  N = static_cast<hsize_t>(offsets.back());
  const hsize_t s = S, a = A;
  Handle obs = h5::CreateDataset(g.get(), "observations", H5T_IEEE_F32LE, {N, s}, w);
  Handle act = h5::CreateDataset(g.get(), "actions", H5T_IEEE_F32LE, {N, a}, w);
  Handle rew = h5::CreateDataset(g.get(), "rewards", H5T_IEEE_F32LE, {N}, w);
  Handle term = h5::CreateDataset(g.get(), "terminals", H5T_STD_U8LE, {N}, w);
  Handle trunc = h5::CreateDataset(g.get(), "truncations", H5T_STD_U8LE, {N}, w);
  Handle succ = h5::CreateDataset(g.get(), "success", H5T_STD_U8LE, {N}, w);
  Handle off = h5::CreateDataset(g.get(), "episode_offsets", H5T_STD_I64LE, {offsets.size()}, w);
  for (size_t i = 0; i < eps.size(); ++i) {
    const Episode& e = eps[i];
    const hsize_t r0 = static_cast<hsize_t>(offsets[i]), T = static_cast<hsize_t>(e.length);
    h5::WriteRows(obs.get(), H5T_NATIVE_FLOAT, r0, T, s, e.obs.data(), w);
    h5::WriteRows(act.get(), H5T_NATIVE_FLOAT, r0, T, a, e.actions.data(), w);
    h5::WriteRows(rew.get(), H5T_NATIVE_FLOAT, r0, T, 0, e.rewards.data(), w);
    h5::WriteRows(term.get(), H5T_NATIVE_UINT8, r0, T, 0, e.terminals.data(), w);
    h5::WriteRows(trunc.get(), H5T_NATIVE_UINT8, r0, T, 0, e.truncations.data(), w);
    h5::WriteRows(succ.get(), H5T_NATIVE_UINT8, r0, T, 0, e.success.data(), w);
  }
  h5::WriteRows(off.get(), H5T_NATIVE_INT64, 0, offsets.size(), 0, offsets.data(), w);
}

void WriteTask(hid_t tasks, const TaskData& t, int index, int S, int A, const Where& file_w) {
  const Where w{file_w.file, t.name, "/tasks/" + t.name};
  Handle g = CreateGroup(tasks, t.name, w);
  h5::WriteStringAttr(g.get(), "name", t.name, w);
  h5::WriteInt64Attr(g.get(), "index", index, w);
  for (const auto& [k, v] : t.params) h5::WriteDoubleAttr(g.get(), k.c_str(), v, w);
  WriteEpisodeSet(g.get(), "episodes", t.episodes, S, A, w);
  if (!t.prompts.empty()) WriteEpisodeSet(g.get(), "prompts", t.prompts, S, A, w);
}

// Writes the whole file at `tmp` (with a user block for the checksum); errors name `shown`.
// Without `seal`: no user block and libhdf5's default (earliest) format, as h5py writes.
void WriteFile(const std::string& tmp, const std::string& shown, const Dataset& ds, bool seal) {
  const Where w{shown, "", "/"};
  Handle fcpl(h5::CheckId(H5Pcreate(H5P_FILE_CREATE), w, "property list"));
  Handle fapl(h5::CheckId(H5Pcreate(H5P_FILE_ACCESS), w, "property list"));
  // The root group's header without times too (a file creation list is a group creation list).
  h5::Check(H5Pset_obj_track_times(fcpl.get(), false), w, "property list");
  if (seal) {
    h5::Check(H5Pset_userblock(fcpl.get(), kUserBlockBytes), w, "user block");
    // Format of HDF5 1.8+: checksummed superblock and object headers (readable by h5py / HDF5 >= 1.10).
    h5::Check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V110), w, "format bounds");
  }
  Handle file(h5::CheckId(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()), w, "create file"));
  WriteFileAttrs(file.get(), ds, w);
  {
    Handle tasks = CreateGroup(file.get(), "tasks", w);
    for (size_t i = 0; i < ds.tasks.size(); ++i)
      WriteTask(tasks.get(), ds.tasks[i], static_cast<int>(i), ds.obs_dim, ds.act_dim, w);
  }
  h5::Check(H5Fclose(file.Release()), w, "close file");
}

// ================================================================ reading

struct FileReader {
  std::string path;
  hid_t file = H5I_INVALID_HID;
  uint64_t file_bytes = 0;
  bool allow_extreme_values = false;
  bool foreign = false;  // no verified checksum: the plausibility checks run
  bool allow_zero_chunks = false;
  ReadHdf5Report* report = nullptr;
  Where At(const std::string& task, const std::string& key) const { return {path, task, key}; }
};

int ReadDim(hid_t file, const char* name, const Where& w) {
  const int64_t v = h5::ReadInt64Attr(file, name, w);
  if (v <= 0 || v > (1 << 20))
    h5::Fail(w, fmt::format("must be a positive dimension (got {})", v), kSchemaHint);
  return static_cast<int>(v);
}

// A file without a readable `format` attribute is damaged when libhdf5 cannot tell, or when it has
// any other part of the schema; only a file with none of them is "not a harmodt dataset".
void RequireFormatAttr(const FileReader& r) {
  const htri_t has = H5Aexists(r.file, "format");
  if (has > 0) return;
  const Where w = r.At("", "/@format");
  if (has < 0)
    h5::Fail(
        w, "the file is damaged: libhdf5 cannot read the root group's attributes: " + h5::TakeErrorMessage(),
        "re-create or re-download it");
  std::vector<std::string> found;
  for (const char* a : {"format_version", "family", "obs_dim", "act_dim", "num_tasks", "horizon"})
    if (H5Aexists(r.file, a) != 0) found.push_back(std::string("@") + a);
  if (H5Lexists(r.file, "tasks", H5P_DEFAULT) != 0) found.push_back("/tasks");
  h5::TakeErrorMessage();
  if (!found.empty())
    h5::Fail(w,
             fmt::format("the file is damaged: its 'format' attribute is missing or unreadable, but it has "
                         "harmodt's {}",
                         fmt::join(found, ", ")),
             "re-create or re-download it; a harmodt file with a checksum is checked before it is parsed");
  h5::Fail(w, "not a harmodt dataset (no 'format' attribute and none of the schema's attributes or groups)",
           "write it with `harmodt collect` or `harmodt data import-npz`");
}

void ReadFileAttrs(const FileReader& r, Dataset* ds) {
  const hid_t f = r.file;
  RequireFormatAttr(r);
  const std::string format = h5::ReadStringAttr(f, "format", r.At("", "/@format"));
  if (format != kFormat)
    h5::Fail(r.At("", "/@format"), fmt::format("format is '{}', expected '{}'", format, kFormat),
             kSchemaHint);
  const int64_t version = h5::ReadInt64Attr(f, "format_version", r.At("", "/@format_version"));
  if (version != kFormatVersion)
    h5::Fail(r.At("", "/@format_version"),
             fmt::format("unknown format version {} (this build reads version {})", version, kFormatVersion),
             "written by a different harmodt version? use a matching build or re-create the file");
  ds->format_version = static_cast<int>(version);
  ds->family = h5::ReadStringAttr(f, "family", r.At("", "/@family"));
  ds->obs_dim = ReadDim(f, "obs_dim", r.At("", "/@obs_dim"));
  ds->act_dim = ReadDim(f, "act_dim", r.At("", "/@act_dim"));
  ds->collector = h5::ReadStringAttr(f, "collector", r.At("", "/@collector"));
  ds->quality = h5::ReadStringAttr(f, "quality", r.At("", "/@quality"));
  ds->seed = h5::ReadUint64Attr(f, "seed", r.At("", "/@seed"));
  const int64_t horizon = h5::ReadInt64Attr(f, "horizon", r.At("", "/@horizon"));
  if (horizon < 0 || horizon > INT32_MAX)
    h5::Fail(r.At("", "/@horizon"), "horizon out of range", kSchemaHint);
  ds->horizon = static_cast<int>(horizon);
  ds->return_scale = h5::ReadDoubleAttr(f, "return_scale", r.At("", "/@return_scale"));
  if (!(ds->return_scale > 0) || !std::isfinite(ds->return_scale))
    h5::Fail(r.At("", "/@return_scale"), "must be a positive finite number", kSchemaHint);
  ds->target_return = h5::ReadDoubleAttr(f, "target_return", r.At("", "/@target_return"));
  if (!std::isfinite(ds->target_return)) h5::Fail(r.At("", "/@target_return"), "must be finite", kSchemaHint);
}

// One dataset of an episode set, opened and shape-checked; `cols` = 0 for rank 1.
struct Column {
  Handle ds;
  Where w;
  hsize_t cols = 0;
  H5T_class_t cls = H5T_NO_CLASS;
};

Column OpenColumn(const FileReader& r, hid_t g, const char* name, hsize_t rows, hsize_t cols,
                  const Where& set_w) {
  Column c;
  c.w = set_w.Key(set_w.key + "/" + name);
  c.cols = cols;
  c.ds = h5::OpenDataset(g, name, c.w);
  const auto dims = h5::Dims(c.ds.get(), c.w);
  const std::vector<hsize_t> want = cols ? std::vector<hsize_t>{rows, cols} : std::vector<hsize_t>{rows};
  if (dims != want) {
    std::vector<std::string> d, e;
    for (auto x : dims) d.push_back(std::to_string(x));
    for (auto x : want) e.push_back(std::to_string(x));
    h5::Fail(c.w, fmt::format("has shape [{}], expected [{}]", fmt::join(d, ", "), fmt::join(e, ", ")),
             cols ? "observations must be [N, obs_dim] and actions [N, act_dim], N = episode_offsets[-1]"
                  : "all per-step datasets must have N = episode_offsets[-1] rows");
  }
  c.cls = h5::TypeClass(c.ds.get(), c.w);
  const bool flag = std::string(name) == "terminals" || std::string(name) == "truncations" ||
                    std::string(name) == "success";
  const bool numeric = c.cls == H5T_INTEGER || c.cls == H5T_FLOAT || (flag && c.cls == H5T_ENUM);
  if (!numeric) h5::Fail(c.w, "must hold numbers (float32 or integers)", kSchemaHint);
  return c;
}

// Reads rows [r0, r0+T) of a float column and checks every value is finite.
std::vector<float> ReadFloats(const Column& c, hsize_t r0, hsize_t T) {
  const hsize_t width = c.cols ? c.cols : 1;
  std::vector<float> v(static_cast<size_t>(T * width));
  h5::ReadRows(c.ds.get(), H5T_NATIVE_FLOAT, r0, T, c.cols, v.data(), c.w);
  const auto bad = std::find_if(v.begin(), v.end(), [](float x) { return !std::isfinite(x); });
  if (bad != v.end()) {
    const size_t i = static_cast<size_t>(bad - v.begin());
    h5::Fail(c.w, fmt::format("contains NaN or Inf at row {}, column {}", r0 + i / width, i % width),
             "the collector produced non-finite values; re-collect or drop those episodes");
  }
  return v;
}

// Reads rows [r0, r0+T) of a 0/1 flag column (integers, floats or h5py's bool enum).
std::vector<uint8_t> ReadFlags(const Column& c, hsize_t r0, hsize_t T) {
  std::vector<double> v(static_cast<size_t>(T));
  if (c.cls == H5T_ENUM) {
    Handle ft(H5Dget_type(c.ds.get()));
    Handle nt(ft.valid() ? H5Tget_native_type(ft.get(), H5T_DIR_ASCEND) : H5I_INVALID_HID);
    if (!nt.valid() || H5Tget_size(nt.get()) != 1)
      h5::Fail(c.w, "enum flags must be 1 byte (numpy bool)", kSchemaHint);
    std::vector<int8_t> raw(v.size());
    h5::ReadRows(c.ds.get(), nt.get(), r0, T, 0, raw.data(), c.w);
    std::copy(raw.begin(), raw.end(), v.begin());
  } else {
    h5::ReadRows(c.ds.get(), H5T_NATIVE_DOUBLE, r0, T, 0, v.data(), c.w);
  }
  std::vector<uint8_t> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    if (v[i] != 0 && v[i] != 1)
      h5::Fail(c.w, fmt::format("value {} at row {} is not 0 or 1", v[i], r0 + i), kSchemaHint);
    out[i] = v[i] == 1 ? 1 : 0;
  }
  return out;
}

// Reads and checks episode_offsets: [E+1], 0 = o[0] < o[1] < ... < o[E].
void CheckChunksStored(const FileReader& r, const Column& c, hsize_t N);

std::vector<int64_t> ReadOffsets(const FileReader& r, hid_t g, const Where& set_w) {
  Column c;
  c.w = set_w.Key(set_w.key + "/episode_offsets");
  const Where& w = c.w;
  c.ds = h5::OpenDataset(g, "episode_offsets", w);
  const hid_t ds = c.ds.get();
  const auto dims = h5::Dims(ds, w);
  if (dims.size() != 1 || dims[0] < 1) h5::Fail(w, "must be a 1-d array [episodes + 1]", kSchemaHint);
  if (h5::TypeClass(ds, w) != H5T_INTEGER) h5::Fail(w, "must hold integers", kSchemaHint);
  if (dims[0] > r.file_bytes)
    h5::Fail(w, fmt::format("implausible length {}", dims[0]), "the file may be corrupted");
  if (r.foreign) CheckChunksStored(r, c, dims[0]);
  std::vector<int64_t> o(static_cast<size_t>(dims[0]));
  h5::ReadRows(ds, H5T_NATIVE_INT64, 0, dims[0], 0, o.data(), w);
  if (o[0] != 0) h5::Fail(w, fmt::format("must start at 0 (got {})", o[0]), kSchemaHint);
  for (size_t i = 1; i < o.size(); ++i)
    if (o[i] <= o[i - 1] || o[i] - o[i - 1] > INT32_MAX)
      h5::Fail(w, fmt::format("episode {} has length {} (offsets must increase)", i - 1, o[i] - o[i - 1]),
               "every episode needs at least one step");
  return o;
}

// ---------------------------------------------------------------- plausibility of foreign files

// Rows and columns per chunk of a chunked dataset ({0, 0} for any other layout).
std::pair<hsize_t, hsize_t> ChunkShape(const Column& c) {
  Handle dcpl(H5Dget_create_plist(c.ds.get()));
  if (!dcpl.valid()) h5::Fail(c.w, "cannot read the dataset's layout: libhdf5: " + h5::TakeErrorMessage());
  if (H5Pget_layout(dcpl.get()) != H5D_CHUNKED) return {0, 0};
  hsize_t dims[2] = {0, 0};
  const int rank = H5Pget_chunk(dcpl.get(), 2, dims);
  if (rank != (c.cols ? 2 : 1) || dims[0] == 0 || (c.cols && dims[1] == 0))
    h5::Fail(c.w, "the dataset's chunk shape is unreadable or does not fit it", "the file is damaged");
  return {dims[0], c.cols ? dims[1] : 1};
}

// Every chunk of rows [0, N) of a chunked dataset must be stored: libhdf5 1.10 keeps no checksum on
// the chunk index, and a chunk that a damaged index no longer finds reads as the fill value (zeros).
void CheckChunksStored(const FileReader& r, const Column& c, hsize_t N) {
  const auto [rows, cols] = ChunkShape(c);
  if (rows == 0) return;
  ++r.report->chunked_datasets;
  const hsize_t width = c.cols ? c.cols : 1;
  for (hsize_t r0 = 0; r0 < N; r0 += rows)
    for (hsize_t c0 = 0; c0 < width; c0 += cols) {
      const hsize_t at[2] = {r0, c0};
      unsigned mask = 0;
      haddr_t addr = HADDR_UNDEF;
      hsize_t size = 0;
      if (H5Dget_chunk_info_by_coord(c.ds.get(), at, &mask, &addr, &size) < 0 || addr == HADDR_UNDEF)
        h5::Fail(c.w,
                 fmt::format("the chunk of rows {}..{}{} is not stored, so it would read as zeros (the chunk "
                             "index is damaged, or the writer stopped early)",
                             r0, std::min(N, r0 + rows) - 1,
                             cols < width ? fmt::format(", columns from {}", c0) : ""),
                 "re-create or re-download the file; HDF5 1.10 keeps no checksum on chunk indexes");
      ++r.report->chunks_checked;
    }
  h5::TakeErrorMessage();
}

// The observations of an episode set, addressed by row of the concatenated dataset.
struct SetRows {
  const std::vector<int64_t>& offsets;
  const std::vector<Episode>& eps;
  int S;
  size_t EpisodeOf(hsize_t row) const {
    return static_cast<size_t>(std::upper_bound(offsets.begin(), offsets.end(), static_cast<int64_t>(row)) -
                               offsets.begin() - 1);
  }
  // True when columns [c0, c1) of `row` are all exactly zero.
  bool Zero(hsize_t row, hsize_t c0, hsize_t c1) const {
    const size_t e = EpisodeOf(row);
    const float* p = eps[e].obs.data() + (row - static_cast<hsize_t>(offsets[e])) * static_cast<hsize_t>(S);
    return std::all_of(p + c0, p + c1, [](float x) { return x == 0.0f; });
  }
};

// A chunk of observations that is all exact zeros while the rows beside it in the same episode
// are not, in a dataset whose other rows are almost never zero (at most 1%), is what a damaged
// chunk index gives; real observations do not vanish in chunk-aligned blocks.
void CheckZeroChunks(const FileReader& r, const Column& obs, const SetRows& rows, hsize_t N) {
  const auto [chunk, cols] = ChunkShape(obs);
  if (chunk == 0 || chunk >= N) return;
  for (hsize_t c0 = 0; c0 < obs.cols; c0 += cols) {
    const hsize_t c1 = std::min<hsize_t>(obs.cols, c0 + cols);
    hsize_t zero_rows = 0;
    for (hsize_t i = 0; i < N; ++i) zero_rows += rows.Zero(i, c0, c1);
    for (hsize_t r0 = 0; r0 < N; r0 += chunk) {
      const hsize_t r1 = std::min(N, r0 + chunk);  // rows [r0, r1)
      bool all_zero = true;
      for (hsize_t i = r0; i < r1 && all_zero; ++i) all_zero = rows.Zero(i, c0, c1);
      if (!all_zero) continue;
      const bool before = r0 > 0 && rows.EpisodeOf(r0 - 1) == rows.EpisodeOf(r0),
                 after = r1 < N && rows.EpisodeOf(r1) == rows.EpisodeOf(r1 - 1);
      const bool lone =
          (before || after) && (!before || !rows.Zero(r0 - 1, c0, c1)) && (!after || !rows.Zero(r1, c0, c1));
      const double elsewhere =
          static_cast<double>(zero_rows - (r1 - r0)) / static_cast<double>(N - (r1 - r0));
      if (!lone || elsewhere > 0.01) continue;
      if (r.allow_zero_chunks) {
        ++r.report->zero_chunks_allowed;
        continue;
      }
      h5::Fail(
          obs.w,
          fmt::format("rows {}..{}{} (one chunk) are all exactly 0 while the rows beside them in episode {} "
                      "are not, and {:.1f}% of the other rows are zero: a damaged chunk index reads as "
                      "zeros",
                      r0, r1 - 1, obs.cols > cols ? fmt::format(", columns {}..{}", c0, c1 - 1) : "",
                      rows.EpisodeOf(r0), 100 * elsewhere),
          "re-create or re-download the file; if the zeros are real, `harmodt data reseal "
          "--allow-zero-chunks FILE` accepts them");
    }
  }
}

// Refuses shapes that cannot fit the file even at deflate's best ratio (corrupted metadata).
void CheckPlausible(const FileReader& r, hsize_t N, int values_per_row, const Where& w) {
  const double bytes = static_cast<double>(N) * (values_per_row + 1) * 4.0;
  if (bytes > 1100.0 * static_cast<double>(r.file_bytes) + 1e6)
    h5::Fail(w, fmt::format("claims {} rows, implausible for a file of {} bytes", N, r.file_bytes),
             "the file may be corrupted");
}

// Reads the episode set `name` ("episodes" or "prompts"); an empty set is an error unless allowed.
std::vector<Episode> ReadEpisodeSet(const FileReader& r, hid_t parent, const char* name, int S, int A,
                                    const Where& task_w, bool allow_empty) {
  const Where w = task_w.Key(task_w.key + "/" + name);
  Handle g = h5::OpenGroup(parent, name, w);
  const std::vector<int64_t> o = ReadOffsets(r, g.get(), w);
  if (o.size() == 1 && !allow_empty)
    h5::Fail(w.Key(w.key + "/episode_offsets"), "the task has no episodes",
             "collect data for it or leave the task out of the file");
  const hsize_t N = static_cast<hsize_t>(o.back());
  CheckPlausible(r, N, S + A, w);
  const Column obs = OpenColumn(r, g.get(), "observations", N, S, w);
  const Column act = OpenColumn(r, g.get(), "actions", N, A, w);
  const Column rew = OpenColumn(r, g.get(), "rewards", N, 0, w);
  const Column term = OpenColumn(r, g.get(), "terminals", N, 0, w);
  const Column trunc = OpenColumn(r, g.get(), "truncations", N, 0, w);
  const Column succ = OpenColumn(r, g.get(), "success", N, 0, w);
  if (r.foreign)
    for (const Column* c : {&obs, &act, &rew, &term, &trunc, &succ}) CheckChunksStored(r, *c, N);
  std::vector<Episode> eps(o.size() - 1);
  for (size_t i = 0; i < eps.size(); ++i) {
    const hsize_t r0 = static_cast<hsize_t>(o[i]), T = static_cast<hsize_t>(o[i + 1] - o[i]);
    Episode& e = eps[i];
    e.length = static_cast<int>(T);
    e.obs = ReadFloats(obs, r0, T);
    e.actions = ReadFloats(act, r0, T);
    e.rewards = ReadFloats(rew, r0, T);
    e.terminals = ReadFlags(term, r0, T);
    e.truncations = ReadFlags(trunc, r0, T);
    e.success = ReadFlags(succ, r0, T);
  }
  if (r.foreign) CheckZeroChunks(r, obs, SetRows{o, eps, S}, N);
  return eps;
}

// Reads group /tasks/<name>; returns its index attribute through `index`.
TaskData ReadTask(const FileReader& r, hid_t tasks, const std::string& name, int S, int A, int64_t* index) {
  const Where w = r.At(name, "/tasks/" + name);
  Handle g = h5::OpenGroup(tasks, name.c_str(), w);
  TaskData t;
  t.name = h5::ReadStringAttr(g.get(), "name", w.Key(w.key + "@name"));
  if (t.name != name)
    h5::Fail(w.Key(w.key + "@name"), fmt::format("is '{}' but the group is named '{}'", t.name, name),
             kSchemaHint);
  *index = h5::ReadInt64Attr(g.get(), "index", w.Key(w.key + "@index"));
  for (const auto& a : h5::AttrNames(g.get(), w))
    if (!kReservedTaskAttrs.count(a))
      t.params[a] = h5::ReadDoubleAttr(g.get(), a.c_str(), w.Key(w.key + "@" + a));
  t.episodes = ReadEpisodeSet(r, g.get(), "episodes", S, A, w, /*allow_empty=*/false);
  if (h5::HasLink(g.get(), "prompts"))
    t.prompts = ReadEpisodeSet(r, g.get(), "prompts", S, A, w, /*allow_empty=*/true);
  return t;
}

void ReadTasks(const FileReader& r, Dataset* ds) {
  const int64_t n = h5::ReadInt64Attr(r.file, "num_tasks", r.At("", "/@num_tasks"));
  Handle tasks = h5::OpenGroup(r.file, "tasks", r.At("", "/tasks"));
  const auto names = h5::LinkNames(tasks.get(), r.At("", "/tasks"));
  if (names.empty())
    h5::Fail(r.At("", "/tasks"), "the file has no tasks", "collect or import at least one task");
  if (n != static_cast<int64_t>(names.size()))
    h5::Fail(r.At("", "/@num_tasks"), fmt::format("says {} tasks but /tasks has {} groups", n, names.size()),
             kSchemaHint);
  ds->tasks.resize(names.size());
  std::vector<bool> seen(names.size(), false);
  for (const auto& name : names) {
    int64_t idx = -1;
    TaskData t = ReadTask(r, tasks.get(), name, ds->obs_dim, ds->act_dim, &idx);
    if (idx < 0 || idx >= n || seen[static_cast<size_t>(idx)])
      h5::Fail(r.At(name, "/tasks/" + name + "@index"),
               fmt::format("index {} is out of range or repeated", idx),
               "task indices must be 0 .. num_tasks-1, each once");
    seen[static_cast<size_t>(idx)] = true;
    ds->tasks[static_cast<size_t>(idx)] = std::move(t);
  }
}

// Refuses rewards and actions no environment produces (kMaxValueMagnitude), unless allowed.
void CheckMagnitudes(const FileReader& r, const Dataset& ds) {
  if (r.allow_extreme_values) return;
  for (const auto& t : ds.tasks)
    for (const char* set : {"episodes", "prompts"}) {
      const auto& eps = std::string(set) == "episodes" ? t.episodes : t.prompts;
      for (size_t i = 0; i < eps.size(); ++i) {
        const ExtremeValue x = FindExtremeValue(eps[i], ds.act_dim);
        if (x.found)
          h5::Fail(r.At(t.name, fmt::format("/tasks/{}/{}/{}", t.name, set, x.key)),
                   fmt::format("episode {}: {}", i, x.Describe()),
                   "the file may be corrupted; `harmodt data stats --allow-extreme-values FILE` reads it "
                   "anyway");
      }
    }
}

Dataset ReadOpenFile(const FileReader& r) {
  Dataset ds;
  ReadFileAttrs(r, &ds);
  ReadTasks(r, &ds);
  ds.Validate(r.path);
  CheckMagnitudes(r, ds);
  return ds;
}

// Opens `path` with libhdf5 and reads and validates all of it; `foreign`: its checksum was not
// verified, so the plausibility checks run (their counts go to `report`).
Dataset OpenAndRead(const std::string& path, uint64_t bytes, const ReadHdf5Options& options, bool foreign,
                    ReadHdf5Report* report) {
  const Where w{path, "", ""};
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_file_locking(fapl.get(), false, true);
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()));
  if (!file.valid())
    h5::Fail(w, "cannot open as HDF5: libhdf5: " + h5::TakeErrorMessage(),
             "the file may be truncated or corrupted");
  const FileReader r{
      path, file.get(), bytes, options.allow_extreme_values, foreign, options.allow_zero_chunks, report};
  try {
    return ReadOpenFile(r);
  } catch (const std::bad_alloc&) {
    h5::Fail(w, "out of memory while reading", "the file may be corrupted, or too large for this machine");
  }
}

// ---------------------------------------------------------------- the isolated read's result

// A Dataset as bytes, sent from the isolated child to its parent (the same binary, so native
// layout); the parent checks every length against what is left.
class Bytes {
 public:
  void U64(uint64_t v) { Raw(&v, sizeof v); }
  void F64(double v) { Raw(&v, sizeof v); }
  void Str(const std::string& v) {
    U64(v.size());
    s_ += v;
  }
  template <typename T>
  void Vec(const std::vector<T>& v) {
    U64(v.size());
    Raw(v.data(), v.size() * sizeof(T));
  }
  void Reserve(size_t n) { s_.reserve(n); }
  std::string Take() { return std::move(s_); }

 private:
  void Raw(const void* p, size_t n) { s_.append(static_cast<const char*>(p), n); }
  std::string s_;
};

class Unbytes {
 public:
  explicit Unbytes(const std::string& s) : s_(s) {}
  uint64_t U64() {
    uint64_t v;
    Raw(&v, sizeof v);
    return v;
  }
  double F64() {
    double v;
    Raw(&v, sizeof v);
    return v;
  }
  std::string Str() {
    const uint64_t n = Count(1);
    std::string v = s_.substr(pos_, n);
    pos_ += n;
    return v;
  }
  template <typename T>
  std::vector<T> Vec() {
    std::vector<T> v(Count(sizeof(T)));
    Raw(v.data(), v.size() * sizeof(T));
    return v;
  }
  bool Done() const { return pos_ == s_.size(); }

 private:
  uint64_t Count(size_t item) {
    const uint64_t n = U64();
    if (n > (s_.size() - pos_) / item) throw std::length_error("inconsistent result");
    return n;
  }
  void Raw(void* p, size_t n) {
    if (n > s_.size() - pos_) throw std::length_error("inconsistent result");
    if (n) std::memcpy(p, s_.data() + pos_, n);
    pos_ += n;
  }
  const std::string& s_;
  size_t pos_ = 0;
};

void PutEpisodes(Bytes* b, const std::vector<Episode>& eps) {
  b->U64(eps.size());
  for (const Episode& e : eps) {
    b->U64(static_cast<uint64_t>(e.length));
    b->Vec(e.obs), b->Vec(e.actions), b->Vec(e.rewards);
    b->Vec(e.terminals), b->Vec(e.truncations), b->Vec(e.success);
  }
}

std::string Serialize(const Dataset& ds, const ReadHdf5Report& report) {
  Bytes b;
  size_t n = 4096;
  for (const TaskData& t : ds.tasks)
    for (const auto* eps : {&t.episodes, &t.prompts})
      for (const Episode& e : *eps)
        n += 64 + 4 * (e.obs.size() + e.actions.size() + e.rewards.size()) + 3 * e.rewards.size();
  b.Reserve(n);  // one allocation: each newly touched page of the child costs a fault
  for (const std::string* s : {&ds.family, &ds.collector, &ds.quality}) b.Str(*s);
  b.U64(static_cast<uint64_t>(ds.obs_dim)), b.U64(static_cast<uint64_t>(ds.act_dim));
  b.U64(ds.seed), b.U64(static_cast<uint64_t>(ds.horizon)), b.U64(static_cast<uint64_t>(ds.format_version));
  b.F64(ds.return_scale), b.F64(ds.target_return);
  b.U64(ds.tasks.size());
  for (const TaskData& t : ds.tasks) {
    b.Str(t.name);
    b.U64(t.params.size());
    for (const auto& [k, v] : t.params) b.Str(k), b.F64(v);
    PutEpisodes(&b, t.episodes);
    PutEpisodes(&b, t.prompts);
  }
  for (int64_t v : {report.chunked_datasets, report.chunks_checked, report.zero_chunks_allowed})
    b.U64(static_cast<uint64_t>(v));
  return b.Take();
}

Dataset Deserialize(const std::string& bytes, ReadHdf5Report* report) {
  Unbytes b(bytes);
  Dataset ds;
  for (std::string* s : {&ds.family, &ds.collector, &ds.quality}) *s = b.Str();
  ds.obs_dim = static_cast<int>(b.U64()), ds.act_dim = static_cast<int>(b.U64());
  ds.seed = b.U64(), ds.horizon = static_cast<int>(b.U64()), ds.format_version = static_cast<int>(b.U64());
  ds.return_scale = b.F64(), ds.target_return = b.F64();
  const auto episodes = [&] {
    std::vector<Episode> eps;
    for (uint64_t n = b.U64(), i = 0; i < n; ++i) {
      Episode e;
      e.length = static_cast<int>(b.U64());
      e.obs = b.Vec<float>(), e.actions = b.Vec<float>(), e.rewards = b.Vec<float>();
      e.terminals = b.Vec<uint8_t>(), e.truncations = b.Vec<uint8_t>(), e.success = b.Vec<uint8_t>();
      eps.push_back(std::move(e));
    }
    return eps;
  };
  for (uint64_t n = b.U64(), i = 0; i < n; ++i) {
    TaskData t;
    t.name = b.Str();
    for (uint64_t m = b.U64(), j = 0; j < m; ++j) {
      std::string k = b.Str();
      t.params[k] = b.F64();
    }
    t.episodes = episodes();
    t.prompts = episodes();
    ds.tasks.push_back(std::move(t));
  }
  for (int64_t* v : {&report->chunked_datasets, &report->chunks_checked, &report->zero_chunks_allowed})
    *v = static_cast<int64_t>(b.U64());
  if (!b.Done()) throw std::length_error("inconsistent result");
  return ds;
}

// A file without a verified checksum reaches libhdf5's parser, which crashes (H5HG_read) or loops
// on some corrupted metadata (libhdf5 1.10). So it is read in a child process only, which sends
// the dataset back: a crash or a hang there is reported as a corrupt file, a UsageError there is
// the reader's own verdict, and the parent never parses the file itself.
Dataset ReadIsolated(const std::string& path, uint64_t bytes, const ReadHdf5Options& options,
                     ReadHdf5Report* report) {
  double limit_s = options.unsealed_time_limit_s;
  if (limit_s <= 0) limit_s = kUnsealedBaseSeconds + static_cast<double>(bytes) / kUnsealedBytesPerSecond;
  const core::IsolatedOutcome out =
      core::RunIsolated(std::function<std::string()>([&] {
                          Dataset ds = OpenAndRead(path, bytes, options, true, report);
                          try {
                            return Serialize(ds, *report);
                          } catch (const std::bad_alloc&) {
                            h5::Fail({path, "", ""}, "out of memory while reading",
                                     "the file may be too large for this machine");
                          }
                        }),
                        limit_s);
  using Kind = core::IsolatedOutcome::Kind;
  const Where w{path, "", ""};
  const char hint[] =
      "re-create or re-download it; a file harmodt wrote (with a checksum) is verified before libhdf5 "
      "parses it";
  switch (out.kind) {
    case Kind::kOk:
      try {
        Dataset ds = Deserialize(out.payload, report);
        ds.Validate(path);
        return ds;
      } catch (const std::bad_alloc&) {
        h5::Fail(w, "out of memory while reading", "the file may be too large for this machine");
      } catch (const std::length_error&) {
        h5::Fail(w,
                 "the HDF5 library failed reading its metadata (the file is corrupt): its result is "
                 "inconsistent",
                 hint);
      }
    case Kind::kUsageError:
      throw core::UsageError(out.message);
    case Kind::kOtherError:
      throw std::runtime_error(fmt::format("'{}': reading failed: {}", path, out.message));
    case Kind::kCrashed:
      h5::Fail(w,
               fmt::format("the HDF5 library failed reading its metadata (the file is corrupt): it crashed "
                           "({})",
                           out.message),
               hint);
    case Kind::kTimedOut:
      h5::Fail(w,
               fmt::format("the HDF5 library failed reading its metadata (the file is corrupt): no result "
                           "within {:.1f} s",
                           limit_s),
               std::string(hint) + "; a valid file on a very slow disk: copy it to a local disk first");
  }
  throw std::logic_error("ReadIsolated: unknown outcome");
}

}  // namespace

void WriteHdf5(const std::string& path, const Dataset& ds) { WriteHdf5(path, ds, WriteHdf5Options{}); }

void WriteHdf5(const std::string& path, const Dataset& ds, const WriteHdf5Options& options) {
  h5::SilenceErrors();
  CheckWritable(path, ds);
  core::WritePathAtomic(path, [&](const std::string& tmp) {
    WriteFile(tmp, path, ds, options.seal);
    if (options.seal) SealHdf5Checksum(tmp);
  });
}

Dataset ReadHdf5(const std::string& path) { return ReadHdf5(path, ReadHdf5Options{}); }

Dataset ReadHdf5(const std::string& path, const ReadHdf5Options& options, ReadHdf5Report* report) {
  ReadHdf5Report unused;
  if (report == nullptr) report = &unused;
  *report = ReadHdf5Report{};
  h5::SilenceErrors();
  const Where w{path, "", ""};
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    h5::Fail(w, "no such file",
             "check the path; make a dataset with `harmodt collect` or `harmodt data import-npz`");
  if (!std::filesystem::is_regular_file(path, ec))
    h5::Fail(w, "not a regular file", "pass an .h5 dataset file");
  const bool verified = options.verify_checksum && VerifyHdf5Checksum(path);
  report->checksum_verified = verified;
  // H5Fis_hdf5 only looks for the superblock signature; it parses no metadata.
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    h5::TakeErrorMessage();
    h5::Fail(w, "not an HDF5 file", "pass a file written by `harmodt collect` or `harmodt data import-npz`");
  }
  const uint64_t bytes = static_cast<uint64_t>(std::filesystem::file_size(path, ec));
  if (!verified) return ReadIsolated(path, bytes, options, report);
  return OpenAndRead(path, bytes, options, false, report);
}

}  // namespace harmodt::data
