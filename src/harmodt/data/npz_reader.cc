// .npz = zip archive (central directory + local headers, optional zip64) of .npy members;
// .npy = magic, version, a Python-dict header ({'descr', 'fortran_order', 'shape'}), raw data.
// Every offset and size is bounds-checked, so corrupted input throws UsageError, never crashes.
#include "harmodt/data/npz_reader.h"

#include <zlib.h>

#include <cctype>
#include <cstring>
#include <fstream>
#include <sstream>

#include "harmodt/core/error.h"

namespace harmodt::data {
namespace {

constexpr char kNpyHint[] = "save it with numpy.savez / numpy.savez_compressed from a C-order numeric array";
constexpr char kZipHint[] = "the file may be truncated or corrupted; re-create it with numpy.savez";

// ================================================================ .npy header

// A tiny parser for the header's Python dict literal.
class DictParser {
 public:
  DictParser(const std::string& s, const std::string& what) : s_(s), what_(what) {}

  void Expect(char c) {
    SkipSpace();
    if (pos_ >= s_.size() || s_[pos_] != c) Bad(fmt::format("expected '{}'", c));
    ++pos_;
  }
  bool Peek(char c) {
    SkipSpace();
    return pos_ < s_.size() && s_[pos_] == c;
  }
  std::string String() {
    SkipSpace();
    if (pos_ >= s_.size() || (s_[pos_] != '\'' && s_[pos_] != '"')) Bad("expected a quoted string");
    const char q = s_[pos_++];
    const size_t end = s_.find(q, pos_);
    if (end == std::string::npos) Bad("unterminated string");
    std::string out = s_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return out;
  }
  bool Bool() {
    SkipSpace();
    if (s_.compare(pos_, 4, "True") == 0) return pos_ += 4, true;
    if (s_.compare(pos_, 5, "False") == 0) return pos_ += 5, false;
    Bad("expected True or False");
  }
  std::vector<int64_t> IntTuple() {
    Expect('(');
    std::vector<int64_t> v;
    while (!Peek(')')) {
      v.push_back(Int());
      if (!Peek(')')) Expect(',');
      if (v.size() > 16) Bad("shape has too many dimensions");
    }
    Expect(')');
    return v;
  }
  [[noreturn]] void Bad(const std::string& why) const {
    core::FailUsage("{}: bad .npy header ({} at character {} of \"{}\") (hint: {})", what_, why, pos_,
                    s_.substr(0, 120), kNpyHint);
  }

 private:
  void SkipSpace() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  int64_t Int() {
    SkipSpace();
    size_t start = pos_;
    while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    if (pos_ == start) Bad("expected a non-negative integer");
    if (pos_ - start > 15) Bad("dimension too large");
    return std::stoll(s_.substr(start, pos_ - start));
  }
  const std::string& s_;
  const std::string& what_;
  size_t pos_ = 0;
};

struct NpyHeader {
  std::string descr;
  bool fortran = false;
  bool has_descr = false, has_fortran = false, has_shape = false;
  std::vector<int64_t> shape;
};

NpyHeader ParseHeaderDict(const std::string& text, const std::string& what) {
  DictParser p(text, what);
  NpyHeader h;
  p.Expect('{');
  while (!p.Peek('}')) {
    const std::string key = p.String();
    p.Expect(':');
    if (key == "descr") {
      if (p.Peek('[')) p.Bad("structured dtypes are not supported");
      h.descr = p.String(), h.has_descr = true;
    } else if (key == "fortran_order") {
      h.fortran = p.Bool(), h.has_fortran = true;
    } else if (key == "shape") {
      h.shape = p.IntTuple(), h.has_shape = true;
    } else {
      p.Bad(fmt::format("unexpected key '{}'", key));
    }
    if (!p.Peek('}')) p.Expect(',');
  }
  p.Expect('}');
  if (!h.has_descr || !h.has_fortran || !h.has_shape)
    p.Bad("needs the keys 'descr', 'fortran_order' and 'shape'");
  return h;
}

// Parses a dtype string like "<f4", "|b1", ">i8" into kind, size and byte order.
void ParseDescr(const std::string& d, const std::string& what, NpyArray* a, bool* swap) {
  if (d.size() >= 2 && d[1] == 'O')
    core::FailUsage("{}: object (pickled) arrays are not supported (hint: {})", what, kNpyHint);
  const bool shaped = d.size() >= 3 && d[0] != '\0' && std::strchr("<>|=", d[0]) &&
                      std::isdigit(static_cast<unsigned char>(d[2]));
  if (!shaped) core::FailUsage("{}: dtype '{}' is not supported (hint: {})", what, d, kNpyHint);
  a->kind = d[1];
  a->item_bytes = std::atoi(d.c_str() + 2);
  const int n = a->item_bytes;
  const bool ok = (a->kind == 'f' && (n == 4 || n == 8)) || (a->kind == 'b' && n == 1) ||
                  ((a->kind == 'i' || a->kind == 'u') && (n == 1 || n == 2 || n == 4 || n == 8));
  if (!ok || d.size() != 2 + std::to_string(n).size())
    core::FailUsage(
        "{}: dtype '{}' is not supported (bool, int8-64, uint8-64, float32, float64 are) (hint: {})", what, d,
        kNpyHint);
  static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "npz reader assumes a little-endian host");
  *swap = d[0] == '>' && n > 1;
}

template <typename T>
double LoadAs(const unsigned char* p, int n, bool swap) {
  unsigned char b[8];
  for (int i = 0; i < n; ++i) b[i] = swap ? p[n - 1 - i] : p[i];
  T v;
  std::memcpy(&v, b, sizeof(T));
  return static_cast<double>(v);
}

double LoadValue(const unsigned char* p, char kind, int n, bool swap) {
  if (kind == 'f') return n == 4 ? LoadAs<float>(p, n, swap) : LoadAs<double>(p, n, swap);
  if (kind == 'b' || kind == 'u') {
    switch (n) {
      case 1:
        return LoadAs<uint8_t>(p, n, swap);
      case 2:
        return LoadAs<uint16_t>(p, n, swap);
      case 4:
        return LoadAs<uint32_t>(p, n, swap);
      default:
        return LoadAs<uint64_t>(p, n, swap);
    }
  }
  switch (n) {
    case 1:
      return LoadAs<int8_t>(p, n, swap);
    case 2:
      return LoadAs<int16_t>(p, n, swap);
    case 4:
      return LoadAs<int32_t>(p, n, swap);
    default:
      return LoadAs<int64_t>(p, n, swap);
  }
}

uint32_t Le(const std::string& b, size_t pos, int n) {
  uint32_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[pos + i]);
  return v;
}

uint64_t Le64(const std::string& b, size_t pos) {
  return static_cast<uint64_t>(Le(b, pos, 4)) | (static_cast<uint64_t>(Le(b, pos + 4, 4)) << 32);
}

// ================================================================ zip

struct ZipEntry {
  std::string name;
  uint16_t flags = 0, method = 0;
  uint32_t crc = 0;
  uint64_t comp = 0, uncomp = 0, local = 0;
};

class ZipReader {
 public:
  ZipReader(const std::string& path, std::string bytes) : path_(path), b_(std::move(bytes)) {}

  std::vector<ZipEntry> Entries() {
    uint64_t count = 0, cd_size = 0, cd_off = 0;
    FindDirectory(&count, &cd_size, &cd_off);
    std::vector<ZipEntry> out;
    uint64_t pos = cd_off;
    for (uint64_t i = 0; i < count; ++i) out.push_back(ReadCentral(&pos));
    return out;
  }

  std::string Extract(const ZipEntry& e) {
    Need(e.local, 30, "local header of " + e.name);
    if (Le(b_, e.local, 4) != 0x04034b50) Bad("bad local header signature of member '" + e.name + "'");
    const uint64_t data = e.local + 30 + Le(b_, e.local + 26, 2) + Le(b_, e.local + 28, 2);
    Need(data, e.comp, "data of " + e.name);
    if (e.flags & 1) Bad("member '" + e.name + "' is encrypted");
    if (e.uncomp > (uint64_t{1} << 32) || e.uncomp > e.comp * 1100 + (1 << 20))
      Bad(fmt::format("member '{}' claims an implausible size {}", e.name, e.uncomp));
    std::string out;
    if (e.method == 0) {
      if (e.comp != e.uncomp) Bad("stored member '" + e.name + "' has different packed and unpacked sizes");
      out = b_.substr(data, e.comp);
    } else if (e.method == 8) {
      out = Inflate(data, e);
    } else {
      Bad(fmt::format("member '{}' uses compression method {} (only stored and deflate are supported)",
                      e.name, e.method));
    }
    const uint32_t crc = static_cast<uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(out.data()), static_cast<uInt>(out.size())));
    if (crc != e.crc) Bad(fmt::format("CRC mismatch in member '{}' (corrupted data)", e.name));
    return out;
  }

 private:
  [[noreturn]] void Bad(const std::string& why) const {
    core::FailUsage("'{}': not a valid .npz (zip) file: {} (hint: {})", path_, why, kZipHint);
  }
  void Need(uint64_t pos, uint64_t n, const std::string& what) const {
    if (pos > b_.size() || n > b_.size() - pos) Bad(what + " lies beyond the end of the file (truncated?)");
  }

  void FindDirectory(uint64_t* count, uint64_t* cd_size, uint64_t* cd_off) {
    if (b_.size() < 22) Bad("too short for a zip file");
    size_t eocd = std::string::npos;
    const size_t lo = b_.size() > 22 + 65535 ? b_.size() - 22 - 65535 : 0;
    for (size_t p = b_.size() - 22 + 1; p-- > lo;) {
      if (Le(b_, p, 4) == 0x06054b50 && p + 22 + Le(b_, p + 20, 2) == b_.size()) {
        eocd = p;
        break;
      }
    }
    if (eocd == std::string::npos) Bad("no end-of-central-directory record (truncated, or not a zip file)");
    *count = Le(b_, eocd + 10, 2);
    *cd_size = Le(b_, eocd + 12, 4);
    *cd_off = Le(b_, eocd + 16, 4);
    if (*count == 0xFFFF || *cd_size == 0xFFFFFFFF || *cd_off == 0xFFFFFFFF)
      ReadZip64End(eocd, count, cd_size, cd_off);
    Need(*cd_off, *cd_size, "central directory");
    if (*count > *cd_size / 46) Bad("central directory entry count does not fit its size");
  }

  void ReadZip64End(size_t eocd, uint64_t* count, uint64_t* cd_size, uint64_t* cd_off) {
    if (eocd < 20 || Le(b_, eocd - 20, 4) != 0x07064b50) Bad("missing zip64 end-of-directory locator");
    const uint64_t rec = Le64(b_, eocd - 20 + 8);
    Need(rec, 56, "zip64 end-of-directory record");
    if (Le(b_, rec, 4) != 0x06064b50) Bad("bad zip64 end-of-directory signature");
    *count = Le64(b_, rec + 32);
    *cd_size = Le64(b_, rec + 40);
    *cd_off = Le64(b_, rec + 48);
  }

  ZipEntry ReadCentral(uint64_t* pos) {
    Need(*pos, 46, "central directory entry");
    const uint64_t p = *pos;
    if (Le(b_, p, 4) != 0x02014b50) Bad("bad central directory signature");
    ZipEntry e;
    e.flags = static_cast<uint16_t>(Le(b_, p + 8, 2));
    e.method = static_cast<uint16_t>(Le(b_, p + 10, 2));
    e.crc = Le(b_, p + 16, 4);
    e.comp = Le(b_, p + 20, 4);
    e.uncomp = Le(b_, p + 24, 4);
    e.local = Le(b_, p + 42, 4);
    const uint32_t n = Le(b_, p + 28, 2), m = Le(b_, p + 30, 2), k = Le(b_, p + 32, 2);
    Need(p + 46, uint64_t{n} + m + k, "central directory entry name");
    e.name = b_.substr(p + 46, n);
    ReadZip64Extra(p + 46 + n, m, &e);
    *pos = p + 46 + n + m + k;
    return e;
  }

  // Replaces 0xFFFFFFFF sizes/offset by the zip64 extra field's 8-byte values (in that order).
  void ReadZip64Extra(uint64_t q, uint32_t len, ZipEntry* e) {
    const uint64_t end = q + len;
    while (q + 4 <= end) {
      const uint32_t id = Le(b_, q, 2), sz = Le(b_, q + 2, 2);
      if (q + 4 + sz > end) Bad("bad extra field in the central directory");
      if (id == 1) {
        uint64_t r = q + 4;
        for (uint64_t* f : {&e->uncomp, &e->comp, &e->local}) {
          if (*f != 0xFFFFFFFF) continue;
          if (r + 8 > q + 4 + sz) Bad("short zip64 extra field");
          *f = Le64(b_, r);
          r += 8;
        }
      }
      q += 4 + sz;
    }
  }

  std::string Inflate(uint64_t data, const ZipEntry& e) {
    std::string out(e.uncomp, '\0');
    z_stream zs{};
    if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) Bad("zlib init failed");
    zs.next_in = reinterpret_cast<Bytef*>(b_.data() + data);
    zs.avail_in = static_cast<uInt>(e.comp);
    zs.next_out = reinterpret_cast<Bytef*>(out.data());
    zs.avail_out = static_cast<uInt>(out.size());
    const int rc = inflate(&zs, Z_FINISH);
    const uint64_t produced = zs.total_out;
    inflateEnd(&zs);
    if (rc != Z_STREAM_END || produced != e.uncomp)
      Bad(fmt::format("member '{}' does not inflate to its declared size (zlib: {})", e.name,
                      zs.msg ? zs.msg : std::to_string(rc)));
    return out;
  }

  std::string path_;
  std::string b_;
};

std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  HARMODT_REQUIRE(in.good(), "'{}': cannot open (hint: check the path)", path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

NpyArray ParseNpy(const std::string& b, const std::string& what) {
  HARMODT_REQUIRE(b.size() >= 10 && b.compare(0, 6, "\x93NUMPY") == 0,
                  "{}: not a .npy array (bad magic) (hint: {})", what, kNpyHint);
  const int major = static_cast<unsigned char>(b[6]);
  HARMODT_REQUIRE(major >= 1 && major <= 3, "{}: unknown .npy format version {} (hint: {})", what, major,
                  kNpyHint);
  const size_t start = major == 1 ? 10 : 12;
  HARMODT_REQUIRE(b.size() >= start, "{}: truncated .npy header", what);
  const size_t hlen = Le(b, 8, major == 1 ? 2 : 4);
  HARMODT_REQUIRE(hlen <= b.size() - start, "{}: .npy header runs past the end (truncated?)", what);
  const NpyHeader h = ParseHeaderDict(b.substr(start, hlen), what);
  NpyArray a;
  bool swap = false;
  ParseDescr(h.descr, what, &a, &swap);
  HARMODT_REQUIRE(!h.fortran,
                  "{}: Fortran-order arrays are not supported (hint: save np.ascontiguousarray(x))", what);
  a.shape = h.shape;
  uint64_t n = 1;
  for (int64_t d : a.shape) {
    HARMODT_REQUIRE(d == 0 || n <= (uint64_t{1} << 40) / static_cast<uint64_t>(d), "{}: shape too large",
                    what);
    n *= static_cast<uint64_t>(d);
  }
  const uint64_t data = b.size() - start - hlen;
  HARMODT_REQUIRE(data == n * static_cast<uint64_t>(a.item_bytes),
                  "{}: has {} data bytes but its shape and dtype need {} (truncated or corrupted)", what,
                  data, n * static_cast<uint64_t>(a.item_bytes));
  a.values.resize(n);
  const auto* p = reinterpret_cast<const unsigned char*>(b.data() + start + hlen);
  for (uint64_t i = 0; i < n; ++i) a.values[i] = LoadValue(p + i * a.item_bytes, a.kind, a.item_bytes, swap);
  return a;
}

std::map<std::string, NpyArray> ReadNpz(const std::string& path) {
  ZipReader zip(path, ReadWholeFile(path));
  std::map<std::string, NpyArray> out;
  for (const ZipEntry& e : zip.Entries()) {
    std::string key = e.name;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    HARMODT_REQUIRE(!out.count(key), "'{}': member '{}' appears twice (hint: {})", path, e.name, kZipHint);
    out[key] = ParseNpy(zip.Extract(e), fmt::format("'{}': key '{}'", path, key));
  }
  return out;
}

}  // namespace harmodt::data
