// A SAC learning curve (FILE.h5.curve.jsonl) for comparisons between runs: each line without its
// wall-clock fields (time_s, perf/SPS), which differ from run to run while the rest must not.
#pragma once
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace harmodt::testing {

inline std::vector<std::string> CurveWithoutTimes(const std::string& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) {
    nlohmann::json j = nlohmann::json::parse(l);
    j.erase("time_s");
    j.erase("perf/SPS");
    out.push_back(j.dump());
  }
  return out;
}

}  // namespace harmodt::testing
