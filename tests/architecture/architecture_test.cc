// The layering rule: every `#include "harmodt/X/..."` in src/harmodt/M/ follows an edge M -> X of
// module_edges.txt, every module folder is listed there, the edges form no cycle, and the edge table
// of docs/architecture.md says the same as the list.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Edges = std::map<std::string, std::set<std::string>>;

const std::string kRoot = HARMODT_SOURCE_DIR;

// module_edges.txt: "module: dep dep ..." lines; '#' starts a comment.
Edges ReadEdges() {
  Edges e;
  std::ifstream in(kRoot + "/tests/architecture/module_edges.txt");
  EXPECT_TRUE(in) << "tests/architecture/module_edges.txt is missing";
  for (std::string line; std::getline(in, line);) {
    line = line.substr(0, line.find('#'));
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::istringstream deps(line.substr(colon + 1));
    std::string m = line.substr(0, colon), d;
    m.erase(0, m.find_first_not_of(' '));
    auto& set = e[m];
    while (deps >> d) set.insert(d);
  }
  return e;
}

TEST(Architecture, EdgeListIsReadable) {
  const Edges e = ReadEdges();
  ASSERT_TRUE(e.count("core"));
  EXPECT_TRUE(e.at("core").empty());
  for (const auto& [m, deps] : e)
    for (const auto& d : deps) EXPECT_TRUE(e.count(d)) << m << " -> " << d << ": " << d << " is not a module";
}

TEST(Architecture, EveryModuleFolderIsListed) {
  const Edges e = ReadEdges();
  for (const auto& dir : fs::directory_iterator(kRoot + "/src/harmodt")) {
    if (!dir.is_directory()) continue;
    EXPECT_TRUE(e.count(dir.path().filename().string())) << "src/harmodt/" << dir.path().filename().string()
                                                         << " is not in tests/architecture/module_edges.txt";
  }
}

TEST(Architecture, EveryIncludeFollowsAnAllowedEdge) {
  const Edges e = ReadEdges();
  const std::regex include(R"re(^\s*#\s*include\s*"harmodt/([a-z_]+)/)re");
  int checked = 0;
  for (const auto& f : fs::recursive_directory_iterator(kRoot + "/src/harmodt")) {
    if (!f.is_regular_file()) continue;
    const fs::path rel = fs::relative(f.path(), kRoot + "/src/harmodt");
    const std::string m = rel.begin()->string();
    std::ifstream in(f.path());
    int n = 0;
    for (std::string line; std::getline(in, line);) {
      ++n;
      std::smatch s;
      if (!std::regex_search(line, s, include)) continue;
      ++checked;
      const std::string x = s[1];
      EXPECT_TRUE(x == m || (e.count(m) && e.at(m).count(x)))
          << "src/harmodt/" << rel.string() << ":" << n << " includes harmodt/" << x << "/, but " << m
          << " -> " << x << " is not an allowed edge (tests/architecture/module_edges.txt)";
    }
  }
  EXPECT_GT(checked, 100);  // the walk found the sources
}

TEST(Architecture, EdgesFormNoCycle) {
  const Edges e = ReadEdges();
  std::map<std::string, int> state;  // 0 unvisited, 1 on the path, 2 done
  std::vector<std::string> path;
  std::function<void(const std::string&)> visit = [&](const std::string& m) {
    state[m] = 1;
    path.push_back(m);
    if (e.count(m))
      for (const auto& d : e.at(m)) {
        if (state[d] == 1) {
          std::string cycle;
          for (const auto& p : path) cycle += p + " -> ";
          ADD_FAILURE() << "cycle: " << cycle << d;
        } else if (state[d] == 0) {
          visit(d);
        }
      }
    path.pop_back();
    state[m] = 2;
  };
  for (const auto& [m, deps] : e)
    if (state[m] == 0) visit(m);
}

// The rows "| module | includes |" of docs/architecture.md's edge table, one module per row.
TEST(Architecture, DocsTableMatchesTheList) {
  std::ifstream in(kRoot + "/docs/architecture.md");
  ASSERT_TRUE(in);
  Edges doc;
  const std::regex row(R"re(^\| `([a-z_]+)` \| ([a-z_, ]*|\(none\)) \|$)re");
  for (std::string line; std::getline(in, line);) {
    std::smatch s;
    if (!std::regex_match(line, s, row)) continue;
    auto& set = doc[s[1]];
    std::string deps = s[2];
    if (deps == "(none)") continue;
    std::istringstream d(std::regex_replace(deps, std::regex(","), " "));
    for (std::string x; d >> x;) set.insert(x);
  }
  EXPECT_EQ(doc, ReadEdges())
      << "docs/architecture.md's edge table differs from tests/architecture/module_edges.txt";
}

}  // namespace
