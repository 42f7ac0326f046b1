// RangeDopplerProcessor against a naive double-precision DFT reference, Parseval, calibration and
// clutter removal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <thread>

#include <unistd.h>

#include "drn/data/errors.hpp"
#include "drn/dsp/range_doppler_processor.hpp"
#include "dsp_test_util.hpp"

namespace {

using drn::test::cd;
using drn::cf32;

constexpr double kEps = std::numeric_limits<float>::epsilon();

// Float FFT error: the rms error of a float FFT of size N is ~ eps sqrt(log2 N) ||X||_2 / sqrt(N)
// per output (Schatzman 1996), and ||X||_2 / sqrt(N) = ||x||_2 by Parseval; the window copy and the
// two stages add a few eps. We bound the max element error by 20x that rms figure (a margin for
// the max over ~1e4 outputs and the two passes).
double fft_tolerance(double input_l2, std::size_t n_total) {
  return 20.0 * kEps * std::sqrt(std::log2(static_cast<double>(n_total))) * input_l2;
}

double l2_per_channel(const drn::FrameCube& f) {
  double e = 0.0;
  for (auto x : f.samples()) e += std::norm(cd(x));
  return std::sqrt(e / static_cast<double>(f.shape().slots * f.shape().rx));
}

struct Case {
  bool clutter;
  std::size_t nr, nd;
};

class RangeDopplerVsNaiveDft : public ::testing::TestWithParam<Case> {};

TEST_P(RangeDopplerVsNaiveDft, CubeAndPowerMatch) {
  const auto c = GetParam();
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{16, 2, 2, 48};
  cfg.range_fft_size = c.nr;
  cfg.doppler_fft_size = c.nd;
  cfg.range_window = drn::WindowSpec{drn::WindowKind::kHann};
  cfg.doppler_window = drn::WindowSpec{drn::WindowKind::kHamming};
  cfg.clutter_removal = c.clutter;
  cfg.rigor = drn::FftPlanRigor::kEstimate;
  auto proc = drn::make_range_doppler_processor(cfg);
  ASSERT_EQ(proc->range_bins(), c.nr);
  ASSERT_EQ(proc->doppler_bins(), c.nd);
  ASSERT_EQ(proc->virtual_channels(), 4u);
  drn::FrameCube frame(cfg.shape);
  drn::RangeDopplerPower power;
  // Two different frames through the same instance: the second catches state kept between runs
  // (e.g. a zero-padding region overwritten by the first).
  for (unsigned seed : {1u, 2u}) {
    drn::test::fill_noise(frame, seed, 100.0);
    // A strong tone as well, so the data are not white.
    drn::test::add_scatterer(frame, drn::test::small_radar({1, 4}, 16, 48), 300.0, 12.0, 1.5, 0.2, 0.0);
    proc->run(frame, power);
    const auto ref = drn::test::reference_cube(frame, c.nr, c.nr, c.nd, drn::test::hann(48), drn::test::hamming(16),
                                               c.clutter);
    const auto view = proc->cube();
    const double tol = fft_tolerance(l2_per_channel(frame), c.nr * c.nd);
    double max_err = 0.0, max_mag = 0.0;
    for (std::size_t v = 0; v < 4; ++v)
      for (std::size_t r = 0; r < c.nr; ++r)
        for (std::size_t d = 0; d < c.nd; ++d) {
          const cd want = ref[(v * c.nr + r) * c.nd + d];
          max_err = std::max(max_err, std::abs(cd(view.at(v, r, d)) - want));
          max_mag = std::max(max_mag, std::abs(want));
        }
    EXPECT_LT(max_err, tol) << "seed " << seed << " max |X| " << max_mag;
    // Power = sum over channels of |X|^2, same (shifted) columns.
    double max_perr = 0.0;
    for (std::size_t r = 0; r < c.nr; ++r)
      for (std::size_t d = 0; d < c.nd; ++d) {
        double p = 0.0;
        for (std::size_t v = 0; v < 4; ++v) p += std::norm(ref[(v * c.nr + r) * c.nd + d]);
        max_perr = std::max(max_perr, std::abs(power.at(r, d) - p));
      }
    // |a|^2 - |b|^2 <= (|a| + |b|) |a - b|, summed over 4 channels.
    EXPECT_LT(max_perr, 4.0 * (2.0 * max_mag + tol) * tol);
  }
}

INSTANTIATE_TEST_SUITE_P(PaddingAndClutter, RangeDopplerVsNaiveDft,
                         ::testing::Values(Case{false, 48, 16}, Case{false, 64, 32}, Case{true, 64, 16},
                                           Case{true, 48, 32}));

TEST(RangeDoppler, RealAdcKeepsPositiveHalfAndUsesRealPart) {
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{8, 3, 2, 40};
  cfg.complex_adc = false;
  cfg.range_fft_size = 64;
  cfg.rigor = drn::FftPlanRigor::kEstimate;
  auto proc = drn::make_range_doppler_processor(cfg);
  ASSERT_EQ(proc->range_bins(), 32u);
  ASSERT_EQ(proc->doppler_bins(), 8u);
  drn::FrameCube frame(cfg.shape);
  drn::test::fill_noise(frame, 7, 50.0);  // imaginary parts are garbage that must be ignored
  drn::RangeDopplerPower power;
  proc->run(frame, power);
  const auto ref = drn::test::reference_cube(frame, 64, 32, 8, drn::test::hann(40), drn::test::hann(8), false, true);
  double e = 0.0;
  for (auto x : frame.samples()) e += double(x.real()) * x.real();
  const double tol = fft_tolerance(std::sqrt(e / 6.0), 64 * 8);
  const auto view = proc->cube();
  double max_err = 0.0;
  for (std::size_t v = 0; v < 6; ++v)
    for (std::size_t r = 0; r < 32; ++r)
      for (std::size_t d = 0; d < 8; ++d)
        max_err = std::max(max_err, std::abs(cd(view.at(v, r, d)) - ref[(v * 32 + r) * 8 + d]));
  EXPECT_LT(max_err, tol);
}

// Parseval with rectangular windows and no padding: sum over cells of the power map equals
// Nr Nd sum |x|^2 (FFTW's unnormalised transforms); relative float error ~ eps log2 N.
TEST(RangeDoppler, ParsevalAndNoisePowerGain) {
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{32, 3, 4, 64};
  cfg.range_window = drn::WindowSpec{drn::WindowKind::kRectangular};
  cfg.doppler_window = drn::WindowSpec{drn::WindowKind::kRectangular};
  cfg.rigor = drn::FftPlanRigor::kEstimate;
  auto proc = drn::make_range_doppler_processor(cfg);
  drn::FrameCube frame(cfg.shape);
  drn::test::fill_noise(frame, 3, 10.0);
  drn::RangeDopplerPower power;
  proc->run(frame, power);
  double in = 0.0, out = 0.0;
  for (auto x : frame.samples()) in += std::norm(cd(x));
  for (float p : power.power) out += p;
  EXPECT_NEAR(out / (64.0 * 32.0 * in), 1.0, 1e-5);

  // noise_power_gain: for unit-modulus samples of random phase, E|X|^2 is exactly the per-cell mean
  // of sum |wr wd x|^2 Nr Nd / (Nr Nd) = sum wr^2 sum wd^2 (Parseval again, with Hann windows).
  cfg.range_window = drn::WindowSpec{drn::WindowKind::kHann};
  cfg.doppler_window = drn::WindowSpec{drn::WindowKind::kHann};
  auto hann_proc = drn::make_range_doppler_processor(cfg);
  for (auto& x : frame.samples()) x = std::polar(1.0f, std::arg(x));
  hann_proc->run(frame, power);
  out = 0.0;
  for (float p : power.power) out += p;
  const double mean_cell_per_channel = out / (64.0 * 32.0 * 12.0);
  const auto wr = drn::test::hann(64), wd = drn::test::hann(32);
  double swr2 = 0.0, swd2 = 0.0, swr = 0.0, swd = 0.0;
  for (double w : wr) swr2 += w * w, swr += w;
  for (double w : wd) swd2 += w * w, swd += w;
  EXPECT_NEAR(mean_cell_per_channel / (swr2 * swd2), 1.0, 1e-5);
  EXPECT_NEAR(hann_proc->gains().noise_power_gain / (swr2 * swd2), 1.0, 1e-6);
  EXPECT_NEAR(hann_proc->gains().coherent_power_gain / (swr * swr * swd * swd), 1.0, 1e-6);
}

// A static reflector (same phase every loop) and a mover on an exact Doppler bin: with clutter
// removal the static one disappears (to float rounding of its range spectrum) and the mover is
// untouched (its loop mean is exactly zero on an integer bin). Without it, the static tone's power
// is exactly the calibrated coherent gain times its amplitude squared.
TEST(RangeDoppler, ClutterRemovalRemovesStaticKeepsMoving) {
  const int loops = 32, samples = 64;
  const auto radar = drn::test::small_radar({1, 4}, loops, samples);
  drn::RangeDopplerConfig cfg = drn::RangeDopplerConfig::from_radar(radar);
  EXPECT_FALSE(cfg.clutter_removal);
  cfg.rigor = drn::FftPlanRigor::kEstimate;
  // On-bin targets: range bin 10 static, range bin 20 moving with Doppler bin +3. Tones built here
  // directly as exp(j2pi(k n / Ns + d l / L)) with a per-channel phase.
  drn::FrameCube stat(cfg.shape), moving(cfg.shape), both(cfg.shape);
  const double a_static = 1000.0, a_moving = 10.0;
  for (std::size_t l = 0; l < cfg.shape.loops; ++l)
    for (std::size_t m = 0; m < cfg.shape.slots; ++m)
      for (std::size_t r = 0; r < cfg.shape.rx; ++r)
        for (std::size_t n = 0; n < cfg.shape.samples; ++n) {
          const double ch = 0.7 * double(m * 4 + r);
          stat.at(l, m, r, n) = cf32(std::polar(a_static, 2.0 * drn::test::kPi * 10.0 * n / samples + ch));
          moving.at(l, m, r, n) =
              cf32(std::polar(a_moving, 2.0 * drn::test::kPi * (20.0 * n / samples + 3.0 * l / loops) - ch));
          both.at(l, m, r, n) = stat.at(l, m, r, n) + moving.at(l, m, r, n);
        }
  drn::RangeDopplerPower p_off, p_on;
  auto off = drn::make_range_doppler_processor(cfg);
  off->run(both, p_off);
  const double cg = off->gains().coherent_power_gain;
  const std::size_t zero_col = loops / 2;
  EXPECT_NEAR(p_off.at(10, zero_col) / (8.0 * a_static * a_static * cg), 1.0, 1e-5);
  EXPECT_NEAR(p_off.at(20, zero_col + 3) / (8.0 * a_moving * a_moving * cg), 1.0, 1e-4);

  cfg.clutter_removal = true;
  auto on = drn::make_range_doppler_processor(cfg);
  on->run(both, p_on);
  const auto ref = drn::test::reference_cube(moving, samples, samples, loops, drn::test::hann(samples),
                                             drn::test::hann(loops), false);
  // Residue of the static tone: its range spectrum (|X| = a Ns / 2 at bin 10) is subtracted in
  // float, leaving ~eps |X| per loop, then summed over loops with the Doppler window.
  const double static_range_mag = a_static * samples * 0.5;
  const double tol = 20.0 * kEps * static_range_mag * std::sqrt(double(loops)) +
                     fft_tolerance(a_moving * std::sqrt(double(loops * samples)), samples * loops);
  const auto view = on->cube();
  double max_err = 0.0;
  for (std::size_t v = 0; v < 8; ++v)
    for (std::size_t r = 0; r < std::size_t(samples); ++r)
      for (std::size_t d = 0; d < std::size_t(loops); ++d)
        max_err = std::max(max_err, std::abs(cd(view.at(v, r, d)) - ref[(v * samples + r) * loops + d]));
  EXPECT_LT(max_err, tol);
  EXPECT_LT(p_on.at(10, zero_col), 1e-6 * p_off.at(10, zero_col));
  EXPECT_NEAR(p_on.at(20, zero_col + 3) / p_off.at(20, zero_col + 3), 1.0, 1e-4);

  drn::RadarConfig with_cr = radar;
  with_cr.clutter_removal = true;
  EXPECT_TRUE(drn::RangeDopplerConfig::from_radar(with_cr).clutter_removal);
}

// Clutter removal is done after the Doppler FFT: with the Doppler window w (times (-1)^l for the
// shift), FFT((x - m) w)[k] = FFT(x w)[k] - m D[k], D = FFT(w) precomputed, m = loop mean of the
// range spectrum (summed while the tile is transposed). The identity is exact; what changes is the
// rounding, which now scales with the clutter *before* it is removed. Checked here against the
// plain reference (time-domain mean removal, double DFTs) with a strong static reflector (1e4, 40 dB
// above the mover and 60 dB above the noise), an odd loop count (15, Doppler padded to 16: the odd
// last loop of the pairwise transpose), an odd range-bin count (45: the odd last bin of a tile),
// complex and real ADC.
TEST(RangeDoppler, ClutterRemovalAfterDopplerFftMatchesTimeDomainReference) {
  for (bool complex_adc : {true, false}) {
    drn::RangeDopplerConfig cfg;
    cfg.shape = drn::CubeShape{15, 2, 2, 40};
    cfg.complex_adc = complex_adc;
    cfg.range_fft_size = complex_adc ? 45 : 90;
    cfg.doppler_fft_size = 16;
    cfg.range_window = drn::WindowSpec{drn::WindowKind::kHann};
    cfg.doppler_window = drn::WindowSpec{drn::WindowKind::kHamming};
    cfg.clutter_removal = true;
    cfg.rigor = drn::FftPlanRigor::kEstimate;
    auto proc = drn::make_range_doppler_processor(cfg);
    const std::size_t R = proc->range_bins(), D = 16, L = 15, S = 40, V = 4;
    ASSERT_EQ(R, 45u);
    drn::FrameCube frame(cfg.shape);
    drn::test::fill_noise(frame, 3, 10.0);
    const double a_static = 1e4, a_moving = 100.0;
    for (std::size_t l = 0; l < L; ++l)
      for (std::size_t v = 0; v < V; ++v)
        for (std::size_t n = 0; n < S; ++n) {
          const double ch = 0.9 * double(v);
          frame.data()[(l * V + v) * S + n] +=
              cf32(std::polar(a_static, 2.0 * drn::test::kPi * 7.3 * n / S + ch)) +
              cf32(std::polar(a_moving, 2.0 * drn::test::kPi * (15.6 * n / S + 2.4 * l / L) - ch));
        }
    drn::RangeDopplerPower power;
    proc->run(frame, power);
    const auto ref = drn::test::reference_cube(frame, cfg.range_fft_size, R, D, drn::test::hann(S),
                                               drn::test::hamming(L), true, !complex_adc);
    // Tolerance, from the float operations actually done:
    //  - the range and Doppler FFTs of the data *with* the clutter: fft_tolerance of the channel's
    //    input energy (the clutter dominates it);
    //  - the loop mean m, a float sum of L range-spectrum values: |error| <= L eps max|X_range|
    //    (recursive-summation bound), max|X_range| <= sum wr max|x|; it is multiplied by
    //    |D[k]| <= sum wd, and D itself (double, rounded to float) adds eps |m| sum wd.
    double e = 0.0, max_x = 0.0;
    for (auto x : frame.samples()) {
      const cd z = complex_adc ? cd(x) : cd(x.real(), 0.0);
      e += std::norm(z);
      max_x = std::max(max_x, std::abs(z));
    }
    double swr = 0.0, swd = 0.0;
    for (double w : drn::test::hann(S)) swr += w;
    for (double w : drn::test::hamming(L)) swd += w;
    const double tol = fft_tolerance(std::sqrt(e / double(V)), cfg.range_fft_size * D) +
                       (double(L) + 1.0) * kEps * swr * max_x * swd;
    const auto view = proc->cube();
    double max_err = 0.0, max_mag = 0.0;
    for (std::size_t v = 0; v < V; ++v)
      for (std::size_t r = 0; r < R; ++r)
        for (std::size_t d = 0; d < D; ++d) {
          const cd want = ref[(v * R + r) * D + d];
          max_err = std::max(max_err, std::abs(cd(view.at(v, r, d)) - want));
          max_mag = std::max(max_mag, std::abs(want));
        }
    EXPECT_LT(max_err, tol) << (complex_adc ? "complex" : "real") << " ADC, max |X| " << max_mag;
    // The static reflector is gone: what is left is the mover, whose peak is far above the bound.
    EXPECT_GT(max_mag, 100.0 * tol);
    double max_perr = 0.0;
    for (std::size_t r = 0; r < R; ++r)
      for (std::size_t d = 0; d < D; ++d) {
        double p = 0.0;
        for (std::size_t v = 0; v < V; ++v) p += std::norm(ref[(v * R + r) * D + d]);
        max_perr = std::max(max_perr, std::abs(power.at(r, d) - p));
      }
    EXPECT_LT(max_perr, double(V) * (2.0 * max_mag + tol) * tol);
  }
}

// run() interleaves the range and Doppler halves per virtual channel (one channel's spectra reused);
// range_stage() + doppler_stage() keep every channel's spectra. Same plans, same arithmetic: the
// cube and the power map must be bit-identical.
TEST(RangeDoppler, StageHalvesEqualRun) {
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{16, 2, 2, 48};
  cfg.range_fft_size = 64;
  cfg.clutter_removal = true;
  cfg.rigor = drn::FftPlanRigor::kEstimate;
  auto a = drn::make_range_doppler_processor(cfg);
  auto b = drn::make_range_doppler_processor(cfg);
  drn::FrameCube frame(cfg.shape);
  drn::test::fill_noise(frame, 5, 30.0);
  drn::RangeDopplerPower pa, pb;
  a->run(frame, pa);
  b->range_stage(frame);
  b->doppler_stage(pb);
  EXPECT_EQ(pa.power, pb.power);
  const auto va = a->cube(), vb = b->cube();
  std::size_t differ = 0;
  for (std::size_t v = 0; v < 4; ++v)
    for (std::size_t r = 0; r < 64; ++r)
      for (std::size_t d = 0; d < 16; ++d) differ += va.at(v, r, d) != vb.at(v, r, d);
  EXPECT_EQ(differ, 0u);
}

// The AVX-512 clones of the copy, transpose and power kernels against the baseline-ISA ones: same
// IEEE operations per element in the same order, no FMA contraction, so the cube and the power map
// must be the same bits. Shapes: the AWR1843 frame (full 8 x 8 blocks), an odd loop count (pairs
// and a last loop after the 8-loop blocks), range bins not a multiple of 8 (the portable tail of a
// tile; an odd count: its last bin summed loop by loop), Doppler zero padding (dense clutter form), clutter on and off, real ADC. On a CPU without
// AVX-512 both are the baseline kernels and the test is skipped.
TEST(RangeDoppler, KernelsGiveTheSameBits) {
  struct Shape {
    drn::CubeShape shape;
    std::size_t nr, nd;
    bool complex_adc;
  };
  const Shape shapes[] = {{drn::CubeShape{128, 3, 4, 256}, 256, 128, true},
                          {drn::CubeShape{13, 2, 3, 44}, 44, 14, true},
                          {drn::CubeShape{21, 1, 2, 40}, 60, 64, true},
                          {drn::CubeShape{10, 1, 2, 45}, 45, 10, true},
                          {drn::CubeShape{16, 2, 2, 64}, 64, 16, false}};
  for (const Shape& sh : shapes) {
    for (bool clutter : {false, true}) {
      drn::RangeDopplerConfig cfg;
      cfg.shape = sh.shape;
      cfg.range_fft_size = sh.nr;
      cfg.doppler_fft_size = sh.nd;
      cfg.complex_adc = sh.complex_adc;
      cfg.clutter_removal = clutter;
      cfg.rigor = drn::FftPlanRigor::kEstimate;
      auto fast = drn::make_range_doppler_processor(cfg);
      if (std::string(fast->kernel_isa()) == "baseline") GTEST_SKIP() << "no AVX-512 on this CPU: one kernel set only";
      cfg.kernels = drn::RangeDopplerConfig::Kernels::kPortable;
      auto portable = drn::make_range_doppler_processor(cfg);
      ASSERT_STREQ(portable->kernel_isa(), "baseline");
      drn::FrameCube frame(cfg.shape);
      drn::test::fill_noise(frame, 11, 40.0);
      // a static reflector, so that the clutter correction subtracts a large term
      for (std::size_t l = 0; l < sh.shape.loops; ++l)
        for (std::size_t c = 0; c < sh.shape.slots * sh.shape.rx; ++c)
          for (std::size_t n = 0; n < sh.shape.samples; ++n)
            frame.data()[(l * sh.shape.slots * sh.shape.rx + c) * sh.shape.samples + n] +=
                std::polar(900.0f, 0.37f * static_cast<float>(n) + 0.5f * static_cast<float>(c));
      drn::RangeDopplerPower pf, pp;
      fast->run(frame, pf);
      portable->run(frame, pp);
      ASSERT_EQ(pf.power.size(), pp.power.size());
      EXPECT_EQ(0, std::memcmp(pf.power.data(), pp.power.data(), pf.power.size() * sizeof(float)))
          << "shape " << sh.shape.loops << "x" << sh.shape.samples << ", clutter " << clutter;
      const auto vf = fast->cube(), vp = portable->cube();
      std::size_t differ = 0;
      for (std::size_t v = 0; v < vf.virtual_channels; ++v)
        for (std::size_t r = 0; r < vf.range_bins; ++r)
          for (std::size_t d = 0; d < vf.doppler_bins; ++d) {
            const cf32 a = vf.at(v, r, d), b = vp.at(v, r, d);
            differ += std::memcmp(&a, &b, sizeof a) != 0;
          }
      EXPECT_EQ(differ, 0u) << "shape " << sh.shape.loops << "x" << sh.shape.samples << ", clutter " << clutter;
    }
  }
}

// Plans made concurrently (the planner mutex serialises them) and frames run concurrently on
// per-instance buffers give exactly the single-threaded result. With FFTW_MEASURE this also relies
// on FFTW's in-process wisdom: the second instance reuses the first one's measured plan, so every
// worker computes bit-identical results (what `drn process --threads N` promises).
TEST(RangeDoppler, ConcurrentPlanningAndExecutionMatchSingleThread) {
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{32, 3, 4, 64};
  cfg.clutter_removal = true;
  cfg.range_fft_size = 128;
  cfg.rigor = drn::FftPlanRigor::kMeasure;
  drn::FrameCube frames[2] = {drn::FrameCube(cfg.shape), drn::FrameCube(cfg.shape)};
  drn::test::fill_noise(frames[0], 21, 30.0);
  drn::test::fill_noise(frames[1], 22, 30.0);
  drn::RangeDopplerPower serial[2], parallel[2];
  {
    auto p = drn::make_range_doppler_processor(cfg);
    p->run(frames[0], serial[0]);
    p->run(frames[1], serial[1]);
  }
  std::unique_ptr<drn::RangeDopplerProcessor> procs[2];
  std::thread workers[2];
  for (int w = 0; w < 2; ++w) {
    workers[w] = std::thread([&, w] {
      procs[w] = drn::make_range_doppler_processor(cfg);
      for (int rep = 0; rep < 20; ++rep) procs[w]->run(frames[w], parallel[w]);
    });
  }
  for (auto& t : workers) t.join();
  for (int w = 0; w < 2; ++w) EXPECT_EQ(parallel[w].power, serial[w].power) << "frame " << w;
}

TEST(RangeDoppler, WisdomFileIsWrittenAndReused) {
  const auto path = std::filesystem::temp_directory_path() / ("drn_test_wisdom_" + std::to_string(::getpid()) + ".txt");
  std::filesystem::remove(path);
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{16, 2, 4, 32};
  cfg.rigor = drn::FftPlanRigor::kMeasure;
  cfg.wisdom_file = path.string();
  drn::FrameCube frame(cfg.shape);
  drn::test::fill_noise(frame, 5, 10.0);
  drn::RangeDopplerPower a, b;
  drn::make_range_doppler_processor(cfg)->run(frame, a);
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_GT(std::filesystem::file_size(path), 0u);
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
  drn::make_range_doppler_processor(cfg)->run(frame, b);  // imports the file
  EXPECT_EQ(a.power, b.power);
  std::filesystem::remove(path);
}

// The wisdom cache (fftw_support.hpp): a corrupt file, an unwritable place and a reused cache must
// never fail planning or change what a frame gives. Each test plans its own shape, so that FFTW's
// in-process wisdom from another test cannot stand in for the file.
namespace wisdom_tests {

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("drn_test_wisdom_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

// Cubes of the same frame from two processors (whose plans may differ) agree within twice the
// float-FFT bound, as each is within one bound of the exact transform (see fft_tolerance).
void expect_same_cube(const drn::RangeDopplerProcessor& a, const drn::RangeDopplerProcessor& b, const drn::FrameCube& frame) {
  const auto va = a.cube(), vb = b.cube();
  ASSERT_EQ(va.range_bins, vb.range_bins);
  ASSERT_EQ(va.doppler_bins, vb.doppler_bins);
  const double tol = 2.0 * fft_tolerance(l2_per_channel(frame), va.range_bins * va.doppler_bins);
  double worst = 0.0;
  for (std::size_t v = 0; v < va.virtual_channels; ++v)
    for (std::size_t r = 0; r < va.range_bins; ++r)
      for (std::size_t d = 0; d < va.doppler_bins; ++d)
        worst = std::max(worst, std::abs(cd(va.at(v, r, d)) - cd(vb.at(v, r, d))));
  EXPECT_LT(worst, tol);
}

}  // namespace wisdom_tests

TEST(RangeDopplerWisdom, CorruptFileIsIgnoredAndReplaced) {
  const auto path = wisdom_tests::scratch("corrupt");
  { std::ofstream(path) << "(fftw-3.3.10 fftwf_wisdom #x12345678 garbage that is not wisdom"; }
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{24, 3, 4, 40};
  cfg.rigor = drn::FftPlanRigor::kMeasure;
  cfg.wisdom_file = path.string();
  drn::FrameCube frame(cfg.shape);
  drn::test::fill_noise(frame, 7, 10.0);
  drn::RangeDopplerPower with_corrupt, plain;
  auto p = drn::make_range_doppler_processor(cfg);
  p->run(frame, with_corrupt);
  EXPECT_FALSE(p->planning_report().wisdom_loaded);
  EXPECT_TRUE(p->planning_report().measured);
  EXPECT_TRUE(p->planning_report().wisdom_written);
  auto est = cfg;
  est.rigor = drn::FftPlanRigor::kEstimate;
  est.wisdom_file.clear();
  auto q = drn::make_range_doppler_processor(est);
  q->run(frame, plain);
  wisdom_tests::expect_same_cube(*p, *q, frame);
  // The corrupt file was replaced by wisdom FFTW reads back.
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first.rfind("(fftw-3", 0), 0u) << first;
  EXPECT_NE(first.find("fftwf_wisdom"), std::string::npos) << first;
  std::filesystem::remove_all(path.parent_path());
}

TEST(RangeDopplerWisdom, UnwritablePlaceDoesNotFailPlanning) {
  // A directory that cannot be created (its parent is a regular file): planning measures, the export
  // fails quietly, the frame is processed as without a cache.
  const auto blocker = wisdom_tests::scratch("a_file");
  { std::ofstream(blocker) << "x"; }
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{20, 3, 4, 36};
  cfg.rigor = drn::FftPlanRigor::kMeasure;
  cfg.wisdom_file = (blocker / "drn" / "wisdom").string();
  drn::FrameCube frame(cfg.shape);
  drn::test::fill_noise(frame, 8, 10.0);
  drn::RangeDopplerPower a, b;
  auto p = drn::make_range_doppler_processor(cfg);
  p->run(frame, a);
  EXPECT_TRUE(p->planning_report().measured);
  EXPECT_FALSE(p->planning_report().wisdom_written);
  auto est = cfg;
  est.rigor = drn::FftPlanRigor::kEstimate;
  auto q = drn::make_range_doppler_processor(est);
  q->run(frame, b);
  wisdom_tests::expect_same_cube(*p, *q, frame);
  std::filesystem::remove_all(blocker.parent_path());
}

TEST(RangeDopplerWisdom, CacheIsReusedAndNotRewritten) {
  const auto path = wisdom_tests::scratch("cache");
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{28, 3, 4, 44};
  cfg.rigor = drn::FftPlanRigor::kMeasure;
  cfg.wisdom_file = path.string();
  auto first = drn::make_range_doppler_processor(cfg);
  EXPECT_TRUE(first->planning_report().measured);
  ASSERT_TRUE(first->planning_report().wisdom_written);
  const auto written = std::filesystem::last_write_time(path);
  std::filesystem::last_write_time(path, written - std::chrono::hours(1));  // a rewrite would move it
  auto second = drn::make_range_doppler_processor(cfg);
  EXPECT_TRUE(second->planning_report().wisdom_loaded);
  EXPECT_FALSE(second->planning_report().measured);
  EXPECT_FALSE(second->planning_report().wisdom_written);
  EXPECT_EQ(std::filesystem::last_write_time(path), written - std::chrono::hours(1));
  // No temporary file left beside the cache.
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(path.parent_path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
  std::filesystem::remove_all(path.parent_path());
}

TEST(RangeDopplerWisdom, EstimatePlansIgnoreTheFile) {
  const auto path = wisdom_tests::scratch("estimate");
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{16, 3, 4, 24};
  cfg.rigor = drn::FftPlanRigor::kEstimate;
  cfg.wisdom_file = path.string();
  auto p = drn::make_range_doppler_processor(cfg);
  EXPECT_FALSE(p->planning_report().wisdom_loaded);
  EXPECT_FALSE(std::filesystem::exists(path));
  std::filesystem::remove_all(path.parent_path());
}

TEST(RangeDopplerWisdom, DefaultCachePathFollowsXdgThenHome) {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  const std::string saved_xdg = xdg ? xdg : "", saved_home = home ? home : "";
  ::setenv("XDG_CACHE_HOME", "/tmp/xdg-test", 1);
  const std::string a = drn::default_fftw_wisdom_cache_path();
  EXPECT_EQ(a.rfind("/tmp/xdg-test/drn/fftw-wisdom-fftw-3", 0), 0u) << a;
  ::setenv("XDG_CACHE_HOME", "", 1);
  ::setenv("HOME", "/home/someone", 1);
  const std::string b = drn::default_fftw_wisdom_cache_path();
  EXPECT_EQ(b.rfind("/home/someone/.cache/drn/fftw-wisdom-", 0), 0u) << b;
  EXPECT_EQ(a.substr(a.find("fftw-wisdom-")), b.substr(b.find("fftw-wisdom-")));
  ::unsetenv("XDG_CACHE_HOME");
  ::unsetenv("HOME");
  EXPECT_EQ(drn::default_fftw_wisdom_cache_path(), "");
  if (xdg) ::setenv("XDG_CACHE_HOME", saved_xdg.c_str(), 1);
  if (home) ::setenv("HOME", saved_home.c_str(), 1);
}

TEST(RangeDoppler, BinConversions) {
  const auto radar = drn::test::small_radar({1, 4, 2}, 128, 256);
  // c fs / (2 S N) = 3e8 * 10e6 / (2 * 10e12 * 256) = 0.5855 m
  EXPECT_NEAR(drn::range_bin_to_m(radar, 256, 1.0), drn::kSpeedOfLight_mps * 10e6 / (2.0 * 10e12 * 256.0), 1e-12);
  const double tc = 42e-6;
  EXPECT_NEAR(drn::doppler_bin_to_mps(radar, 128, -2.0), -2.0 * radar.wavelength_m() / (2.0 * 128 * 3 * tc), 1e-12);
}

TEST(RangeDoppler, InvalidConfigurationsAreReported) {
  drn::RangeDopplerConfig cfg;
  cfg.shape = drn::CubeShape{16, 2, 4, 64};
  cfg.rigor = drn::FftPlanRigor::kEstimate;
  auto bad = cfg;
  bad.range_fft_size = 32;
  EXPECT_THROW(drn::make_range_doppler_processor(bad), drn::ConfigError);
  bad = cfg;
  bad.doppler_fft_size = 17;
  EXPECT_THROW(drn::make_range_doppler_processor(bad), drn::ConfigError);
  bad = cfg;
  bad.shape.rx = 0;
  EXPECT_THROW(drn::make_range_doppler_processor(bad), drn::ConfigError);
  auto proc = drn::make_range_doppler_processor(cfg);
  drn::FrameCube wrong(drn::CubeShape{16, 2, 4, 32});
  drn::RangeDopplerPower power;
  EXPECT_THROW(proc->run(wrong, power), drn::InputError);
  EXPECT_EQ(proc->config().doppler_fft_size, 16u);
  EXPECT_EQ(proc->config().range_fft_size, 64u);
}

}  // namespace
