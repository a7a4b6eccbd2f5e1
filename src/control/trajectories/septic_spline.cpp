#include "helitrack/control/trajectories/septic_spline.hpp"

#include <Eigen/LU>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace helitrack {
namespace {

constexpr int kOrder = 8;       // coefficients per segment (degree 7)
constexpr int kKnotDerivs = 4;  // p, p', p'', p''' shared at a knot

// k!/(k-n)! (the n-th derivative's factor of s^k), zero when n > k.
double FallingFactorial(int k, int n) {
  if (n > k) return 0.0;
  double f = 1.0;
  for (int i = 0; i < n; ++i) f *= static_cast<double>(k - i);
  return f;
}

using Mat8 = Eigen::Matrix<double, kOrder, kOrder>;

// Maps normalised coefficients a (s in [0, 1]) to the end derivatives D = (D0..D3 at s=0, D0..D3 at s=1).
Mat8 EndDerivativeMap() {
  Mat8 a = Mat8::Zero();
  for (int n = 0; n < kKnotDerivs; ++n) {
    a(n, n) = FallingFactorial(n, n);
    for (int k = n; k < kOrder; ++k) a(kKnotDerivs + n, k) = FallingFactorial(k, n);
  }
  return a;
}

// Snap-integral Gram matrix in normalised time: \int_0^1 P''''(s)^2 ds = a^T Q a.
Mat8 NormalisedSnapGram() {
  Mat8 q = Mat8::Zero();
  for (int i = 4; i < kOrder; ++i)
    for (int l = 4; l < kOrder; ++l)
      q(i, l) = FallingFactorial(i, 4) * FallingFactorial(l, 4) / static_cast<double>(i + l - 7);
  return q;
}

}  // namespace

SepticSpline::SepticSpline(std::vector<double> knot_times_s, std::vector<Coefficients> coefficients)
    : knot_times_(std::move(knot_times_s)), coefficients_(std::move(coefficients)) {
  if (knot_times_.size() != coefficients_.size() + 1 || coefficients_.empty())
    throw std::invalid_argument("SepticSpline: need one more knot than segments");
}

SepticSpline::SepticSpline(std::vector<double> knot_times_s, const std::vector<SplineVector>& knot_values,
                           SplineEnds ends)
    : knot_times_(std::move(knot_times_s)) {
  const int knots = static_cast<int>(knot_times_.size());
  const int min_knots = ends == SplineEnds::kRest ? 2 : 4;
  if (knots < min_knots)
    throw std::invalid_argument("need at least " + std::to_string(min_knots) + " knots, got " +
                                std::to_string(knots));
  if (static_cast<int>(knot_values.size()) != knots)
    throw std::invalid_argument("one value per knot time expected");
  for (int i = 0; i < knots; ++i) {
    if (!std::isfinite(knot_times_[static_cast<std::size_t>(i)]) || !knot_values[static_cast<std::size_t>(i)].allFinite())
      throw std::invalid_argument("knot " + std::to_string(i) + " is not finite");
    if (i > 0 && !(knot_times_[static_cast<std::size_t>(i)] > knot_times_[static_cast<std::size_t>(i - 1)]))
      throw std::invalid_argument("knot " + std::to_string(i) + ": times must increase strictly");
  }
  const int segments = knots - 1;

  // Scaled time t' = t / time_unit keeps the segment durations near 1, so H's entries (powers T^(k+l-7)) stay
  // within a few decades of each other whatever the units of the file.
  std::vector<double> durations(static_cast<std::size_t>(segments));
  for (int j = 0; j < segments; ++j)
    durations[static_cast<std::size_t>(j)] =
        knot_times_[static_cast<std::size_t>(j + 1)] - knot_times_[static_cast<std::size_t>(j)];
  std::vector<double> sorted = durations;
  std::nth_element(sorted.begin(), sorted.begin() + segments / 2, sorted.end());
  const double time_unit = sorted[static_cast<std::size_t>(segments / 2)];

  // Global unknown index of derivative n at knot i: 4 i + n. Fixed: positions, and for rest ends p', p'', p''' at
  // both ends (zero).
  const int unknowns = kKnotDerivs * knots;
  std::vector<int> free_index(static_cast<std::size_t>(unknowns), -1);
  int free_count = 0;
  for (int i = 0; i < knots; ++i) {
    for (int n = 1; n < kKnotDerivs; ++n) {
      const bool end = i == 0 || i == knots - 1;
      if (ends == SplineEnds::kRest && end) continue;
      free_index[static_cast<std::size_t>(kKnotDerivs * i + n)] = free_count++;
    }
  }

  const Mat8 m = EndDerivativeMap().inverse();  // a = M D
  const Mat8 q = NormalisedSnapGram();
  std::vector<Mat8> segment_map(static_cast<std::size_t>(segments));  // a = M S_j d'
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(segments) * 36);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(free_count, kSplineChannels);
  for (int j = 0; j < segments; ++j) {
    const double t = durations[static_cast<std::size_t>(j)] / time_unit;
    Mat8 s = Mat8::Zero();
    for (int n = 0; n < kKnotDerivs; ++n) s(n, n) = s(kKnotDerivs + n, kKnotDerivs + n) = std::pow(t, n);
    const Mat8 ms = m * s;
    segment_map[static_cast<std::size_t>(j)] = ms;
    const Mat8 h = std::pow(t, -7.0) * ms.transpose() * q * ms;  // cost of segment j in its end derivatives
    for (int r = 0; r < kOrder; ++r) {
      const int gr = kKnotDerivs * j + r;  // rows 0..3 at knot j, 4..7 at knot j+1
      const int fr = free_index[static_cast<std::size_t>(gr)];
      if (fr < 0) continue;
      for (int c = 0; c < kOrder; ++c) {
        const int gc = kKnotDerivs * j + c;
        const int fc = free_index[static_cast<std::size_t>(gc)];
        if (fc >= 0) {
          triplets.emplace_back(fr, fc, h(r, c));
        } else if (c % kKnotDerivs == 0) {  // a fixed position; fixed end derivatives are zero
          rhs.row(fr) -= h(r, c) * knot_values[static_cast<std::size_t>(gc / kKnotDerivs)].transpose();
        }
      }
    }
  }

  Eigen::MatrixXd free_solution = Eigen::MatrixXd::Zero(free_count, kSplineChannels);
  if (free_count > 0) {
    Eigen::SparseMatrix<double> hpp(free_count, free_count);
    hpp.setFromTriplets(triplets.begin(), triplets.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(hpp);
    if (ldlt.info() != Eigen::Success) throw std::invalid_argument("minimum-snap system is singular");
    free_solution = ldlt.solve(rhs);
    if (ldlt.info() != Eigen::Success || !free_solution.allFinite())
      throw std::invalid_argument("minimum-snap system could not be solved");
  }

  coefficients_.resize(static_cast<std::size_t>(segments));
  for (int j = 0; j < segments; ++j) {
    Eigen::Matrix<double, kOrder, kSplineChannels> d = Eigen::Matrix<double, kOrder, kSplineChannels>::Zero();
    for (int r = 0; r < kOrder; ++r) {
      const int g = kKnotDerivs * j + r;
      const int f = free_index[static_cast<std::size_t>(g)];
      if (f >= 0) {
        d.row(r) = free_solution.row(f);
      } else if (r % kKnotDerivs == 0) {
        d.row(r) = knot_values[static_cast<std::size_t>(g / kKnotDerivs)].transpose();
      }
    }
    coefficients_[static_cast<std::size_t>(j)] = segment_map[static_cast<std::size_t>(j)] * d;
  }
}

int SepticSpline::SegmentAt(double time_s) const noexcept {
  const auto it = std::upper_bound(knot_times_.begin(), knot_times_.end(), time_s);
  const int index = static_cast<int>(it - knot_times_.begin()) - 1;
  return std::clamp(index, 0, segment_count() - 1);
}

SplineVector SepticSpline::SegmentDerivative(int segment, double local_time_s, int order) const noexcept {
  const std::size_t j = static_cast<std::size_t>(segment);
  const double duration = knot_times_[j + 1] - knot_times_[j];
  const double s = local_time_s / duration;
  const Coefficients& a = coefficients_[j];
  SplineVector value = SplineVector::Zero();
  for (int k = kOrder - 1; k >= order; --k)  // Horner in s
    value = value * s + FallingFactorial(k, order) * a.row(k).transpose();
  return value / std::pow(duration, order);
}

SplineVector SepticSpline::Derivative(double time_s, int order) const noexcept {
  if (!(time_s > knot_times_.front())) {
    return order == 0 ? SegmentDerivative(0, 0.0, 0) : SplineVector::Zero();
  }
  if (time_s >= knot_times_.back()) {
    const int last = segment_count() - 1;
    return order == 0 ? SegmentDerivative(last, knot_times_.back() - knot_times_[static_cast<std::size_t>(last)], 0)
                      : SplineVector::Zero();
  }
  const int j = SegmentAt(time_s);
  return SegmentDerivative(j, time_s - knot_times_[static_cast<std::size_t>(j)], order);
}

void SepticSpline::Evaluate(double time_s, SplineVector* value, SplineVector* first, SplineVector* second,
                            SplineVector* third) const noexcept {
  const double t = std::clamp(time_s, knot_times_.front(), knot_times_.back());
  const int j = SegmentAt(t);
  const double tau = t - knot_times_[static_cast<std::size_t>(j)];
  *value = SegmentDerivative(j, tau, 0);
  const bool inside = time_s > knot_times_.front() && time_s < knot_times_.back();
  *first = inside ? SegmentDerivative(j, tau, 1) : SplineVector::Zero();
  *second = inside ? SegmentDerivative(j, tau, 2) : SplineVector::Zero();
  *third = inside ? SegmentDerivative(j, tau, 3) : SplineVector::Zero();
}

double SepticSpline::SnapIntegral(int channel) const {
  const Mat8 q = NormalisedSnapGram();
  double total = 0.0;
  for (int j = 0; j < segment_count(); ++j) {
    const double duration = knot_times_[static_cast<std::size_t>(j + 1)] - knot_times_[static_cast<std::size_t>(j)];
    const Eigen::Matrix<double, kOrder, 1> a = coefficients_[static_cast<std::size_t>(j)].col(channel);
    total += a.dot(q * a) / std::pow(duration, 7);
  }
  return total;
}

}  // namespace helitrack
