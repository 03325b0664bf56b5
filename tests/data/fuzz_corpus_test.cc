// The corrupted-input corpus of scripts/fuzz_corpus.sh, run in-process: every case is read (data
// stats: ReadHdf5; import: ImportNpzDir + WriteHdf5, as the CLI does) in a child process of its own,
// so a crash or hang of the reader is counted instead of ending the run. Skipped unless
// HARMODT_FUZZ_MANIFEST names the corpus manifest (the script sets it); HARMODT_FUZZ_RESULTS, if
// set, receives one line per case. A refusal counts as correct only when its message names the
// file, is one printable line and holds the case's expected text.
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "data_test_util.h"
#include "harmodt/core/isolated.h"
#include "harmodt/data/hdf5_io.h"
#include "harmodt/data/npz_import.h"

namespace harmodt::data {
namespace {

using Kind = core::IsolatedOutcome::Kind;

struct Case {
  std::string id, cmd, input, expect, contains;  // `contains`: text the refusal must hold ("" any)
};

std::vector<Case> ReadManifest(const std::string& path) {
  std::ifstream in(path);
  std::vector<Case> cases;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    Case c;
    std::getline(s, c.id, '\t');
    std::getline(s, c.cmd, '\t');
    std::getline(s, c.input, '\t');
    std::getline(s, c.expect, '\t');
    std::getline(s, c.contains, '\t');
    if (!c.input.empty()) cases.push_back(c);
  }
  return cases;
}

// The class of a refusal: its message must name the file, be one line of printable bytes (member
// names and headers echoed escaped), hold the expected text, and be expected at all.
std::string RefusalClass(const Case& c, const std::string& named, const std::string& msg) {
  if (msg.find(named) == std::string::npos) return "refused-unnamed";
  if (msg.find('\n') != std::string::npos) return "refused-multiline";
  const bool raw = std::any_of(msg.begin(), msg.end(), [](char ch) { return ch >= 0 && ch < 0x20; });
  if (raw) return "refused-raw-bytes";
  if (!c.contains.empty() && msg.find(c.contains) == std::string::npos) return "refused-wrong-message";
  if (c.expect == "read") return "unexpected-refusal";
  if (msg.find("the HDF5 library failed reading its metadata") != std::string::npos)
    return "refused-isolated";
  return "refused";
}

// The case folder DIR of an import case (its input is DIR/t/0.npz).
std::string ImportDir(const Case& c) {
  return std::filesystem::path(c.input).parent_path().parent_path().string();
}

TEST(FuzzCorpus, EveryCaseReadsOrIsRefusedNamingTheFile) {
  const char* manifest = std::getenv("HARMODT_FUZZ_MANIFEST");
  if (manifest == nullptr) GTEST_SKIP() << "HARMODT_FUZZ_MANIFEST is not set (run scripts/fuzz_corpus.sh)";
  const std::vector<Case> cases = ReadManifest(manifest);
  ASSERT_FALSE(cases.empty()) << manifest;
  const char* results_path = std::getenv("HARMODT_FUZZ_RESULTS");
  std::ofstream results;
  if (results_path) results.open(results_path);
  std::map<std::string, int> count;
  std::vector<std::string> problems;
  double slowest = 0;
  for (const Case& c : cases) {
    const core::IsolatedOutcome out = core::RunIsolated(
        [&] {
          if (c.cmd == "stats") {
            ReadHdf5(c.input);
          } else {
            const std::string dir = ImportDir(c);
            WriteHdf5(dir + "/out.h5", ImportNpzDir(dir, NpzImportOptions{}));
          }
        },
        120);
    slowest = std::max(slowest, out.seconds);
    std::string cls;
    switch (out.kind) {
      case Kind::kOk:
        cls = c.expect == "refuse" ? "unexpected-read" : "read";
        break;
      case Kind::kUsageError:
        cls = RefusalClass(c, c.cmd == "stats" ? c.input : ImportDir(c), out.message);
        break;
      case Kind::kOtherError:
        cls = "other-exception";
        break;
      case Kind::kCrashed:
        cls = "crash";
        break;
      case Kind::kTimedOut:
        cls = "hang";
        break;
    }
    if (c.cmd == "import") std::filesystem::remove(ImportDir(c) + "/out.h5");
    ++count[cls];
    std::string msg = out.message.substr(0, 300);
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    if (results.is_open())
      results << c.id << '\t' << cls << '\t' << static_cast<int>(out.seconds * 1000) << '\t' << c.input
              << '\t' << msg << '\n';
    if (cls != "read" && cls != "refused" && cls != "refused-isolated")
      problems.push_back(c.id + " " + cls + " " + c.input + ": " + msg);
  }
  std::printf("fuzz corpus: %zu cases, slowest %.1f s\n", cases.size(), slowest);
  for (const auto& [k, n] : count) std::printf("  %-20s %6d\n", k.c_str(), n);
  for (const auto& p : problems) ADD_FAILURE() << p;
}

}  // namespace
}  // namespace harmodt::data
