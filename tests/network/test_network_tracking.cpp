// Trackers over the network: measurements relayed over several hops and applied at their own time
// beat the same measurements applied as current (paired Monte Carlo); a failed UAV and 30 % packet
// loss do not break the other UAVs' tracks.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "../tracking/tracking_test_support.hpp"
#include "drn/network/in_process_network.hpp"
#include "drn/tracking/tracker.hpp"

namespace drn {
namespace {

using tracking::ComponentMask;
using tracking::StateVector;
using tracking::Tracker;
using tracking::TrackerConfig;
using tracking::TrackStatus;

constexpr double kDt = 0.5;  // slot (s)

struct RunResult {
  std::vector<double> rmse_position_m;  // per surviving UAV, over the evaluated slots
  bool all_confirmed = true;            // every surviving UAV confirmed at every evaluated slot
  std::uint64_t delayed_applied = 0;
};

struct Scenario {
  std::vector<Eigen::Vector3d> uavs;
  ComponentMask mask = tracking::kRangeBit | tracking::kRadialVelocityBit;
  tracking::test::Sigmas sigmas{1.0, 0.02, 0.1};
  double q = 0.1;  // target acceleration PSD (m^2/s^3)
  StateVector start;
  int slots = 80;
  int evaluate_from = 20;
  network::NetworkConfig net;
  TrackerConfig tracker;
};

// Slot loop: network slot, receive, measure, publish, track. Every UAV runs its own tracker on its own
// radar's frames and whatever reaches it.
RunResult run(const Scenario& sc, std::uint64_t seed) {
  tracking::test::Gaussian g(seed);
  const tracking::NearlyConstantVelocityModel model(sc.q);
  network::NetworkConfig nc = sc.net;
  nc.node_count = static_cast<int>(sc.uavs.size());
  nc.seed = seed;
  network::InProcessNetwork net(nc);
  std::vector<Tracker> trackers(sc.uavs.size(), Tracker(sc.tracker));
  std::vector<double> e2(sc.uavs.size(), 0.0);
  RunResult result;
  StateVector truth = sc.start;
  for (int k = 0; k < sc.slots; ++k) {
    const double t = k * kDt;
    if (k > 0) truth = tracking::test::propagate_truth(model, truth, kDt, g);
    net.begin_slot(k, t, sc.uavs);
    for (std::size_t i = 0; i < sc.uavs.size(); ++i) {
      if (!net.alive(static_cast<int>(i))) continue;
      for (const network::RadarMessage& m : net.receive(static_cast<int>(i))) trackers[i].add(m.measurements());
      tracking::SensorState pose;
      pose.position_m = sc.uavs[i];
      const tracking::RadarMeasurement z = tracking::test::measure(truth, pose, static_cast<int>(i), t, sc.mask, sc.sigmas, g);
      trackers[i].add(z);
      network::RadarMessage msg;
      msg.measurement_time_s = t;
      msg.origin_pose = pose;
      msg.add(z);
      net.publish(static_cast<int>(i), msg);
      const tracking::TrackEstimate& e = trackers[i].step(t);
      if (k >= sc.evaluate_from) {
        if (e.status != TrackStatus::kConfirmed) result.all_confirmed = false;
        e2[i] += (e.x.head<3>() - truth.head<3>()).squaredNorm();
      }
    }
  }
  for (std::size_t i = 0; i < sc.uavs.size(); ++i) {
    if (!net.alive(static_cast<int>(i))) continue;
    result.rmse_position_m.push_back(std::sqrt(e2[i] / (sc.slots - sc.evaluate_from)));
    result.delayed_applied += trackers[i].counters().delayed_applied;
  }
  return result;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

TEST(NetworkTracking, DelayedMeasurementsAtTheirOwnTimeBeatApplyingThemAsCurrent) {
  // Zigzag chain 0-1-2-3 (consecutive UAVs 86 m apart, the others beyond the 100 m radio range), hop
  // limit 3: UAV j's frames reach UAV i |i - j| slots late. Range + Doppler, so no UAV can track alone.
  Scenario sc;
  sc.uavs = {{0, 0, 50}, {70, 50, 60}, {140, 0, 45}, {210, 50, 55}};
  sc.start << 100.0, 60.0, 15.0, 3.0, -1.0, 0.0;
  sc.net.hop_limit = 3;
  sc.tracker.motion_noise = sc.q;
  sc.tracker.init_window_s = 2.0;  // combines frames up to 3 slots apart for the first fix
  // Paired comparison over seeded runs: the same truth, noise and packet fates for both policies.
  constexpr int kRuns = 30;
  std::vector<double> diff;
  double sum_refilter = 0.0, sum_current = 0.0;
  for (int r = 0; r < kRuns; ++r) {
    Scenario a = sc, b = sc;
    a.tracker.delay_policy = tracking::DelayPolicy::kRefilter;
    b.tracker.delay_policy = tracking::DelayPolicy::kApplyAsCurrent;
    const RunResult ra = run(a, 100 + r), rb = run(b, 100 + r);
    ASSERT_GT(ra.delayed_applied, 0u);
    const double ma = mean(ra.rmse_position_m), mb = mean(rb.rmse_position_m);
    sum_refilter += ma;
    sum_current += mb;
    diff.push_back(mb - ma);
  }
  const double d = mean(diff);
  double var = 0.0;
  for (double x : diff) var += (x - d) * (x - d);
  const double se = std::sqrt(var / (kRuns - 1) / kRuns);
  std::printf("[ delayed ] mean position RMSE: at own time %.3f m, as current %.3f m; paired difference %.3f +- %.3f m\n",
              sum_refilter / kRuns, sum_current / kRuns, d, se);
  // One-sided paired t-test at 0.1 %: t > 3.4 for 29 degrees of freedom.
  EXPECT_GT(d / se, 3.4);
}

TEST(NetworkTracking, FailedUavAndLossyLinksDoNotBreakTheOthersTracks) {
  // Five UAVs on a 40 m circle (all within radio range), hop limit 2, range + Doppler only: each UAV
  // needs its neighbours' frames to localise the target. UAV 2 fails at 10 s; every link drops 30 % of
  // the copies. Reference: the same runs without faults.
  Scenario sc;
  for (int i = 0; i < 5; ++i)
    sc.uavs.emplace_back(40.0 * std::cos(2 * std::numbers::pi * i / 5), 40.0 * std::sin(2 * std::numbers::pi * i / 5), 50.0 + 5.0 * i);
  sc.start << 5.0, -5.0, 15.0, 1.5, 0.5, 0.0;
  sc.net.hop_limit = 2;
  sc.tracker.motion_noise = sc.q;
  sc.tracker.init_window_s = 2.0;
  Scenario faulty = sc;
  faulty.net.packet_loss_probability = 0.3;
  faulty.net.failures = {{2, 10.0}};
  constexpr int kRuns = 10;
  double rmse_ok = 0.0, rmse_faulty = 0.0;
  for (int r = 0; r < kRuns; ++r) {
    const RunResult ok = run(sc, 200 + r), bad = run(faulty, 200 + r);
    EXPECT_TRUE(ok.all_confirmed);
    EXPECT_TRUE(bad.all_confirmed) << "run " << r;
    EXPECT_EQ(bad.rmse_position_m.size(), 4u);  // the failed UAV is not evaluated
    rmse_ok += mean(ok.rmse_position_m) / kRuns;
    rmse_faulty += mean(bad.rmse_position_m) / kRuns;
  }
  std::printf("[ faults ] mean position RMSE without faults %.3f m, with a failed UAV and 30 %% loss %.3f m\n", rmse_ok,
              rmse_faulty);
  // Information left: ~70 % of the others' frames and 4 of 5 radars, so the error should grow by about
  // 1 / sqrt(0.7 * 0.8) = 1.34 at worst (relays recover part of the loss); 1.6 leaves room for the
  // Monte Carlo scatter of 10 runs. A broken track would be many times worse.
  EXPECT_LT(rmse_faulty, 1.6 * rmse_ok);
}

}  // namespace
}  // namespace drn
