// The synthesizer's phase model and amplitudes against SIGNAL-MODEL.md's formula, written out
// independently in test_synthesizer_common.hpp (double precision, one exp per sample).
//
// Error budget used for the tolerances (all relative to the sample magnitude a):
//  - every sample, the first included, carries the phasor recurrence's error, bounded by
//    kRecurrenceBound = 2e-6 (derived: 28 u = 1.67e-6, u = 2^-24, for the three-term recurrence
//    run at most 4 steps from an anchor restarted in double every 128 samples; synthesizer.cpp
//    add_tones_body), which RecurrenceDriftIsBounded below measures directly, plus float
//    accumulation and storage. (Until 2026-12-18 the sample at n = 0 was the double-precision start
//    phasor rounded once to float, within 2^-24 rad; now it is 3 backward steps from the anchor.)
//    Rows of at most 32 samples (the phase tests below use Ns = 8 and 16) are a single 32-sample
//    block anchored at n = 0, so their first sample is still float(z0) exactly rounded: 2^-24 rad
//    (kFloatPhase).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>

#include "drn/data/errors.hpp"
#include "drn/dsp/synthesizer.hpp"
#include "test_synthesizer_common.hpp"

namespace drn {
namespace {

using test::add_point;
using test::clean_scene;
using test::default_radar;
using test::direction;
using test::ReferenceModel;
using test::wrap_pi;

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kFloatPhase = 0x1.0p-24;       // rad, one float rounding of a phasor
constexpr double kRecurrenceBound = 2e-6;       // relative, synthesizer.cpp add_tone
constexpr double kSampleBound = kRecurrenceBound + 2 * kFloatPhase;  // + float accumulation and storage

// Physical TX antenna of each slot in default_radar(): masks 1, 4, 2.
constexpr int kSlotTx[3] = {0, 2, 1};

TEST(Synthesizer, EverySampleMatchesTheFormula) {
  const RadarConfig config = default_radar(/*loops=*/6, /*samples=*/96);  // 96: a partial 64-block too
  const ReferenceModel ref(config);
  ChirpTrainSynthesizer synth(config);
  Scene scene = clean_scene();
  const Eigen::Vector3d p0 = 37.3 * direction(0.4, -0.15);
  const Eigen::Vector3d v(1.5, -0.7, 4.2);  // not radial: u changes from chirp to chirp too
  add_point(scene, p0, v, 0.5);
  FrameCube cube;
  for (std::size_t frame : {0u, 3u}) {
    synth.synthesize_frame(scene, frame, 1, cube);
    const double t_frame = frame * config.frame.frame_period_s;
    double worst = 0.0;
    for (int l = 0; l < 6; ++l) {
      for (int m = 0; m < 3; ++m) {
        const Eigen::Vector3d pos = p0 + v * ref.chirp_time(l, m, t_frame);
        const double a = test::expected_amplitude_counts(config, 0.5, pos.norm());
        for (int r = 0; r < 4; ++r) {
          for (int n = 0; n < 96; ++n) {
            const std::complex<double> expected =
                a * ref.unit_sample(p0 + v * t_frame, v, l, m, kSlotTx[m], r, n);
            const std::complex<double> got(cube.at(l, m, r, n));
            worst = std::max(worst, std::abs(got - expected) / a);
          }
        }
      }
    }
    std::printf("frame %zu: worst |x - formula| / a = %.3g (bound %.3g)\n", frame, worst, kSampleBound);
    EXPECT_LE(worst, kSampleBound) << "frame " << frame;
  }
}

TEST(Synthesizer, BeatFrequencyIsTwoSlopeRangeOverC) {
  // A static target on boresight, on the virtual element at the origin (slot 0 = TX0, RX0): the
  // beat tone is exactly 2 S R / c. Estimated from phase differences of consecutive samples (no FFT):
  // their mean telescopes to (phi[N-1] - phi[0]) / (N - 1), so its error is at most
  // 2 kSampleBound / (N - 1) rad per sample.
  const RadarConfig config = default_radar(2, 256);
  ChirpTrainSynthesizer synth(config);
  for (double range : {3.0, 40.0, 123.4}) {
    Scene scene = clean_scene();
    add_point(scene, Eigen::Vector3d(0, 0, range), Eigen::Vector3d::Zero(), 1.0);
    FrameCube cube;
    synth.synthesize_frame(scene, 0, 1, cube);
    const auto chirp = cube.chirp(0, 0, 0);
    double sum = 0.0;
    for (std::size_t n = 0; n + 1 < chirp.size(); ++n) {
      sum += std::arg(std::complex<double>(chirp[n + 1]) * std::conj(std::complex<double>(chirp[n])));
    }
    const double fs = config.profiles[0].sample_rate_hz;
    // Phase differences give the tone in [-fs/2, fs/2); a complex ADC's beat tones span [0, fs).
    const double f_est = std::fmod(sum / (chirp.size() - 1) * fs / kTwoPi + fs, fs);
    const double f_expected = 2.0 * config.profiles[0].slope_hz_per_s * range / kSpeedOfLight_mps;
    const double tol_hz = 2.0 * kSampleBound / (chirp.size() - 1) * fs / kTwoPi;
    std::printf("R = %.1f m: f_b = %.6f Hz, expected %.6f Hz (tol %.3g Hz)\n", range, f_est, f_expected, tol_hz);
    EXPECT_NEAR(f_est, f_expected, tol_hz) << "range " << range;
    EXPECT_GT(f_est, 0.0) << "the beat tone sits at a positive frequency";
  }
}

TEST(Synthesizer, ChirpToChirpDopplerPhaseIncludesTheSlotOffset) {
  // Boresight target receding at v: the element term (p_tx + p_rx).u vanishes (p has no b part),
  // so the n = 0 phase of (l, m) minus that of (0, 0) is 2 pi f_a 2 v dt / c with
  // dt = (l M + m) Tc (from tau = 2 R(t) / c). It must grow for a receding target.
  const RadarConfig config = default_radar(8, 16);
  const ReferenceModel ref(config);
  ChirpTrainSynthesizer synth(config);
  const double v = 3.0;
  Scene scene = clean_scene();
  add_point(scene, Eigen::Vector3d(0, 0, 40.0), Eigen::Vector3d(0, 0, v), 0.1);
  FrameCube cube;
  synth.synthesize_frame(scene, 0, 1, cube);
  const std::complex<double> x00(cube.at(0, 0, 0, 0));
  for (int l = 0; l < 8; ++l) {
    for (int m = 0; m < 3; ++m) {
      const double dt = ref.chirp_time(l, m);
      const double expected = wrap_pi(kTwoPi * ref.f_a * 2.0 * v * dt / kSpeedOfLight_mps);
      const double got = std::arg(std::complex<double>(cube.at(l, m, 0, 0)) * std::conj(x00));
      EXPECT_NEAR(wrap_pi(got - expected), 0.0, 2 * kFloatPhase + 1e-9) << "loop " << l << " slot " << m;
    }
  }
  // Within one loop, slot m lags slot 0 by the TDM offset 2 pi (2 v / lambda) m Tc (SIGNAL-MODEL.md's
  // lambda form); it differs from the exact f_a form by the factor f_c / f_a - 1 (= 1.7e-3 here).
  for (int m = 1; m < 3; ++m) {
    const double lambda_form = kTwoPi * (2.0 * v / ref.lambda) * m * ref.tc;
    const double got = std::arg(std::complex<double>(cube.at(0, m, 0, 0)) * std::conj(x00));
    const double approx_error = std::abs(lambda_form) * std::abs(kSpeedOfLight_mps / (ref.lambda * ref.f_a) - 1.0);
    EXPECT_GT(got, 0.0) << "receding target: phase grows from slot to slot";
    EXPECT_NEAR(got, lambda_form, approx_error + 2 * kFloatPhase) << "slot " << m;
  }
}

TEST(Synthesizer, VirtualElementPhaseIsMinusTwoPiPDotUOverLambda) {
  const RadarConfig config = default_radar(1, 8);
  const ReferenceModel ref(config);
  ChirpTrainSynthesizer synth(config);
  for (const auto& [az, el] : {std::pair{0.44, 0.14}, std::pair{-0.9, 0.0}, std::pair{0.2, -0.5}}) {
    const Eigen::Vector3d u = direction(az, el);
    Scene scene = clean_scene();
    add_point(scene, 25.0 * u, Eigen::Vector3d::Zero(), 1.0);
    FrameCube cube;
    synth.synthesize_frame(scene, 0, 1, cube);
    const std::complex<double> reference(cube.at(0, 0, 0, 0));  // TX0 + RX0 at the array origin
    for (int m = 0; m < 3; ++m) {
      for (int r = 0; r < 4; ++r) {
        const Eigen::Vector3d p = ref.tx_m[kSlotTx[m]] + ref.rx_m[r];
        const double exact = -kTwoPi * ref.f_a * p.dot(u) / kSpeedOfLight_mps;  // from the exact tau
        const double lambda_form = -kTwoPi * p.dot(u) / ref.lambda;
        // |exact - lambda form| = 2 pi |p.u| |1/lambda - f_a/c|: the approximation's known error.
        const double approx_error = kTwoPi * std::abs(p.dot(u)) * std::abs(1.0 / ref.lambda - ref.f_a / kSpeedOfLight_mps);
        const double got = std::arg(std::complex<double>(cube.at(0, m, r, 0)) * std::conj(reference));
        EXPECT_NEAR(wrap_pi(got - exact), 0.0, 2 * kFloatPhase + 1e-9) << "slot " << m << " rx " << r;
        EXPECT_NEAR(wrap_pi(got - lambda_form), 0.0, approx_error + 2 * kFloatPhase) << "slot " << m << " rx " << r;
      }
    }
  }
}

TEST(Synthesizer, AmplitudeFollowsTheRadarEquation) {
  const RadarConfig config = default_radar(1, 64);
  ChirpTrainSynthesizer synth(config);
  for (const auto& [rcs, range] : {std::pair{0.1, 50.0}, std::pair{10.0, 12.0}, std::pair{1.0, 140.0}}) {
    Scene scene = clean_scene();
    add_point(scene, range * direction(0.3, 0.1), Eigen::Vector3d::Zero(), rcs);
    FrameCube cube;
    synth.synthesize_frame(scene, 0, 1, cube);
    const double expected = test::expected_amplitude_counts(config, rcs, range);
    EXPECT_NEAR(synth.amplitude_counts(rcs, range), expected, 1e-12 * expected);
    for (const cf32& x : cube.samples()) ASSERT_NEAR(std::abs(std::complex<double>(x)), expected, kSampleBound * expected);
  }
  // R^-4: doubling the range divides the magnitude by 4.
  EXPECT_NEAR(synth.amplitude_counts(1.0, 20.0) / synth.amplitude_counts(1.0, 40.0), 4.0, 1e-12);
}

TEST(Synthesizer, SlotWithTwoTxSumsBothContributions) {
  // Slot 0 with mask 5 (TX0 and TX2 together) must equal the sum of a slot with TX0 alone and a
  // slot with TX2 alone, for a static target (slot times then do not matter).
  RadarConfig both = default_radar(2, 32);
  both.chirps = {ChirpConfig{0, 0, 0, 0, 0, 0, 0, 5}};
  both.frame.chirp_end_idx = 0;
  RadarConfig separate = default_radar(2, 32);
  separate.chirps = {ChirpConfig{0, 0, 0, 0, 0, 0, 0, 1}, ChirpConfig{1, 1, 0, 0, 0, 0, 0, 4}};
  separate.frame.chirp_end_idx = 1;
  Scene scene = clean_scene();
  add_point(scene, 30.0 * direction(0.35, 0.05), Eigen::Vector3d::Zero(), 1.0);
  ChirpTrainSynthesizer s_both(both), s_separate(separate);
  FrameCube c_both, c_sep;
  s_both.synthesize_frame(scene, 0, 1, c_both);
  s_separate.synthesize_frame(scene, 0, 1, c_sep);
  const double a = s_both.amplitude_counts(1.0, 30.0);
  for (int r = 0; r < 4; ++r) {
    for (int n = 0; n < 32; ++n) {
      const std::complex<double> sum = std::complex<double>(c_sep.at(0, 0, r, n)) + std::complex<double>(c_sep.at(0, 1, r, n));
      EXPECT_NEAR(std::abs(std::complex<double>(c_both.at(0, 0, r, n)) - sum), 0.0, 4 * kSampleBound * a);
    }
  }
}

TEST(Synthesizer, RangeMigrationMovesTheBeatFrequencyOnlyWhenEnabled) {
  // 7 m/s over a 128-loop frame (16 ms): 0.11 m of range walk, 7.5 kHz of beat frequency.
  const RadarConfig config = default_radar(128, 256);
  const ReferenceModel ref(config);
  ChirpTrainSynthesizer synth(config);
  const double r0 = 60.0, v = 7.0;
  const double fs = ref.fs;
  auto beat = [&](const FrameCube& c, int loop) {
    const auto chirp = c.chirp(loop, 0, 0);
    double sum = 0.0;
    for (std::size_t n = 0; n + 1 < chirp.size(); ++n)
      sum += std::arg(std::complex<double>(chirp[n + 1]) * std::conj(std::complex<double>(chirp[n])));
    return sum / (chirp.size() - 1) * fs / kTwoPi;
  };
  const double tol_hz = 2.0 * kSampleBound / 255 * fs / kTwoPi;
  for (bool migration : {true, false}) {
    Scene scene = clean_scene();
    scene.options.range_migration = migration;
    add_point(scene, Eigen::Vector3d(0, 0, r0), Eigen::Vector3d(0, 0, v), 1.0);
    FrameCube cube;
    synth.synthesize_frame(scene, 0, 1, cube);
    const double range_last = r0 + v * ref.chirp_time(127, 0);
    const double f_first = 2 * ref.slope * r0 / kSpeedOfLight_mps;
    const double f_last = 2 * ref.slope * (migration ? range_last : r0) / kSpeedOfLight_mps;
    EXPECT_NEAR(beat(cube, 0), f_first, tol_hz);
    EXPECT_NEAR(beat(cube, 127), f_last, tol_hz) << "migration " << migration;
    // The Doppler phase follows R(t) either way.
    const double dphi = wrap_pi(kTwoPi * ref.f_a * 2.0 * (range_last - r0) / kSpeedOfLight_mps);
    const double got = std::arg(std::complex<double>(cube.at(127, 0, 0, 0)) * std::conj(std::complex<double>(cube.at(0, 0, 0, 0))));
    // Each of the two samples is within kSampleBound (relative) of its formula, so its phase within
    // asin(kSampleBound) ~ kSampleBound rad.
    EXPECT_NEAR(wrap_pi(got - dphi), 0.0, 2 * kSampleBound + 1e-9) << "migration " << migration;
  }
}

TEST(Synthesizer, RecurrenceDriftIsBounded) {
  // Long chirps (1024 samples) and a beat tone near fs/2 (the largest step phase): the blocked float
  // recurrence stays within kRecurrenceBound of a direct exp per sample, while a plain float
  // recurrence (z *= w, written here) drifts with n.
  RadarConfig config = default_radar(1, 1024);
  config.profiles[0].slope_hz_per_s = 2e12;  // 1024 samples = 102 us: keep the sweep in the ramp
  config.profiles[0].ramp_end_time_s = 110e-6;
  const ReferenceModel ref(config);
  ChirpTrainSynthesizer synth(config);
  Scene scene = clean_scene();
  const double range = 0.49 * ref.fs * kSpeedOfLight_mps / (2 * ref.slope);  // f_b = 0.49 fs
  add_point(scene, Eigen::Vector3d(0, 0, range), Eigen::Vector3d::Zero(), 1.0);
  FrameCube cube;
  synth.synthesize_frame(scene, 0, 1, cube);
  const double a = synth.amplitude_counts(1.0, range);
  double worst = 0.0, worst_plain = 0.0;
  const std::complex<double> w_d = ref.unit_sample(Eigen::Vector3d(0, 0, range), Eigen::Vector3d::Zero(), 0, 0, 0, 0, 1) /
                                   ref.unit_sample(Eigen::Vector3d(0, 0, range), Eigen::Vector3d::Zero(), 0, 0, 0, 0, 0);
  const std::complex<float> w(w_d);
  std::complex<float> z = cube.at(0, 0, 0, 0);
  for (int n = 0; n < 1024; ++n) {
    const std::complex<double> exact = a * ref.unit_sample(Eigen::Vector3d(0, 0, range), Eigen::Vector3d::Zero(), 0, 0, 0, 0, n);
    worst = std::max(worst, std::abs(std::complex<double>(cube.at(0, 0, 0, n)) - exact) / a);
    worst_plain = std::max(worst_plain, std::abs(std::complex<double>(z) - exact) / a);
    z *= w;
  }
  std::printf("recurrence drift over 1024 samples: blocked %.3g, plain float %.3g (relative)\n", worst, worst_plain);
  EXPECT_LE(worst, kRecurrenceBound + 2 * kFloatPhase);
}

TEST(Synthesizer, TruthReportsGeometryAndSnr) {
  const RadarConfig config = default_radar(128, 256);
  ChirpTrainSynthesizer synth(config);
  Scene scene = clean_scene();
  const Eigen::Vector3d p0 = 50.0 * direction(0.3, 0.1);
  const Eigen::Vector3d v = Eigen::Vector3d(0.5, 0.0, 2.0);
  add_point(scene, p0, v, 0.1);
  const auto truth = synth.frame_truth(scene, 2);
  ASSERT_EQ(truth.size(), 1u);
  const double tc = 42e-6;
  const double t_mid = 2 * 0.1 + 0.5 * 128 * 3 * tc;
  const Eigen::Vector3d p = p0 + v * t_mid;
  EXPECT_NEAR(truth[0].time_s, t_mid, 1e-12);
  EXPECT_NEAR(truth[0].range_m, p.norm(), 1e-9);
  EXPECT_NEAR(truth[0].radial_velocity_mps, p.dot(v) / p.norm(), 1e-9);
  EXPECT_NEAR(truth[0].azimuth_rad, std::atan2(p.x(), p.z()), 1e-12);
  EXPECT_NEAR(truth[0].elevation_rad, std::asin(p.y() / p.norm()), 1e-12);
  // SNR per sample = amplitude^2 / noise power (what the cube shows); integration over 256 x 128 x 12.
  const double a = test::expected_amplitude_counts(config, 0.1, p.norm());
  const double snr = a * a / synth.noise_power_counts2();
  EXPECT_NEAR(truth[0].snr_per_sample_db, 10 * std::log10(snr), 1e-9);
  EXPECT_NEAR(truth[0].snr_integrated_db, 10 * std::log10(snr * 256 * 128 * 12), 1e-9);
  std::printf("0.1 m^2 at %.1f m: SNR %.1f dB per sample, %.1f dB integrated\n", p.norm(),
              truth[0].snr_per_sample_db, truth[0].snr_integrated_db);
}

TEST(Synthesizer, RadarPoseMovesWorldTargetsIntoTheArrayFrame) {
  // A radar at (10, 5, 2) looking North (+y) with v up: h = v x b = z x y = -x (West).
  const RadarConfig config = default_radar(2, 16);
  ChirpTrainSynthesizer synth(config);
  Scene world = clean_scene();
  RadarPose pose;
  pose.position_m = Eigen::Vector3d(10, 5, 2);
  pose.world_from_array.col(0) = Eigen::Vector3d(-1, 0, 0);
  pose.world_from_array.col(1) = Eigen::Vector3d(0, 0, 1);
  pose.world_from_array.col(2) = Eigen::Vector3d(0, 1, 0);
  world.radar_pose = pose;
  add_point(world, Eigen::Vector3d(7, 35, 6), Eigen::Vector3d(0, 2, 0), 1.0);  // world ENU
  Scene array = clean_scene();
  add_point(array, Eigen::Vector3d(3, 4, 30), Eigen::Vector3d(0, 0, 2), 1.0);  // same, array frame
  FrameCube cw, ca;
  synth.synthesize_frame(world, 0, 1, cw);
  synth.synthesize_frame(array, 0, 1, ca);
  // Same samples up to the float rounding of the two paths (the pose transform rounds in double).
  const double a = synth.amplitude_counts(1.0, Eigen::Vector3d(3, 4, 30).norm());
  for (std::size_t i = 0; i < cw.size(); ++i) {
    ASSERT_LE(std::abs(std::complex<double>(cw.data()[i]) - std::complex<double>(ca.data()[i])), 2 * kSampleBound * a) << i;
  }
  const auto tw = synth.frame_truth(world, 0), ta = synth.frame_truth(array, 0);
  EXPECT_NEAR(tw[0].azimuth_rad, ta[0].azimuth_rad, 1e-12);
  EXPECT_NEAR(tw[0].radial_velocity_mps, ta[0].radial_velocity_mps, 1e-12);
}

TEST(Synthesizer, RealAdcKeepsTheRealPart) {
  RadarConfig complex_cfg = default_radar(4, 64);
  RadarConfig real_cfg = complex_cfg;
  real_cfg.adc_output_fmt = 0;
  Scene scene;  // noise and quantisation on
  add_point(scene, Eigen::Vector3d(1, 0, 20), Eigen::Vector3d(0, 0, 1), 1.0);
  ChirpTrainSynthesizer sc(complex_cfg), sr(real_cfg);
  FrameCube cc, cr;
  sc.synthesize_frame(scene, 0, 9, cc);
  sr.synthesize_frame(scene, 0, 9, cr);
  for (std::size_t i = 0; i < cc.size(); ++i) {
    ASSERT_EQ(cr.data()[i].real(), cc.data()[i].real()) << i;
    ASSERT_EQ(cr.data()[i].imag(), 0.0f) << i;
  }
}

/// A moving part (issue 5's extension point): one scatterer on a circle of radius 0.3 m around
/// a hub 30 m out on boresight, turning in the (h, b) plane at 40 rev/s.
class SpinningPoint final : public ScattererSource {
 public:
  static Eigen::Vector3d position(double t) {
    const double a = 2 * std::numbers::pi * 40.0 * t;
    return Eigen::Vector3d(0.3 * std::cos(a), 0.0, 30.0 + 0.3 * std::sin(a));
  }
  std::size_t scatterer_count() const override { return 1; }
  void scatterers_at(double t_s, std::span<ScattererState> out) const override {
    out[0].position_m = position(t_s);
    out[0].rcs_m2 = 0.2;
    out[0].phase_rad = 0.0;
  }
  Eigen::Vector3d reference_position_at(double) const override { return Eigen::Vector3d(0, 0, 30); }
  Eigen::Vector3d reference_velocity_at(double) const override { return Eigen::Vector3d::Zero(); }
};

TEST(Synthesizer, ScattererSourcesArePlacedChirpByChirp) {
  // The synthesizer asks a ScattererSource once per chirp: every chirp's samples follow the formula
  // at the source's position at t(l, m) (micro-Doppler sources need nothing else).
  const RadarConfig config = default_radar(16, 32);
  const ReferenceModel ref(config);
  ChirpTrainSynthesizer synth(config);
  Scene scene = clean_scene();
  Target part;
  part.name = "blade tip";
  part.source = std::make_shared<SpinningPoint>();
  scene.targets.push_back(part);
  FrameCube cube;
  synth.synthesize_frame(scene, 1, 1, cube);
  double worst = 0.0;
  for (int l = 0; l < 16; ++l) {
    for (int m = 0; m < 3; ++m) {
      const Eigen::Vector3d pos = SpinningPoint::position(ref.chirp_time(l, m, config.frame.frame_period_s));
      const double a = test::expected_amplitude_counts(config, 0.2, pos.norm());
      for (int r = 0; r < 4; ++r) {
        for (int n = 0; n < 32; ++n) {
          const std::complex<double> expected = a * ref.unit_sample(pos, Eigen::Vector3d::Zero(), 0, 0, kSlotTx[m], r, n);
          worst = std::max(worst, std::abs(std::complex<double>(cube.at(l, m, r, n)) - expected) / a);
        }
      }
    }
  }
  EXPECT_LE(worst, kSampleBound);
  const auto truth = synth.frame_truth(scene, 1);
  EXPECT_EQ(truth[0].name, "blade tip");
  EXPECT_NEAR(truth[0].range_m, 30.0, 1e-12);
}

TEST(Synthesizer, GeometryWithoutTheMaskedAntennasIsAConfigError) {
  RadarConfig config = default_radar(2, 16);
  config.geometry = board_geometry("ula", 2, 4);  // TX2 (mask 4) does not exist
  EXPECT_THROW(ChirpTrainSynthesizer{config}, ConfigError);
}

}  // namespace
}  // namespace drn
