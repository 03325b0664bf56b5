// Mean and population standard deviation, one definition for every module (eval's suite means,
// the report's tables and bootstrap). Both are NaN for an empty list; Std is 0 for one value.
#pragma once
#include <vector>

namespace harmodt::core {

double Mean(const std::vector<double>& x);
double Std(const std::vector<double>& x);

}  // namespace harmodt::core
