// Variance model pieces against closed forms and bounds; peak grouping against a plain reference.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "drn/detection/measurement.hpp"
#include "drn/detection/peaks.hpp"
#include "drn/dsp/windows.hpp"

namespace drn {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WindowMoments, RectangularGivesTheToneCrlb) {
  for (std::size_t n : {8u, 64u, 256u}) {
    const std::vector<float> w(n, 1.0f);
    const WindowMoments m = window_moments(w);
    const double N = static_cast<double>(n);
    EXPECT_NEAR(m.sum_t2, N * (N * N - 1) / 12, 1e-9 * N * N * N);
    // var(omega) = 6 / (s N (N^2 - 1)) (Rife & Boorstyn)
    EXPECT_NEAR(frequency_variance_per_sample_snr(m, 10.0), 6.0 / (10.0 * N * (N * N - 1)), 1e-12);
  }
}

TEST(WindowMoments, TaperNeverBeatsTheBound) {
  for (WindowKind k : {WindowKind::kHann, WindowKind::kHamming, WindowKind::kBlackmanHarris, WindowKind::kTaylor}) {
    const auto w = make_window({k}, 64);
    const std::vector<float> rect(64, 1.0f);
    EXPECT_GT(frequency_variance_per_sample_snr(window_moments(w), 1.0),
              frequency_variance_per_sample_snr(window_moments(rect), 1.0));
  }
}

TEST(Scalloping, RectangularMatchesDirichletKernel) {
  const std::size_t n = 32;
  const std::vector<float> w(n, 1.0f);
  for (double d : {0.0, 0.1, 0.25, 0.5}) {
    const double ref = d == 0 ? 1.0 : std::pow(std::sin(kPi * d) / (n * std::sin(kPi * d / n)), 2);
    EXPECT_NEAR(scalloping_power_ratio(w, n, d), ref, 1e-9);
  }
  // zero padding x2: half a padded bin is a quarter of an original bin
  EXPECT_NEAR(scalloping_power_ratio(w, 2 * n, 0.5), std::pow(std::sin(kPi * 0.25) / (n * std::sin(kPi * 0.25 / n)), 2), 1e-9);
}

// The interpolator's variance can never be below the Cramer-Rao bound of the whole record:
// CRLB in bins^2 = 6 / (N (N^2 - 1) s_tot) (N_fft / 2 pi)^2 with s_tot = rho K sum(w^2) / sum(w)^2.
TEST(InterpolatorVariance, AboveTheCramerRaoBound) {
  for (WindowKind k : {WindowKind::kRectangular, WindowKind::kHann, WindowKind::kBlackmanHarris}) {
    for (std::size_t pad : {1u, 2u}) {
      const std::size_t n = 64;
      const auto w = make_window({k}, n);
      const auto g = window_gains(w);
      InterpolatorVariance iv(w, n * pad);
      const double rho = 100.0, K = 8;
      const double s_tot = rho * K * g.sum_squares / (g.sum * g.sum);
      const double crlb = 6.0 / (n * (n * n - 1.0) * s_tot) * std::pow(n * pad / (2 * kPi), 2);
      for (double d = -0.5; d <= 0.5; d += 0.125) {
        const double v = iv.variance_bins2(d, rho, 8);
        EXPECT_GE(v, crlb * 0.999) << "window " << to_string(WindowSpec{k}) << " pad " << pad << " delta " << d;
        // tapered windows: within a small factor of the bound (measured: up to 10.4 for
        // Blackman-Harris, whose wide main lobe spreads the information over more than three
        // bins; rect without padding is a poor three-point case near delta = +-0.5)
        if (k != WindowKind::kRectangular) {
          EXPECT_LT(v, 12 * crlb);
        }
      }
    }
  }
}

// Peak grouping against a plain reference: a hit is kept iff no neighbouring hit (3x3, Doppler
// circular) is stronger (ties: earlier raster index wins); then strongest first, capped.
TEST(PeakGrouping, MatchesPlainReference) {
  std::mt19937_64 rng(5);
  std::exponential_distribution<float> e(1.0f);
  const std::size_t R = 30, D = 16;
  RangeDopplerPower map;
  map.resize(R, D);
  for (auto& p : map.power) p = std::floor(e(rng) * 4.0f);  // many ties on purpose
  std::vector<CfarHit> hits;
  for (std::size_t r = 0; r < R; ++r)
    for (std::size_t d = 0; d < D; ++d)
      if (map.at(r, d) >= 3.0f) hits.push_back({static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(d), map.at(r, d), 0, 0});
  std::vector<CfarHit> ref;
  auto is_hit = [&](std::size_t r, std::size_t d) { return map.at(r, d) >= 3.0f; };
  for (const auto& h : hits) {
    bool keep = true;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const long rr = static_cast<long>(h.range_bin) + dr;
        if ((dr == 0 && dc == 0) || rr < 0 || rr >= static_cast<long>(R)) continue;
        const std::size_t cc = (h.doppler_col + D + dc) % D;
        if (!is_hit(rr, cc)) continue;
        const float q = map.at(rr, cc), p = map.at(h.range_bin, h.doppler_col);
        if (q > p || (q == p && rr * D + cc < h.range_bin * D + h.doppler_col)) keep = false;
      }
    if (keep) ref.push_back(h);
  }
  std::stable_sort(ref.begin(), ref.end(), [](const CfarHit& a, const CfarHit& b) { return a.power > b.power; });
  ASSERT_GT(ref.size(), 10u);
  std::vector<std::uint8_t> mask;
  std::vector<CfarHit> peaks;
  group_peaks(map, hits, 10, mask, peaks);
  ASSERT_EQ(peaks.size(), 10u);
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(peaks[i].range_bin, ref[i].range_bin);
    EXPECT_EQ(peaks[i].doppler_col, ref[i].doppler_col);
  }
  group_peaks(map, hits, 1000, mask, peaks);
  EXPECT_EQ(peaks.size(), ref.size());
}

}  // namespace
}  // namespace drn
