#include "helitrack/math/statistics.hpp"

#include <algorithm>
#include <cmath>

namespace helitrack {

double QuantileOfSorted(const std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const double position = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(position));
  const std::size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (position - static_cast<double>(i)) * (v[j] - v[i]);
}

double Quantile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return QuantileOfSorted(values, q);
}

}  // namespace helitrack
