#pragma once
// Tapering windows for the range, Doppler and angle FFTs, with the gains that calibrate powers.
//
// All windows are DFT-even ("periodic", Harris 1978): w[n] for n = 0..N-1 is one period of the
// N-periodic window, so the closed-form gains hold exactly for every N (a symmetric window would
// deviate by O(1/N)). A tone of amplitude a at an exact bin gives |X| = a * N * coherent_gain; white
// noise of variance s2 gives E|X|^2 = s2 * N * noise_gain; the SNR loss of the window is
// coherent_gain^2 / noise_gain = 1 / enbw_bins.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace drn {

enum class WindowKind {
  kRectangular,
  kHann,            ///< 0.5 - 0.5 cos
  kHamming,         ///< 0.54 - 0.46 cos
  kBlackman,        ///< 0.42 - 0.5 cos + 0.08 cos2 (exact-ish "classic" Blackman)
  kBlackmanHarris,  ///< 4-term, -92 dB (0.35875, 0.48829, 0.14128, 0.01168)
  kTaylor,          ///< Taylor, nbar terms, peak sidelobe taylor_sidelobe_db below the mainlobe
};

struct WindowSpec {
  WindowKind kind = WindowKind::kHann;
  int taylor_nbar = 4;               ///< number of nearly constant-level sidelobes (>= 1)
  double taylor_sidelobe_db = 30.0;  ///< peak sidelobe level below the mainlobe, dB (> 0)
};

/// Closed-form-checked gains of a sampled window w[0..N-1].
struct WindowGains {
  double sum = 0.0;             ///< sum w
  double sum_squares = 0.0;     ///< sum w^2
  double coherent_gain = 0.0;   ///< sum w / N
  double noise_gain = 0.0;      ///< sum w^2 / N
  double enbw_bins = 0.0;       ///< equivalent noise bandwidth = N sum w^2 / (sum w)^2
};

/// Fill `out` (length N >= 1) with the window. Taylor needs 2*(nbar-1) < N. Throws ConfigError on
/// invalid parameters (naming the parameter and its value).
void fill_window(const WindowSpec& spec, std::span<float> out);
std::vector<float> make_window(const WindowSpec& spec, std::size_t length);

/// Gains of an arbitrary window (computed in double).
WindowGains window_gains(std::span<const float> window);

/// Taylor coefficients F_1..F_{nbar-1}: w[n] = 1 + 2 sum_m F_m cos(2 pi m (n - N/2) / N).
/// (Carrara, Goodman & Majewski 1995, eq. for the "Taylor weighting".) Exposed for tests.
std::vector<double> taylor_coefficients(int nbar, double sidelobe_db);

/// "rect", "hann", "hamming", "blackman", "blackman-harris", "taylor" or "taylor:NBAR:SLL_DB".
/// Throws ConfigError naming the value and the accepted names.
WindowSpec parse_window(const std::string& text);
std::string to_string(const WindowSpec& spec);

}  // namespace drn
