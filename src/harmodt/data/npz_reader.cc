// .npz = zip archive (central directory + local headers, optional zip64) of .npy members;
// .npy = magic, version, a Python-dict header ({'descr', 'fortran_order', 'shape'}), raw data.
// Every offset and size is bounds-checked, so corrupted input throws UsageError, never crashes;
// members are read from the file and inflated in pieces, so memory is the arrays plus 2 MiB.
#include "harmodt/data/npz_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <new>

#include "harmodt/core/error.h"
#include "harmodt/data/text_check.h"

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
                    Printable(s_.substr(0, 120)), kNpyHint);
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
      p.Bad(fmt::format("unexpected key '{}'", Printable(key)));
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
  if (!shaped) core::FailUsage("{}: dtype '{}' is not supported (hint: {})", what, Printable(d), kNpyHint);
  a->kind = d[1];
  a->item_bytes = std::atoi(d.c_str() + 2);
  const int n = a->item_bytes;
  const bool ok = (a->kind == 'f' && (n == 4 || n == 8)) || (a->kind == 'b' && n == 1) ||
                  ((a->kind == 'i' || a->kind == 'u') && (n == 1 || n == 2 || n == 4 || n == 8));
  if (!ok || d.size() != 2 + std::to_string(n).size())
    core::FailUsage(
        "{}: dtype '{}' is not supported (bool, int8-64, uint8-64, float32, float64 are) (hint: {})", what,
        Printable(d), kNpyHint);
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

// ================================================================ .npy stream

// The longest .npy header accepted (numpy writes a few hundred bytes; its own limit is 10000).
constexpr uint64_t kMaxNpyHeader = 1 << 16;

// Decodes one .npy blob fed in pieces: the header first, then the values straight into the
// final array, allocated once from the header's shape after the memory cap is checked.
class NpyDecoder {
 public:
  NpyDecoder(std::string what, uint64_t* budget) : what_(std::move(what)), budget_(budget) {}

  void Feed(const unsigned char* p, size_t n) {
    while (n > 0 && !have_header_) {
      const uint64_t want = HeaderBytesWanted();  // grows as the version and length become known
      const size_t take = static_cast<size_t>(std::min<uint64_t>(n, want - head_.size()));
      head_.append(reinterpret_cast<const char*>(p), take);
      p += take, n -= take;
      if (head_.size() == want) ParseHeaderIfComplete();
    }
    if (n > 0) FeedData(p, n);
  }

  NpyArray Finish() {
    HARMODT_REQUIRE(head_.size() >= 10 || have_header_, "{}: not a .npy array (too short) (hint: {})", what_,
                    kNpyHint);
    HARMODT_REQUIRE(have_header_, "{}: .npy header runs past the end (truncated?)", what_);
    const uint64_t got = filled_ * a_.item_bytes + partial_len_, need = Need();
    HARMODT_REQUIRE(got == need,
                    "{}: has {} data bytes but its shape and dtype need {} (truncated or corrupted)", what_,
                    got, need);
    return std::move(a_);
  }

 private:
  // Bytes of magic + version + length + header dict, as far as known yet.
  uint64_t HeaderBytesWanted() const {
    if (head_.size() < 10) return 10;
    const int major = static_cast<unsigned char>(head_[6]);
    const uint64_t start = major == 1 ? 10 : 12;
    if (head_.size() < start) return start;
    return start + Le(head_, 8, major == 1 ? 2 : 4);
  }

  void ParseHeaderIfComplete() {
    HARMODT_REQUIRE(head_.compare(0, 6, "\x93NUMPY") == 0, "{}: not a .npy array (bad magic) (hint: {})",
                    what_, kNpyHint);
    const int major = static_cast<unsigned char>(head_[6]);
    HARMODT_REQUIRE(major >= 1 && major <= 3, "{}: unknown .npy format version {} (hint: {})", what_, major,
                    kNpyHint);
    const size_t start = major == 1 ? 10 : 12;
    if (head_.size() < start) return;  // the 4-byte length of versions 2 and 3 is still coming
    const uint64_t hlen = Le(head_, 8, major == 1 ? 2 : 4);
    HARMODT_REQUIRE(hlen <= kMaxNpyHeader, "{}: .npy header of {} bytes is implausible (corrupted?)", what_,
                    hlen);
    if (head_.size() < start + hlen) return;
    const NpyHeader h = ParseHeaderDict(head_.substr(start, hlen), what_);
    ParseDescr(h.descr, what_, &a_, &swap_);
    HARMODT_REQUIRE(!h.fortran,
                    "{}: Fortran-order arrays are not supported (hint: save np.ascontiguousarray(x))", what_);
    a_.shape = h.shape;
    Allocate();
    have_header_ = true;
  }

  void Allocate() {
    uint64_t n = 1;
    for (int64_t d : a_.shape) {
      HARMODT_REQUIRE(d == 0 || n <= (uint64_t{1} << 40) / static_cast<uint64_t>(d), "{}: shape too large",
                      what_);
      n *= static_cast<uint64_t>(d);
    }
    const uint64_t bytes = n * kNpyValueBytes;
    if (bytes > *budget_)
      core::FailUsage(
          "{}: its array of {} values would take {:.1f} MiB in memory, over what is left of the memory cap "
          "({:.1f} MiB) (hint: a corrupted header or a zip bomb; a real episode this large needs a larger "
          "cap, `data import-npz --max-episode-mb`)",
          what_, n, static_cast<double>(bytes) / (1 << 20), static_cast<double>(*budget_) / (1 << 20));
    *budget_ -= bytes;
    a_.values.resize(n);
  }

  uint64_t Need() const { return a_.values.size() * static_cast<uint64_t>(a_.item_bytes); }

  void FeedData(const unsigned char* p, size_t n) {
    const int w = a_.item_bytes;
    if (filled_ * w + partial_len_ + n > Need())
      core::FailUsage("{}: has more data bytes than its shape and dtype need ({}) (truncated or corrupted)",
                      what_, Need());
    while (n > 0 && partial_len_ > 0) {  // an item split between two pieces
      partial_[partial_len_++] = *p++, --n;
      if (partial_len_ == w) a_.values[filled_++] = LoadValue(partial_, a_.kind, w, swap_), partial_len_ = 0;
    }
    for (; n >= static_cast<size_t>(w); p += w, n -= w)
      a_.values[filled_++] = LoadValue(p, a_.kind, w, swap_);
    for (; n > 0; --n) partial_[partial_len_++] = *p++;
  }

  std::string what_;
  uint64_t* budget_;
  std::string head_;
  bool have_header_ = false, swap_ = false;
  NpyArray a_;
  uint64_t filled_ = 0;
  unsigned char partial_[8] = {};
  int partial_len_ = 0;
};

// ================================================================ the file

// A regular file opened without blocking, read at offsets. Anything else (a FIFO, device, socket
// or directory, also behind a symlink) is refused from stat before the open, since opening some
// devices acts; and again from fstat of the descriptor, in case the path changed in between:
// O_NONBLOCK keeps that open of a FIFO from waiting for a writer, and nothing is read from it.
class InputFile {
 public:
  explicit InputFile(const std::string& path) : path_(path) {
    struct stat st {};
    HARMODT_REQUIRE(::stat(path.c_str(), &st) == 0, "'{}': cannot open: {} (hint: check the path)", path,
                    std::strerror(errno));
    RequireRegular(st);
    fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    HARMODT_REQUIRE(fd_ >= 0, "'{}': cannot open: {} (hint: check the path)", path, std::strerror(errno));
    if (::fstat(fd_, &st) != 0) st.st_mode = 0;
    if (!S_ISREG(st.st_mode)) ::close(fd_);
    RequireRegular(st);
    size_ = static_cast<uint64_t>(st.st_size);
  }
  ~InputFile() { ::close(fd_); }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  uint64_t size() const { return size_; }
  // Reads bytes [pos, pos + n), which the caller has checked lie inside the file.
  void Read(uint64_t pos, uint64_t n, char* out) const {
    while (n > 0) {
      const ssize_t got =
          ::pread(fd_, out, static_cast<size_t>(std::min<uint64_t>(n, 1 << 30)), static_cast<off_t>(pos));
      if (got < 0 && errno == EINTR) continue;
      HARMODT_REQUIRE(got > 0, "'{}': read failed at byte {}: {}", path_, pos,
                      got < 0 ? std::strerror(errno) : "the file shrank while being read");
      out += got, pos += static_cast<uint64_t>(got), n -= static_cast<uint64_t>(got);
    }
  }
  std::string Read(uint64_t pos, uint64_t n) const {
    std::string s(n, '\0');
    Read(pos, n, s.data());
    return s;
  }

 private:
  void RequireRegular(const struct stat& st) const {
    if (S_ISREG(st.st_mode)) return;
    const char* kind = S_ISFIFO(st.st_mode)   ? "a FIFO"
                       : S_ISCHR(st.st_mode)  ? "a character device"
                       : S_ISBLK(st.st_mode)  ? "a block device"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                       : S_ISDIR(st.st_mode)  ? "a directory"
                                              : "not a regular file";
    core::FailUsage(
        "'{}': is {}, not a regular file, so it is not read (hint: an .npz episode must be a file)", path_,
        kind);
  }

  std::string path_;
  int fd_ = -1;
  uint64_t size_ = 0;
};

// ================================================================ zip

struct ZipEntry {
  std::string name;  // raw bytes
  uint16_t flags = 0, method = 0;
  uint32_t crc = 0;
  uint64_t comp = 0, uncomp = 0, local = 0;
};

// Pieces in which member data are read and inflated.
constexpr uint64_t kPiece = 1 << 20;
// The central directory of an npz of a few arrays is a few hundred bytes.
constexpr uint64_t kMaxCentralDirectory = 1 << 24;

class ZipReader {
 public:
  explicit ZipReader(const std::string& path) : path_(path), f_(path) {}

  std::vector<ZipEntry> Entries() {
    uint64_t count = 0, cd_size = 0, cd_off = 0;
    FindDirectory(&count, &cd_size, &cd_off);
    cd_ = f_.Read(cd_off, cd_size);
    std::vector<ZipEntry> out;
    uint64_t pos = 0;
    for (uint64_t i = 0; i < count; ++i) out.push_back(ReadCentral(&pos));
    return out;
  }

  // Streams member `e` (CRC-checked) into `out`.
  void Extract(const ZipEntry& e, NpyDecoder* out) {
    const std::string shown = Printable(e.name);
    Need(e.local, 30, "local header of " + shown);
    const std::string local = f_.Read(e.local, 30);
    if (Le(local, 0, 4) != 0x04034b50) Bad("bad local header signature of member '" + shown + "'");
    const uint64_t data = e.local + 30 + Le(local, 26, 2) + Le(local, 28, 2);
    Need(data, e.comp, "data of " + shown);
    if (e.flags & 1) Bad("member '" + shown + "' is encrypted");
    if (e.uncomp > (uint64_t{1} << 32) || e.uncomp > e.comp * 1100 + (1 << 20))
      Bad(fmt::format("member '{}' claims an implausible size {}", shown, e.uncomp));
    uint64_t produced = 0;
    uLong crc = crc32(0L, Z_NULL, 0);
    const auto emit = [&](const unsigned char* p, size_t n) {
      produced += n;
      if (produced > e.uncomp) Bad(fmt::format("member '{}' inflates to more than its declared size", shown));
      crc = crc32(crc, p, static_cast<uInt>(n));
      out->Feed(p, n);
    };
    if (e.method == 0) {
      if (e.comp != e.uncomp) Bad("stored member '" + shown + "' has different packed and unpacked sizes");
      std::string piece;
      for (uint64_t at = 0; at < e.comp; at += kPiece) {
        piece = f_.Read(data + at, std::min(kPiece, e.comp - at));
        emit(reinterpret_cast<const unsigned char*>(piece.data()), piece.size());
      }
    } else if (e.method == 8) {
      Inflate(data, e, shown, emit);
    } else {
      Bad(fmt::format("member '{}' uses compression method {} (only stored and deflate are supported)", shown,
                      e.method));
    }
    if (produced != e.uncomp)
      Bad(fmt::format("member '{}' inflates to {} bytes, not its declared {}", shown, produced, e.uncomp));
    if (static_cast<uint32_t>(crc) != e.crc)
      Bad(fmt::format("CRC mismatch in member '{}' (corrupted data)", shown));
  }

 private:
  [[noreturn]] void Bad(const std::string& why) const {
    core::FailUsage("'{}': not a valid .npz (zip) file: {} (hint: {})", path_, why, kZipHint);
  }
  void Need(uint64_t pos, uint64_t n, const std::string& what) const {
    if (pos > f_.size() || n > f_.size() - pos) Bad(what + " lies beyond the end of the file (truncated?)");
  }
  void NeedCd(uint64_t pos, uint64_t n, const std::string& what) const {
    if (pos > cd_.size() || n > cd_.size() - pos) Bad(what + " lies beyond the central directory");
  }

  void FindDirectory(uint64_t* count, uint64_t* cd_size, uint64_t* cd_off) {
    if (f_.size() < 22) Bad("too short for a zip file");
    const uint64_t tail_at = f_.size() > 22 + 65535 ? f_.size() - 22 - 65535 : 0;
    const std::string b = f_.Read(tail_at, f_.size() - tail_at);
    size_t eocd = std::string::npos;
    for (size_t p = b.size() - 22 + 1; p-- > 0;) {
      if (Le(b, p, 4) == 0x06054b50 && p + 22 + Le(b, p + 20, 2) == b.size()) {
        eocd = p;
        break;
      }
    }
    if (eocd == std::string::npos) Bad("no end-of-central-directory record (truncated, or not a zip file)");
    *count = Le(b, eocd + 10, 2);
    *cd_size = Le(b, eocd + 12, 4);
    *cd_off = Le(b, eocd + 16, 4);
    if (*count == 0xFFFF || *cd_size == 0xFFFFFFFF || *cd_off == 0xFFFFFFFF)
      ReadZip64End(tail_at + eocd, count, cd_size, cd_off);
    Need(*cd_off, *cd_size, "central directory");
    if (*cd_size > kMaxCentralDirectory)
      Bad(fmt::format("central directory of {} bytes is implausible", *cd_size));
    if (*count > *cd_size / 46) Bad("central directory entry count does not fit its size");
  }

  void ReadZip64End(uint64_t eocd, uint64_t* count, uint64_t* cd_size, uint64_t* cd_off) {
    if (eocd < 20) Bad("missing zip64 end-of-directory locator");
    const std::string loc = f_.Read(eocd - 20, 20);
    if (Le(loc, 0, 4) != 0x07064b50) Bad("missing zip64 end-of-directory locator");
    const uint64_t at = Le64(loc, 8);
    Need(at, 56, "zip64 end-of-directory record");
    const std::string rec = f_.Read(at, 56);
    if (Le(rec, 0, 4) != 0x06064b50) Bad("bad zip64 end-of-directory signature");
    *count = Le64(rec, 32);
    *cd_size = Le64(rec, 40);
    *cd_off = Le64(rec, 48);
  }

  ZipEntry ReadCentral(uint64_t* pos) {
    NeedCd(*pos, 46, "central directory entry");
    const uint64_t p = *pos;
    const std::string& b = cd_;
    if (Le(b, p, 4) != 0x02014b50) Bad("bad central directory signature");
    ZipEntry e;
    e.flags = static_cast<uint16_t>(Le(b, p + 8, 2));
    e.method = static_cast<uint16_t>(Le(b, p + 10, 2));
    e.crc = Le(b, p + 16, 4);
    e.comp = Le(b, p + 20, 4);
    e.uncomp = Le(b, p + 24, 4);
    e.local = Le(b, p + 42, 4);
    const uint32_t n = Le(b, p + 28, 2), m = Le(b, p + 30, 2), k = Le(b, p + 32, 2);
    NeedCd(p + 46, uint64_t{n} + m + k, "central directory entry name");
    e.name = b.substr(p + 46, n);
    ReadZip64Extra(p + 46 + n, m, &e);
    *pos = p + 46 + n + m + k;
    return e;
  }

  // Replaces 0xFFFFFFFF sizes/offset by the zip64 extra field's 8-byte values (in that order).
  void ReadZip64Extra(uint64_t q, uint32_t len, ZipEntry* e) {
    const uint64_t end = q + len;
    while (q + 4 <= end) {
      const uint32_t id = Le(cd_, q, 2), sz = Le(cd_, q + 2, 2);
      if (q + 4 + sz > end) Bad("bad extra field in the central directory");
      if (id == 1) {
        uint64_t r = q + 4;
        for (uint64_t* f : {&e->uncomp, &e->comp, &e->local}) {
          if (*f != 0xFFFFFFFF) continue;
          if (r + 8 > q + 4 + sz) Bad("short zip64 extra field");
          *f = Le64(cd_, r);
          r += 8;
        }
      }
      q += 4 + sz;
    }
  }

  template <typename Emit>
  void Inflate(uint64_t data, const ZipEntry& e, const std::string& shown, const Emit& emit) {
    z_stream zs{};
    if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) Bad("zlib init failed");
    struct End {
      z_stream* z;
      ~End() { inflateEnd(z); }
    } end{&zs};
    std::string in;
    std::vector<unsigned char> out(kPiece);
    uint64_t read = 0;
    int rc = Z_OK;
    while (rc != Z_STREAM_END) {
      if (zs.avail_in == 0 && read < e.comp) {
        in = f_.Read(data + read, std::min(kPiece, e.comp - read));
        read += in.size();
        zs.next_in = reinterpret_cast<Bytef*>(in.data());
        zs.avail_in = static_cast<uInt>(in.size());
      }
      zs.next_out = out.data();
      zs.avail_out = static_cast<uInt>(out.size());
      rc = inflate(&zs, Z_NO_FLUSH);
      const size_t got = out.size() - zs.avail_out;
      if (got > 0) emit(out.data(), got);
      const bool stuck = rc == Z_BUF_ERROR && zs.avail_in == 0 && read == e.comp;
      if ((rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) || stuck)
        Bad(fmt::format("member '{}' does not inflate (zlib: {})", shown,
                        zs.msg  ? zs.msg
                        : stuck ? "the data end early"
                                : std::to_string(rc)));
    }
  }

  std::string path_;
  InputFile f_;
  std::string cd_;  // the central directory
};

}  // namespace

NpyArray ParseNpy(const std::string& b, const std::string& what, uint64_t memory_cap) {
  NpyDecoder d(what, &memory_cap);
  d.Feed(reinterpret_cast<const unsigned char*>(b.data()), b.size());
  return d.Finish();
}

std::map<std::string, NpyArray> ReadNpz(const std::string& path, uint64_t memory_cap) {
  ZipReader zip(path);
  std::map<std::string, NpyArray> out;
  for (const ZipEntry& e : zip.Entries()) {
    std::string key = e.name;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    HARMODT_REQUIRE(!out.count(key), "'{}': member '{}' appears twice (hint: {})", path, Printable(e.name),
                    kZipHint);
    try {
      NpyDecoder d(fmt::format("'{}': key '{}'", path, Printable(key)), &memory_cap);
      zip.Extract(e, &d);
      out[key] = d.Finish();
    } catch (const std::bad_alloc&) {
      core::FailUsage(
          "'{}': key '{}': out of memory while reading it (hint: free memory, or lower the cap "
          "`data import-npz --max-episode-mb`)",
          path, Printable(key));
    }
  }
  return out;
}

}  // namespace harmodt::data
