#pragma once
// Piecewise septic (7th-order) polynomials that minimise the snap integral, the interpolant behind the `waypoints`
// and `file` trajectories.
//
// Formulation: the closed-form unconstrained QP of Richter, Bry and Roy, "Polynomial trajectory planning for
// aggressive quadrotor flight in dense indoor environments" (ISRR 2013), Sec. 3. The unknowns are the derivatives
// d = (p, p', p'', p''') at every knot, shared by the two segments that meet there, so continuity up to jerk holds
// by construction. Each segment's 8 coefficients are an invertible map of its 8 end derivatives, a = A^-1 d, and its
// cost is the snap integral J_j = \int_0^{T_j} |p''''(t)|^2 dt = a^T Q_j a. With the knot positions (and, for `rest`
// ends, the end velocities, accelerations and jerks) fixed, the free derivatives solve
//     H_PP d_P = -H_PF d_F,   H = sum_j A_j^-T Q_j A_j^-1,
// a symmetric positive definite, block-tridiagonal system (Eigen's sparse SimplicialLDLT, once at construction).
// Optimality makes snap, crackle and pop (derivatives 4..6) continuous at the interior knots as well: the natural
// conditions of the Euler-Lagrange equation p^(8) = 0 (tests check this, and the optimum, against a dense KKT oracle
// of the coefficient form of Mellinger and Kumar, ICRA 2011).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "helitrack/math/types.hpp"

namespace helitrack {

/// Boundary conditions at the first and last knot.
enum class SplineEnds {
  kRest,     ///< velocity, acceleration and jerk zero (waypoint routes start and end hovering)
  kNatural,  ///< free: snap, crackle and pop vanish there (the natural septic spline, for logged paths)
};

/// Up to four channels (x, y, z, yaw) interpolated together over common knot times.
inline constexpr int kSplineChannels = 4;
using SplineVector = Eigen::Matrix<double, kSplineChannels, 1>;

class SepticSpline {
 public:
  /// Knots: strictly increasing times (at least 2 for rest ends, 4 for natural ends, where fewer leave a cubic
  /// undetermined) and the values of each channel at them. Throws std::invalid_argument naming the bad knot.
  SepticSpline(std::vector<double> knot_times_s, const std::vector<SplineVector>& knot_values, SplineEnds ends);

  /// The `order`-th time derivative (0..7) at time t; before the first knot and after the last one the spline holds
  /// the end value (derivatives zero). Allocation-free.
  SplineVector Derivative(double time_s, int order) const noexcept;
  /// The same on one segment, at local time tau in [0, T_j] (tests take left and right limits at a knot with it).
  SplineVector SegmentDerivative(int segment, double local_time_s, int order) const noexcept;

  /// p, p', p'', p''' at once (one segment search).
  void Evaluate(double time_s, SplineVector* value, SplineVector* first, SplineVector* second,
                SplineVector* third) const noexcept;

  /// \int |p''''|^2 dt of one channel over the whole spline (the cost the construction minimises).
  double SnapIntegral(int channel) const;

  int segment_count() const { return static_cast<int>(coefficients_.size()); }
  const std::vector<double>& knot_times_s() const { return knot_times_; }
  double start_time_s() const { return knot_times_.front(); }
  double end_time_s() const { return knot_times_.back(); }

  /// Coefficients of segment j in normalised time s = tau / T_j in [0, 1]: p(s) = sum_k a_k s^k (row k, channel col).
  using Coefficients = Eigen::Matrix<double, 8, kSplineChannels>;
  const Coefficients& coefficients(int segment) const { return coefficients_[static_cast<std::size_t>(segment)]; }
  /// Builds a spline from given segment coefficients (tests perturb an optimum with it).
  SepticSpline(std::vector<double> knot_times_s, std::vector<Coefficients> coefficients);

 private:
  int SegmentAt(double time_s) const noexcept;

  std::vector<double> knot_times_;
  std::vector<Coefficients> coefficients_;
};

}  // namespace helitrack
