#pragma once
// The one quantile of helitrack: linear interpolation between order statistics (Hyndman and Fan's definition 7,
// numpy's and R's default). Used by the run metrics (controller step time) and by every study summary
// (docs/scale.md).
#include <vector>

namespace helitrack {

/// The q-quantile (0 <= q <= 1) of `values`: with the values sorted v_0 <= ... <= v_{n-1} and h = q (n - 1),
/// v_floor(h) + (h - floor(h)) (v_floor(h)+1 - v_floor(h)). Returns 0 for no values. Takes a copy (it sorts).
double Quantile(std::vector<double> values, double q);

/// The same on values already sorted ascending (no copy).
double QuantileOfSorted(const std::vector<double>& sorted, double q);

}  // namespace helitrack
