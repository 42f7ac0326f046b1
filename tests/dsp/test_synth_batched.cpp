// The synthesizer's batched tone setup (per chirp: every tone's carrier phasor, antenna term and
// recurrence steps computed together, vectorised across tones, then several tones summed per pass)
// against SIGNAL-MODEL.md's formula, in the cases the batching adds: tone counts that are not whole
// vectors or whole groups of in-flight tones, reflection phases that change from chirp to chirp
// (the synthesizer keeps exp(j phase) while it is unchanged), the exact antenna phasor used when the
// antenna term of the beat step exceeds its series' range, and the three kernel sets agreeing bit for
// bit with many tones and phase noise.
//
// Tolerance of a sum of K scatterers (relative to A = sum of their magnitudes a_k): each tone is
// within kSampleBound * a_k of its formula (test_synthesizer.cpp's budget: recurrence 2e-6 plus two
// float roundings), and each of the K float additions into the row adds at most 2^-24 of the running
// sum (<= A): |x - sum formula| <= A (kSampleBound + K 2^-24).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <memory>
#include <numbers>
#include <utility>
#include <vector>

#include "drn/dsp/synthesizer.hpp"
#include "test_synthesizer_common.hpp"

namespace drn {
namespace {

using test::clean_scene;
using test::default_radar;
using test::direction;
using test::ReferenceModel;

constexpr double kFloatPhase = 0x1.0p-24;
constexpr double kSampleBound = 2e-6 + 2 * kFloatPhase;  // as in test_synthesizer.cpp
constexpr int kSlotTx[3] = {0, 2, 1};                      // physical TX of each slot of default_radar()

/// K point scatterers on straight lines, each with a reflection phase that turns at its own rate
/// (phase_k(t) = phi_k + omega_k t), so that exp(j phase) must be re-evaluated every chirp.
class TurningPhasePoints final : public ScattererSource {
 public:
  struct Point {
    Eigen::Vector3d p0, v;
    double rcs_m2, phase0_rad, omega_rad_per_s;
  };
  explicit TurningPhasePoints(std::vector<Point> points) : points_(std::move(points)) {}
  std::size_t scatterer_count() const override { return points_.size(); }
  void scatterers_at(double t_s, std::span<ScattererState> out) const override {
    for (std::size_t k = 0; k < points_.size(); ++k) {
      out[k].position_m = points_[k].p0 + points_[k].v * t_s;
      out[k].rcs_m2 = points_[k].rcs_m2;
      out[k].phase_rad = points_[k].phase0_rad + points_[k].omega_rad_per_s * t_s;
    }
  }
  Eigen::Vector3d reference_position_at(double t_s) const override { return points_[0].p0 + points_[0].v * t_s; }
  Eigen::Vector3d reference_velocity_at(double) const override { return points_[0].v; }
  const std::vector<Point>& points() const { return points_; }

 private:
  std::vector<Point> points_;
};

/// Adds one target made of `source` to the scene.
void add_target(Scene& scene, std::shared_ptr<const ScattererSource> source, const char* name) {
  Target target;
  target.name = name;
  target.source = std::move(source);
  scene.targets.push_back(target);
}

std::vector<TurningPhasePoints::Point> make_points(std::size_t count, double omega_rad_per_s) {
  std::vector<TurningPhasePoints::Point> pts;
  for (std::size_t k = 0; k < count; ++k) {
    const double kd = static_cast<double>(k);
    pts.push_back({(12.0 + 9.7 * kd) * direction(-0.5 + 0.13 * kd, 0.07 * std::sin(kd)),
                   Eigen::Vector3d(0.3 * std::cos(kd), 0.1, -2.0 + 0.9 * kd), 0.05 + 0.1 * kd, 0.7 * kd,
                   omega_rad_per_s * (1.0 + kd)});
  }
  return pts;
}

/// Worst |x - sum of formula samples| / A over the cube, A = sum of the scatterers' magnitudes.
double worst_relative_error(const RadarConfig& config, const TurningPhasePoints& source, const FrameCube& cube,
                            int loops, int samples, double t_frame) {
  const ReferenceModel ref(config);
  double worst = 0.0;
  for (int l = 0; l < loops; ++l) {
    for (int m = 0; m < 3; ++m) {
      const double t = ref.chirp_time(l, m, t_frame);
      for (int r = 0; r < 4; ++r) {
        for (int n = 0; n < samples; ++n) {
          std::complex<double> expected = 0.0;
          double sum_a = 0.0;
          for (const auto& p : source.points()) {
            const Eigen::Vector3d pos = p.p0 + p.v * t;
            const double a = test::expected_amplitude_counts(config, p.rcs_m2, pos.norm());
            sum_a += a;
            expected += a * std::polar(1.0, p.phase0_rad + p.omega_rad_per_s * t) *
                        ref.unit_sample(pos, Eigen::Vector3d::Zero(), 0, 0, kSlotTx[m], r, n);
          }
          worst = std::max(worst, std::abs(std::complex<double>(cube.at(l, m, r, n)) - expected) / sum_a);
        }
      }
    }
  }
  return worst;
}

TEST(SynthBatched, EveryToneCountAndTurningPhasesFollowTheFormula) {
  // 1..9 scatterers: 4..36 tones per chirp (not whole vectors of 8 doubles, nor whole groups of 3
  // in-flight tones), Ns = 100 (a partial 32-sample group), phases turning between chirps.
  const int loops = 3, samples = 100;
  const RadarConfig config = default_radar(loops, samples);
  ChirpTrainSynthesizer synth(config);
  for (std::size_t count = 1; count <= 9; ++count) {
    Scene scene = clean_scene();
    auto source = std::make_shared<TurningPhasePoints>(make_points(count, 2.0e3));
    add_target(scene, source, "points");
    FrameCube cube;
    synth.synthesize_frame(scene, 2, 1, cube);
    const double worst = worst_relative_error(config, *source, cube, loops, samples, 2 * config.frame.frame_period_s);
    const double bound = kSampleBound + static_cast<double>(count) * kFloatPhase;
    std::printf("%zu scatterers: worst |x - formula| / A = %.3g (bound %.3g)\n", count, worst, bound);
    EXPECT_LE(worst, bound) << count << " scatterers";
  }
}

TEST(SynthBatched, RecurrenceStaysWithinItsBoundAtTheWorstBeatFrequencies) {
  // The tone lanes follow the three-term recurrence v_{p+1} = c v_p - v_{p-1}, c = 2 cos(16 omega),
  // from an anchor in the middle of each 128-sample block (synthesizer.cpp add_tones_body). Its
  // errors grow fastest where |U_n(c/2)| reaches n + 1, i.e. c near +-2: beat frequencies within a
  // few 1e-6 fs of the multiples of fs / 32 (16 omega near 0 or pi), where the rounding of c to float
  // enters most. The derived bound there is 28 u = 1.67e-6 (u = 2^-24), inside kRecurrenceBound =
  // 2e-6 (plus the two float roundings of kSampleBound). One boresight scatterer (antenna term 0:
  // the beat is exactly 2 S R / c), 32 multiples x 21 offsets of +-1e-5 fs, Ns = 224 (a whole block
  // and a 96-sample partial one) and 160, 192 (partial blocks of 32 and 64) at fewer offsets.
  // A run from the block's start to its end (7 steps) instead reaches 2.5e-6 on this grid (float
  // model of the kernel), so the grid fails it.
  for (const int samples : {224, 160, 192}) {
    const RadarConfig config = default_radar(1, samples);
    const ReferenceModel ref(config);
    ChirpTrainSynthesizer synth(config);
    const int step = samples == 224 ? 1 : 10;
    double worst = 0.0, worst_f = 0.0;
    for (int m = 1; m <= 32; ++m) {
      for (int k = -10; k <= 10; k += step) {
        const double f_over_fs = m / 32.0 + k * 1e-6;
        const double range = f_over_fs * ref.fs * kSpeedOfLight_mps / (2.0 * ref.slope);
        Scene scene = clean_scene();
        auto source = std::make_shared<TurningPhasePoints>(std::vector<TurningPhasePoints::Point>{
            {Eigen::Vector3d(0, 0, range), Eigen::Vector3d::Zero(), 1.0, 0.3 + m, 0.0}});
        add_target(scene, source, "point");
        FrameCube cube;
        synth.synthesize_frame(scene, 0, 1, cube);
        const double e = worst_relative_error(config, *source, cube, 1, samples, 0.0);
        if (e > worst) worst = e, worst_f = f_over_fs;
      }
    }
    std::printf("Ns %d: worst |x - formula| / a = %.3g at f_b = %.7f fs (bound %.3g)\n", samples, worst, worst_f,
                kSampleBound + kFloatPhase);
    EXPECT_LE(worst, kSampleBound + kFloatPhase) << "Ns " << samples;
  }
}

TEST(SynthBatched, FarAntennaUsesTheExactAntennaPhasor) {
  // An RX antenna 4000 half-wavelengths (7.8 m) off the others puts the antenna part of the beat
  // step, 2 pi S (p.u) / (c fs), at ~0.08 rad, beyond the 0.05 rad of its series: the synthesizer
  // switches to the exact phasor for those tones (and only those), which must still follow the
  // formula. (The series itself would still be accurate at 0.08 rad, truncation 1e-15: what this
  // checks is that the exact branch writes the right tones, not that it is needed.)
  const int loops = 2, samples = 64;
  RadarConfig config = default_radar(loops, samples);
  config.geometry.rx_h[3] = 4000.0;
  const double lambda = ReferenceModel(config).lambda;
  const double p_dot_u = 4000.0 * lambda / 2 * std::sin(0.5);  // h component of u for azimuth 0.5 rad
  const double antenna_rad = 2 * std::numbers::pi * 10e12 * p_dot_u / (kSpeedOfLight_mps * 10e6);
  ASSERT_GT(antenna_rad, 0.05) << "the geometry must exercise the exact branch";
  ChirpTrainSynthesizer synth(config);
  Scene scene = clean_scene();
  auto source = std::make_shared<TurningPhasePoints>(std::vector<TurningPhasePoints::Point>{
      {30.0 * direction(0.5, 0.0), Eigen::Vector3d(0, 0, 2.0), 1.0, 0.3, 0.0}});
  add_target(scene, source, "point");
  FrameCube cube;
  synth.synthesize_frame(scene, 0, 1, cube);
  const double worst = worst_relative_error(config, *source, cube, loops, samples, 0.0);
  std::printf("far antenna (%.3f rad per sample): worst |x - formula| / a = %.3g\n", antenna_rad, worst);
  EXPECT_LE(worst, kSampleBound + kFloatPhase);
}

TEST(SynthBatched, KernelSetsAgreeBitForBitWithManyTones) {
  // Seven scatterers (28 tones per chirp: groups of 3 in flight plus a remainder of 1), noise,
  // quantisation, with and without phase noise: the AVX-512 and AVX2 clones give the portable bits.
  // Ns = 100 (one 128-sample block), 96, 160, 192 (rows ending in the partial blocks of 96, 32 and
  // 64 samples, each anchored on its own: add_tones_body).
  for (const int samples : {100, 96, 160, 192}) {
    const RadarConfig config = default_radar(4, samples);
    ChirpTrainSynthesizer portable(config, ChirpTrainSynthesizer::KernelChoice::kPortable);
    for (auto choice : {ChirpTrainSynthesizer::KernelChoice::kFastest, ChirpTrainSynthesizer::KernelChoice::kAvx2}) {
      ChirpTrainSynthesizer fast(config, choice);
      for (bool phase_noise : {false, true}) {
        Scene scene;  // noise and quantisation on
        scene.options.phase_noise = phase_noise;
        add_target(scene, std::make_shared<TurningPhasePoints>(make_points(7, 500.0)), "points");
        FrameCube a, b;
        fast.synthesize_frame(scene, 1, 5, a);
        portable.synthesize_frame(scene, 1, 5, b);
        for (std::size_t k = 0; k < a.size(); ++k)
          ASSERT_EQ(a.data()[k], b.data()[k]) << k << " phase noise " << phase_noise << " choice "
                                               << static_cast<int>(choice) << " Ns " << samples;
      }
    }
  }
}

}  // namespace
}  // namespace drn
