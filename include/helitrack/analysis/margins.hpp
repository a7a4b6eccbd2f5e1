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
};

/// The margins of L on the grid (frequencies increasing). Crossovers are interpolated between grid points (|L| in
/// dB and the unwrapped phase, linear in log f). Points with a non-finite L are skipped. Throws
/// std::invalid_argument for grids of different lengths or fewer than two points.
LoopMargins MarginsOf(const std::vector<double>& frequency_hz, const std::vector<std::complex<double>>& loop);

/// The disk's gain and phase ranges of a disk margin alpha (balanced).
void DiskRanges(double alpha, double* gain_low, double* gain_high, double* phase_deg);

/// The phase of each point unwrapped along the grid [rad].
std::vector<double> UnwrappedPhase(const std::vector<std::complex<double>>& values);

}  // namespace helitrack::analysis
