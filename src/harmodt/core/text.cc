#include "harmodt/core/text.h"

#include <algorithm>
#include <cctype>
#include <cstdint>

#include "harmodt/core/error.h"

namespace harmodt::core {

std::vector<std::string> SplitList(const std::string& text, const std::string& flag) {
  std::vector<std::string> out;
  if (text.empty()) return out;
  size_t start = 0;
  for (;;) {
    const size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    HARMODT_REQUIRE(!item.empty(), "{} '{}': empty item (expected A,B,C)", flag, text);
    out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<uint64_t> ParseSeeds(const std::string& text, const std::string& flag) {
  std::vector<uint64_t> out;
  for (const auto& item : SplitList(text, flag)) {
    const bool digits =
        std::all_of(item.begin(), item.end(), [](unsigned char c) { return std::isdigit(c); });
    HARMODT_REQUIRE(digits && item.size() <= 19, "{} '{}': '{}' is not a non-negative integer", flag, text,
                    item);
    const uint64_t v = std::stoull(item);
    HARMODT_REQUIRE(v <= static_cast<uint64_t>(INT64_MAX), "{} '{}': seed {} is above {}", flag, text, item,
                    INT64_MAX);
    HARMODT_REQUIRE(std::find(out.begin(), out.end(), v) == out.end(), "{} '{}': seed {} repeats", flag, text,
                    v);
    out.push_back(v);
  }
  HARMODT_REQUIRE(!out.empty(), "{}: give at least one seed", flag);
  return out;
}

std::string Count(int64_t n, const std::string& noun) {
  return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

}  // namespace harmodt::core
