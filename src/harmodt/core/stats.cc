#include "harmodt/core/stats.h"

#include <cmath>

namespace harmodt::core {

double Std(const std::vector<double>& x) {
  const double m = Mean(x);
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return x.empty() ? std::nan("") : std::sqrt(s / static_cast<double>(x.size()));
}

}  // namespace harmodt::core
