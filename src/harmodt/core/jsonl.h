// The one JSON-lines reader: metrics.jsonl, eval_history.jsonl and the like. A line that does not
// parse as a JSON object (a torn last line after a crash, a blank line) is skipped.
#pragma once
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace harmodt::core {

// Calls fn(record) for each JSON object line of `path`, in order; a missing file has no lines.
void ForEachJsonLine(const std::string& path, const std::function<void(const nlohmann::json&)>& fn);

}  // namespace harmodt::core
