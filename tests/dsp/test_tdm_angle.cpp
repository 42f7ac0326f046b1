// Virtual array, TDM slot-phase compensation with velocity disambiguation, and angle of arrival
// (FFT beamformer + elevation, Capon), against plain models written here from SIGNAL-MODEL.md.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>

#include "drn/data/errors.hpp"
#include "drn/dsp/angle_estimation.hpp"
#include "drn/dsp/peak_interpolation.hpp"
#include "drn/dsp/range_doppler_processor.hpp"
#include "drn/dsp/tdm_mimo.hpp"
#include "dsp_test_util.hpp"

namespace {

using drn::cf32;
using drn::test::cd;
using drn::test::kPi;

constexpr double kDeg = kPi / 180.0;
// 3 dB beamwidth of an N-element half-wavelength ULA in u = sin(az) cos(el): 0.886 * 2 / N.
double beamwidth_u(std::size_t n) { return 0.886 * 2.0 / static_cast<double>(n); }

// Positions (half-wavelengths) of the virtual elements, computed here from the board geometry and
// the masks, independently of make_virtual_array.
struct Pos {
  double h, v;
};
std::vector<Pos> positions(const drn::RadarConfig& r) {
  std::vector<Pos> p;
  for (int m = 0; m < r.num_slots(); ++m) {
    int tx = 0;
    while (!(r.slot_tx_mask(m) & (1u << tx))) ++tx;
    for (int rx = 0; rx < 4; ++rx) p.push_back({r.geometry.tx_h[tx] + r.geometry.rx_h[rx], r.geometry.tx_v[tx] + r.geometry.rx_v[rx]});
  }
  return p;
}

// Plain ULA/URA snapshot: element at p (metres) sees exp(-j 2 pi p.u / lambda), p = (h, v) lambda/2.
std::vector<cf32> plane_wave(const std::vector<Pos>& pos, double az, double el, cd amp = 1.0) {
  const double uh = std::sin(az) * std::cos(el), uv = std::sin(el);
  std::vector<cf32> x(pos.size());
  for (std::size_t i = 0; i < pos.size(); ++i) x[i] = cf32(amp * std::polar(1.0, -kPi * (pos[i].h * uh + pos[i].v * uv)));
  return x;
}

double coherence(std::span<const cf32> x, std::span<const cf32> a) {
  cd s{};
  double ex = 0.0, ea = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    s += std::conj(cd(a[i])) * cd(x[i]);
    ex += std::norm(cd(x[i]));
    ea += std::norm(cd(a[i]));
  }
  return std::norm(s) / (ex * ea);
}

TEST(VirtualArray, Awr1843BoostTdmOrders) {
  // TX0, TX2, TX1: azimuth ULA h = 0..7 from slots 0 and 1; TX1's row one half-wavelength up.
  const auto a = drn::make_virtual_array(drn::test::small_radar({1, 4, 2}, 8, 16));
  ASSERT_EQ(a.size(), 12u);
  EXPECT_EQ(a.azimuth_h, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(a.azimuth_channels, (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_DOUBLE_EQ(a.elevation_dv, 1.0);
  EXPECT_EQ(a.elevation_h, (std::vector<int>{2, 3, 4, 5}));
  EXPECT_EQ(a.elevation_channels, (std::vector<std::size_t>{8, 9, 10, 11}));
  EXPECT_TRUE(a.overlaps.empty());
  // TX0, TX1, TX2 order: the main row comes from slots 0 and 2.
  const auto b = drn::make_virtual_array(drn::test::small_radar({1, 2, 4}, 8, 16));
  EXPECT_EQ(b.azimuth_channels, (std::vector<std::size_t>{0, 1, 2, 3, 8, 9, 10, 11}));
  EXPECT_EQ(b.elevation_channels, (std::vector<std::size_t>{4, 5, 6, 7}));
  // 2 TX only: 8-element ULA, no elevation.
  const auto c = drn::make_virtual_array(drn::test::small_radar({1, 4}, 8, 16));
  EXPECT_EQ(c.azimuth_aperture(), 8u);
  EXPECT_TRUE(c.elevation_channels.empty());
  // TX0 twice: coincident elements are reported as overlaps, the earliest slot in the ULA.
  const auto d = drn::make_virtual_array(drn::test::small_radar({1, 4, 1}, 8, 16));
  EXPECT_EQ(d.overlaps.size(), 4u);
  EXPECT_EQ(d.azimuth_channels.size(), 8u);
  // Generic ULA preset.
  const auto u = drn::make_virtual_array(drn::test::small_radar({1, 2, 4}, 8, 16, "ula", 3));
  EXPECT_EQ(u.azimuth_aperture(), 12u);
  // Two TX at once has no single virtual position.
  EXPECT_THROW(drn::make_virtual_array(drn::test::small_radar({3, 4}, 8, 16)), drn::ConfigError);
}

struct Scene {
  drn::RadarConfig radar;
  std::unique_ptr<drn::RangeDopplerProcessor> proc;
  drn::RangeDopplerPower power;
};

// Synthesize one target per SIGNAL-MODEL, run the range-Doppler stage, and return the snapshot of
// the strongest cell with the measured (aliased) velocity from sub-bin interpolation.
struct Measured {
  std::vector<cf32> snapshot;
  double velocity_mps;
};
Measured measure(Scene& s, double range_m, double velocity_mps, double az, double el, double noise_sigma,
                 unsigned seed) {
  drn::FrameCube f(s.radar.cube_shape());
  if (noise_sigma > 0.0) drn::test::fill_noise(f, seed, noise_sigma);
  drn::test::add_scatterer(f, s.radar, 1.0, range_m, velocity_mps, az, el, 0.3);
  s.proc->run(f, s.power);
  std::size_t best = 0;
  for (std::size_t i = 0; i < s.power.power.size(); ++i)
    if (s.power.power[i] > s.power.power[best]) best = i;
  const std::size_t r = best / s.power.doppler_bins, col = best % s.power.doppler_bins;
  Measured m;
  m.snapshot.resize(s.proc->virtual_channels());
  s.proc->cube().snapshot(r, col, m.snapshot);
  const auto wd = drn::make_window(s.proc->config().doppler_window, s.radar.num_loops());
  drn::PeakInterpolator interp(wd, s.power.doppler_bins);
  const std::size_t nd = s.power.doppler_bins;
  const double off = interp.offset_from_powers(s.power.at(r, (col + nd - 1) % nd), s.power.at(r, col),
                                               s.power.at(r, (col + 1) % nd));
  m.velocity_mps = drn::doppler_bin_to_mps(s.radar, nd, s.power.doppler_bin(col) + off);
  return m;
}

Scene make_scene(std::vector<std::uint32_t> masks, int loops = 32, int samples = 64) {
  Scene s;
  s.radar = drn::test::small_radar(masks, loops, samples);
  auto cfg = drn::RangeDopplerConfig::from_radar(s.radar);
  cfg.rigor = drn::FftPlanRigor::kEstimate;
  s.proc = drn::make_range_doppler_processor(cfg);
  return s;
}

TEST(TdmMimo, CompensationRestoresThePlainArrayModel) {
  auto s = make_scene({1, 4, 2});
  const auto array = drn::make_virtual_array(s.radar);
  drn::TdmCompensator tdm(s.radar, array);
  const auto pos = positions(s.radar);
  EXPECT_NEAR(tdm.max_velocity_mps(), s.radar.wavelength_m() / (4.0 * 3 * s.radar.chirp_period_s()), 1e-12);
  for (auto [v, az, el] : {std::tuple{3.1, 20.0, 8.0}, std::tuple{-5.0, -35.0, -5.0}, std::tuple{0.7, 50.0, 12.0}}) {
    const auto m = measure(s, 21.3, v, az * kDeg, el * kDeg, 0.0, 0);
    const auto model = plane_wave(pos, az * kDeg, el * kDeg);
    std::vector<cf32> comp(m.snapshot.size());
    tdm.compensate(m.snapshot, v, comp);
    // Residual phase errors come only from what the plain model ignores (range migration over the
    // frame, < 1e-3 rad here): coherence 1 - O(1e-6). Uncompensated, slot m is off by 2pi 2v m Tc / lambda.
    EXPECT_GT(coherence(comp, model), 0.9999) << "v=" << v;
    if (std::abs(v) > 1.0) {
      EXPECT_LT(coherence(m.snapshot, model), 0.99) << "v=" << v;
    }
    // Compensating with the measured (interpolated) velocity is as good to within the
    // interpolation error of the Doppler peak.
    tdm.compensate(m.snapshot, m.velocity_mps, comp);
    EXPECT_GT(coherence(comp, model), 0.999) << "v=" << v << " measured " << m.velocity_mps;
  }
}

TEST(TdmMimo, VelocityAmbiguityResolvedByBeamCoherence) {
  auto s = make_scene({1, 4, 2});
  const auto array = drn::make_virtual_array(s.radar);
  drn::TdmCompensator tdm(s.radar, array);
  const double vmax = tdm.max_velocity_mps();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uv(-0.9, 0.9), uaz(-50.0, 50.0), uel(-10.0, 10.0);
  int trials = 0, correct = 0;
  std::vector<cf32> comp(array.size());
  for (int k : {-1, 0, 1}) {
    for (int t = 0; t < 6; ++t) {
      const double v_true = uv(rng) * vmax + k * 2.0 * vmax;
      const double az = uaz(rng) * kDeg, el = uel(rng) * kDeg;
      const auto m = measure(s, 15.0, v_true, az, el, 0.0, 0);
      // The measured velocity is the aliased one.
      EXPECT_NEAR(m.velocity_mps, v_true - k * 2.0 * vmax, 0.05 * vmax);
      const auto h = tdm.resolve(m.snapshot, m.velocity_mps, comp);
      ++trials;
      if (h.alias == k) ++correct;
      EXPECT_EQ(h.alias, k) << "v_true " << v_true << " az " << az / kDeg << " score " << h.score << " vs "
                            << h.runner_up_score;
      EXPECT_FALSE(h.ambiguous);
      if (h.alias == k) {
        EXPECT_NEAR(h.velocity_mps, v_true, 0.05 * vmax);
      }
    }
  }
  EXPECT_EQ(correct, trials);
}

// Reliability of the beam criterion with noise (the figures quoted in tdm_mimo.hpp come from 3000
// trials per SNR of this same model). Snapshots from the plain model: element phase
// -pi (h u_h + v u_v) plus the slot motion phase 2 pi (2 v / lambda) m Tc, complex noise of the
// given per-element SNR. Bounds: measured rates minus >= 4.5 binomial standard deviations for 600
// trials (99.7 % -> sd 0.22 %; 95.9 % -> sd 0.8 %).
TEST(TdmMimo, VelocityDisambiguationReliabilityVsSnr) {
  const auto radar = drn::test::small_radar({1, 4, 2}, 64, 128);
  const auto array = drn::make_virtual_array(radar);
  drn::TdmCompensator tdm(radar, array);
  const double vmax = tdm.max_velocity_mps(), lam = radar.wavelength_m(), tc = radar.chirp_period_s();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uv(-0.95, 0.95), uaz(-60, 60), uel(-15, 15), ph(0, 2.0 * kPi);
  for (auto [snr_db, min_rate] : {std::pair{6.0, 0.92}, std::pair{10.0, 0.985}, std::pair{15.0, 0.995}}) {
    std::normal_distribution<float> g(0.f, static_cast<float>(std::sqrt(0.5 * std::pow(10.0, -snr_db / 10.0))));
    int ok = 0;
    const int n = 600;
    std::vector<cf32> x(array.size()), c(array.size());
    for (int t = 0; t < n; ++t) {
      const int k = t % 3 - 1;
      const double vm = uv(rng) * vmax, vt = vm + k * 2.0 * vmax;
      const double az = uaz(rng) * kDeg, el = uel(rng) * kDeg;
      const double uh = std::sin(az) * std::cos(el), uvv = std::sin(el);
      const double p0 = ph(rng);
      for (std::size_t i = 0; i < array.size(); ++i) {
        const auto& e = array.elements[i];
        const double phase = p0 - kPi * (e.h * uh + e.v * uvv) + 2.0 * kPi * 2.0 * vt / lam * e.slot * tc;
        x[i] = cf32(std::polar(1.0, phase)) + cf32(g(rng), g(rng));
      }
      ok += tdm.resolve(x, vm, c).alias == k;
    }
    const double rate = double(ok) / n;
    RecordProperty("correct_rate_at_" + std::to_string(int(snr_db)) + "dB", std::to_string(rate));
    EXPECT_GE(rate, min_rate) << "per-element SNR " << snr_db << " dB";
  }
}

TEST(TdmMimo, OverlapCriterionAndAmbiguousArrays) {
  // TX0, TX2, TX0: slots 0 and 2 coincide; the overlap criterion applies.
  auto s = make_scene({1, 4, 1});
  const auto array = drn::make_virtual_array(s.radar);
  ASSERT_FALSE(array.overlaps.empty());
  drn::TdmCompensator tdm(s.radar, array);
  std::vector<cf32> comp(array.size());
  const double vmax = tdm.max_velocity_mps();
  for (int k : {-1, 0, 1}) {
    const double v_true = 0.4 * vmax + k * 2.0 * vmax;
    const auto m = measure(s, 10.0, v_true, 0.3, 0.0, 0.0, 0);
    const auto h = tdm.resolve(m.snapshot, m.velocity_mps, comp);
    EXPECT_EQ(h.alias, k);
    EXPECT_GT(h.score, 0.999);
  }
  // One slot only: nothing to resolve.
  auto one = make_scene({1});
  const auto a1 = drn::make_virtual_array(one.radar);
  drn::TdmCompensator t1(one.radar, a1);
  const auto m = measure(one, 10.0, 1.0, 0.1, 0.0, 0.0, 0);
  std::vector<cf32> c1(a1.size());
  EXPECT_EQ(t1.resolve(m.snapshot, m.velocity_mps, c1).alias, 0);
}

TEST(AngleFft, SpectrumMatchesNaiveBeamAndSignConvention) {
  const auto radar = drn::test::small_radar({1, 4, 2}, 8, 16);
  const auto array = drn::make_virtual_array(radar);
  drn::AngleFftEstimator est(array, drn::AngleFftConfig{64});
  const auto x = plane_wave(positions(radar), 25.0 * kDeg, 0.0, cd(0.3, 0.4));
  std::vector<float> spec(64);
  est.azimuth_spectrum(x, spec);
  std::size_t peak = 0;
  for (std::size_t i = 0; i < 64; ++i) {
    cd b{};
    const double u = est.grid_u(static_cast<double>(i));
    EXPECT_NEAR(u, 2.0 * (double(i) - 32.0) / 64.0, 1e-15);
    for (std::size_t e = 0; e < 8; ++e) b += cd(x[e]) * std::polar(1.0, kPi * e * u);  // matched beam
    EXPECT_NEAR(spec[i], std::norm(b), 1e-5 * 64.0 * 0.25);
    if (spec[i] > spec[peak]) peak = i;
  }
  // Source towards +h (positive azimuth) peaks at positive u = sin 25deg = 0.42 -> index ~ 32 + 13.5.
  EXPECT_NEAR(est.grid_u(double(peak)), std::sin(25.0 * kDeg), 2.0 / 64.0);
}

TEST(AngleFft, SingleSourceAzimuthElevation) {
  const auto radar = drn::test::small_radar({1, 4, 2}, 8, 16);
  const auto array = drn::make_virtual_array(radar);
  const auto pos = positions(radar);
  drn::AngleFftEstimator est(array, drn::AngleFftConfig{64});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uaz(-60.0, 60.0), uel(-20.0, 20.0), uph(0.0, 2.0 * kPi);
  const double bw = beamwidth_u(8);
  double max_err_u = 0.0, max_err_el = 0.0;
  for (int t = 0; t < 100; ++t) {
    const double az = uaz(rng) * kDeg, el = uel(rng) * kDeg;
    const auto x = plane_wave(pos, az, el, std::polar(2.0, uph(rng)));
    const auto a = est.estimate(x);
    ASSERT_TRUE(a.has_elevation);
    max_err_u = std::max(max_err_u, std::abs(a.u_h - std::sin(az) * std::cos(el)));
    max_err_el = std::max(max_err_el, std::abs(a.elevation_rad - el));
    // Noise-free single source: the Newton-refined peak is the exact maximiser of |B(u)|, so the error
    // is float rounding only; 1% of a beamwidth is a generous bound.
    EXPECT_NEAR(a.azimuth_rad, az, 0.01 * bw / std::cos(az)) << "az " << az / kDeg << " el " << el / kDeg;
    EXPECT_NEAR(a.elevation_rad, el, 0.01 * 2.0 / std::cos(el)) << "az " << az / kDeg << " el " << el / kDeg;
  }
  EXPECT_LT(max_err_u, 0.01 * bw);
  RecordProperty("max_abs_error_u", std::to_string(max_err_u));
  RecordProperty("max_abs_error_el_rad", std::to_string(max_err_el));

  // With noise: 8-element ULA, per-element SNR 20 dB; the CRB of u for a single source is
  // var(u) = 6 / (pi^2 N (N^2 - 1) SNR) -> std 3.5e-3. Every trial within 5 sigma.
  std::normal_distribution<float> g(0.0f, static_cast<float>(0.1 / std::sqrt(2.0)));
  const double crb_std = std::sqrt(6.0 / (kPi * kPi * 8 * 63 * 100.0));
  for (int t = 0; t < 100; ++t) {
    const double az = uaz(rng) * kDeg;
    auto x = plane_wave(pos, az, 0.0);
    for (auto& xi : x) xi += cf32(g(rng), g(rng));
    EXPECT_NEAR(est.estimate(x).u_h, std::sin(az), 5.0 * crb_std);
  }
}

TEST(AngleFft, FullChainFromSynthesizedFrame) {
  auto s = make_scene({1, 4, 2});
  const auto array = drn::make_virtual_array(s.radar);
  drn::TdmCompensator tdm(s.radar, array);
  drn::AngleFftEstimator est(array);
  std::vector<cf32> comp(array.size());
  for (auto [v, az, el] : {std::tuple{2.0, -40.0, 10.0}, std::tuple{-6.0, 15.0, -7.0}, std::tuple{9.0, 33.0, 3.0}}) {
    const auto m = measure(s, 17.7, v, az * kDeg, el * kDeg, 0.0, 0);
    const auto h = tdm.resolve(m.snapshot, m.velocity_mps, comp);
    EXPECT_NEAR(h.velocity_mps, v, 0.05);
    const auto a = est.estimate(comp);
    // Doppler interpolation error (~1e-3 bin) leaves a tiny slot-phase error: 2% of a beamwidth.
    EXPECT_NEAR(a.azimuth_rad, az * kDeg, 0.02 * beamwidth_u(8) / std::cos(az * kDeg));
    EXPECT_NEAR(a.elevation_rad, el * kDeg, 0.02);
  }
}

// Plain Capon reference with Eigen: R = mean x x^H, forward-backward, loading, P = 1/(a^H R^-1 a).
std::vector<double> capon_reference(const std::vector<std::vector<cf32>>& snaps, const std::vector<double>& u,
                                    double loading, bool fb) {
  const int n = 8;
  Eigen::MatrixXcd r = Eigen::MatrixXcd::Zero(n, n);
  for (const auto& x : snaps) {
    Eigen::VectorXcd v(n);
    for (int i = 0; i < n; ++i) v[i] = cd(x[i]);
    r += v * v.adjoint();
  }
  r /= static_cast<double>(snaps.size());
  if (fb) {
    Eigen::MatrixXcd j = Eigen::MatrixXcd::Zero(n, n);
    for (int i = 0; i < n; ++i) j(i, n - 1 - i) = 1.0;
    r = 0.5 * (r + j * r.conjugate() * j);
  }
  r += loading * r.trace().real() / n * Eigen::MatrixXcd::Identity(n, n);
  const Eigen::MatrixXcd ri = r.inverse();
  std::vector<double> p;
  for (double uu : u) {
    Eigen::VectorXcd a(n);
    for (int i = 0; i < n; ++i) a[i] = std::polar(1.0, -kPi * i * uu);
    p.push_back(1.0 / (a.adjoint() * ri * a)(0, 0).real());
  }
  return p;
}

std::vector<std::vector<cf32>> two_sources(const std::vector<Pos>& pos, double u1, double u2, int k, double noise,
                                           bool coherent, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ph(0.0, 2.0 * kPi);
  std::normal_distribution<float> g(0.0f, static_cast<float>(noise / std::sqrt(2.0)));
  std::vector<std::vector<cf32>> out;
  for (int i = 0; i < k; ++i) {
    const auto a = plane_wave(pos, std::asin(u1), 0.0, std::polar(1.0, coherent ? 0.0 : ph(rng)));
    const auto b = plane_wave(pos, std::asin(u2), 0.0, std::polar(1.0, coherent ? 1.0 : ph(rng)));
    std::vector<cf32> x(a.size());
    for (std::size_t e = 0; e < x.size(); ++e) x[e] = a[e] + b[e] + cf32(g(rng), g(rng));
    out.push_back(x);
  }
  return out;
}

std::vector<cf32> flatten(const std::vector<std::vector<cf32>>& s) {
  std::vector<cf32> f;
  for (const auto& x : s) f.insert(f.end(), x.begin(), x.end());
  return f;
}

TEST(Capon, MatchesPlainReference) {
  const auto radar = drn::test::small_radar({1, 4}, 8, 16);
  const auto array = drn::make_virtual_array(radar);
  for (bool fb : {false, true}) {
    drn::CaponConfig cfg;
    cfg.forward_backward = fb;
    cfg.diagonal_loading = 1e-2;
    drn::CaponEstimator capon(array, cfg);
    const auto snaps = two_sources(positions(radar), -0.3, 0.25, 12, 0.1, false, 3);
    std::vector<float> p(cfg.scan_points);
    capon.spectrum(flatten(snaps), snaps.size(), p);
    const std::vector<double> u(capon.scan_u().begin(), capon.scan_u().end());
    const auto ref = capon_reference(snaps, u, 1e-2, fb);
    for (std::size_t i = 0; i < u.size(); ++i) EXPECT_NEAR(p[i] / ref[i], 1.0, 1e-4) << "u=" << u[i];
  }
}

// Count the local maxima of the averaged FFT beam within 3 dB of its maximum: two equal sources
// resolved by the beamformer give two such peaks; rectangular-aperture sidelobes (-13 dB) do not count.
int fft_peaks(drn::AngleFftEstimator& est, const std::vector<std::vector<cf32>>& snaps) {
  std::vector<float> s(est.config().fft_size), acc(est.config().fft_size, 0.0f);
  for (const auto& x : snaps) {
    est.azimuth_spectrum(x, s);
    for (std::size_t i = 0; i < s.size(); ++i) acc[i] += s[i];
  }
  const float mx = *std::max_element(acc.begin(), acc.end());
  int peaks = 0;
  const std::size_t n = acc.size();
  for (std::size_t i = 0; i < n; ++i)
    if (acc[i] > acc[(i + n - 1) % n] && acc[i] >= acc[(i + 1) % n] && acc[i] > 0.5f * mx) ++peaks;
  return peaks;
}

TEST(Capon, ResolvesTwoSourcesBelowTheFftResolution) {
  const auto radar = drn::test::small_radar({1, 4}, 8, 16);
  const auto array = drn::make_virtual_array(radar);
  const auto pos = positions(radar);
  const double bw = beamwidth_u(8);
  drn::AngleFftEstimator fft(array, drn::AngleFftConfig{256});
  drn::CaponConfig cfg;
  cfg.scan_points = 801;
  drn::CaponEstimator capon(array, cfg);
  std::vector<float> p(cfg.scan_points);
  double u_found[4];
  // Separations in 3 dB beamwidths; 32 incoherent snapshots (e.g. successive frames or loops),
  // per-element SNR 30 dB. Capon's error bound: 10% of a beamwidth.
  for (double sep : {1.5, 0.6}) {
    const double u1 = 0.1 - 0.5 * sep * bw, u2 = 0.1 + 0.5 * sep * bw;
    const auto snaps = two_sources(pos, u1, u2, 32, std::sqrt(1e-3), false, 9);
    capon.spectrum(flatten(snaps), snaps.size(), p);
    const std::size_t found = capon.find_peaks(p, u_found, 20.0);
    ASSERT_GE(found, 2u) << "separation " << sep;
    double a = std::min(u_found[0], u_found[1]), b = std::max(u_found[0], u_found[1]);
    EXPECT_NEAR(a, u1, 0.1 * bw) << "separation " << sep;
    EXPECT_NEAR(b, u2, 0.1 * bw) << "separation " << sep;
    const int nf = fft_peaks(fft, snaps);
    RecordProperty("fft_peaks_at_" + std::to_string(sep), nf);
    if (sep < 1.0) {
      EXPECT_EQ(nf, 1) << "the FFT beamformer should not resolve " << sep << " beamwidths";
    } else {
      EXPECT_EQ(nf, 2) << "the FFT beamformer resolves " << sep << " beamwidths too";
    }
  }
  // Coherent sources (one snapshot): forward-backward + spatial smoothing (subarrays of 6).
  drn::CaponConfig coh = cfg;
  coh.subarray_size = 6;
  drn::CaponEstimator capon_coh(array, coh);
  const double u1 = -0.2, u2 = -0.2 + 1.5 * bw;
  const auto snaps = two_sources(pos, u1, u2, 1, std::sqrt(1e-4), true, 4);
  capon_coh.spectrum(flatten(snaps), 1, p);
  const std::size_t found = capon_coh.find_peaks(p, u_found, 20.0);
  ASSERT_GE(found, 2u);
  EXPECT_NEAR(std::min(u_found[0], u_found[1]), u1, 0.1 * bw);
  EXPECT_NEAR(std::max(u_found[0], u_found[1]), u2, 0.1 * bw);
}

// Plain MUSIC reference: eigenvectors of the (forward-backward) sample covariance with Eigen's
// dynamic solver; q(u) = |E_n^H a(u)|^2 / n.
std::vector<double> music_reference_q(const std::vector<std::vector<cf32>>& snaps, const std::vector<double>& u,
                                      std::size_t sources) {
  const int n = 8;
  Eigen::MatrixXcd r = Eigen::MatrixXcd::Zero(n, n);
  for (const auto& x : snaps) {
    Eigen::VectorXcd v(n);
    for (int i = 0; i < n; ++i) v[i] = cd(x[i]);
    r += v * v.adjoint();
  }
  r /= static_cast<double>(snaps.size());
  Eigen::MatrixXcd j = Eigen::MatrixXcd::Zero(n, n);
  for (int i = 0; i < n; ++i) j(i, n - 1 - i) = 1.0;
  r = 0.5 * (r + j * r.conjugate() * j);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXcd> es(r);
  const Eigen::MatrixXcd en = es.eigenvectors().leftCols(n - static_cast<int>(sources));
  std::vector<double> q;
  for (double uu : u) {
    Eigen::VectorXcd a(n);
    for (int i = 0; i < n; ++i) a[i] = std::polar(1.0, -kPi * i * uu);
    q.push_back((en.adjoint() * a).squaredNorm() / n);
  }
  return q;
}

TEST(Music, MatchesPlainReferenceAndResolves) {
  const auto radar = drn::test::small_radar({1, 4}, 8, 16);
  const auto array = drn::make_virtual_array(radar);
  const double bw = beamwidth_u(8);
  drn::MusicConfig cfg;
  cfg.scan_points = 801;
  drn::MusicEstimator music(array, cfg);
  drn::CaponEstimator peaks_helper(array, drn::CaponConfig{801});
  std::vector<float> p(cfg.scan_points);
  const double u1 = 0.1 - 0.3 * bw, u2 = 0.1 + 0.3 * bw;  // 0.6 beamwidth apart
  const auto snaps = two_sources(positions(radar), u1, u2, 32, std::sqrt(1e-3), false, 9);
  music.spectrum(flatten(snaps), snaps.size(), 2, p);
  const std::vector<double> u(music.scan_u().begin(), music.scan_u().end());
  const auto q = music_reference_q(snaps, u, 2);
  // q in [0, 1]; the float snapshots are the same in both, the rest is double: 1e-9 absolute.
  for (std::size_t i = 0; i < u.size(); ++i) EXPECT_NEAR(1.0 / p[i], q[i], 1e-9 + 1e-6 * q[i]) << "u=" << u[i];
  double found[4];
  ASSERT_GE(peaks_helper.find_peaks(p, found, 20.0), 2u);
  EXPECT_NEAR(std::min(found[0], found[1]), u1, 0.1 * bw);
  EXPECT_NEAR(std::max(found[0], found[1]), u2, 0.1 * bw);
  EXPECT_THROW(drn::MusicEstimator(array, drn::MusicConfig{361, true, 9}), drn::ConfigError);
}

}  // namespace
