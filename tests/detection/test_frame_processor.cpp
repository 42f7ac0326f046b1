// The frame processor on synthesized frames (ChirpTrainSynthesizer, SIGNAL-MODEL.md) and on the
// real OpenRadar capture: targets found at their true range, velocity and angles; two targets two
// cells apart resolved; reported variances honest; the multi-threaded driver gives identical output
// whatever the thread count and rethrows the error of the lowest failing frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <string>

#include "detection_test_util.hpp"
#include "drn/data/capture.hpp"
#include "drn/data/errors.hpp"
#include "drn/detection/frame_processor.hpp"
#include "drn/dsp/windows.hpp"
#include "test_files.hpp"

namespace drn {
namespace {

using test::PointTarget;
constexpr double kPi = std::numbers::pi;

struct ChainCase {
  std::vector<int> tx_order;
  WindowKind window;
  std::size_t range_pad, doppler_pad;
};

// Per-channel map SNR rho (after both windowed FFTs) -> per-sample SNR: rho ENBW_r ENBW_d / (N L).
double per_sample_snr_db(const RadarConfig& radar, WindowKind wr, WindowKind wd, double rho_db) {
  const auto gr = window_gains(make_window({wr}, radar.num_samples()));
  const auto gd = window_gains(make_window({wd}, radar.num_loops()));
  return rho_db + 10 * std::log10(gr.enbw_bins * gd.enbw_bins / (radar.num_samples() * double(radar.num_loops())));
}

ProcessingOptions options_for(const ChainCase& c) {
  ProcessingOptions o;
  o.range_window = {c.window};
  o.doppler_window = {c.window};
  o.range_zero_pad = c.range_pad;
  o.doppler_zero_pad = c.doppler_pad;
  o.rigor = FftPlanRigor::kEstimate;
  o.cfar.pfa = 1e-6;
  o.max_detections = 32;
  return o;
}

// Resolution cells: range c / (2 B), velocity lambda / (2 L M Tc), azimuth 2 / N_az in u_h.
struct Cells {
  double range_m, velocity_mps, u_h;
};
Cells cells_of(const RadarConfig& radar, const VirtualArray& array) {
  return {kSpeedOfLight_mps / (2 * radar.sampled_bandwidth_hz()),
          radar.wavelength_m() / (2.0 * radar.num_loops() * radar.num_slots() * radar.chirp_period_s()),
          2.0 / array.azimuth_aperture()};
}

class TargetsFound : public ::testing::TestWithParam<int> {};

TEST_P(TargetsFound, AtTrueRangeVelocityAndAnglesWithinAQuarterCell) {
  const ChainCase cases[] = {
      {{0, 2, 1}, WindowKind::kHann, 1, 1},
      {{0, 1, 2}, WindowKind::kBlackmanHarris, 2, 2},
      {{0, 2}, WindowKind::kHamming, 1, 2},
      {{1, 0, 2}, WindowKind::kTaylor, 2, 1},
  };
  const ChainCase& cc = cases[GetParam()];
  const RadarConfig radar = test::small_radar(128, 64, cc.tx_order);
  ChirpTrainSynthesizer synth(radar);
  FrameProcessor proc(radar, options_for(cc));
  const Cells cell = cells_of(radar, proc.virtual_array());
  const bool elevated = proc.virtual_array().elevation_channels.size() > 0;
  const double vmax = radar.wavelength_m() / (4 * radar.num_slots() * radar.chirp_period_s());
  const double max_range = proc.range_of_bin_m(128);
  std::mt19937_64 rng(4242 + GetParam());
  std::uniform_real_distribution<double> U(0, 1);
  FrameCube frame;
  std::vector<Detection> dets;
  for (int n_targets = 1; n_targets <= 5; ++n_targets) {
    std::vector<PointTarget> targets;
    while (static_cast<int>(targets.size()) < n_targets) {
      PointTarget t{};
      t.range_m = (0.08 + 0.8 * U(rng)) * max_range;
      t.velocity_mps = (2 * U(rng) - 1) * 0.8 * vmax;
      t.azimuth_rad = (2 * U(rng) - 1) * 45 * kPi / 180;
      t.elevation_rad = elevated ? (2 * U(rng) - 1) * 20 * kPi / 180 : 0.0;
      t.phase_rad = 2 * kPi * U(rng);
      // keep targets 4 cells apart in range or in velocity so that each is its own peak
      bool separate = true;
      for (const auto& o : targets)
        separate &= std::abs(o.range_m - t.range_m) > 4 * cell.range_m ||
                    std::abs(o.velocity_mps - t.velocity_mps) > 4 * cell.velocity_mps;
      if (!separate) continue;
      const double rho_db = 20 + 15 * U(rng);  // per-channel map SNR 20..35 dB
      t.rcs_m2 = test::rcs_for_snr(synth, t.range_m, per_sample_snr_db(radar, cc.window, cc.window, rho_db));
      targets.push_back(t);
    }
    const Scene scene = test::point_scene(radar, targets);
    synth.synthesize_frame(scene, 0, 77 + n_targets, frame);
    proc.process(frame, dets);
    const auto truth = synth.frame_truth(scene, 0);
    ASSERT_GE(dets.size(), targets.size());
    for (const auto& t : truth) {
      // nearest detection in (range, velocity) cells
      const Detection* best = nullptr;
      double best_d = 1e9;
      for (const auto& d : dets) {
        const double dist = std::hypot((d.range_m - t.range_m) / cell.range_m, (d.velocity_mps - t.radial_velocity_mps) / cell.velocity_mps);
        if (dist < best_d) { best_d = dist; best = &d; }
      }
      ASSERT_NE(best, nullptr);
      SCOPED_TRACE("case " + std::to_string(GetParam()) + " targets " + std::to_string(n_targets) + " " + t.name);
      // a quarter of a resolution cell on every axis (the estimators' errors at >= 20 dB are a few
      // hundredths of a cell: see VariancesHonest)
      EXPECT_LT(std::abs(best->range_m - t.range_m), 0.25 * cell.range_m);
      EXPECT_LT(std::abs(best->velocity_mps - t.radial_velocity_mps), 0.25 * cell.velocity_mps);
      const double u_true = std::sin(t.azimuth_rad) * std::cos(t.elevation_rad);
      const double u_est = std::sin(best->azimuth_rad) * std::cos(best->elevation_rad);
      EXPECT_LT(std::abs(u_est - u_true), 0.25 * cell.u_h);
      if (elevated) {
        // elevation from a two-row array (dv = 1): the cell in u_v is 2; ask for 0.05 (> 5 sigma at 20 dB)
        EXPECT_LT(std::abs(std::sin(best->elevation_rad) - std::sin(t.elevation_rad)), 0.05);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(TdmOrdersWindowsPadding, TargetsFound, ::testing::Values(0, 1, 2, 3));

TEST(TwoTargets, TwoCellsApartAreResolved) {
  const RadarConfig radar = test::small_radar(128, 64, {0, 2, 1});
  ChirpTrainSynthesizer synth(radar);
  FrameProcessor proc(radar, options_for({{0, 2, 1}, WindowKind::kHann, 1, 1}));
  const Cells cell = cells_of(radar, proc.virtual_array());
  FrameCube frame;
  std::vector<Detection> dets;
  // (a) two range cells apart, same velocity; (b) two velocity cells apart, same range.
  for (int axis = 0; axis < 2; ++axis) {
    const double r0 = proc.range_of_bin_m(40), v0 = proc.velocity_of_bin_mps(5);
    PointTarget a{r0, v0, -15 * kPi / 180, 0, 0}, b = a;
    b.azimuth_rad = 20 * kPi / 180;
    b.phase_rad = 1.0;
    if (axis == 0) b.range_m += 2 * cell.range_m; else b.velocity_mps += 2 * cell.velocity_mps;
    a.rcs_m2 = test::rcs_for_snr(synth, a.range_m, per_sample_snr_db(radar, WindowKind::kHann, WindowKind::kHann, 30));
    b.rcs_m2 = a.rcs_m2;
    const Scene scene = test::point_scene(radar, {a, b});
    synth.synthesize_frame(scene, 0, 5 + axis, frame);
    proc.process(frame, dets);
    const auto truth = synth.frame_truth(scene, 0);
    for (const auto& t : truth) {
      int found = 0;
      for (const auto& d : dets)
        found += std::abs(d.range_m - t.range_m) < 0.3 * cell.range_m &&
                 std::abs(d.velocity_mps - t.radial_velocity_mps) < 0.3 * cell.velocity_mps;
      EXPECT_EQ(found, 1) << "axis " << axis << " " << t.name;
    }
  }
}

// Variances are honest: over many noisy frames the RMS of (estimate - truth) / reported sigma must
// be 1 within 30 %. With n independent trials of a Gaussian error, the sample RMS of z has a
// relative standard deviation of 1/sqrt(2n) (n = 300: 4 %), so the [0.7, 1.3] band is ~7 sigma
// wide: it fails only if a reported variance is off by more than ~30 %, not by chance. The target's
// position is drawn anew in every trial (uniform over a cell), so the bias of the sub-bin
// estimators at any offset counts against them.
void check_honest_variances(double rho_db, int trials) {
  const RadarConfig radar = test::small_radar(64, 32, {0, 2});
  ChirpTrainSynthesizer synth(radar);
  ChainCase cc{{0, 2}, WindowKind::kHann, 1, 1};
  ProcessingOptions opt = options_for(cc);
  opt.cfar.pfa = 1e-3;
  FrameProcessor proc(radar, opt);
  std::mt19937_64 rng(2024 + static_cast<int>(rho_db));
  std::uniform_real_distribution<double> U(0, 1);
  FrameCube frame;
  std::vector<Detection> dets;
  double z2[3] = {0, 0, 0};
  int n = 0;
  for (int trial = 0; trial < trials; ++trial) {
    PointTarget t{};
    t.range_m = proc.range_of_bin_m(20 + U(rng));
    t.velocity_mps = proc.velocity_of_bin_mps(3 + U(rng));
    t.azimuth_rad = std::asin(0.4 * (2 * U(rng) - 1));
    t.phase_rad = 2 * kPi * U(rng);
    t.rcs_m2 = test::rcs_for_snr(synth, t.range_m, per_sample_snr_db(radar, cc.window, cc.window, rho_db));
    Scene scene = test::point_scene(radar, {t});
    scene.options.quantization = false;  // the pure model (quantisation noise is not in the variance)
    synth.synthesize_frame(scene, 0, 1000 + trial, frame);
    proc.process(frame, dets);
    const auto truth = synth.frame_truth(scene, 0).front();
    ASSERT_FALSE(dets.empty());
    const Detection& d = dets.front();
    z2[0] += std::pow(d.range_m - truth.range_m, 2) / d.range_var_m2;
    z2[1] += std::pow(d.velocity_mps - truth.radial_velocity_mps, 2) / d.velocity_var_m2ps2;
    z2[2] += std::pow(d.azimuth_rad - truth.azimuth_rad, 2) / d.azimuth_var_rad2;
    ++n;
  }
  const char* names[3] = {"range", "velocity", "azimuth"};
  for (int i = 0; i < 3; ++i) {
    const double rms_z = std::sqrt(z2[i] / n);
    std::printf("rho %.0f dB: %s RMS(error / reported sigma) = %.3f over %d trials\n", rho_db, names[i], rms_z, n);
    EXPECT_GT(rms_z, 0.7) << names[i] << " at " << rho_db << " dB";
    EXPECT_LT(rms_z, 1.3) << names[i] << " at " << rho_db << " dB";
  }
}

TEST(VariancesHonest, HighSnr) { check_honest_variances(30.0, 300); }
TEST(VariancesHonest, LowSnr) { check_honest_variances(14.0, 300); }

// Bitwise comparison of two detection lists (the same code on the same frame gives the same bits).
void expect_same_detections(const std::vector<Detection>& a, const std::vector<Detection>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].range_bin, b[i].range_bin) << what << " detection " << i;
    EXPECT_EQ(a[i].doppler_bin, b[i].doppler_bin) << what << " detection " << i;
    EXPECT_EQ(a[i].range_m, b[i].range_m) << what << " detection " << i;
    EXPECT_EQ(a[i].velocity_mps, b[i].velocity_mps) << what << " detection " << i;
    EXPECT_EQ(a[i].azimuth_rad, b[i].azimuth_rad) << what << " detection " << i;
    EXPECT_EQ(a[i].elevation_rad, b[i].elevation_rad) << what << " detection " << i;
    EXPECT_EQ(a[i].snr_db, b[i].snr_db) << what << " detection " << i;
    EXPECT_EQ(a[i].range_var_m2, b[i].range_var_m2) << what << " detection " << i;
    EXPECT_EQ(a[i].azimuth_var_rad2, b[i].azimuth_var_rad2) << what << " detection " << i;
  }
}

struct ParallelCase {
  RadarConfig radar;
  ProcessingOptions opt;
  std::vector<FrameCube> frames;
};
ParallelCase parallel_case(std::size_t n_frames) {
  ParallelCase c{test::small_radar(64, 32, {0, 2, 1}), options_for({{0, 2, 1}, WindowKind::kHann, 1, 1}), {}};
  c.opt.cfar.pfa = 1e-3;  // some false alarms too, so the lists are long
  c.frames = test::point_target_frames(c.radar, {{30, 2.0, 0.2, 0.1, 0}, {60, -3.0, -0.4, 0.0, 0}}, n_frames, -5, 9);
  return c;
}

// Frames are handed to whichever worker is free, so frame i's detections must not depend on the
// frames a worker processed before it, nor on the thread count, nor on the batch: checked against
// one FrameProcessor per frame (fresh state), for 1, 2 and 3 threads and for three batches in a row
// on the same pool (the second in reverse order, the third a part of the first).
TEST(ParallelFrames, IdenticalToOneFreshProcessorPerFrame) {
  const ParallelCase c = parallel_case(9);
  std::vector<std::vector<Detection>> reference(c.frames.size());
  std::size_t total = 0;
  for (std::size_t f = 0; f < c.frames.size(); ++f) {
    FrameProcessor fresh(c.radar, c.opt);
    fresh.process(c.frames[f], reference[f]);
    total += reference[f].size();
  }
  EXPECT_GE(total, 2 * c.frames.size());
  std::vector<FrameCube> reversed(c.frames.rbegin(), c.frames.rend());
  for (std::size_t threads : {1u, 2u, 3u}) {
    ParallelFrameProcessor proc(c.radar, c.opt, threads);
    std::vector<std::vector<Detection>> out;
    for (int batch = 0; batch < 3; ++batch) {
      const std::size_t n = c.frames.size();
      const std::span<const FrameCube> frames = batch == 0   ? std::span<const FrameCube>(c.frames)
                                                : batch == 1 ? std::span<const FrameCube>(reversed)
                                                             : std::span<const FrameCube>(c.frames).subspan(2, 5);
      proc.process(frames, out);
      ASSERT_EQ(out.size(), frames.size());
      for (std::size_t i = 0; i < frames.size(); ++i) {
        const std::size_t f = batch == 0 ? i : batch == 1 ? n - 1 - i : i + 2;
        expect_same_detections(out[i], reference[f],
                               std::to_string(threads) + " threads, batch " + std::to_string(batch) + ", frame " +
                                   std::to_string(f));
      }
    }
  }
}

TEST(ParallelFrames, BatchesSmallerThanThePool) {
  const ParallelCase c = parallel_case(2);
  std::vector<std::vector<Detection>> reference(c.frames.size());
  FrameProcessor one(c.radar, c.opt);
  for (std::size_t f = 0; f < c.frames.size(); ++f) one.process(c.frames[f], reference[f]);
  ParallelFrameProcessor proc(c.radar, c.opt, 3);
  std::vector<std::vector<Detection>> out(5);
  proc.process(std::span<const FrameCube>(), out);
  EXPECT_TRUE(out.empty());
  for (std::size_t n : {1u, 2u}) {
    proc.process(std::span<const FrameCube>(c.frames).first(n), out);
    ASSERT_EQ(out.size(), n);
    for (std::size_t f = 0; f < n; ++f) expect_same_detections(out[f], reference[f], "batch of " + std::to_string(n));
  }
}

// Frames 3 and 4 of the batch have the wrong shape (loops 31 and 30 instead of 32). Whatever the
// thread count and the timing, the error rethrown is frame 3's (the lowest failing index), every
// frame before it has been processed, and the pool processes the next batch normally. (With the
// fixed split frames w, w + 2, ... the 2-thread pool rethrew worker 0's error: frame 4's.)
TEST(ParallelFrames, LowestFailingFrameIsRethrown) {
  const ParallelCase c = parallel_case(7);
  std::vector<std::vector<Detection>> reference(c.frames.size());
  FrameProcessor one(c.radar, c.opt);
  for (std::size_t f = 0; f < c.frames.size(); ++f) one.process(c.frames[f], reference[f]);
  std::vector<FrameCube> bad = c.frames;
  for (std::size_t f : {3u, 4u}) {
    CubeShape s = bad[f].shape();
    s.loops -= f - 2;  // frame 3: 31 loops, frame 4: 30
    bad[f].reshape(s);
  }
  for (std::size_t threads : {1u, 2u, 3u}) {
    ParallelFrameProcessor proc(c.radar, c.opt, threads);
    std::vector<std::vector<Detection>> out;
    for (int rep = 0; rep < 5; ++rep) {  // the timing differs from run to run; the error may not
      try {
        proc.process(bad, out);
        ADD_FAILURE() << threads << " threads: no exception";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("loops 31"), std::string::npos) << threads << " threads: " << e.what();
      }
      ASSERT_EQ(out.size(), bad.size());
      for (std::size_t f = 0; f < 3; ++f)
        expect_same_detections(out[f], reference[f], std::to_string(threads) + " threads, frame before the failure");
    }
    proc.process(c.frames, out);
    for (std::size_t f = 0; f < c.frames.size(); ++f)
      expect_same_detections(out[f], reference[f], std::to_string(threads) + " threads, batch after the failure");
  }
}

// One NaN or infinite sample spreads through both FFTs to the whole map, where no CFAR comparison
// holds: without the check the frame reported zero detections and no error. Each value in one
// sample of an otherwise good frame (two strong targets) is refused; the good frame still passes.
TEST(NonFiniteSamples, AreRefusedNotReportedAsAnEmptyFrame) {
  const ParallelCase c = parallel_case(1);
  FrameProcessor proc(c.radar, c.opt);
  std::vector<Detection> dets;
  proc.process(c.frames[0], dets);
  ASSERT_FALSE(dets.empty());
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                          -std::numeric_limits<float>::infinity()}) {
    FrameCube frame = c.frames[0];
    frame.data()[frame.size() / 3] = cf32(bad, 0.0f);
    try {
      proc.process(frame, dets);
      ADD_FAILURE() << bad << ": no exception, " << dets.size() << " detections";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("NaN or infinite"), std::string::npos) << e.what();
    }
  }
  proc.process(c.frames[0], dets);  // the processor is still usable
  EXPECT_FALSE(dets.empty());
}

// The real capture: one frame, 128 loops x 8 virtual channels (2 TX x 4 RX) x 128 samples, stored
// as (loops, virtual, samples) complex128 holding unsigned 16-bit words. Its radar configuration
// was not published; a plausible AWR1843 2-TX configuration gives the shape (the claim tested is
// about bins, not metres): the strongest peak is the static reflector at zero Doppler (clutter
// removal off), and a moving object shows as a detection well off zero Doppler.
TEST(RealCapture, StaticReflectorAndMovingObjectDetected) {
  const std::filesystem::path path = test::shared_data("openradar/doppler_example_1.npy");
  DRN_SKIP_IF_ABSENT(path);
  const RadarConfig radar = test::small_radar(128, 128, {0, 2});
  CaptureOptions copt;
  copt.reinterpret_unsigned = true;
  auto reader = open_capture(path, radar, copt);
  ASSERT_EQ(reader->frame_count(), 1u);
  FrameCube frame;
  reader->read_frame(0, frame);
  ProcessingOptions opt;
  opt.rigor = FftPlanRigor::kEstimate;
  opt.clutter_removal = 0;
  opt.cfar.pfa = 1e-6;
  FrameProcessor proc(radar, opt);
  std::vector<Detection> dets;
  proc.process(frame, dets);
  ASSERT_FALSE(dets.empty());
  for (std::size_t i = 0; i < std::min<std::size_t>(dets.size(), 8); ++i)
    std::printf("real capture detection %zu: range bin %u doppler bin %d snr %.1f dB az %.1f deg\n", i, dets[i].range_bin,
                dets[i].doppler_bin, dets[i].snr_db, dets[i].azimuth_rad * 180 / kPi);
  // the strongest detection is the global maximum of the map (peak grouping keeps it) and static
  const RangeDopplerPower& map = proc.power_map();
  const auto max_it = std::max_element(map.power.begin(), map.power.end());
  const std::size_t max_cell = static_cast<std::size_t>(max_it - map.power.begin());
  EXPECT_EQ(dets.front().range_bin, max_cell / map.doppler_bins);
  EXPECT_EQ(dets.front().doppler_bin, 0);
  // a moving object: a detection at least 3 Doppler bins from zero, well above the CFAR threshold
  bool moving = false;
  for (const auto& d : dets) moving |= std::abs(d.doppler_bin) >= 3 && d.snr_db > 15.0;
  EXPECT_TRUE(moving);
}

}  // namespace
}  // namespace drn

namespace drn {
namespace {

// False alarms through the whole chain: noise-only synthesized frames of the default radar
// (256 x 128 map, 12 virtual channels) through the FFTs, integration and CFAR. Unlike the iid
// maps of test_cfar, neighbouring cells here are correlated by the Hann windows (the training
// cells are not independent), so this measures how far the iid-cell threshold still holds.
// 32 frames = 1.05e6 cells; at Pfa = 1e-4 about 105 alarms (Poisson sd ~10), band [Pfa/2, 2 Pfa].
TEST(ChainFalseAlarms, NoiseOnlyFramesMatchPfaWithinFactorTwo) {
  const RadarConfig radar = load_radar(std::string(DRN_SOURCE_DIR) + "/configs/awr1843_drone.cfg");
  ChirpTrainSynthesizer synth(radar);
  Scene empty;
  empty.source = "noise only";
  for (CfarKind kind : {CfarKind::kCellAveraging, CfarKind::kGreatestOf, CfarKind::kSmallestOf, CfarKind::kOrderStatistic}) {
    ProcessingOptions opt;
    opt.rigor = FftPlanRigor::kEstimate;
    opt.cfar.kind = kind;
    opt.cfar.pfa = 1e-4;
    FrameProcessor proc(radar, opt);
    FrameCube frame;
    std::vector<Detection> dets;
    std::size_t alarms = 0, cells = 0;
    for (std::size_t f = 0; f < 32; ++f) {
      synth.synthesize_frame(empty, f, 31, frame);
      proc.process(frame, dets);
      alarms += proc.cfar_hits().size();
      cells += proc.power_map().power.size();
    }
    const double rate = static_cast<double>(alarms) / cells;
    std::printf("chain CFAR %s: %zu false alarms in %zu cells, rate %.3g (requested 1e-4)\n", to_string(kind).c_str(),
                alarms, cells, rate);
    EXPECT_GE(rate, 0.5e-4) << to_string(kind);
    EXPECT_LE(rate, 2e-4) << to_string(kind);
  }
}

}  // namespace
}  // namespace drn
