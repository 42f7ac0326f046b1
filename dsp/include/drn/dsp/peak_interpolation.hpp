#pragma once
// Sub-bin interpolation of spectral peaks (range, Doppler, angle).
//
// Estimator: window-matched three-point magnitude ratio. For a tone at fractional offset delta from
// bin k, the magnitudes at k-1, k, k+1 are A |W(delta+1)|, A |W(delta)|, A |W(delta-1)| with W the
// window's DTFT in units of FFT bins (zero padding included), so the statistic
//   q = (|X[k+1]| - |X[k-1]|) / (|X[k-1]| + |X[k]| + |X[k+1]|)
// is a function of delta alone (independent of A). It is tabulated once, at construction, from the
// actual window and FFT size (delta in [-0.5, 0.5], 1025 points, checked monotonic) and inverted by
// linear interpolation in the table (interpolation error ~1e-6 bin). Unlike the log-parabolic (Gaussian) fit, it has no model bias for
// any window; the residual bias is the tabulation error (measured in tests/dsp/test_peak_interpolation).
// It holds for the non-coherent sum over channels too: sqrt(sum_v |X_v|^2) = |W| sqrt(sum |A_v|^2).
#include <cstddef>
#include <span>
#include <vector>

namespace drn {

class PeakInterpolator {
 public:
  /// window: the taper applied before the FFT (length N <= fft_size, zero-padded to fft_size).
  /// Throws ConfigError if the statistic is not monotonic (window with a main lobe narrower than
  /// one bin would be needed for that; none of windows.hpp's windows).
  PeakInterpolator(std::span<const float> window, std::size_t fft_size);

  /// Offset in bins, in [-0.5, 0.5]; true peak position = k + offset. Magnitudes (not powers) of
  /// bins k-1, k, k+1, with bin k the local maximum. Clamped to [-0.5, 0.5].
  double offset_from_magnitudes(double left, double centre, double right) const;
  /// Same from powers |X|^2 (square roots taken).
  double offset_from_powers(double left, double centre, double right) const;

 private:
  std::vector<double> q_;      // statistic at delta_[i], increasing
  std::vector<double> delta_;
};

/// Log-parabolic (Gaussian) three-point fit on powers: 0.5 (ln L - ln R) / (ln L - 2 ln C + ln R).
/// Cheap, window-agnostic, biased (a few hundredths of a bin for Hann); used for angle spectra.
double log_parabolic_peak_offset(double left_power, double centre_power, double right_power);

}  // namespace drn
