#include "helitrack/analysis/margins.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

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

}  // namespace helitrack::analysis
