// Mean and population standard deviation, one definition for every module (eval's suite means,
// the report's tables and bootstrap). Both are NaN for an empty list; Std is 0 for one value.
#pragma once
#include <cmath>
#include <vector>

namespace harmodt::core {

template <class T>  // any arithmetic element type (counts, rates)
double Mean(const std::vector<T>& x) {
  double s = 0;
  for (const T& v : x) s += static_cast<double>(v);
  return x.empty() ? std::nan("") : s / static_cast<double>(x.size());
}
inline double Mean(const std::vector<double>& x) { return Mean<double>(x); }  // also Mean({1, 2})
double Std(const std::vector<double>& x);

}  // namespace harmodt::core
