// Text that comes from a data file (attribute strings, member and group names) shown in a message
// or kept in a Dataset: non-printable bytes escaped, and a UTF-8 and control-character check.
#pragma once
#include <string>

namespace harmodt::data {

// Longest task name, task parameter name or label (family, collector, quality) a dataset may hold.
inline constexpr size_t kMaxNameBytes = 256;

// `s` with every byte outside printable ASCII shown as \xNN, so that a message stays one line
// and a terminal receives no control bytes.
std::string Printable(const std::string& s);

// Empty when `s` is valid UTF-8 without control characters (U+0000-U+001F, U+007F) and at most
// `max_bytes` long; otherwise what is wrong ("byte 0xff at offset 3 is not valid UTF-8").
std::string TextProblem(const std::string& s, size_t max_bytes);

}  // namespace harmodt::data
