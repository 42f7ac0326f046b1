// Tracker: initiation (range + bearing, range-only with three radars), confirmation, false alarms,
// loss after a long NLOS gap and re-initiation, delayed measurements applied at their own time
// (exactly equal to in-order filtering), invalid measurements rejected at the door.
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drn/tracking/tracker.hpp"
#include "tracking_test_support.hpp"

namespace drn::tracking {
namespace {

constexpr double kDt = 0.5;

std::vector<SensorState> four_radars() {
  return {test::fixed_sensor(70, 0, 55), test::fixed_sensor(-35, 60, 40), test::fixed_sensor(-35, -60, 65),
          test::fixed_sensor(5, 10, 90)};
}

// Truth of a target under the NCV model with q, sampled slot by slot.
std::vector<StateVector> truth_track(int steps, double q, std::uint64_t seed) {
  test::Gaussian g(seed);
  const NearlyConstantVelocityModel m(q);
  StateVector x;
  x << 0.0, 0.0, 20.0, 1.5, 0.5, 0.0;
  std::vector<StateVector> out = {x};
  for (int k = 1; k < steps; ++k) out.push_back(x = test::propagate_truth(m, x, kDt, g));
  return out;
}

TrackerConfig config_for(double q) {
  TrackerConfig c;
  c.motion_noise = q;
  return c;
}

TEST(Tracker, InitiatesFromRangeAndBearingAndConfirms) {
  const auto truth = truth_track(40, 0.05, 51);
  test::Gaussian g(52);
  Tracker tr(config_for(0.05));
  const test::Sigmas sig{1.0, 0.02, 0.05};
  for (int k = 0; k < 40; ++k) {
    tr.add(test::measure(truth[k], four_radars()[0], 0, k * kDt, kRangeBit | kBearingBits, sig, g));
    const TrackEstimate& e = tr.step(k * kDt);
    if (k == 0) {
      EXPECT_EQ(e.status, TrackStatus::kTentative);
    }
    if (k >= 2) {
      EXPECT_EQ(e.status, TrackStatus::kConfirmed) << k;  // confirm_hits = 3
    }
  }
  EXPECT_EQ(tr.counters().initiations, 1u);
  // Final error within the 99.9 % NEES gate of the filter's own covariance (independent draw).
  EXPECT_LT(test::nees(truth.back(), tr.estimate().x, tr.estimate().P), 22.46);
}

// TrackerConfig::init_max_range_m and the altitude band gate initiation fixes. One radar with range +
// bearing at (70, 0, 55) m sees a target ~78 m away at 20 m height (range sigma 1 m, bearing 0.02 rad:
// the fix's sigmas are ~1.6 m). A 50 m limit must refuse every fix, a 150 m limit accept it; a band of
// [40, 60] m puts the fix ~12 of its sigmas below the band (refused), [0, 40] m contains it (accepted).
TEST(Tracker, InitiationFixesBeyondRangeOrOutsideTheAltitudeBandAreRefused) {
  const auto truth = truth_track(10, 0.05, 71);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  auto run = [&](double max_range_m, double min_alt_m, double max_alt_m) {
    test::Gaussian g(72);
    TrackerConfig c = config_for(0.05);
    c.init_max_range_m = max_range_m;
    c.min_altitude_m = min_alt_m;
    c.max_altitude_m = max_alt_m;
    Tracker tr(c);
    for (int k = 0; k < 10; ++k) {
      tr.add(test::measure(truth[k], four_radars()[0], 0, k * kDt, kRangeBit | kBearingBits, sig, g));
      tr.step(k * kDt);
    }
    return tr.counters().initiations;
  };
  EXPECT_EQ(run(50.0, -1e300, 1e300), 0u);
  EXPECT_EQ(run(150.0, -1e300, 1e300), 1u);
  EXPECT_EQ(run(1e300, 40.0, 60.0), 0u);
  EXPECT_EQ(run(1e300, 0.0, 40.0), 1u);
}

TEST(Tracker, RangeOnlyNeedsThreeRadars) {
  const auto truth = truth_track(30, 0.05, 53);
  test::Gaussian g(54);
  const test::Sigmas sig{1.0, 0.0, 0.0};
  Tracker two(config_for(0.05)), three(config_for(0.05));
  const auto radars = four_radars();
  for (int k = 0; k < 30; ++k) {
    for (int s = 0; s < 3; ++s) {
      const RadarMeasurement z = test::measure(truth[k], radars[s], s, k * kDt, kRangeBit, sig, g);
      if (s < 2) two.add(z);
      three.add(z);
    }
    two.step(k * kDt);
    three.step(k * kDt);
  }
  EXPECT_EQ(two.estimate().status, TrackStatus::kNone);
  EXPECT_EQ(two.counters().initiations, 0u);
  EXPECT_EQ(three.estimate().status, TrackStatus::kConfirmed);
  EXPECT_LT(test::nees(truth.back(), three.estimate().x, three.estimate().P), 22.46);
}

TEST(Tracker, AzimuthOnlyRadarsInitiateWithTheHeightPrior) {
  const auto truth = truth_track(40, 0.05, 65);
  test::Gaussian g(66);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  Tracker tr(config_for(0.05));
  const auto radars = four_radars();
  for (int k = 0; k < 40; ++k) {
    for (int s = 0; s < 3; ++s) tr.add(test::measure(truth[k], radars[s], s, k * kDt, kAzimuthBit, sig, g));
    tr.step(k * kDt);
  }
  ASSERT_EQ(tr.estimate().status, TrackStatus::kConfirmed);
  // Horizontal error inside the 99.9 % gate of the filter's horizontal position covariance (2 dof).
  const Eigen::Vector2d e = tr.estimate().x.head<2>() - truth.back().head<2>();
  EXPECT_LT(e.dot(tr.estimate().P.topLeftCorner<2, 2>().inverse() * e), 13.82);
}

TEST(Tracker, FalseAlarmsAreRejectedByTheGate) {
  // Three radars with range + bearing; every frame holds the target and 3 false alarms uniform in a
  // 200 m x 200 m x 60 m box. The track must stay on the target and the clutter be counted.
  const int steps = 80;
  const auto truth = truth_track(steps, 0.05, 55);
  test::Gaussian g(56);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  Tracker tr(config_for(0.05));
  const auto radars = four_radars();
  double e2 = 0.0;
  int counted = 0;
  for (int k = 0; k < steps; ++k) {
    for (int s = 0; s < 3; ++s) {
      tr.add(test::measure(truth[k], radars[s], s, k * kDt, kRangeBit | kBearingBits, sig, g));
      for (int c = 0; c < 3; ++c) {
        StateVector clutter = StateVector::Zero();
        clutter.head<3>() << 200.0 * (g.uniform() - 0.5), 200.0 * (g.uniform() - 0.5), 60.0 * g.uniform();
        tr.add(test::measure(clutter, radars[s], s, k * kDt, kRangeBit | kBearingBits, sig, g));
      }
    }
    const TrackEstimate& e = tr.step(k * kDt);
    if (k >= 10) {
      EXPECT_EQ(e.status, TrackStatus::kConfirmed) << k;
      e2 += (e.x.head<3>() - truth[k].head<3>()).squaredNorm();
      ++counted;
    }
  }
  const double rmse = std::sqrt(e2 / counted);
  std::printf("[ clutter ] position RMSE %.3f m, false alarms counted %llu of %d clutter detections\n", rmse,
              static_cast<unsigned long long>(tr.counters().false_alarms), 9 * steps);
  // Without clutter the position RMSE of this geometry is ~0.6 m (three 1 m ranges, 0.02 rad at ~70 m);
  // 2 m allows a few wrong associations but not a track on clutter (clutter is tens of metres away).
  EXPECT_LT(rmse, 2.0);
  // Clutter after the track exists: 3 per frame, 3 frames per step; at most a handful were used.
  EXPECT_GE(tr.counters().false_alarms, static_cast<std::uint64_t>(0.95 * 9 * (steps - 1)));
  EXPECT_EQ(tr.counters().initiations, 1u);
}

TEST(Tracker, LostAfterLongNlosGapThenReinitiated) {
  const int steps = 120;
  const auto truth = truth_track(steps, 0.05, 57);
  test::Gaussian g(58);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  TrackerConfig cfg = config_for(0.05);
  cfg.lost_after_s = 10.0;
  Tracker tr(cfg);
  const auto radars = four_radars();
  bool was_lost = false;
  for (int k = 0; k < steps; ++k) {
    const bool nlos = k >= 20 && k < 60;  // 20 s without any measurement
    if (!nlos)
      for (int s = 0; s < 2; ++s) tr.add(test::measure(truth[k], radars[s], s, k * kDt, kRangeBit | kBearingBits, sig, g));
    const TrackEstimate& e = tr.step(k * kDt);
    if (k == 19) {
      EXPECT_EQ(e.status, TrackStatus::kConfirmed);
    }
    if (k == 35) {
      EXPECT_EQ(e.status, TrackStatus::kConfirmed);  // 7.5 s into the gap: still coasting
    }
    if (k == 59) {
      EXPECT_EQ(e.status, TrackStatus::kLost);
      was_lost = true;
    }
  }
  EXPECT_TRUE(was_lost);
  EXPECT_EQ(tr.counters().losses, 1u);
  EXPECT_EQ(tr.counters().initiations, 2u);
  EXPECT_EQ(tr.estimate().track_id, 2u);
  EXPECT_EQ(tr.estimate().status, TrackStatus::kConfirmed);
  EXPECT_LT(test::nees(truth.back(), tr.estimate().x, tr.estimate().P), 22.46);
}

TEST(Tracker, DelayedMeasurementsAtTheirOwnTimeEqualInOrderFiltering) {
  // Radar 0 (own, range + bearing) arrives at once; radars 1..3 (range + Doppler) arrive 1, 2 and 3
  // slots late, as over 1-3 hops. After the last arrivals the re-filtering tracker must hold exactly
  // the estimate of a tracker that got every measurement at its own slot: same operations in the
  // same order, so equal up to rounding (1e-9 relative).
  const int steps = 40;
  const auto truth = truth_track(steps, 0.1, 59);
  test::Gaussian g(60);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  const auto radars = four_radars();
  std::vector<std::vector<RadarMeasurement>> z(steps);
  for (int k = 0; k < steps; ++k)
    for (int s = 0; s < 4; ++s)
      z[k].push_back(test::measure(truth[k], radars[s], s, k * kDt, s == 0 ? (kRangeBit | kBearingBits) : (kRangeBit | kRadialVelocityBit), sig, g));
  // Also with the IMM: its checkpoints hold both modes' states and the mode probabilities.
  for (const bool imm : {false, true})
  for (FilterKind kind : {FilterKind::kEkf, FilterKind::kUkf}) {
    TrackerConfig cfg = config_for(0.1);
    cfg.filter = kind;
    cfg.imm = imm;
    if (imm) cfg.motion_noise = 0.01;  // straight mode; the manoeuvre mode has the default 0.2
    Tracker in_order(cfg), delayed(cfg);
    for (int k = 0; k < steps + 3; ++k) {
      for (int s = 0; s < 4; ++s) {
        if (k < steps) in_order.add(z[k][s]);
        const int src = k - s;  // radar s is s slots late
        if (src >= 0 && src < steps) delayed.add(z[src][s]);
      }
      in_order.step(k * kDt);
      delayed.step(k * kDt);
    }
    const TrackEstimate& a = in_order.estimate();
    const TrackEstimate& b = delayed.estimate();
    ASSERT_EQ(a.status, TrackStatus::kConfirmed);
    ASSERT_EQ(b.status, TrackStatus::kConfirmed);
    std::printf("[ delayed %s%s ] |x_delayed - x_in_order| = %.3g (|x| = %.3g), refilters %llu\n",
                kind == FilterKind::kEkf ? "EKF" : "UKF", imm ? " IMM" : "", (a.x - b.x).norm(), a.x.norm(),
                static_cast<unsigned long long>(delayed.counters().refilters));
    EXPECT_LT((a.x - b.x).norm(), 1e-9 * a.x.norm()) << (kind == FilterKind::kEkf ? "EKF" : "UKF");
    EXPECT_LT((a.P - b.P).norm(), 1e-9 * a.P.norm());
    for (int j = 0; j < in_order.filter().mode_count(); ++j)
      EXPECT_NEAR(delayed.filter().mode_probabilities()(j), in_order.filter().mode_probabilities()(j), 1e-9);
    EXPECT_GT(delayed.counters().refilters, 0u);
    EXPECT_EQ(delayed.counters().associated, in_order.counters().associated);
    EXPECT_GT(delayed.counters().delayed_applied, 0u);
    // The slot-0 measurements of radars 1..3 predate the track (initiated at slot 0): too old for both.
    EXPECT_EQ(delayed.counters().rejected_too_old, 3u);
  }
}

TEST(Tracker, MeasurementsOlderThanTheHistoryAreDroppedAndCounted) {
  const auto truth = truth_track(30, 0.05, 61);
  test::Gaussian g(62);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  TrackerConfig cfg = config_for(0.05);
  cfg.history_s = 2.0;
  Tracker tr(cfg);
  const auto radars = four_radars();
  for (int k = 0; k < 30; ++k) {
    tr.add(test::measure(truth[k], radars[0], 0, k * kDt, kRangeBit | kBearingBits, sig, g));
    tr.step(k * kDt);
  }
  const StateVector x = tr.estimate().x;
  tr.add(test::measure(truth[20], radars[1], 1, 20 * kDt, kRangeBit | kBearingBits, sig, g));  // 4.5 s old
  tr.step(29 * kDt);
  EXPECT_EQ(tr.counters().rejected_too_old, 1u);
  EXPECT_EQ(tr.estimate().x, x);
}

TEST(Tracker, InvalidMeasurementsAreRejectedAndCountedWithTheTrackUntouched) {
  const auto truth = truth_track(10, 0.05, 63);
  test::Gaussian g(64);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  Tracker tr(config_for(0.05));
  for (int k = 0; k < 10; ++k) {
    tr.add(test::measure(truth[k], four_radars()[0], 0, k * kDt, kRangeBit | kBearingBits, sig, g));
    tr.step(k * kDt);
  }
  const TrackEstimate before = tr.estimate();
  RadarMeasurement z = test::measure(truth[9], four_radars()[1], 1, 9 * kDt, kRangeBit | kBearingBits, sig, g);
  RadarMeasurement nan_value = z, inf_value = z, zero_var = z, neg_var = z;
  nan_value.value[0] = std::numeric_limits<double>::quiet_NaN();
  inf_value.value[2] = std::numeric_limits<double>::infinity();
  zero_var.variance[1] = 0.0;
  neg_var.variance[0] = -1.0;
  for (const RadarMeasurement& bad : {nan_value, inf_value, zero_var, neg_var}) tr.add(bad);
  tr.step(9 * kDt);
  EXPECT_EQ(tr.counters().rejected_invalid, 4u);
  EXPECT_EQ(tr.estimate().x, before.x);
  EXPECT_EQ(tr.estimate().P, before.P);
  EXPECT_EQ(tr.filter().health().rejected_invalid, 0u);  // never reached the filter
}

TEST(Tracker, ConfigCheckNamesTheBadField) {
  TrackerConfig c;
  EXPECT_EQ(c.check(), "");
  c.gate_probability = 1.5;
  EXPECT_NE(c.check().find("gate_probability = 1.5"), std::string::npos);
  EXPECT_THROW(Tracker{c}, std::invalid_argument);
}

TEST(Tracker, ConfigRefusesAVerticalNoiseWithTheRandomWalk) {
  TrackerConfig c;
  c.motion = MotionModelKind::kRandomWalk;
  c.vertical_motion_noise = 0.01;
  EXPECT_NE(c.check().find("vertical_motion_noise = 0.01"), std::string::npos);
  EXPECT_THROW(Tracker{c}, std::invalid_argument);
  c.motion = MotionModelKind::kNearlyConstantVelocity;
  EXPECT_EQ(c.check(), "");
}

TEST(Tracker, CuedTrackIsConfirmedAndFollowsTheTarget) {
  const auto truth = truth_track(30, 0.05, 61);
  test::Gaussian g(62);
  Tracker tr(config_for(0.05));
  StateMatrix P0 = StateMatrix::Zero();
  P0.diagonal() << 100.0, 100.0, 100.0, 1.0, 1.0, 1.0;
  ASSERT_TRUE(tr.start_from_cue(test::sample(truth[0], P0, g), P0, 0.0));
  EXPECT_EQ(tr.estimate().status, TrackStatus::kConfirmed);
  StateMatrix bad = P0;
  bad(0, 0) = -1.0;
  EXPECT_FALSE(tr.start_from_cue(truth[0], bad, 0.0));  // refused, track kept
  EXPECT_EQ(tr.counters().initiations, 1u);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  for (int k = 1; k < 30; ++k) {
    for (int s = 0; s < 3; ++s) tr.add(test::measure(truth[k], four_radars()[s], s, k * kDt, kRangeBit, sig, g));
    EXPECT_EQ(tr.step(k * kDt).status, TrackStatus::kConfirmed) << k;
  }
  EXPECT_LT(test::nees(truth.back(), tr.estimate().x, tr.estimate().P), 22.46);  // 99.9 % chi-square(6)
}

TEST(Tracker, TrackThatLeftItsCovarianceIsLostAfterMissedStepsAndReinitiated) {
  // The track is cued 60 m away from the target with a 1 m sigma: every detection fails the gate.
  // With drop_after_missed_steps = 3 the track is lost at the third step of misses and re-initiated
  // from the detections (range + bearing of one radar) at the next step.
  const auto truth = truth_track(12, 0.05, 71);
  test::Gaussian g(72);
  TrackerConfig c = config_for(0.05);
  ASSERT_EQ(c.drop_after_missed_steps, 3);
  Tracker tr(c);
  StateVector wrong = truth[0];
  wrong(0) += 60.0;
  ASSERT_TRUE(tr.start_from_cue(wrong, StateMatrix::Identity(), 0.0));
  const test::Sigmas sig{1.0, 0.02, 0.05};
  int lost_at = -1;
  for (int k = 1; k < 12; ++k) {
    tr.add(test::measure(truth[k], four_radars()[0], 0, k * kDt, kRangeBit | kBearingBits, sig, g));
    const TrackEstimate& e = tr.step(k * kDt);
    if (lost_at < 0 && e.status == TrackStatus::kLost) lost_at = k;
  }
  EXPECT_EQ(lost_at, 3);
  EXPECT_EQ(tr.counters().missed_step_drops, 1u);
  EXPECT_EQ(tr.counters().initiations, 2u);  // the cue, then the re-initiation
  EXPECT_NE(tr.estimate().status, TrackStatus::kLost);
  EXPECT_LT((tr.estimate().x.head<3>() - truth.back().head<3>()).norm(), 10.0);  // ~5 sigma of a 1 m / 1 deg fix at 70 m
  // With the rule disabled the wrong track is kept (the rule is what drops it).
  c.drop_after_missed_steps = 0;
  Tracker keep(c);
  ASSERT_TRUE(keep.start_from_cue(wrong, StateMatrix::Identity(), 0.0));
  for (int k = 1; k < 12; ++k) {
    keep.add(test::measure(truth[k], four_radars()[0], 0, k * kDt, kRangeBit | kBearingBits, sig, g));
    keep.step(k * kDt);
  }
  EXPECT_EQ(keep.counters().losses, 0u);
}

TEST(Tracker, AltitudeBandProjectsTheMirrorImageOntoTheBand) {
  // Estimate at 90 m with the band [0, 40]: after a step it sits on the 40 m edge, its other
  // components moved along the covariance (P a / a P a), the covariance unchanged.
  TrackerConfig c = config_for(0.05);
  c.min_altitude_m = 0.0;
  c.max_altitude_m = 40.0;
  Tracker tr(c);
  StateVector x;
  x << 10.0, 20.0, 90.0, 1.0, 0.0, 0.0;
  StateMatrix P = StateMatrix::Identity() * 4.0;
  P(0, 2) = P(2, 0) = 2.0;  // east correlated with up: east moves by 2/4 of the altitude change
  ASSERT_TRUE(tr.start_from_cue(x, P, 0.0));
  tr.step(0.0);
  EXPECT_NEAR(tr.estimate().x(2), 40.0, 1e-12);
  EXPECT_NEAR(tr.estimate().x(0), 10.0 - 0.5 * 50.0, 1e-12);
  EXPECT_NEAR(tr.estimate().x(1), 20.0, 1e-12);
  EXPECT_LT((tr.estimate().P - P).norm(), 1e-12);
  // Inside the band nothing changes.
  Tracker inside(c);
  x(2) = 20.0;
  ASSERT_TRUE(inside.start_from_cue(x, P, 0.0));
  inside.step(0.0);
  EXPECT_EQ(inside.estimate().x, x);
}

}  // namespace
}  // namespace drn::tracking

namespace drn::tracking {
namespace {

// Reported estimate: a confirmed track is reported as is; after it is lost, the lost track coasting by
// prediction is reported, also while a tentative track started by a false alarm is on trial and after
// that one is dropped; a new confirmed track replaces it. The coasting estimate is checked against the
// motion model's prediction of the estimate at the loss (F x, F P F' + Q), computed here.
TEST(Tracker, TentativeTrackIsNotReportedTheLostTrackCoastsUntilANewOneIsConfirmed) {
  const auto truth = truth_track(40, 0.05, 81);
  test::Gaussian g(82);
  TrackerConfig c = config_for(0.05);
  Tracker tr(c);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  const SensorState radar = four_radars()[0];
  // A false alarm 60 m east of the target: far outside every gate of the true track.
  StateVector ghost = truth[0];
  ghost(0) += 60.0;
  TrackEstimate at_loss;
  bool tentative_seen = false;
  int reconfirmed_at = -1;
  for (int k = 0; k < 40; ++k) {
    const bool false_alarm_only = k >= 6 && k <= 10;  // 3 missed steps (6..8): lost; 9, 10: a ghost track
    tr.add(test::measure(false_alarm_only ? ghost : truth[k], radar, 0, k * kDt, kRangeBit | kBearingBits, sig, g));
    const TrackEstimate& e = tr.step(k * kDt);
    const TrackEstimate r = tr.reported_estimate();
    if (k < 6) {
      if (k >= 2) {
        ASSERT_EQ(e.status, TrackStatus::kConfirmed) << k;
        EXPECT_EQ(r.status, TrackStatus::kConfirmed);
        EXPECT_EQ(r.x, e.x);
      }
    } else if (k == 8) {
      ASSERT_EQ(e.status, TrackStatus::kLost);  // third missed step
      at_loss = e;
      EXPECT_EQ(r.x, e.x);
    } else if (k > 8 && reconfirmed_at < 0) {
      if (e.status == TrackStatus::kConfirmed) {
        reconfirmed_at = k;
        EXPECT_EQ(r.status, TrackStatus::kConfirmed);
        EXPECT_EQ(r.x, e.x);
        EXPECT_LT((r.x.head<3>() - truth[k].head<3>()).norm(), 10.0);  // the true target, not the ghost
        continue;
      }
      tentative_seen = tentative_seen || e.status == TrackStatus::kTentative;
      // Not the tentative track (at the ghost, or the true target before it is confirmed) but the
      // lost track's prediction to this step.
      EXPECT_EQ(r.status, TrackStatus::kLost) << k;
      const NearlyConstantVelocityModel m(c.motion_noise);
      const double dt = k * kDt - at_loss.time_s;
      const StateMatrix F = m.transition(dt);
      const StateVector x = F * at_loss.x;
      const StateMatrix P = F * at_loss.P * F.transpose() + m.process_noise(dt);
      EXPECT_LT((r.x - x).norm(), 1e-9) << k;
      EXPECT_LT((r.P - P).norm(), 1e-9 * P.norm()) << k;
      EXPECT_GT((r.x.head<3>() - ghost.head<3>()).norm(), 40.0) << k;
    }
  }
  EXPECT_TRUE(tentative_seen);   // the ghost did start a tentative track (else the test shows nothing)
  EXPECT_GT(reconfirmed_at, 0);  // and the true target was re-acquired
  // A tracker that never had a confirmed track reports nothing while its first track is tentative.
  Tracker fresh(c);
  fresh.add(test::measure(truth[0], radar, 0, 0.0, kRangeBit | kBearingBits, sig, g));
  ASSERT_EQ(fresh.step(0.0).status, TrackStatus::kTentative);
  EXPECT_EQ(fresh.reported_estimate().status, TrackStatus::kNone);
}

// Four range-only radars, centimetre ranges: after the target turns abruptly (velocity +2 m/s north in
// one step, far outside the NCV model), the radar due west keeps its detections inside the gate (the
// north error is across its line of sight), the three radars north and south fail it. Since a step in which
// at least half of the frames miss the gate counts as missed, the track is lost within 3 steps of the turn (the rule
// "no frame associated" never fired: the one sensor kept it confirmed and wrong), and re-initiated by
// multilateration near the truth.
TEST(Tracker, TrackKeptAliveByOneGatingSensorIsLostWhenHalfTheFramesMissTheGate) {
  const double dt = 1.0;
  // Radar 0 due west of the path: its line of sight is along east, across the north error of the track.
  const std::vector<SensorState> radars = {test::fixed_sensor(-80, 0, 30), test::fixed_sensor(10, 80, 50),
                                           test::fixed_sensor(20, -70, 45), test::fixed_sensor(60, 60, 55)};
  StateVector x;
  x << 0.0, 0.0, 10.0, 1.5, 0.0, 0.0;
  std::vector<StateVector> truth;
  for (int k = 0; k < 30; ++k) {
    truth.push_back(x);
    if (k == 10) x(4) = 2.0;  // abrupt turn
    x.head<3>() += dt * x.tail<3>();
  }
  test::Gaussian g(91);
  TrackerConfig c = config_for(0.01);
  c.min_altitude_m = 0.0;
  c.max_altitude_m = 35.0;
  c.init_altitude_hint_m = 10.0;
  Tracker tr(c);
  StateMatrix P0 = StateMatrix::Zero();
  P0.diagonal() << 1.0, 1.0, 1.0, 0.1, 0.1, 0.1;
  ASSERT_TRUE(tr.start_from_cue(truth[0], P0, 0.0));
  const test::Sigmas sig{0.02, 0.02, 0.05};
  int lost_at = -1;
  for (int k = 1; k < 30; ++k) {
    for (int s = 0; s < 4; ++s) tr.add(test::measure(truth[k], radars[s], s, k * dt, kRangeBit, sig, g));
    const TrackEstimate& e = tr.step(k * dt);
    if (k <= 11) {
      EXPECT_EQ(e.status, TrackStatus::kConfirmed) << k;  // the turn is seen from step 11
    }
    if (lost_at < 0 && e.status == TrackStatus::kLost) lost_at = k;
  }
  EXPECT_GE(lost_at, 12);
  EXPECT_LE(lost_at, 14);
  EXPECT_EQ(tr.estimate().status, TrackStatus::kConfirmed);
  // 20 cm: ~10 sigma of a four-range fix with 2 cm ranges at these geometries (a loose bound).
  EXPECT_LT((tr.estimate().x.head<3>() - truth.back().head<3>()).norm(), 0.2);
}

// The initiation prior's velocity covariance is diag(sh^2, sh^2, sz^2): init_speed_sigma_mps
// horizontally, init_vertical_speed_sigma_mps vertically (an altitude-holding target climbs far slower
// than it flies). It is what a track initiated from one range + bearing detection starts with (the fix
// has no velocity, so the velocity block is the prior itself, uncorrelated with the position) and what
// a lost track's velocity reverts to. NaN keeps the isotropic prior. Exact: nothing updates the
// velocity between the fix (or the loss) and the step that reports it.
TEST(Tracker, InitiationAndLossUseTheVerticalVelocityPrior) {
  const auto truth = truth_track(12, 0.05, 111);
  test::Gaussian g(112);
  const test::Sigmas sig{1.0, 0.02, 0.05};
  const SensorState radar = four_radars()[0];
  TrackerConfig c = config_for(0.05);
  c.init_speed_sigma_mps = 5.0;
  c.init_vertical_speed_sigma_mps = 0.3;
  Eigen::Matrix3d expected = Eigen::Vector3d(25.0, 25.0, 0.09).asDiagonal();
  auto velocity_block_is = [](const TrackEstimate& e, const Eigen::Matrix3d& P_vv) {
    EXPECT_LT((e.P.bottomRightCorner<3, 3>() - P_vv).norm(), 1e-12 * P_vv.norm());
    EXPECT_EQ((e.P.topRightCorner<3, 3>().norm()), 0.0);
    EXPECT_EQ(e.x.tail<3>().norm(), 0.0);  // zero-mean prior
  };
  {
    Tracker tr(c);
    tr.add(test::measure(truth[0], radar, 0, 0.0, kRangeBit | kBearingBits, sig, g));
    const TrackEstimate& e = tr.step(0.0);
    ASSERT_EQ(e.status, TrackStatus::kTentative);
    velocity_block_is(e, expected);
  }
  {
    // Lost by missed steps (the cue 60 m off, as in TrackThatLeftItsCovariance... above): at the step
    // of the loss the estimate is the last position with the prior velocity.
    Tracker tr(c);
    StateVector wrong = truth[0];
    wrong(0) += 60.0;
    ASSERT_TRUE(tr.start_from_cue(wrong, StateMatrix::Identity(), 0.0));
    int lost_at = -1;
    for (int k = 1; k < 4 && lost_at < 0; ++k) {
      tr.add(test::measure(truth[k], radar, 0, k * kDt, kRangeBit | kBearingBits, sig, g));
      const TrackEstimate& e = tr.step(k * kDt);
      if (e.status == TrackStatus::kLost) {
        lost_at = k;
        velocity_block_is(e, expected);
      }
    }
    EXPECT_EQ(lost_at, 3);
  }
  {
    c.init_vertical_speed_sigma_mps = std::numeric_limits<double>::quiet_NaN();  // isotropic
    Tracker tr(c);
    tr.add(test::measure(truth[0], radar, 0, 0.0, kRangeBit | kBearingBits, sig, g));
    velocity_block_is(tr.step(0.0), 25.0 * Eigen::Matrix3d::Identity());
  }
  for (const double bad : {0.0, -0.3, std::numeric_limits<double>::infinity()}) {
    c.init_vertical_speed_sigma_mps = bad;
    EXPECT_NE(c.check().find("init_vertical_speed_sigma_mps"), std::string::npos) << bad;
    EXPECT_THROW(Tracker{c}, std::invalid_argument) << bad;
  }
}

// Range-only initiation with relayed (one step late) ranges: the newest frames of the sensors mix
// times (own at t, the others' at t - 1), which a target at 1.5 m/s with centimetre ranges makes
// inconsistent: with four ranges the fix's residual test refuses it at every step (the old newest-frame
// choice never initiated here). The tracker multilaterates the newest time at which three sensors have
// a frame, so it initiates at the second step, near the truth.
TEST(Tracker, MultilaterationUsesRangesOfOneTime) {
  // Radar 0 (own) east of the path, on its line: its range changes by ~1.4 m per step.
  const std::vector<SensorState> radars = {test::fixed_sensor(90, 0, 40), test::fixed_sensor(0, 80, 50),
                                           test::fixed_sensor(-60, -40, 55), test::fixed_sensor(10, -70, 60)};
  auto truth_at = [](double t) {
    StateVector x;
    x << 1.5 * t, 0.0, 10.0, 1.5, 0.0, 0.0;
    return x;
  };
  test::Gaussian g(101);
  TrackerConfig c = config_for(0.01);
  c.init_altitude_hint_m = 10.0;
  c.init_speed_sigma_mps = 1.5;
  Tracker tr(c);
  const test::Sigmas sig{0.02, 0.02, 0.05};
  int initiated_at = -1;
  for (int k = 0; k < 6 && initiated_at < 0; ++k) {
    const double t = k;
    tr.add(test::measure(truth_at(t), radars[0], 0, t, kRangeBit, sig, g));  // own, now
    if (k >= 1)                                                                // relayed, one step late
      for (int s = 1; s < 4; ++s) tr.add(test::measure(truth_at(t - 1), radars[s], s, t - 1, kRangeBit, sig, g));
    if (tr.step(t).status != TrackStatus::kNone) initiated_at = k;
  }
  EXPECT_EQ(initiated_at, 1);
  // The fix at t = 0 (centimetres) moved to t = 1 by the zero-mean velocity prior (1.5 m/s per axis)
  // and one own range: within the 1.5 m the target moved plus a margin.
  EXPECT_LT((tr.estimate().x.head<3>() - truth_at(1.0).head<3>()).norm(), 2.0);
}

}  // namespace
}  // namespace drn::tracking
