// Windows against their closed-form gains (DFT-even windows: the sums of the cosine terms vanish
// exactly over a period, so coherent gain = a0 and noise gain = a0^2 + sum_k a_k^2 / 2 for every N).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "drn/data/errors.hpp"
#include "drn/dsp/windows.hpp"

namespace {

using drn::WindowKind;
using drn::WindowSpec;

struct ClosedForm {
  WindowKind kind;
  std::vector<double> a;  // cosine-sum coefficients a0, a1, ... (alternating signs in the window)
};

// Float rounding of each sample is <= 2^-24 relative; the sums over N samples, done in double by
// window_gains, then carry a relative error below N * 2^-24 in the worst case: 1e-7 * N bounds it.
double tolerance(std::size_t n) { return 1e-7 * static_cast<double>(n); }

class CosineWindows : public ::testing::TestWithParam<ClosedForm> {};

TEST_P(CosineWindows, GainsMatchClosedForm) {
  const auto& cf = GetParam();
  double cg = cf.a[0];
  double ng = cf.a[0] * cf.a[0];
  for (std::size_t k = 1; k < cf.a.size(); ++k) ng += cf.a[k] * cf.a[k] / 2.0;
  for (std::size_t n : {16u, 63u, 64u, 255u, 256u, 1024u}) {
    const auto w = drn::make_window(WindowSpec{cf.kind}, n);
    const auto g = drn::window_gains(w);
    EXPECT_NEAR(g.coherent_gain, cg, tolerance(n)) << "N=" << n;
    EXPECT_NEAR(g.noise_gain, ng, tolerance(n)) << "N=" << n;
    EXPECT_NEAR(g.enbw_bins, ng / (cg * cg), 10 * tolerance(n)) << "N=" << n;
    // Sample values from the formula, written out here independently.
    for (std::size_t i = 0; i < n; i += 7) {
      double ref = 0.0;
      for (std::size_t k = 0; k < cf.a.size(); ++k) {
        ref += (k % 2 ? -1.0 : 1.0) * cf.a[k] * std::cos(2.0 * std::numbers::pi * k * i / n);
      }
      EXPECT_NEAR(w[i], ref, 1e-6);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    All, CosineWindows,
    ::testing::Values(ClosedForm{WindowKind::kRectangular, {1.0}}, ClosedForm{WindowKind::kHann, {0.5, 0.5}},
                      ClosedForm{WindowKind::kHamming, {0.54, 0.46}},
                      ClosedForm{WindowKind::kBlackman, {0.42, 0.5, 0.08}},
                      ClosedForm{WindowKind::kBlackmanHarris, {0.35875, 0.48829, 0.14128, 0.01168}}));

TEST(Windows, HannEnbwIsOneAndAHalfBins) {
  const auto g = drn::window_gains(drn::make_window(WindowSpec{WindowKind::kHann}, 128));
  EXPECT_NEAR(g.enbw_bins, 1.5, 1e-6);
  EXPECT_NEAR(g.coherent_gain, 0.5, 1e-7);
}

// Taylor: w = 1 + 2 sum F_m cos(2 pi m x) with x centred, so coherent gain 1 and noise gain
// 1 + 2 sum F_m^2 exactly; and the peak sidelobe sits at the requested level.
TEST(Windows, TaylorGainsAndSidelobeLevel) {
  for (auto [nbar, sll] : {std::pair{4, 30.0}, std::pair{5, 35.0}, std::pair{6, 40.0}}) {
    const auto f = drn::taylor_coefficients(nbar, sll);
    ASSERT_EQ(f.size(), static_cast<std::size_t>(nbar - 1));
    double ng = 1.0;
    for (double fm : f) ng += 2.0 * fm * fm;
    const std::size_t n = 128;
    WindowSpec spec{WindowKind::kTaylor, nbar, sll};
    const auto w = drn::make_window(spec, n);
    const auto g = drn::window_gains(w);
    EXPECT_NEAR(g.coherent_gain, 1.0, tolerance(n));
    EXPECT_NEAR(g.noise_gain, ng, tolerance(n));
    // Peak sidelobe by a naive, 16x zero-padded DTFT: outside the first null, the highest lobe.
    const std::size_t pad = 16 * n;
    std::vector<double> mag(pad / 2);
    for (std::size_t k = 0; k < pad / 2; ++k) {
      std::complex<double> s{};
      for (std::size_t i = 0; i < n; ++i) s += static_cast<double>(w[i]) * std::polar(1.0, -2.0 * std::numbers::pi * k * i / pad);
      mag[k] = std::abs(s);
    }
    std::size_t k = 1;
    while (k + 1 < mag.size() && mag[k + 1] < mag[k]) ++k;  // walk down the main lobe to its null
    double peak_sidelobe = 0.0;
    for (; k < mag.size(); ++k) peak_sidelobe = std::max(peak_sidelobe, mag[k]);
    const double level_db = 20.0 * std::log10(peak_sidelobe / mag[0]);
    // Taylor's design holds the first nbar-1 sidelobes near -sll; for finite N and the nbar used here
    // the realised peak is within about 1 dB of the design value (Carrara et al., table 3.1).
    EXPECT_NEAR(level_db, -sll, 1.0) << "nbar=" << nbar << " sll=" << sll;
  }
}

TEST(Windows, ParseAndErrors) {
  EXPECT_EQ(drn::parse_window("hann").kind, WindowKind::kHann);
  EXPECT_EQ(drn::parse_window("blackman-harris").kind, WindowKind::kBlackmanHarris);
  const auto t = drn::parse_window("taylor:5:35");
  EXPECT_EQ(t.kind, WindowKind::kTaylor);
  EXPECT_EQ(t.taylor_nbar, 5);
  EXPECT_DOUBLE_EQ(t.taylor_sidelobe_db, 35.0);
  EXPECT_EQ(drn::to_string(t), "taylor:5:35");
  EXPECT_THROW(drn::parse_window("kaiser"), drn::ConfigError);
  EXPECT_THROW(drn::parse_window("taylor:x"), drn::ConfigError);
  EXPECT_THROW(drn::parse_window("taylor:0:30"), drn::ConfigError);
  EXPECT_THROW(drn::make_window(WindowSpec{WindowKind::kTaylor, 10, 30.0}, 16), drn::ConfigError);
  EXPECT_THROW(drn::make_window(WindowSpec{WindowKind::kHann}, 0), drn::ConfigError);
  try {
    drn::parse_window("kaiser");
  } catch (const drn::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("kaiser"), std::string::npos);
  }
}

}  // namespace
