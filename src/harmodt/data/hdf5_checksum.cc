// CRC-32 user-block header of harmodt HDF5 files (see hdf5_checksum.h, docs/data-format.md).
#include "harmodt/data/hdf5_checksum.h"

#include <unistd.h>
#include <zlib.h>

#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "harmodt/core/error.h"

namespace harmodt::data {
namespace {

constexpr char kMagic[] = "harmodt-dataset checksum v1\n";
constexpr char kMagicPrefix[] = "harmodt-dataset checksum";
constexpr char kReseal[] =
    "if you edited it on purpose, run `harmodt data reseal FILE`; otherwise re-create it";

struct FileCloser {
  void operator()(FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<FILE, FileCloser>;

// CRC-32 of bytes [offset, offset + n) of `f`; false on a read error or short read.
bool Crc32Of(FILE* f, long offset, uint64_t n, uint32_t* crc) {
  if (std::fseek(f, offset, SEEK_SET) != 0) return false;
  std::vector<unsigned char> buf(1 << 20);
  uLong c = crc32(0L, Z_NULL, 0);
  while (n > 0) {
    const size_t want = static_cast<size_t>(std::min<uint64_t>(n, buf.size()));
    if (std::fread(buf.data(), 1, want, f) != want) return false;
    c = crc32(c, buf.data(), static_cast<uInt>(want));
    n -= want;
  }
  *crc = static_cast<uint32_t>(c);
  return true;
}

int64_t FileSize(FILE* f) {
  if (std::fseek(f, 0, SEEK_END) != 0) return -1;
  return static_cast<int64_t>(std::ftell(f));
}

}  // namespace

void SealHdf5Checksum(const std::string& path) {
  File f(std::fopen(path.c_str(), "r+b"));
  HARMODT_REQUIRE(f != nullptr, "cannot open '{}' to write its checksum: {}", path, std::strerror(errno));
  const int64_t size = FileSize(f.get());
  HARMODT_REQUIRE(size >= kUserBlockBytes, "'{}': file too small for a user block", path);
  const uint64_t payload = static_cast<uint64_t>(size - kUserBlockBytes);
  uint32_t crc = 0;
  HARMODT_REQUIRE(Crc32Of(f.get(), kUserBlockBytes, payload, &crc), "'{}': cannot read back for checksum",
                  path);
  char header[kUserBlockBytes] = {};
  std::snprintf(header, sizeof(header), "%spayload_bytes %020" PRIu64 "\ncrc32 %08" PRIx32 "\n", kMagic,
                payload, crc);
  const bool ok = std::fseek(f.get(), 0, SEEK_SET) == 0 &&
                  std::fwrite(header, 1, sizeof(header), f.get()) == sizeof(header) &&
                  std::fflush(f.get()) == 0 && ::fsync(::fileno(f.get())) == 0;
  HARMODT_REQUIRE(ok, "cannot write the checksum of '{}': {} (disk full?)", path, std::strerror(errno));
}

bool VerifyHdf5Checksum(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"));
  HARMODT_REQUIRE(f != nullptr, "'{}': cannot open: {}", path, std::strerror(errno));
  char header[kUserBlockBytes + 1] = {};
  const size_t got = std::fread(header, 1, kUserBlockBytes, f.get());
  if (std::strncmp(header, kMagicPrefix, sizeof(kMagicPrefix) - 1) != 0) return false;
  HARMODT_REQUIRE(
      got == static_cast<size_t>(kUserBlockBytes) && std::strncmp(header, kMagic, sizeof(kMagic) - 1) == 0,
      "'{}': damaged or unknown checksum header (hint: {})", path, kReseal);
  uint64_t payload = 0;
  uint32_t crc = 0;
  const int n = std::sscanf(header + sizeof(kMagic) - 1, "payload_bytes %20" SCNu64 "\ncrc32 %8" SCNx32,
                            &payload, &crc);
  HARMODT_REQUIRE(n == 2, "'{}': damaged checksum header (hint: {})", path, kReseal);
  const int64_t size = FileSize(f.get());
  const uint64_t have = size > kUserBlockBytes ? static_cast<uint64_t>(size - kUserBlockBytes) : 0;
  HARMODT_REQUIRE(
      have >= payload,
      "'{}': file is truncated ({} of {} bytes) (hint: an interrupted copy or download? re-create it)", path,
      size, payload + kUserBlockBytes);
  HARMODT_REQUIRE(have == payload, "'{}': file has {} bytes more than when it was written (hint: {})", path,
                  have - payload, kReseal);
  uint32_t actual = 0;
  HARMODT_REQUIRE(Crc32Of(f.get(), kUserBlockBytes, payload, &actual), "'{}': read error while checking",
                  path);
  HARMODT_REQUIRE(
      actual == crc,
      "'{}': checksum mismatch (stored {:08x}, computed {:08x}): the file is corrupted or was modified "
      "after harmodt wrote it (hint: {})",
      path, crc, actual, kReseal);
  return true;
}

}  // namespace harmodt::data
