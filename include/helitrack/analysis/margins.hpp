#pragma once
// Stability margins of a loop broken at one point, from its loop transfer L(j w) on a frequency grid (negative
// feedback: the closed loop is 1 / (1 + L)). Conventions as python-control's stability_margins and MATLAB's
// allmargin: gain margins at the phase crossovers (arg L = -180 deg mod 360), phase margin at the gain crossovers
// (|L| = 1), delay margin PM / w_c; and the balanced disk margin of Seiler, Packard and Gahinet, "An introduction
// to disk margins" (IEEE Control Systems 2020): alpha = 1 / max |S - 1/2| with S = 1 / (1 + L), the largest disk
// of simultaneous gain and phase variations f = (1 + d/2) / (1 - d/2), |d| < alpha, that the loop tolerates.
#include <complex>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace helitrack::analysis {

struct LoopMargins {
  /// The gain increase that destabilises (the smallest 1/|L| > 1 at a phase crossover) [dB, positive]; none if no
  /// phase crossover has |L| < 1.
  std::optional<double> gain_margin_up_db;
  std::optional<double> gain_margin_up_hz;
  /// The gain decrease that destabilises (the largest 1/|L| < 1 at a phase crossover) [dB, negative].
  std::optional<double> gain_margin_down_db;
  std::optional<double> gain_margin_down_hz;
  /// The smallest 180 + arg L at a gain crossover, wrapped to (-180, 180] [deg]; none without a gain crossover.
  std::optional<double> phase_margin_deg;
  std::optional<double> crossover_hz;  ///< the gain crossover of the phase margin
  /// The smallest PM / w_c over the gain crossovers with a positive phase margin [s].
  std::optional<double> delay_margin_s;
  double disk_alpha = 0.0;             ///< the balanced disk margin
  double disk_gain_low = 1.0, disk_gain_high = 1.0;  ///< its gain range [-]: (1 - a/2)/(1 + a/2), (1 + a/2)/(1 - a/2)
  double disk_phase_deg = 0.0;         ///< its phase range, +- 2 atan(a/2) [deg]
  double disk_frequency_hz = 0.0;      ///< where max |S - 1/2| is reached
  double peak_sensitivity = 0.0;       ///< max |S|
  double peak_complementary = 0.0;     ///< max |T| = max |L / (1 + L)|
  /// The loop's bandwidths as Skogestad and Postlethwaite define them (Multivariable Feedback Control, 2.4.5): where
  /// |S| first rises through 1/sqrt(2) (up to it feedback attenuates a disturbance at the break by at least 3 dB),
  /// and where |T| last falls through 1/sqrt(2) (up to it the loop follows a command through the break) [Hz]; none
  /// when the grid holds no such crossing.
  std::optional<double> sensitivity_bandwidth_hz;
  std::optional<double> complementary_bandwidth_hz;
};

/// The margins of L on the grid (frequencies increasing). Crossovers are interpolated between grid points (|L| in
/// dB and the unwrapped phase, linear in log f). Points with a non-finite L are skipped. Throws
/// std::invalid_argument for grids of different lengths or fewer than two points.
LoopMargins MarginsOf(const std::vector<double>& frequency_hz, const std::vector<std::complex<double>>& loop);

/// The disk's gain and phase ranges of a disk margin alpha (balanced).
void DiskRanges(double alpha, double* gain_low, double* gain_high, double* phase_deg);

/// The disk margin of a loop broken at several channels at once (Seiler, Packard and Gahinet 2020, section
/// "Multiple-input, multiple-output systems"): every channel i carries its own factor f_i = (1 + d_i/2) / (1 - d_i/2),
/// the d_i complex and independent, |d_i| < alpha. With S = (I + L)^-1 the sensitivity at the break, the loop stays
/// stable for every such set exactly when alpha mu(S - I/2) < 1 at every frequency, mu the structured singular value
/// for a diagonal complex perturbation. mu is bounded above by min over positive diagonal D of
/// sigma_max(D (S - I/2) D^-1) (Doyle 1982), exact for up to three channels; so `alpha` here is never larger than
/// the true margin (a guarantee). `coupled_alpha` is the margin against one full complex matrix perturbation,
/// 1 / max sigma_max(S - I/2) (the channels perturbed together, cross-coupling included): never above `alpha`.
/// Perturbing one channel alone is a special case, so `alpha` is at most the smallest loop-at-a-time disk margin.
struct MultiloopDiskMargin {
  double alpha = 0.0;
  double gain_low = 1.0, gain_high = 1.0;  ///< each channel's gain range the disk allows [-]
  double phase_deg = 0.0;                  ///< each channel's phase range, +- [deg]
  double frequency_hz = 0.0;               ///< where mu peaks
  double coupled_alpha = 0.0;
  double coupled_frequency_hz = 0.0;
};

/// The multiloop disk margin from the sensitivity S(j w) at the break on a grid (square matrices of one size).
/// Non-finite points are skipped; throws std::invalid_argument for grids of different lengths, no usable point, or
/// matrices that are not square of one size.
MultiloopDiskMargin MultiloopDiskMarginOf(const std::vector<double>& frequency_hz,
                                          const std::vector<Eigen::MatrixXcd>& sensitivity);

/// The upper bound of the structured singular value of m for a diagonal complex perturbation: min over positive
/// diagonal D of sigma_max(D m D^-1). log sigma_max(e^X m e^-X) is convex in the diagonal X (Sezginer and Overton
/// 1990), so a coordinate search on log D finds the minimum; `log_scaling` (size m.rows(), its first entry held at
/// 0) is the start and returns the minimiser, so that a sweep over frequencies can start each point from the last.
double StructuredSingularValueUpperBound(const Eigen::MatrixXcd& m, Eigen::VectorXd* log_scaling);

/// The phase of each point unwrapped along the grid [rad].
std::vector<double> UnwrappedPhase(const std::vector<std::complex<double>>& values);

}  // namespace helitrack::analysis
