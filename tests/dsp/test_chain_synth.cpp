// The dsp chain on frames from the chirp-train synthesizer (helper "synth", independent code):
// range FFT -> Doppler FFT -> peak -> window-matched interpolation -> TDM compensation with velocity
// disambiguation -> azimuth FFT + elevation. Truth from the synthesizer's frame_truth().
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "drn/dsp/angle_estimation.hpp"
#include "drn/dsp/peak_interpolation.hpp"
#include "drn/dsp/range_doppler_processor.hpp"
#include "drn/dsp/scene.hpp"
#include "drn/dsp/synthesizer.hpp"
#include "drn/dsp/tdm_mimo.hpp"
#include "dsp_test_util.hpp"

namespace {

using drn::cf32;
constexpr double kDeg = drn::test::kPi / 180.0;

struct Case {
  std::vector<std::uint32_t> masks;
  drn::WindowKind window;
  std::size_t range_pad;
  double range_m, radial_mps, az_deg, el_deg;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << "slots " << c.masks.size() << " window " << static_cast<int>(c.window) << " pad " << c.range_pad << " R "
      << c.range_m << " v " << c.radial_mps << " az " << c.az_deg << " el " << c.el_deg;
}

class ChainOnSynthesizedFrames : public ::testing::TestWithParam<Case> {};

TEST_P(ChainOnSynthesizedFrames, TargetFoundAtTruth) {
  const auto c = GetParam();
  const auto radar = drn::test::small_radar(c.masks, 64, 128);
  drn::ChirpTrainSynthesizer synth(radar, drn::ChirpTrainSynthesizer::KernelChoice::kPortable);
  const double az = c.az_deg * kDeg, el = c.el_deg * kDeg;
  const Eigen::Vector3d u(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
  drn::Trajectory traj;
  traj.position_m = c.range_m * u;
  traj.velocity_mps = c.radial_mps * u;
  drn::Scene scene;
  scene.targets.push_back(drn::Target{"t", drn::SwerlingCase::k0,
                                      std::make_shared<drn::RigidTarget>(traj, std::vector<drn::ScattererOffset>{{Eigen::Vector3d::Zero(), 1000.0, 0.0}})});
  drn::FrameCube frame;
  synth.synthesize_frame(scene, 0, 42, frame);
  const auto truth = synth.frame_truth(scene, 0).at(0);
  ASSERT_GT(truth.snr_integrated_db, 40.0);  // the bounds below assume a high-SNR target
  drn::SynthesisStats st = synth.synthesize_frame(scene, 0, 42, frame);
  ASSERT_EQ(st.clipped_samples, 0u);

  auto cfg = drn::RangeDopplerConfig::from_radar(radar);
  cfg.range_window = cfg.doppler_window = drn::WindowSpec{c.window};
  cfg.range_fft_size = 128 * c.range_pad;
  cfg.rigor = drn::FftPlanRigor::kEstimate;
  auto proc = drn::make_range_doppler_processor(cfg);
  drn::RangeDopplerPower power;
  proc->run(frame, power);
  std::size_t best = 0;
  for (std::size_t i = 0; i < power.power.size(); ++i)
    if (power.power[i] > power.power[best]) best = i;
  const std::size_t r = best / power.doppler_bins, col = best % power.doppler_bins, nd = power.doppler_bins;
  drn::PeakInterpolator ri(drn::make_window(cfg.range_window, 128), cfg.range_fft_size);
  drn::PeakInterpolator di(drn::make_window(cfg.doppler_window, 64), nd);
  const double dr = ri.offset_from_powers(power.at(r - 1, col), power.at(r, col), power.at(r + 1, col));
  const double dd = di.offset_from_powers(power.at(r, (col + nd - 1) % nd), power.at(r, col), power.at(r, (col + 1) % nd));
  const double range_m = drn::range_bin_to_m(radar, cfg.range_fft_size, r + dr);
  const double vel_aliased = drn::doppler_bin_to_mps(radar, nd, power.doppler_bin(col) + dd);

  const auto array = drn::make_virtual_array(radar);
  drn::TdmCompensator tdm(radar, array);
  drn::AngleFftEstimator angle(array);
  std::vector<cf32> snap(array.size()), comp(array.size());
  proc->cube().snapshot(r, col, snap);
  const auto h = tdm.resolve(snap, vel_aliased, comp);
  const auto a = angle.estimate(comp);

  // Bounds: 0.1 of a resolution cell (range bin c fs / (2 S Nr), velocity bin, 3 dB beamwidth 0.886*2/8
  // in u). At > 40 dB integrated SNR the CRB standard deviations are < 0.01 cell, and the
  // interpolators are unbiased to < 1e-5 bin, so 0.1 cell is a >= 10 sigma bound.
  const double range_bin_m = drn::range_bin_to_m(radar, cfg.range_fft_size, 1.0);
  const double vel_bin = drn::doppler_bin_to_mps(radar, nd, 1.0);
  EXPECT_NEAR(range_m, truth.range_m, 0.1 * range_bin_m);
  EXPECT_NEAR(h.velocity_mps, truth.radial_velocity_mps, 0.1 * vel_bin) << "aliased " << vel_aliased;
  EXPECT_NEAR(a.u_h, std::sin(truth.azimuth_rad) * std::cos(truth.elevation_rad), 0.1 * 0.886 * 2.0 / 8.0);
  EXPECT_NEAR(a.azimuth_rad, truth.azimuth_rad, 0.1 * 0.886 * 2.0 / 8.0 / std::cos(truth.azimuth_rad));
  // Elevation from the 4-element elevated row against the 8-element main row: phase std at this SNR
  // is < 0.01 rad; 0.1 rad of phase -> 0.1 / pi in sin(el).
  EXPECT_NEAR(std::sin(a.elevation_rad), std::sin(truth.elevation_rad), 0.1 / drn::test::kPi);
}

INSTANTIATE_TEST_SUITE_P(
    TdmOrdersWindowsPadding, ChainOnSynthesizedFrames,
    ::testing::Values(Case{{1, 4, 2}, drn::WindowKind::kHann, 1, 30.3, 4.0, 20.0, 5.0},
                      Case{{1, 2, 4}, drn::WindowKind::kBlackmanHarris, 2, 18.7, -3.3, -30.0, -8.0},
                      // beyond the unambiguous +-7.7 m/s: resolved by the beam criterion
                      Case{{1, 4, 2}, drn::WindowKind::kHamming, 2, 42.0, 11.0, 10.0, 3.0},
                      Case{{4, 2, 1}, drn::WindowKind::kHann, 1, 25.0, -12.5, 45.0, 0.0}));

}  // namespace
