#pragma once
// Empirical frequency response by Welch-averaged cross spectra (thesis (6.8)-(6.9)):
//   F(jw) = Sxy(jw) / Sxx(jw),  Sxy = <conj(X) Y>,  Sxx = <|X|^2>,
// with the magnitude-squared coherence gamma^2 = |Sxy|^2 / (Sxx Syy). The conventions are those
// of scipy.signal.csd/welch (scaling='density', one-sided, detrend='constant', average='mean',
// periodic windows), so the densities can be compared one to one.
#include <complex>
#include <cstddef>
#include <vector>

namespace teletune::ident {

enum class Window { kHann, kHamming, kRectangular };

struct WelchOptions {
  Window window = Window::kHann;     ///< taper applied to each segment (periodic form)
  std::size_t segment_length = 256;  ///< samples per segment (FFT length), >= 8
  double overlap = 0.5;              ///< fraction of a segment shared with the next, [0, 1)
  bool detrend_mean = true;          ///< remove each segment's mean before the FFT
  /// Threads summing the segments; 0 = all cores. The segments are summed in fixed blocks of
  /// 4096 whose partial sums are added in order, so the result is the same for any count.
  unsigned threads = 0;
  /// Throws UsageError naming the offending field.
  void validate() const;
  /// Samples shared between consecutive segments: floor(overlap * segment_length).
  std::size_t overlap_samples() const;
};

/// The periodic window of length n (scipy.signal.get_window(name, n, fftbins=True)).
std::vector<double> make_window(Window w, std::size_t n);

struct CrossSpectrum {
  double sample_time = 0;            ///< s
  std::size_t segments = 0;          ///< number of averaged segments
  std::vector<double> omega;         ///< rad/s, 0 .. pi/T, segment_length/2 + 1 bins
  std::vector<double> Sxx, Syy;      ///< one-sided power spectral densities, unit^2/Hz
  std::vector<std::complex<double>> Sxy;  ///< one-sided cross spectral density
  std::vector<std::complex<double>> F;    ///< Sxy / Sxx (6.8); NaN where Sxx == 0
  std::vector<double> coherence;     ///< |Sxy|^2 / (Sxx Syy) in [0, 1]; 0 where undefined
};

/// Welch estimate from equally spaced samples x (input) and y (output), T = sample time in s.
/// Throws InputError if the series differ in length or are shorter than one segment.
CrossSpectrum welch_cross_spectrum(const std::vector<double>& x, const std::vector<double>& y,
                                   double sample_time, const WelchOptions& options = {});

}  // namespace teletune::ident
