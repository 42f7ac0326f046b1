// The per-step path allocates nothing: filter predict/update (EKF and UKF) and Tracker add/step with
// own and late measurements (the re-filter path), single-model and IMM, once the track exists and the buffers are warm.
// Counted by replacing the global operator new in this test binary only
// (tests/support/counting_allocator.hpp).
#include <vector>

#include <gtest/gtest.h>

#include "../support/counting_allocator.hpp"
#include "drn/tracking/tracker.hpp"
#include "tracking_test_support.hpp"

namespace drn::tracking {
namespace {

using CountAllocations = ::drn::test::AllocationCounter;

TEST(NoAllocation, FilterUpdates) {
  test::Gaussian g(81);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  for (FilterKind kind : {FilterKind::kEkf, FilterKind::kUkf}) {
    auto f = make_filter(kind, std::make_unique<NearlyConstantVelocityModel>(0.1));
    StateVector x;
    x << 10, 20, 15, 1, 0, 0;
    ASSERT_TRUE(f->initialize(x, 4.0 * StateMatrix::Identity(), 0.0));
    std::vector<RadarMeasurement> zs;
    for (int k = 1; k <= 50; ++k)
      zs.push_back(test::measure(x, test::fixed_sensor(60, 0, 50), 0, 0.5 * k, kAllComponentBits, sig, g));
    long n = 0;
    {
      CountAllocations c;
      for (const RadarMeasurement& z : zs) f->update(z);
      n = c.operator_new_calls();
    }
    EXPECT_EQ(n, 0) << f->name();
    EXPECT_EQ(f->health().updates_applied, 50u);
  }
}

// imm: the two-mode IMM (its checkpoints hold both modes and the probabilities; fixed-size).
void tracker_steps_with_late_measurements(bool imm) {
  test::Gaussian g(82);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  const NearlyConstantVelocityModel model(0.1);
  StateVector truth;
  truth << 0, 0, 20, 1.5, 0.5, 0;
  TrackerConfig cfg;
  cfg.motion_noise = 0.1;
  cfg.imm = imm;
  Tracker tr(cfg);
  const std::vector<SensorState> radars = {test::fixed_sensor(70, 0, 55), test::fixed_sensor(-35, 60, 40),
                                           test::fixed_sensor(-35, -60, 65)};
  std::vector<RadarMeasurement> late;  // radar 1 and 2 arrive 2 slots late
  auto slot = [&](int k) {
    const double t = 0.5 * k;
    tr.add(test::measure(truth, radars[0], 0, t, kRangeBit | kBearingBits, sig, g));
    late.push_back(test::measure(truth, radars[1], 1, t, kRangeBit | kRadialVelocityBit, sig, g));
    late.push_back(test::measure(truth, radars[2], 2, t, kRangeBit | kRadialVelocityBit, sig, g));
    if (late.size() >= 6) {
      tr.add(late[0]);
      tr.add(late[1]);
      late.erase(late.begin(), late.begin() + 2);
    }
    tr.step(t);
    truth = test::propagate_truth(model, truth, 0.5, g);
  };
  late.reserve(16);
  for (int k = 0; k < 40; ++k) slot(k);  // warm up: track confirmed, history buffers at steady size
  ASSERT_EQ(tr.estimate().status, TrackStatus::kConfirmed);
  const auto refilters_before = tr.counters().refilters;
  long n = 0;
  {
    CountAllocations c;
    for (int k = 40; k < 80; ++k) slot(k);
    n = c.operator_new_calls();
  }
  EXPECT_EQ(n, 0) << (imm ? "IMM" : "single model");
  EXPECT_GE(tr.counters().refilters - refilters_before, 39u);
  EXPECT_EQ(tr.estimate().status, TrackStatus::kConfirmed);
}

TEST(NoAllocation, TrackerStepsWithLateMeasurements) { tracker_steps_with_late_measurements(false); }
TEST(NoAllocation, ImmTrackerStepsWithLateMeasurements) { tracker_steps_with_late_measurements(true); }

}  // namespace
}  // namespace drn::tracking
