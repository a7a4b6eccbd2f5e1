#include "helitrack/analysis/spectral.hpp"

#include <fftw3.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>

namespace helitrack::analysis {
namespace {

// FFTW's planner is not thread-safe (its execution is): plans are made one at a time (FFTW manual, 5.4).
std::mutex& PlannerLock() {
  static std::mutex lock;
  return lock;
}

// A real-to-complex transform of one segment length, owning its buffers.
class RealFft {
 public:
  explicit RealFft(int n) {
    in_ = fftw_alloc_real(static_cast<std::size_t>(n));
    out_ = fftw_alloc_complex(static_cast<std::size_t>(n / 2 + 1));
    const std::lock_guard<std::mutex> guard(PlannerLock());
    plan_ = fftw_plan_dft_r2c_1d(n, in_, out_, FFTW_ESTIMATE);
  }
  ~RealFft() {
    {
      const std::lock_guard<std::mutex> guard(PlannerLock());
      fftw_destroy_plan(plan_);
    }
    fftw_free(in_);
    fftw_free(out_);
  }
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;

  double* input() { return in_; }
  void Execute() { fftw_execute(plan_); }
  std::complex<double> Bin(int k) const { return {out_[k][0], out_[k][1]}; }

 private:
  double* in_ = nullptr;
  fftw_complex* out_ = nullptr;
  fftw_plan plan_ = nullptr;
};

double Mean(std::span<const double> v) {
  double sum = 0.0;
  for (const double x : v) sum += x;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

}  // namespace

CrossSpectra WelchCrossSpectra(std::span<const double> x, std::span<const double> y, double dt_s, int segment) {
  if (x.size() != y.size()) throw std::invalid_argument("spectra: the two records differ in length");
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) throw std::invalid_argument("spectra: the sample time must be positive");
  if (segment < 8 || static_cast<std::size_t>(segment) > x.size())
    throw std::invalid_argument("spectra: a segment of " + std::to_string(segment) + " samples for a record of " +
                                std::to_string(x.size()));
  const int n = segment, half = n / 2;
  const double pi = 3.14159265358979323846;
  std::vector<double> window(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) window[i] = 0.5 - 0.5 * std::cos(2.0 * pi * i / n);  // periodic Hann
  CrossSpectra s;
  s.frequency_hz.resize(static_cast<std::size_t>(half));
  for (int k = 1; k <= half; ++k) s.frequency_hz[k - 1] = k / (n * dt_s);
  s.sxx.assign(half, 0.0);
  s.syy.assign(half, 0.0);
  s.sxy.assign(half, {0.0, 0.0});
  RealFft fx(n), fy(n);
  const std::size_t hop = static_cast<std::size_t>(std::max(1, n / 2));
  for (std::size_t start = 0; start + n <= x.size(); start += hop) {
    const std::span<const double> xs = x.subspan(start, n), ys = y.subspan(start, n);
    const double mx = Mean(xs), my = Mean(ys);
    for (int i = 0; i < n; ++i) {
      fx.input()[i] = window[i] * (xs[i] - mx);
      fy.input()[i] = window[i] * (ys[i] - my);
    }
    fx.Execute();
    fy.Execute();
    for (int k = 1; k <= half; ++k) {
      const std::complex<double> a = fx.Bin(k), b = fy.Bin(k);
      s.sxx[k - 1] += std::norm(a);
      s.syy[k - 1] += std::norm(b);
      s.sxy[k - 1] += std::conj(a) * b;
    }
    ++s.averages;
  }
  return s;
}

namespace {

double RandomError(double coherence, int averages) {
  // Bendat and Piersol's normalised random error of |H|, as CIFER uses it (Tischler eq. 7.52).
  const double g = std::sqrt(std::clamp(coherence, 1e-12, 1.0));
  return std::sqrt(std::max(0.0, 1.0 - g * g)) / (g * std::sqrt(2.0 * std::max(1, averages)));
}

}  // namespace

FrequencyResponse FrequencyResponseOf(std::span<const double> x, std::span<const double> y, double dt_s, int segment) {
  const CrossSpectra s = WelchCrossSpectra(x, y, dt_s, segment);
  FrequencyResponse r;
  r.frequency_hz = s.frequency_hz;
  for (std::size_t k = 0; k < s.sxx.size(); ++k) {
    const double sxx = std::max(s.sxx[k], std::numeric_limits<double>::min());
    const double syy = std::max(s.syy[k], std::numeric_limits<double>::min());
    r.response.push_back(s.sxy[k] / sxx);
    r.coherence.push_back(std::clamp(std::norm(s.sxy[k]) / (sxx * syy), 0.0, 1.0));
    r.random_error.push_back(RandomError(r.coherence.back(), s.averages));
  }
  return r;
}

FrequencyResponse BrokenLoopResponseOf(std::span<const double> d, std::span<const double> u, std::span<const double> c,
                                       double dt_s, int segment) {
  const FrequencyResponse du = FrequencyResponseOf(d, u, dt_s, segment);
  const FrequencyResponse dc = FrequencyResponseOf(d, c, dt_s, segment);
  // Where the excitation has (almost) no power, u = c + d is c and the ratio tends to -1 whatever the loop: a
  // deterministic simulation can still show a high coherence there. Such bins (the excitation 40 dB below its peak
  // in this window) are given coherence 0, so they are neither margins nor the composite's choice.
  const CrossSpectra excitation = WelchCrossSpectra(d, d, dt_s, segment);
  const double peak = *std::max_element(excitation.sxx.begin(), excitation.sxx.end());
  FrequencyResponse r;
  r.frequency_hz = du.frequency_hz;
  for (std::size_t k = 0; k < du.size(); ++k) {
    const bool excited = excitation.sxx[k] >= 1e-4 * peak && peak > 0.0;
    r.response.push_back(-dc.response[k] / du.response[k]);
    r.coherence.push_back(excited ? std::min(du.coherence[k], dc.coherence[k]) : 0.0);
    r.random_error.push_back(excited ? std::max(du.random_error[k], dc.random_error[k])
                                     : std::numeric_limits<double>::infinity());
  }
  return r;
}

FrequencyResponse CompositeResponse(const std::vector<FrequencyResponse>& per_window,
                                    const std::vector<double>& frequencies_hz) {
  FrequencyResponse r;
  for (const double f : frequencies_hz) {
    double best_error = std::numeric_limits<double>::infinity();
    std::complex<double> value;
    double coherence = 0.0, bin_hz = 0.0;
    for (const FrequencyResponse& w : per_window) {
      if (w.size() == 0 || f < w.frequency_hz.front() || f > w.frequency_hz.back()) continue;
      const auto it = std::lower_bound(w.frequency_hz.begin(), w.frequency_hz.end(), f);
      std::size_t k = static_cast<std::size_t>(it - w.frequency_hz.begin());
      if (k > 0 && (k == w.size() || f - w.frequency_hz[k - 1] < w.frequency_hz[k] - f)) --k;
      if (w.random_error[k] < best_error) {
        best_error = w.random_error[k];
        value = w.response[k];
        coherence = w.coherence[k];
        bin_hz = w.frequency_hz[k];
      }
    }
    if (!std::isfinite(best_error)) continue;  // no window reaches this frequency
    // At the bin's own frequency: below the longest window's bin spacing several grid points share a bin, and a
    // bin's estimate put at a grid point half a bin away would carry that offset into the phase and the margins.
    if (!r.frequency_hz.empty() && bin_hz <= r.frequency_hz.back()) continue;
    r.frequency_hz.push_back(bin_hz);
    r.response.push_back(value);
    r.coherence.push_back(coherence);
    r.random_error.push_back(best_error);
  }
  return r;
}

std::vector<double> LogFrequencies(double low_hz, double high_hz, int count) {
  std::vector<double> f(static_cast<std::size_t>(std::max(count, 1)));
  for (int i = 0; i < count; ++i)
    f[i] = count == 1 ? low_hz : low_hz * std::pow(high_hz / low_hz, static_cast<double>(i) / (count - 1));
  return f;
}

FrequencyResponse InstrumentalResponses::Pair(std::size_t output, std::size_t input) const {
  FrequencyResponse r;
  r.frequency_hz = frequency_hz;
  r.response = response.at(output).at(input);
  r.coherence = coherence.at(output);
  for (const double g : r.coherence) r.random_error.push_back(RandomError(g, averages));
  return r;
}

InstrumentalResponses InstrumentalResponsesOf(const std::vector<std::span<const double>>& excitations,
                                              const std::vector<std::span<const double>>& inputs,
                                              const std::vector<std::span<const double>>& outputs, double dt_s,
                                              int segment) {
  const std::size_t m = excitations.size(), n_out = outputs.size();
  if (m == 0 || inputs.size() != m)
    throw std::invalid_argument("spectra: one excitation per input is needed (" + std::to_string(m) +
                                " excitations, " + std::to_string(inputs.size()) + " inputs)");
  const std::size_t length = excitations.front().size();
  for (const auto* group : {&excitations, &inputs, &outputs})
    for (const std::span<const double>& record : *group)
      if (record.size() != length) throw std::invalid_argument("spectra: the records differ in length");
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) throw std::invalid_argument("spectra: the sample time must be positive");
  if (segment < 8 || static_cast<std::size_t>(segment) > length)
    throw std::invalid_argument("spectra: a segment of " + std::to_string(segment) + " samples for a record of " +
                                std::to_string(length));
  const int n = segment, half = n / 2;
  const double pi = 3.14159265358979323846;
  std::vector<double> window(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) window[i] = 0.5 - 0.5 * std::cos(2.0 * pi * i / n);  // periodic Hann
  using CMatrix = Eigen::MatrixXcd;
  // Per bin: S_dd (m x m), S_du (m x m), S_dy (m x n_out), S_yy (n_out).
  std::vector<CMatrix> s_dd(half, CMatrix::Zero(m, m)), s_du(half, CMatrix::Zero(m, m)),
      s_dy(half, CMatrix::Zero(m, n_out));
  std::vector<Eigen::VectorXd> s_yy(half, Eigen::VectorXd::Zero(n_out));
  RealFft fft(n);
  // The spectra of one segment of every record: d, u, y in that order.
  std::vector<std::span<const double>> records = excitations;
  records.insert(records.end(), inputs.begin(), inputs.end());
  records.insert(records.end(), outputs.begin(), outputs.end());
  Eigen::MatrixXcd bins(half, records.size());
  InstrumentalResponses r;
  const std::size_t hop = static_cast<std::size_t>(std::max(1, n / 2));
  for (std::size_t start = 0; start + n <= length; start += hop) {
    for (std::size_t c = 0; c < records.size(); ++c) {
      const std::span<const double> xs = records[c].subspan(start, n);
      const double mean = Mean(xs);
      for (int i = 0; i < n; ++i) fft.input()[i] = window[i] * (xs[i] - mean);
      fft.Execute();
      for (int k = 1; k <= half; ++k) bins(k - 1, static_cast<Eigen::Index>(c)) = fft.Bin(k);
    }
    for (int k = 0; k < half; ++k) {
      const Eigen::VectorXcd d = bins.row(k).segment(0, m).transpose();
      const Eigen::VectorXcd u = bins.row(k).segment(m, m).transpose();
      const Eigen::VectorXcd y = bins.row(k).segment(2 * m, n_out).transpose();
      s_dd[k] += d.conjugate() * d.transpose();
      s_du[k] += d.conjugate() * u.transpose();
      s_dy[k] += d.conjugate() * y.transpose();
      s_yy[k] += y.cwiseAbs2();
    }
    ++r.averages;
  }
  r.frequency_hz.resize(half);
  for (int k = 1; k <= half; ++k) r.frequency_hz[k - 1] = k / (n * dt_s);
  r.response.assign(n_out, std::vector<std::vector<std::complex<double>>>(m, std::vector<std::complex<double>>(half)));
  r.coherence.assign(n_out, std::vector<double>(half, 0.0));
  for (int k = 0; k < half; ++k) {
    // A bin where some excitation has no power (or two are proportional) determines no full H: coherence 0.
    const Eigen::JacobiSVD<CMatrix> svd_du(s_du[k]), svd_dd(s_dd[k]);
    const double cond_du = svd_du.singularValues()(m - 1) / std::max(svd_du.singularValues()(0), 1e-300);
    const double cond_dd = svd_dd.singularValues()(m - 1) / std::max(svd_dd.singularValues()(0), 1e-300);
    const bool determined = cond_du > 1e-8 && cond_dd > 1e-8;
    const CMatrix h = determined ? CMatrix(s_du[k].fullPivLu().solve(s_dy[k])) : CMatrix::Zero(m, n_out);
    for (std::size_t o = 0; o < n_out; ++o) {
      for (std::size_t i = 0; i < m; ++i) r.response[o][i][k] = h(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(o));
      if (!determined || !(s_yy[k](o) > 0.0)) continue;
      const Eigen::VectorXcd s = s_dy[k].col(static_cast<Eigen::Index>(o));
      const std::complex<double> explained = s.dot(s_dd[k].fullPivLu().solve(s));  // s^H S_dd^-1 s
      r.coherence[o][k] = std::clamp(explained.real() / s_yy[k](o), 0.0, 1.0);
    }
  }
  return r;
}

}  // namespace helitrack::analysis
