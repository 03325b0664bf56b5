// Thin RAII and error helpers over the libhdf5 C API, shared by the dataset reader and writer.
// Every failure becomes a core::UsageError that names the file, task and key (an HDF5 path).
#pragma once
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace harmodt::data::h5 {

// Owns one hid_t and closes it with the matching H5?close.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { Reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Reset();
  // Gives up ownership (for a close whose status must be checked).
  hid_t Release() {
    hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Where a problem is: file, task ("" for file level) and key ("/tasks/reach/episodes/rewards",
// attributes as "/tasks/reach@index").
struct Where {
  std::string file, task, key;
  Where Key(const std::string& k) const { return {file, task, k}; }
  std::string Str() const;
};

// Throws UsageError "'file': task 't', key 'k': problem (hint: hint)".
[[noreturn]] void Fail(const Where& w, const std::string& problem, const std::string& hint = "");

// Turns off libhdf5's automatic error-stack printing (idempotent).
void SilenceErrors();
// The innermost message on libhdf5's error stack ("" if none); clears the stack.
std::string TakeErrorMessage();

// --- writing (failures are reported as "cannot write") ---
void Check(herr_t status, const Where& w, const char* what);
hid_t CheckId(hid_t id, const Where& w, const char* what);
void WriteStringAttr(hid_t obj, const char* name, const std::string& value, const Where& w);
void WriteInt64Attr(hid_t obj, const char* name, int64_t value, const Where& w);
void WriteUint64Attr(hid_t obj, const char* name, uint64_t value, const Where& w);
void WriteDoubleAttr(hid_t obj, const char* name, double value, const Where& w);
// Creates a contiguous dataset of `type` with `dims` (rank 1 or 2).
Handle CreateDataset(hid_t group, const char* name, hid_t type, const std::vector<hsize_t>& dims,
                     const Where& w);
// Writes rows [row0, row0 + rows) of a rank-1 (cols = 0) or rank-2 dataset from `buf`.
void WriteRows(hid_t ds, hid_t mem_type, hsize_t row0, hsize_t rows, hsize_t cols, const void* buf,
               const Where& w);

// --- reading (failures name the key and give a hint) ---
bool HasLink(hid_t group, const char* name);
bool HasAttr(hid_t obj, const char* name);
Handle OpenGroup(hid_t parent, const char* name, const Where& w);
Handle OpenDataset(hid_t group, const char* name, const Where& w);
std::string ReadStringAttr(hid_t obj, const char* name, const Where& w);
int64_t ReadInt64Attr(hid_t obj, const char* name, const Where& w);
uint64_t ReadUint64Attr(hid_t obj, const char* name, const Where& w);
double ReadDoubleAttr(hid_t obj, const char* name, const Where& w);
// Names of all attributes / links of an object, in name order.
std::vector<std::string> AttrNames(hid_t obj, const Where& w);
std::vector<std::string> LinkNames(hid_t group, const Where& w);
// Shape of a dataset.
std::vector<hsize_t> Dims(hid_t ds, const Where& w);
// Type class of a dataset's elements.
H5T_class_t TypeClass(hid_t ds, const Where& w);
// Reads rows [row0, row0 + rows) of a rank-1 (cols = 0) or rank-2 dataset into `buf`,
// converting to `mem_type`.
void ReadRows(hid_t ds, hid_t mem_type, hsize_t row0, hsize_t rows, hsize_t cols, void* buf, const Where& w);

}  // namespace harmodt::data::h5
