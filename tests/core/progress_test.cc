// The progress line carries the bar, the counts, the ETA and the latest metrics.
#include "harmodt/core/progress.h"

#include <gtest/gtest.h>

namespace harmodt::core {
namespace {

TEST(Progress, LineShowsCountsEtaAndTheMetrics) {
  Progress p("train harmodt-f", 200, /*log_every_s=*/1e9);
  p.Update(0);
  p.Update(50, "loss 0.1234 lr 3.00e-04 eval 0.500");
  const std::string line = p.Line(false);
  EXPECT_EQ(line.rfind("train harmodt-f [######..................] 50/200 ", 0), 0u) << line;
  EXPECT_NE(line.find(" ETA "), std::string::npos) << line;
  // The metrics end the line, after two spaces (they were dropped once by a short format string).
  const std::string tail = "  loss 0.1234 lr 3.00e-04 eval 0.500";
  ASSERT_GE(line.size(), tail.size());
  EXPECT_EQ(line.substr(line.size() - tail.size()), tail) << line;
  EXPECT_NE(p.Line(true).find(" took "), std::string::npos);
  Progress bare("collect", 10, 1e9);
  bare.Update(3);
  EXPECT_NE(bare.Line(false).back(), ' ')
      << "no trailing spaces without metrics: '" << bare.Line(false) << "'";
}

TEST(Progress, FormatDuration) {
  EXPECT_EQ(Progress::FormatDuration(12.34), "12.3s");
  EXPECT_EQ(Progress::FormatDuration(185), "3m05s");
  EXPECT_EQ(Progress::FormatDuration(3720), "1h02m");
  EXPECT_EQ(Progress::FormatDuration(-1), "?");
}

}  // namespace
}  // namespace harmodt::core
