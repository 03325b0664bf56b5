#include "harmodt/core/jsonl.h"

#include <fstream>
#include <nlohmann/json.hpp>

namespace harmodt::core {

void ForEachJsonLine(const std::string& path, const std::function<void(const nlohmann::json&)>& fn) {
  std::ifstream in(path);
  std::string line;
  while (in && std::getline(in, line)) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (!j.is_discarded() && j.is_object()) fn(j);
  }
}

}  // namespace harmodt::core
