// The interpolator's variance model (measurement.hpp: signal x noise and noise x noise terms) against a
// Monte Carlo of the estimator itself, written out here: a windowed tone in white noise on K channels,
// three DFT bins computed directly, noise-subtracted powers, PeakInterpolator. The straddle of the other
// map axis is an SNR scale (it multiplies every bin's amplitude), so it is covered by the SNR sweep.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "drn/detection/measurement.hpp"
#include "drn/dsp/peak_interpolation.hpp"
#include "drn/dsp/windows.hpp"

namespace drn {
namespace {

constexpr double kPi = std::numbers::pi;
using cd = std::complex<double>;

struct McResult {
  double var_bins2 = 0.0;
  int trials = 0;
};

// Offset estimates of a tone at bin k0 + delta (N samples, FFT size N, window w) with per-channel map
// SNR rho on bin (a^2 |W(0)|^2 / (K N0) with N0 = sigma^2 sum w^2), K channels of equal amplitude and
// random phases, noise mean mu = K N0 subtracted as the chain does (frame_processor.cpp).
McResult monte_carlo(const std::vector<float>& w, double delta, double rho, int K, int trials, std::uint64_t seed) {
  const std::size_t N = w.size();
  const double k0 = static_cast<double>(N / 4);
  double sw = 0, sw2 = 0;
  for (float x : w) sw += x, sw2 += double(x) * x;
  const double n0 = sw2;  // sigma^2 = 1 per sample
  const double amp = std::sqrt(rho * K * n0 / (sw * sw) / K);  // per channel: a_v^2 = rho N0 / |W(0)|^2
  const double mu = K * n0;
  const PeakInterpolator interp(w, N);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, std::sqrt(0.5));
  std::uniform_real_distribution<double> ph(0.0, 2 * kPi);
  std::vector<cd> x(N);
  // DFT kernels of bins k0 - 1, k0, k0 + 1, windowed.
  std::vector<cd> ker(3 * N);
  for (int j = 0; j < 3; ++j)
    for (std::size_t n = 0; n < N; ++n)
      ker[j * N + n] = double(w[n]) * std::polar(1.0, -2 * kPi * (k0 - 1 + j) * static_cast<double>(n) / N);
  double se = 0.0;
  McResult r;
  for (int t = 0; t < trials; ++t) {
    double p[3] = {0, 0, 0};
    for (int v = 0; v < K; ++v) {
      const double phase = ph(rng);
      for (std::size_t n = 0; n < N; ++n)
        x[n] = amp * std::polar(1.0, phase + 2 * kPi * (k0 + delta) * static_cast<double>(n) / N) + cd(g(rng), g(rng));
      for (int j = 0; j < 3; ++j) {
        cd acc{};
        for (std::size_t n = 0; n < N; ++n) acc += ker[j * N + n] * x[n];
        p[j] += std::norm(acc);
      }
    }
    auto sig = [mu](double q) { return std::max(q - mu, 1e-6 * mu); };
    const double est = interp.offset_from_powers(sig(p[0]), sig(p[1]), sig(p[2]));
    se += (est - delta) * (est - delta);
    ++r.trials;
  }
  r.var_bins2 = se / r.trials;
  return r;
}

// The model's variance within the Monte Carlo's confidence interval: the sample mean square of n
// errors has a relative sd of sqrt(2 / n) (Gaussian errors; 3.2 % for n = 2000), so 4 sd = 13 %;
// plus 15 % for the higher-order terms the model leaves out (curvature of sqrt and of the ratio; their
// size was measured with this Monte Carlo: +12..16 % at 9 dB, +2 % at 15 dB). Below ~8 dB per channel
// (near the CFAR threshold) the estimator leaves the small-error regime altogether (measured at 6 dB:
// 0.8 .. 1.6 x the model, the +-0.5 clamp and the peak bin's choice). The first-order model alone
// (eta / (rho K), what the chain reported before) is 1.5-1.8 x low at 9 dB: checked as well.
TEST(InterpolatorVarianceMonteCarlo, MatchesTheEstimatorDownToNineDb) {
  const std::vector<float> w = make_window(WindowSpec{WindowKind::kHann}, 64);
  const InterpolatorVariance model(w, 64);
  const int K = 12, trials = 2000;
  std::uint64_t seed = 1;
  for (double rho_db : {9.0, 15.0, 25.0}) {
    for (double delta : {0.0, 0.3}) {
      const double rho = std::pow(10.0, rho_db / 10.0);
      const McResult mc = monte_carlo(w, delta, rho, K, trials, seed++);
      const double v = model.variance_bins2(delta, rho, K);
      const double v1 = model.eta(delta) / (rho * K);
      std::printf("rho %4.1f dB delta %.2f: MC var %.3e, model %.3e (ratio %.3f), first-order only %.3e (ratio %.3f)\n",
                  rho_db, delta, mc.var_bins2, v, mc.var_bins2 / v, v1, mc.var_bins2 / v1);
      const double tol = 4.0 * std::sqrt(2.0 / trials) + 0.15;
      EXPECT_NEAR(mc.var_bins2 / v, 1.0, tol) << "rho " << rho_db << " dB, delta " << delta;
      if (rho_db == 9.0) {
        EXPECT_GT(mc.var_bins2 / v1, 1.0 + tol) << "the first-order model is not enough at 9 dB";
      }
    }
  }
}

}  // namespace
}  // namespace drn
