// The median of a set of values, the one place the project takes it.
#pragma once

#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

namespace camnav {

// The value at the middle of `values` once sorted (of an even count, the upper of the middle
// two); NaN when there is none.
inline double Median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace camnav
