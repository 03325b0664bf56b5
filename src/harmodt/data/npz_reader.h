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

// Bytes one value of an NpyArray takes in memory (a double), whatever its dtype in the file.
inline constexpr uint64_t kNpyValueBytes = sizeof(double);
// Default memory cap of ReadNpz: the arrays of one .npz file may take at most this much memory.
inline constexpr uint64_t kDefaultNpzMemoryCap = uint64_t{1} << 30;

// Parses one .npy blob; `what` names it in errors (UsageError with a hint on any bad header).
// The array may take at most `memory_cap` bytes in memory.
NpyArray ParseNpy(const std::string& bytes, const std::string& what,
                  uint64_t memory_cap = kDefaultNpzMemoryCap);

// Reads every member of an .npz file, keyed by member name without ".npy". Only a regular file
// is opened (a FIFO, device or socket is refused before any read, so no read blocks). Members are
// inflated in pieces straight into their arrays; their arrays together may take at most
// `memory_cap` bytes, which is checked from each .npy header before anything is allocated.
// UsageError naming the file and member on a missing or non-regular file, bad zip structure, CRC
// mismatch, bad .npy content, an array over the cap, or memory running out.
std::map<std::string, NpyArray> ReadNpz(const std::string& path, uint64_t memory_cap = kDefaultNpzMemoryCap);

}  // namespace harmodt::data
