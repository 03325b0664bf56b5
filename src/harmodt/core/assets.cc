#include "harmodt/core/assets.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "harmodt/core/error.h"

namespace harmodt::core {

std::string ReadAsset(const std::string& rel) {
  if (const char* dir = std::getenv("HARMODT_ASSETS")) {
    std::ifstream in(std::string(dir) + "/" + rel, std::ios::binary);
    if (in) {
      std::stringstream ss;
      ss << in.rdbuf();
      return ss.str();
    }
  }
  const auto& all = EmbeddedAssets();
  auto it = all.find(rel);
  HARMODT_REQUIRE(it != all.end(), "asset '{}' is not embedded (rebuild after adding it under assets/)", rel);
  return it->second;
}

}  // namespace harmodt::core
