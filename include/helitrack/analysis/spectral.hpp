#pragma once
// Frequency responses from time histories: Welch's averaged cross-spectra (Hann windows, 50 % overlap, each
// segment's mean removed) with FFTW, the coherence, and CIFER's composite of several window lengths (Tischler and
// Remple, "Aircraft and Rotorcraft System Identification", ch. 7-8: at each frequency the window whose estimate has
// the least random error, e_r = sqrt(1 - g^2) / (|g| sqrt(2 n_d))).
#include <complex>
#include <span>
#include <vector>

namespace helitrack::analysis {

/// A frequency response on a grid of frequencies, with its coherence.
struct FrequencyResponse {
  std::vector<double> frequency_hz;
  std::vector<std::complex<double>> response;
  std::vector<double> coherence;      ///< gamma^2 in [0, 1]
  std::vector<double> random_error;   ///< CIFER's e_r of |H| (normalised), from the coherence and the averages
  [[nodiscard]] std::size_t size() const { return frequency_hz.size(); }
};

/// Auto- and cross-spectra of a pair of records, one-sided, on the segment's FFT bins 1 .. n/2 (the mean's bin is
/// left out). Densities up to a common scale: only their ratios are used.
struct CrossSpectra {
  std::vector<double> frequency_hz;
  std::vector<double> sxx, syy;
  std::vector<std::complex<double>> sxy;  ///< E[conj(X) Y]
  int averages = 0;                        ///< segments averaged
};

/// Welch's estimate with segments of `segment` samples (at least 8 and at most the record), sample time `dt_s`.
/// Throws std::invalid_argument for records of different or too short length, or a non-positive dt.
CrossSpectra WelchCrossSpectra(std::span<const double> x, std::span<const double> y, double dt_s, int segment);

/// H1 = Sxy / Sxx with the coherence |Sxy|^2 / (Sxx Syy), one segment length.
FrequencyResponse FrequencyResponseOf(std::span<const double> x, std::span<const double> y, double dt_s, int segment);

/// The response of a loop broken at an input, measured in closed loop from an excitation d added there (Tischler
/// ch. 5, "closed-loop identification"): u = c + d enters the plant, c is what the rest of the loop sends. The loop
/// transfer seen at the break is L = -G_dc / G_du = -S_dc / S_du (negative feedback: u = d - L u); its coherence is
/// the lower of the two from d. d is uncorrelated with the loop's noise, so the estimate is unbiased where u and c
/// are not.
FrequencyResponse BrokenLoopResponseOf(std::span<const double> d, std::span<const double> u, std::span<const double> c,
                                       double dt_s, int segment);

/// CIFER's composite of the estimates of several window lengths, on `frequencies_hz`: at each frequency the window
/// with the least random error at its nearest bin, reported at that bin's frequency (increasing; a bin that an
/// earlier grid point already gave is not repeated, so below the longest window's bin spacing there are fewer
/// points than frequencies).
FrequencyResponse CompositeResponse(const std::vector<FrequencyResponse>& per_window,
                                    const std::vector<double>& frequencies_hz);

/// `count` frequencies spaced logarithmically from `low_hz` to `high_hz`.
std::vector<double> LogFrequencies(double low_hz, double high_hz, int count);

}  // namespace helitrack::analysis

namespace helitrack::analysis {

/// Frequency responses of a multi-input system measured in closed loop, one excitation per input as its instrument
/// (the instrumental-variable estimate of closed-loop identification; Ljung, "System Identification", 2nd ed.,
/// sec. 13.4; Tischler and Remple ch. 5). With y = H u + noise and each excitation d_i uncorrelated with the noise,
/// the cross-spectra give S_dy = S_du H^T at every bin, so H = (S_du^-1 S_dy)^T whatever the feedback makes u:
/// inputs that the loop moves together (the controller answers one channel's excitation on all four) are told
/// apart, where the ratio of one excitation's spectra would credit one input with the others' effect.
struct InstrumentalResponses {
  std::vector<double> frequency_hz;
  /// response[o][i][k]: output o from input i at bin k.
  std::vector<std::vector<std::vector<std::complex<double>>>> response;
  /// coherence[o][k]: the multiple coherence of output o with all the excitations, s^H S_dd^-1 s / S_yy (0 at a
  /// bin where the excitations' cross-spectral matrix is singular: some input is not excited there).
  std::vector<std::vector<double>> coherence;
  int averages = 0;
  /// One input-output pair as a FrequencyResponse (the output's multiple coherence as its coherence).
  [[nodiscard]] FrequencyResponse Pair(std::size_t output, std::size_t input) const;
};

/// Welch's estimate (as WelchCrossSpectra) of every response from `inputs` to `outputs` with `excitations` as
/// instruments (as many as inputs). Records of one length; throws std::invalid_argument otherwise.
InstrumentalResponses InstrumentalResponsesOf(const std::vector<std::span<const double>>& excitations,
                                              const std::vector<std::span<const double>>& inputs,
                                              const std::vector<std::span<const double>>& outputs, double dt_s,
                                              int segment);

}  // namespace helitrack::analysis
