// CRC-32 user-block header of harmodt HDF5 files (see hdf5_checksum.h, docs/data-format.md).
#include "harmodt/data/hdf5_checksum.h"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "harmodt/core/error.h"
#include "harmodt/data/text_check.h"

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

// Offset of the HDF5 superblock signature where libhdf5 looks for it (0, 512, 1024, 2048, ...),
// or -1 if there is none.
int64_t FindHdf5Signature(FILE* f, int64_t size) {
  static const unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  for (int64_t at = 0; at + 8 <= size; at = at == 0 ? kUserBlockBytes : 2 * at) {
    unsigned char buf[8];
    if (std::fseek(f, static_cast<long>(at), SEEK_SET) != 0 || std::fread(buf, 1, 8, f) != 8) return -1;
    if (std::memcmp(buf, kSignature, 8) == 0) return at;
  }
  return -1;
}

struct Header {
  uint64_t payload = 0;  // valid when !overflow
  bool overflow = false;
  std::string payload_text;
  uint32_t crc = 0;
};

// Parses the exact layout SealHdf5Checksum writes: magic, "payload_bytes " and 20 decimal digits,
// "crc32 " and 8 hex digits, each line ending in '\n', then zeros to the end of the user block.
Header ParseHeader(const std::string& path, const char* b, size_t got) {
  const auto damaged = [&](const std::string& what) {
    core::FailUsage("'{}': damaged checksum header: {} (hint: {})", path, what, kReseal);
  };
  if (got < static_cast<size_t>(kUserBlockBytes))
    damaged(
        fmt::format("the file has only {} bytes, less than the {}-byte user block", got, kUserBlockBytes));
  const std::string s(b, kUserBlockBytes);
  const size_t magic = sizeof(kMagic) - 1;
  if (s.compare(0, magic, kMagic) != 0)
    damaged(fmt::format("first line is '{}', expected '{}' (or a newer harmodt wrote it)",
                        Printable(s.substr(0, s.find('\n'))), Printable(std::string(kMagic, magic - 1))));
  const auto field = [&](size_t at, const char* key, size_t digits, bool hex) {
    const size_t k = std::strlen(key);
    const std::string value = s.substr(at + k, digits);
    if (s.compare(at, k, key) != 0) damaged(fmt::format("expected '{}' at byte {}", Printable(key), at));
    const bool ok = std::all_of(value.begin(), value.end(), [&](char c) {
      return (c >= '0' && c <= '9') || (hex && c >= 'a' && c <= 'f');  // as written: lower case
    });
    if (!ok || s[at + k + digits] != '\n')
      damaged(fmt::format("{}field '{}' is not {} {} digits and a newline", key,
                          Printable(s.substr(at + k, digits + 1)), digits,
                          hex ? "lower-case hex" : "decimal"));
    return value;
  };
  const size_t line2 = magic, line3 = line2 + 14 + 20 + 1, end = line3 + 6 + 8 + 1;
  const std::string payload = field(line2, "payload_bytes ", 20, false);
  const std::string crc = field(line3, "crc32 ", 8, true);
  for (size_t i = end; i < s.size(); ++i)
    if (s[i] != '\0')
      damaged(fmt::format("byte {} of the user block is {:#04x}, expected 0", i, s[i] & 0xff));
  Header h;
  h.payload_text = payload;
  for (char c : payload) {
    const uint64_t digit = static_cast<uint64_t>(c - '0');
    h.overflow = h.overflow || h.payload > (UINT64_MAX - digit) / 10;
    h.payload = 10 * h.payload + digit;
  }
  h.crc = static_cast<uint32_t>(std::stoul(crc, nullptr, 16));
  return h;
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
  const int64_t size = FileSize(f.get());
  HARMODT_REQUIRE(size >= 0 && std::fseek(f.get(), 0, SEEK_SET) == 0, "'{}': cannot read: {}", path,
                  std::strerror(errno));
  char header[kUserBlockBytes] = {};
  const size_t got = std::fread(header, 1, kUserBlockBytes, f.get());
  const int64_t superblock = FindHdf5Signature(f.get(), size);
  if (superblock == 0) return false;  // no user block: a plain HDF5 file (h5py), read unsealed
  const bool has_magic =
      got >= sizeof(kMagicPrefix) - 1 && std::memcmp(header, kMagicPrefix, sizeof(kMagicPrefix) - 1) == 0;
  if (superblock < 0 && !has_magic) return false;  // not HDF5 at all; the caller says so
  // A user block (the HDF5 data starts at 512, 1024, ...) or a harmodt magic: it must be a valid
  // header, else a damaged magic would turn off the CRC check.
  HARMODT_REQUIRE(has_magic,
                  "'{}': damaged checksum header: the {}-byte user block before the HDF5 data does not "
                  "start with '{}' (hint: {})",
                  path, superblock, kMagicPrefix, kReseal);
  const Header h = ParseHeader(path, header, got);
  const uint64_t have = size > kUserBlockBytes ? static_cast<uint64_t>(size - kUserBlockBytes) : 0;
  HARMODT_REQUIRE(!h.overflow && h.payload <= static_cast<uint64_t>(INT64_MAX - kUserBlockBytes),
                  "'{}': damaged checksum header: payload_bytes {} is out of range for a file of {} bytes "
                  "(hint: {})",
                  path, h.payload_text, size, kReseal);
  if (have != h.payload) {
    // A wrong size with a matching CRC of what is there: the header's size field was damaged.
    uint32_t actual = 0;
    const bool intact = Crc32Of(f.get(), kUserBlockBytes, have, &actual) && actual == h.crc;
    HARMODT_REQUIRE(!intact,
                    "'{}': damaged checksum header: payload_bytes {} does not match the {} bytes after the "
                    "user block, whose CRC-32 {:08x} is the stored one (hint: {})",
                    path, h.payload, have, actual, kReseal);
    HARMODT_REQUIRE(have >= h.payload,
                    "'{}': file is truncated ({} of {} bytes) (hint: an interrupted copy or download? "
                    "re-create it)",
                    path, size, h.payload + kUserBlockBytes);
    core::FailUsage("'{}': file has {} bytes more than when it was written (hint: {})", path,
                    have - h.payload, kReseal);
  }
  uint32_t actual = 0;
  HARMODT_REQUIRE(Crc32Of(f.get(), kUserBlockBytes, h.payload, &actual), "'{}': read error while checking",
                  path);
  HARMODT_REQUIRE(
      actual == h.crc,
      "'{}': checksum mismatch (stored {:08x}, computed {:08x}): the file is corrupted or was modified "
      "after harmodt wrote it (hint: {})",
      path, h.crc, actual, kReseal);
  return true;
}

}  // namespace harmodt::data
