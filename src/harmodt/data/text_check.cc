// Printable escaping and the UTF-8 check of text read from data files (text_check.h).
#include "harmodt/data/text_check.h"

#include <fmt/format.h>

namespace harmodt::data {

std::string Printable(const std::string& s) {
  std::string out;
  for (unsigned char c : s)
    out += c >= 0x20 && c < 0x7f ? std::string(1, static_cast<char>(c)) : fmt::format("\\x{:02x}", c);
  return out;
}

// Length of the UTF-8 sequence starting at s[i] (1-4), or 0 when it is not a valid one
// (overlong forms, surrogates and code points above U+10FFFF are invalid).
static size_t Utf8Length(const std::string& s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  if (c < 0x80) return 1;
  size_t n = c >= 0xC2 && c <= 0xDF ? 2 : c >= 0xE0 && c <= 0xEF ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k)
    if ((b(k) & 0xC0) != 0x80) return 0;
  if ((c == 0xE0 && b(1) < 0xA0) || (c == 0xED && b(1) > 0x9F)) return 0;  // overlong, surrogate
  if ((c == 0xF0 && b(1) < 0x90) || (c == 0xF4 && b(1) > 0x8F)) return 0;  // overlong, > U+10FFFF
  return n;
}

std::string TextProblem(const std::string& s, size_t max_bytes) {
  if (s.size() > max_bytes) return fmt::format("{} bytes long, more than {}", s.size(), max_bytes);
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) return fmt::format("control byte 0x{:02x} at offset {}", c, i);
    const size_t n = Utf8Length(s, i);
    if (n == 0) return fmt::format("byte 0x{:02x} at offset {} is not valid UTF-8", c, i);
    i += n;
  }
  return "";
}

}  // namespace harmodt::data
