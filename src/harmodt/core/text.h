// Small parsers of command-line text, one each, shared by every command: comma lists and seed
// lists. Errors are UsageErrors naming the flag and the bad item.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace harmodt::core {

// Splits "a,b,c" at commas. Every item must be non-empty ("0.1,,0.2" and a trailing comma are
// refused, naming `flag`). An empty text gives an empty list.
std::vector<std::string> SplitList(const std::string& text, const std::string& flag);

// Comma-separated non-negative integer seeds ("0,1,2") up to INT64_MAX, at least one, none repeated.
std::vector<uint64_t> ParseSeeds(const std::string& text, const std::string& flag = "--seeds");

// "1 head", "8 heads": a count with its noun in the right number (regular plurals only).
std::string Count(int64_t n, const std::string& noun);

}  // namespace harmodt::core
