#include "helitrack/analysis/margins.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/SVD>

namespace helitrack::analysis {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Db(double magnitude) { return 20.0 * std::log10(magnitude); }

// Linear interpolation of y at the zero of z between two grid points, in log f.
struct Crossing {
  double log_f, fraction;
};
Crossing Between(double f0, double f1, double z0, double z1) {
  const double t = z0 == z1 ? 0.0 : z0 / (z0 - z1);
  return {std::log(f0) + t * (std::log(f1) - std::log(f0)), t};
}

}  // namespace

std::vector<double> UnwrappedPhase(const std::vector<std::complex<double>>& values) {
  std::vector<double> phase(values.size());
  for (std::size_t k = 0; k < values.size(); ++k) {
    double p = std::arg(values[k]);
    if (k > 0) {
      while (p - phase[k - 1] > kPi) p -= 2.0 * kPi;
      while (p - phase[k - 1] < -kPi) p += 2.0 * kPi;
    }
    phase[k] = p;
  }
  return phase;
}

void DiskRanges(double alpha, double* gain_low, double* gain_high, double* phase_deg) {
  const double h = 0.5 * alpha;
  *gain_low = (1.0 - h) / (1.0 + h);
  *gain_high = h < 1.0 ? (1.0 + h) / (1.0 - h) : std::numeric_limits<double>::infinity();
  *phase_deg = 2.0 * std::atan(h) * 180.0 / kPi;
}

LoopMargins MarginsOf(const std::vector<double>& frequency_hz, const std::vector<std::complex<double>>& loop) {
  if (frequency_hz.size() != loop.size()) throw std::invalid_argument("margins: frequencies and values differ in count");
  std::vector<double> f;
  std::vector<std::complex<double>> l;
  for (std::size_t k = 0; k < loop.size(); ++k) {
    if (std::isfinite(loop[k].real()) && std::isfinite(loop[k].imag()) && std::abs(loop[k]) > 0.0 &&
        frequency_hz[k] > 0.0) {
      f.push_back(frequency_hz[k]);
      l.push_back(loop[k]);
    }
  }
  if (f.size() < 2) throw std::invalid_argument("margins: fewer than two usable frequencies");
  const std::vector<double> phase = UnwrappedPhase(l);
  LoopMargins m;
  // Sensitivities and the disk margin, on the grid.
  double worst = 0.0;
  for (std::size_t k = 0; k < l.size(); ++k) {
    const std::complex<double> s = 1.0 / (1.0 + l[k]);
    m.peak_sensitivity = std::max(m.peak_sensitivity, std::abs(s));
    m.peak_complementary = std::max(m.peak_complementary, std::abs(l[k] * s));
    const double d = std::abs(s - 0.5);
    if (d > worst) {
      worst = d;
      m.disk_frequency_hz = f[k];
    }
  }
  // Bandwidths: |S| and |T| in dB against -3.01 dB, crossings interpolated in log f.
  const double half_power_db = Db(std::sqrt(0.5));
  for (std::size_t k = 0; k + 1 < l.size(); ++k) {
    const double s0 = Db(std::abs(1.0 / (1.0 + l[k]))) - half_power_db;
    const double s1 = Db(std::abs(1.0 / (1.0 + l[k + 1]))) - half_power_db;
    if (!m.sensitivity_bandwidth_hz && s0 < 0.0 && s1 >= 0.0) {
      m.sensitivity_bandwidth_hz = std::exp(Between(f[k], f[k + 1], s0, s1).log_f);
    }
    const double t0 = Db(std::abs(l[k] / (1.0 + l[k]))) - half_power_db;
    const double t1 = Db(std::abs(l[k + 1] / (1.0 + l[k + 1]))) - half_power_db;
    if (t0 >= 0.0 && t1 < 0.0) m.complementary_bandwidth_hz = std::exp(Between(f[k], f[k + 1], t0, t1).log_f);
  }
  m.disk_alpha = worst > 0.0 ? 1.0 / worst : std::numeric_limits<double>::infinity();
  DiskRanges(m.disk_alpha, &m.disk_gain_low, &m.disk_gain_high, &m.disk_phase_deg);

  for (std::size_t k = 0; k + 1 < l.size(); ++k) {
    // Gain crossovers: |L| = 1.
    const double g0 = Db(std::abs(l[k])), g1 = Db(std::abs(l[k + 1]));
    if ((g0 >= 0.0) != (g1 >= 0.0)) {
      const Crossing c = Between(f[k], f[k + 1], g0, g1);
      const double p = phase[k] + c.fraction * (phase[k + 1] - phase[k]);
      double pm = std::remainder(p + kPi, 2.0 * kPi) * 180.0 / kPi;  // 180 + arg L in (-180, 180]
      if (pm <= -180.0) pm += 360.0;
      const double fc = std::exp(c.log_f);
      if (!m.phase_margin_deg || pm < *m.phase_margin_deg) {
        m.phase_margin_deg = pm;
        m.crossover_hz = fc;
      }
      if (pm > 0.0) {
        const double delay = (pm * kPi / 180.0) / (2.0 * kPi * fc);
        if (!m.delay_margin_s || delay < *m.delay_margin_s) m.delay_margin_s = delay;
      }
    }
    // Phase crossovers: arg L = -180 deg + 360 n.
    const double a = (phase[k] + kPi) / (2.0 * kPi), b = (phase[k + 1] + kPi) / (2.0 * kPi);
    const double lo = std::min(a, b), hi = std::max(a, b);
    for (double n = std::ceil(lo); n <= hi && hi > lo; n += 1.0) {
      const double t = (n - a) / (b - a);
      const double gain_db = g0 + t * (g1 - g0);
      const double fx = std::exp(std::log(f[k]) + t * (std::log(f[k + 1]) - std::log(f[k])));
      const double margin = -gain_db;  // 1 / |L| in dB
      if (margin > 0.0 && (!m.gain_margin_up_db || margin < *m.gain_margin_up_db)) {
        m.gain_margin_up_db = margin;
        m.gain_margin_up_hz = fx;
      }
      if (margin < 0.0 && (!m.gain_margin_down_db || margin > *m.gain_margin_down_db)) {
        m.gain_margin_down_db = margin;
        m.gain_margin_down_hz = fx;
      }
    }
  }
  return m;
}

namespace {

double LargestSingularValue(const Eigen::MatrixXcd& m) {
  return Eigen::JacobiSVD<Eigen::MatrixXcd>(m).singularValues()(0);
}

// sigma_max(D m D^-1) with D = diag(exp(x)): entry (i, j) of m scaled by exp(x_i - x_j).
double ScaledNorm(const Eigen::MatrixXcd& m, const Eigen::VectorXd& x) {
  Eigen::MatrixXcd scaled = m;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) scaled(i, j) *= std::exp(x[i] - x[j]);
  }
  return LargestSingularValue(scaled);
}

}  // namespace

double StructuredSingularValueUpperBound(const Eigen::MatrixXcd& m, Eigen::VectorXd* log_scaling) {
  const Eigen::Index n = m.rows();
  if (log_scaling->size() != n) *log_scaling = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd& x = *log_scaling;
  x.array() -= x[0];
  double best = ScaledNorm(m, x);
  if (n < 2) return best;
  // Coordinate search: the function is convex along each coordinate, so a golden section on a bracket about the
  // current value finds that coordinate's minimum; the bracket widens while the minimum sits at its edge.
  constexpr double kGolden = 0.6180339887498949;
  for (int sweep = 0; sweep < 60; ++sweep) {
    const double before = best;
    double largest_move = 0.0;
    for (Eigen::Index i = 1; i < n; ++i) {
      const double start = x[i];
      double half_width = 1.0;
      for (int widen = 0; widen < 8; ++widen) {
        // Scalings beyond e^+-30 are a decoupled loop's limit, not a better bound worth the overflow.
        double lo = std::max(start - half_width, -30.0), hi = std::min(start + half_width, 30.0);
        Eigen::VectorXd probe = x;
        auto value = [&](double xi) {
          probe[i] = xi;
          return ScaledNorm(m, probe);
        };
        double a = hi - kGolden * (hi - lo), b = lo + kGolden * (hi - lo);
        double fa = value(a), fb = value(b);
        for (int it = 0; it < 40 && hi - lo > 1e-7; ++it) {
          if (fa <= fb) {
            hi = b;
            b = a;
            fb = fa;
            a = hi - kGolden * (hi - lo);
            fa = value(a);
          } else {
            lo = a;
            a = b;
            fa = fb;
            b = lo + kGolden * (hi - lo);
            fb = value(b);
          }
        }
        const double xi = 0.5 * (lo + hi), fi = value(xi);
        if (fi < best) {
          best = fi;
          x[i] = xi;
        }
        if (std::abs(x[i] - start) < 0.9 * half_width || std::abs(x[i]) > 29.0) break;  // interior, or at the cap
        half_width *= 4.0;
      }
      largest_move = std::max(largest_move, std::abs(x[i] - start));
    }
    if (before - best <= 1e-12 * before && largest_move < 1e-6) break;
  }
  return best;
}

MultiloopDiskMargin MultiloopDiskMarginOf(const std::vector<double>& frequency_hz,
                                          const std::vector<Eigen::MatrixXcd>& sensitivity) {
  if (frequency_hz.size() != sensitivity.size()) {
    throw std::invalid_argument("multiloop disk margin: frequencies and matrices differ in count");
  }
  MultiloopDiskMargin result;
  double worst_mu = 0.0, worst_sigma = 0.0;
  bool any = false;
  Eigen::VectorXd log_scaling;
  Eigen::Index size = -1;
  for (std::size_t k = 0; k < sensitivity.size(); ++k) {
    const Eigen::MatrixXcd& s = sensitivity[k];
    if (s.rows() != s.cols() || s.rows() == 0 || (size >= 0 && s.rows() != size)) {
      throw std::invalid_argument("multiloop disk margin: sensitivities must be square matrices of one size");
    }
    size = s.rows();
    if (!s.allFinite() || !(frequency_hz[k] > 0.0)) continue;
    any = true;
    const Eigen::MatrixXcd m = s - 0.5 * Eigen::MatrixXcd::Identity(size, size);
    const double mu = StructuredSingularValueUpperBound(m, &log_scaling);
    if (mu > worst_mu) {
      worst_mu = mu;
      result.frequency_hz = frequency_hz[k];
    }
    const double sigma = LargestSingularValue(m);
    if (sigma > worst_sigma) {
      worst_sigma = sigma;
      result.coupled_frequency_hz = frequency_hz[k];
    }
  }
  if (!any) throw std::invalid_argument("multiloop disk margin: no usable frequency");
  constexpr double kInf = std::numeric_limits<double>::infinity();
  result.alpha = worst_mu > 0.0 ? 1.0 / worst_mu : kInf;
  result.coupled_alpha = worst_sigma > 0.0 ? 1.0 / worst_sigma : kInf;
  DiskRanges(result.alpha, &result.gain_low, &result.gain_high, &result.phase_deg);
  return result;
}

}  // namespace helitrack::analysis
