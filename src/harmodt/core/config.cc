#include "harmodt/core/config.h"

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "harmodt/core/text.h"

namespace harmodt::core {
namespace detail {

void FromText(const std::string& key, const std::string& text, bool& out) {
  if (text == "true" || text == "1" || text == "on") {
    out = true;
  } else if (text == "false" || text == "0" || text == "off") {
    out = false;
  } else {
    FailUsage("config key '{}': expected true/false, got '{}'", key, text);
  }
}

template <typename I>
static I ParseInt(const std::string& key, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  long long v = std::strtoll(text.c_str(), &end, 10);
  // Accept "1e6"-style integers too.
  if (end && *end != '\0') {
    double d = std::strtod(text.c_str(), &end);
    HARMODT_REQUIRE(end && *end == '\0' && d == static_cast<double>(static_cast<long long>(d)),
                    "config key '{}': expected an integer, got '{}'", key, text);
    v = static_cast<long long>(d);
  }
  HARMODT_REQUIRE(!text.empty() && errno == 0, "config key '{}': expected an integer, got '{}'", key, text);
  return static_cast<I>(v);
}

void FromText(const std::string& key, const std::string& text, int& out) { out = ParseInt<int>(key, text); }
void FromText(const std::string& key, const std::string& text, int64_t& out) {
  out = ParseInt<int64_t>(key, text);
}

void FromText(const std::string& key, const std::string& text, double& out) {
  char* end = nullptr;
  errno = 0;
  out = std::strtod(text.c_str(), &end);
  HARMODT_REQUIRE(!text.empty() && end && *end == '\0' && errno == 0,
                  "config key '{}': expected a number, got '{}'", key, text);
}

void FromText(const std::string& /*key*/, const std::string& text, std::string& out) { out = text; }

void FromText(const std::string& key, const std::string& text, std::vector<int>& out) {
  out.clear();
  for (const std::string& item : SplitList(text, key)) {  // empty items are refused, naming the key
    int v = 0;
    FromText(key, item, v);
    out.push_back(v);
  }
}

}  // namespace detail

Override ParseOverride(const std::string& text) {
  auto eq = text.find('=');
  auto dot = text.find('.');
  HARMODT_REQUIRE(eq != std::string::npos && dot != std::string::npos && dot < eq && dot > 0 && eq > dot + 1,
                  "--set '{}': expected group.key=value (e.g. model.preset=small)", text);
  return {text.substr(0, dot), text.substr(dot + 1, eq - dot - 1), text.substr(eq + 1)};
}

nlohmann::json ReadJsonFile(const std::string& path, const std::string& flag) {
  std::ifstream in(path);
  HARMODT_REQUIRE(in.good(), "{} '{}': cannot open file", flag, path);
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    core::FailUsage("{} '{}': not valid JSON ({})", flag, path, e.what());
  }
}

}  // namespace harmodt::core
