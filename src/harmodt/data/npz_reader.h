// Reader of NumPy .npy arrays and .npz archives (a zip of .npy members, stored or deflate) in
// plain C++ with zlib. Limits: little- or big-endian bool/int/uint/float32/float64, C order only;
// no pickled object arrays, structured dtypes, Fortran order, encryption or multi-disk zips.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace harmodt::data {

struct NpyArray {
  std::vector<int64_t> shape;  // () for a scalar
  char kind = 'f';             // 'f' float, 'i' signed int, 'u' unsigned int, 'b' bool
  int item_bytes = 4;
  std::vector<double> values;  // [prod(shape)] row-major, converted to double

  int64_t Size() const { return static_cast<int64_t>(values.size()); }
};

// Parses one .npy blob; `what` names it in errors (UsageError with a hint on any bad header).
NpyArray ParseNpy(const std::string& bytes, const std::string& what);

// Reads every member of an .npz file, keyed by member name without ".npy". UsageError naming the
// file and member on a missing file, bad zip structure, CRC mismatch or bad .npy content.
std::map<std::string, NpyArray> ReadNpz(const std::string& path);

}  // namespace harmodt::data
