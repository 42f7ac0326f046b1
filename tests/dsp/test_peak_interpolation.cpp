// Sub-bin peak interpolation: bias across fractional offsets for every window, with and without
// zero padding, measured against naive DFTs of exact tones computed here.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "drn/data/errors.hpp"
#include "drn/dsp/peak_interpolation.hpp"
#include "drn/dsp/windows.hpp"
#include "dsp_test_util.hpp"

namespace {

using drn::test::cd;
using drn::test::kPi;

// Naive DFT of w[n] exp(j 2 pi f n / nfft) at integer bin k (double precision).
cd dft_at(const std::vector<float>& w, std::size_t nfft, double f, long k) {
  cd s{};
  for (std::size_t n = 0; n < w.size(); ++n) s += double(w[n]) * std::polar(1.0, 2.0 * kPi * (f - double(k)) * n / nfft);
  return s;
}

struct Case {
  drn::WindowSpec window;
  std::size_t n, pad;
};

class PeakBias : public ::testing::TestWithParam<Case> {};

TEST_P(PeakBias, WindowMatchedEstimatorIsUnbiased) {
  const auto c = GetParam();
  const auto w = drn::make_window(c.window, c.n);
  const std::size_t nfft = c.n * c.pad;
  drn::PeakInterpolator interp(w, nfft);
  const long k = static_cast<long>(nfft / 4);
  double max_bias = 0.0, max_bias_logpar = 0.0, max_bias_sum = 0.0;
  for (int i = 0; i <= 50; ++i) {
    const double delta = -0.5 + i / 50.0;
    const double f = double(k) + delta;
    const double l = std::abs(dft_at(w, nfft, f, k - 1)), m = std::abs(dft_at(w, nfft, f, k)),
                 r = std::abs(dft_at(w, nfft, f, k + 1));
    max_bias = std::max(max_bias, std::abs(interp.offset_from_magnitudes(l, m, r) - delta));
    max_bias_logpar = std::max(max_bias_logpar, std::abs(drn::log_parabolic_peak_offset(l * l, m * m, r * r) - delta));
    // Non-coherent sum over 3 channels of different amplitudes: same shape, same estimate.
    const double g = 1.0 + 4.0 + 0.25;
    max_bias_sum = std::max(max_bias_sum, std::abs(interp.offset_from_powers(g * l * l, g * m * m, g * r * r) - delta));
  }
  // Residual = linear interpolation in a 1025-point table of a smooth function: (1/1024)^2 scale.
  // 1e-4 bin is a conservative bound, far below the 0.05 bin requirement.
  EXPECT_LT(max_bias, 1e-4) << drn::to_string(c.window) << " N=" << c.n << " pad=" << c.pad;
  EXPECT_LT(max_bias_sum, 1e-4);
  RecordProperty("max_bias_bins", std::to_string(max_bias));
  RecordProperty("max_bias_log_parabolic_bins", std::to_string(max_bias_logpar));
  std::printf("%-16s N=%4zu pad=%zu  window-matched max bias %.2e bin, log-parabolic %.2e bin\n",
              drn::to_string(c.window).c_str(), c.n, c.pad, max_bias, max_bias_logpar);
}

INSTANTIATE_TEST_SUITE_P(
    Windows, PeakBias,
    ::testing::Values(Case{{drn::WindowKind::kRectangular}, 64, 2}, Case{{drn::WindowKind::kRectangular}, 64, 1},
                      Case{{drn::WindowKind::kHann}, 64, 1}, Case{{drn::WindowKind::kHann}, 256, 1},
                      Case{{drn::WindowKind::kHann}, 48, 2}, Case{{drn::WindowKind::kHamming}, 128, 1},
                      Case{{drn::WindowKind::kBlackman}, 128, 1}, Case{{drn::WindowKind::kBlackmanHarris}, 128, 1},
                      Case{{drn::WindowKind::kTaylor, 4, 30.0}, 128, 1}, Case{{drn::WindowKind::kHann}, 128, 4}));

TEST(PeakInterpolation, NoisyToneErrorIsSmall) {
  // Hann, N = 128, tone SNR per sample 0 dB -> post-FFT SNR ~ 128 * 0.5^2/0.375 = 85 (19 dB).
  // Error std is a few hundredths of a bin; check the mean over trials is unbiased to < 0.01 bin
  // (standard error of the mean over 400 trials ~ 0.002 bin).
  const auto w = drn::make_window({drn::WindowKind::kHann}, 128);
  drn::PeakInterpolator interp(w, 128);
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, std::sqrt(0.5));
  for (double delta : {-0.3, 0.0, 0.25}) {
    double sum = 0.0;
    const int trials = 400;
    for (int t = 0; t < trials; ++t) {
      std::vector<cd> x(128);
      for (std::size_t n = 0; n < 128; ++n) x[n] = std::polar(1.0, 2.0 * kPi * (20.0 + delta) * n / 128.0) + cd(g(rng), g(rng));
      double mag[3];
      for (int j = 0; j < 3; ++j) {
        cd s{};
        for (std::size_t n = 0; n < 128; ++n) s += double(w[n]) * x[n] * std::polar(1.0, -2.0 * kPi * (19 + j) * n / 128.0);
        mag[j] = std::abs(s);
      }
      sum += interp.offset_from_magnitudes(mag[0], mag[1], mag[2]);
    }
    EXPECT_NEAR(sum / trials, delta, 0.01);
  }
}

TEST(PeakInterpolation, InvalidInput) {
  const std::vector<float> w(64, 1.0f);
  EXPECT_THROW(drn::PeakInterpolator(w, 32), drn::ConfigError);
  EXPECT_THROW(drn::PeakInterpolator(std::vector<float>{}, 32), drn::ConfigError);
}

}  // namespace
