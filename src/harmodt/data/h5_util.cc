// libhdf5 C API helpers: handle ownership, silenced error stack, typed attribute and row I/O.
#include "harmodt/data/h5_util.h"

#include <algorithm>

#include "harmodt/core/error.h"

namespace harmodt::data::h5 {

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    Reset();
    id_ = o.id_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Handle::Reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE:
      H5Fclose(id_);
      break;
    case H5I_GROUP:
      H5Gclose(id_);
      break;
    case H5I_DATASET:
      H5Dclose(id_);
      break;
    case H5I_DATASPACE:
      H5Sclose(id_);
      break;
    case H5I_DATATYPE:
      H5Tclose(id_);
      break;
    case H5I_ATTR:
      H5Aclose(id_);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id_);
      break;
    default:
      break;
  }
  id_ = H5I_INVALID_HID;
}

std::string Where::Str() const {
  std::string s = fmt::format("'{}'", file);
  if (!task.empty()) s += fmt::format(": task '{}'", task);
  if (!key.empty()) s += fmt::format(", key '{}'", key);
  return s;
}

void Fail(const Where& w, const std::string& problem, const std::string& hint) {
  if (hint.empty()) core::FailUsage("{}: {}", w.Str(), problem);
  core::FailUsage("{}: {} (hint: {})", w.Str(), problem, hint);
}

void SilenceErrors() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

static herr_t InnermostCb(unsigned n, const H5E_error2_t* e, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (n == 0 && e->desc) *out = e->desc;
  return 0;
}

std::string TakeErrorMessage() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, InnermostCb, &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg;
}

// ---------------------------------------------------------------- writing

void Check(herr_t status, const Where& w, const char* what) {
  if (status < 0)
    Fail(w, fmt::format("cannot write ({}): libhdf5: {}", what, TakeErrorMessage()), "disk full?");
}

hid_t CheckId(hid_t id, const Where& w, const char* what) {
  if (id < 0) Fail(w, fmt::format("cannot write ({}): libhdf5: {}", what, TakeErrorMessage()), "disk full?");
  return id;
}

static void WriteScalarAttr(hid_t obj, const char* name, hid_t file_type, hid_t mem_type, const void* v,
                            const Where& w) {
  Handle space(CheckId(H5Screate(H5S_SCALAR), w, "dataspace"));
  Handle attr(CheckId(H5Acreate2(obj, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), w, name));
  Check(H5Awrite(attr.get(), mem_type, v), w, name);
}

void WriteStringAttr(hid_t obj, const char* name, const std::string& value, const Where& w) {
  Handle type(CheckId(H5Tcopy(H5T_C_S1), w, "string type"));
  Check(H5Tset_size(type.get(), H5T_VARIABLE), w, "string type");
  Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), w, "string type");
  const char* p = value.c_str();
  WriteScalarAttr(obj, name, type.get(), type.get(), &p, w);
}

void WriteInt64Attr(hid_t obj, const char* name, int64_t value, const Where& w) {
  WriteScalarAttr(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value, w);
}

void WriteUint64Attr(hid_t obj, const char* name, uint64_t value, const Where& w) {
  WriteScalarAttr(obj, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &value, w);
}

void WriteDoubleAttr(hid_t obj, const char* name, double value, const Where& w) {
  WriteScalarAttr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, w);
}

Handle CreateDataset(hid_t group, const char* name, hid_t type, const std::vector<hsize_t>& dims,
                     const Where& w) {
  Handle space(CheckId(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), w, name));
  // No creation and modification times in the object header: the same data give the same bytes.
  Handle dcpl(CheckId(H5Pcreate(H5P_DATASET_CREATE), w, name));
  Check(H5Pset_obj_track_times(dcpl.get(), false), w, name);
  return Handle(
      CheckId(H5Dcreate2(group, name, type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), w, name));
}

// Selects rows [row0, row0 + rows) in the dataset's file space and makes a matching memory space.
static void SelectRows(hid_t ds, hsize_t row0, hsize_t rows, hsize_t cols, Handle* file_space,
                       Handle* mem_space) {
  *file_space = Handle(H5Dget_space(ds));
  const hsize_t start[2] = {row0, 0};
  const hsize_t count[2] = {rows, cols};
  const int rank = cols == 0 ? 1 : 2;
  if (file_space->valid() &&
      H5Sselect_hyperslab(file_space->get(), H5S_SELECT_SET, start, nullptr, count, nullptr) >= 0) {
    *mem_space = Handle(H5Screate_simple(rank, count, nullptr));
  }
}

void WriteRows(hid_t ds, hid_t mem_type, hsize_t row0, hsize_t rows, hsize_t cols, const void* buf,
               const Where& w) {
  Handle fs, ms;
  SelectRows(ds, row0, rows, cols, &fs, &ms);
  if (!ms.valid()) Fail(w, "cannot select rows for writing: libhdf5: " + TakeErrorMessage());
  Check(H5Dwrite(ds, mem_type, ms.get(), fs.get(), H5P_DEFAULT, buf), w, "data");
}

// ---------------------------------------------------------------- reading

static const char kCorruptHint[] = "the file may be truncated or corrupted; re-create it";

bool HasLink(hid_t group, const char* name) { return H5Lexists(group, name, H5P_DEFAULT) > 0; }

bool HasAttr(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }

// Opens member `name` of `parent` and checks it is an object of `type` ("group" or "dataset").
static Handle OpenObject(hid_t parent, const char* name, H5I_type_t type, const char* what, const Where& w) {
  if (!HasLink(parent, name))
    Fail(w, fmt::format("missing {}", what), "the file does not follow docs/data-format.md");
  Handle obj(H5Oopen(parent, name, H5P_DEFAULT));
  if (!obj.valid())
    Fail(w, fmt::format("cannot open {}: libhdf5: {}", what, TakeErrorMessage()), kCorruptHint);
  if (H5Iget_type(obj.get()) != type)
    Fail(w, fmt::format("is not a {}", what), "the file does not follow docs/data-format.md");
  return obj;
}

Handle OpenGroup(hid_t parent, const char* name, const Where& w) {
  return OpenObject(parent, name, H5I_GROUP, "group", w);
}

Handle OpenDataset(hid_t group, const char* name, const Where& w) {
  return OpenObject(group, name, H5I_DATASET, "dataset", w);
}

// Opens attribute `name`, checks it holds exactly one element and returns it with its type.
static Handle OpenScalarAttr(hid_t obj, const char* name, const Where& w, Handle* type) {
  if (!HasAttr(obj, name)) Fail(w, "missing attribute", "the file does not follow docs/data-format.md");
  Handle attr(H5Aopen(obj, name, H5P_DEFAULT));
  if (!attr.valid()) Fail(w, "cannot open attribute: libhdf5: " + TakeErrorMessage(), kCorruptHint);
  Handle space(H5Aget_space(attr.get()));
  if (!space.valid() || H5Sget_simple_extent_npoints(space.get()) != 1)
    Fail(w, "attribute must hold exactly one value");
  *type = Handle(H5Aget_type(attr.get()));
  if (!type->valid()) Fail(w, "cannot read attribute type: libhdf5: " + TakeErrorMessage(), kCorruptHint);
  return attr;
}

std::string ReadStringAttr(hid_t obj, const char* name, const Where& w) {
  Handle type;
  Handle attr = OpenScalarAttr(obj, name, w, &type);
  if (H5Tget_class(type.get()) != H5T_STRING) Fail(w, "attribute must be a string");
  Handle mem(H5Tcopy(H5T_C_S1));
  if (H5Tis_variable_str(type.get()) > 0) {
    char* p = nullptr;
    if (H5Tset_size(mem.get(), H5T_VARIABLE) < 0 || H5Tset_cset(mem.get(), H5Tget_cset(type.get())) < 0 ||
        H5Aread(attr.get(), mem.get(), &p) < 0)
      Fail(w, "cannot read string attribute: libhdf5: " + TakeErrorMessage(), kCorruptHint);
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  const size_t n = H5Tget_size(type.get());
  if (n == 0 || n > (1u << 20)) Fail(w, "string attribute has an implausible size", kCorruptHint);
  std::string buf(n, '\0');
  if (H5Tset_size(mem.get(), n) < 0 || H5Tset_strpad(mem.get(), H5T_STR_NULLPAD) < 0 ||
      H5Aread(attr.get(), mem.get(), buf.data()) < 0)
    Fail(w, "cannot read string attribute: libhdf5: " + TakeErrorMessage(), kCorruptHint);
  return buf.substr(0, std::min(n, buf.find('\0')));
}

template <typename T>
static T ReadNumber(hid_t obj, const char* name, hid_t mem_type, bool integer, const Where& w) {
  Handle type;
  Handle attr = OpenScalarAttr(obj, name, w, &type);
  const H5T_class_t c = H5Tget_class(type.get());
  if (integer && c != H5T_INTEGER) Fail(w, "attribute must be an integer");
  if (!integer && c != H5T_INTEGER && c != H5T_FLOAT) Fail(w, "attribute must be a number");
  T v{};
  if (H5Aread(attr.get(), mem_type, &v) < 0)
    Fail(w, "cannot read attribute: libhdf5: " + TakeErrorMessage(), kCorruptHint);
  return v;
}

int64_t ReadInt64Attr(hid_t obj, const char* name, const Where& w) {
  Handle type;
  OpenScalarAttr(obj, name, w, &type);
  if (H5Tget_class(type.get()) == H5T_INTEGER && H5Tget_sign(type.get()) == H5T_SGN_NONE &&
      ReadNumber<uint64_t>(obj, name, H5T_NATIVE_UINT64, true, w) > static_cast<uint64_t>(INT64_MAX))
    Fail(w, "integer attribute out of range");
  return ReadNumber<int64_t>(obj, name, H5T_NATIVE_INT64, true, w);
}

uint64_t ReadUint64Attr(hid_t obj, const char* name, const Where& w) {
  Handle type;
  OpenScalarAttr(obj, name, w, &type);
  if (H5Tget_class(type.get()) == H5T_INTEGER && H5Tget_sign(type.get()) != H5T_SGN_NONE &&
      ReadNumber<int64_t>(obj, name, H5T_NATIVE_INT64, true, w) < 0)
    Fail(w, "attribute must not be negative");
  return ReadNumber<uint64_t>(obj, name, H5T_NATIVE_UINT64, true, w);
}

double ReadDoubleAttr(hid_t obj, const char* name, const Where& w) {
  return ReadNumber<double>(obj, name, H5T_NATIVE_DOUBLE, false, w);
}

static herr_t CollectAttr(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

static herr_t CollectLink(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

std::vector<std::string> AttrNames(hid_t obj, const Where& w) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  if (H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, CollectAttr, &names) < 0)
    Fail(w, "cannot list attributes: libhdf5: " + TakeErrorMessage(), kCorruptHint);
  return names;
}

std::vector<std::string> LinkNames(hid_t group, const Where& w) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  if (H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &idx, CollectLink, &names) < 0)
    Fail(w, "cannot list group members: libhdf5: " + TakeErrorMessage(), kCorruptHint);
  return names;
}

std::vector<hsize_t> Dims(hid_t ds, const Where& w) {
  Handle space(H5Dget_space(ds));
  const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 0 || rank > 8)
    Fail(w, "cannot read the dataset's shape: libhdf5: " + TakeErrorMessage(), kCorruptHint);
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0)
    Fail(w, "cannot read the dataset's shape: libhdf5: " + TakeErrorMessage(), kCorruptHint);
  return dims;
}

H5T_class_t TypeClass(hid_t ds, const Where& w) {
  Handle type(H5Dget_type(ds));
  const H5T_class_t c = type.valid() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
  if (c == H5T_NO_CLASS)
    Fail(w, "cannot read the dataset's type: libhdf5: " + TakeErrorMessage(), kCorruptHint);
  return c;
}

void ReadRows(hid_t ds, hid_t mem_type, hsize_t row0, hsize_t rows, hsize_t cols, void* buf, const Where& w) {
  if (rows == 0) return;
  Handle fs, ms;
  SelectRows(ds, row0, rows, cols, &fs, &ms);
  if (!ms.valid() || H5Dread(ds, mem_type, ms.get(), fs.get(), H5P_DEFAULT, buf) < 0)
    Fail(w, "cannot read data: libhdf5: " + TakeErrorMessage(), kCorruptHint);
}

}  // namespace harmodt::data::h5
