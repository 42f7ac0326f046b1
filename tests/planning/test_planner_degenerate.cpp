// Degenerate inputs: each has a defined outcome, finite numbers, and the status that names it.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drn/data/errors.hpp"
#include "drn/planning/waypoint_planner.hpp"

namespace {

using namespace drn::planning;
namespace trk = drn::tracking;

PlannerConfig base_config() {
  PlannerConfig c;
  c.slot_s = 1.0;
  c.max_speed_mps = 5.0;
  c.max_acceleration_mps2 = 2.0;
  c.min_altitude_m = 10.0;
  c.max_altitude_m = 100.0;
  c.min_separation_m = 5.0;
  c.target_safety_distance_m = 50.0;
  return c;
}

TargetPrediction target_at(const Eigen::Vector3d& p, double prior_variance = 1e12) {
  TargetPrediction t;
  t.state.head<3>() = p;
  t.covariance = StateMatrix::Identity() * prior_variance;
  t.rcs_m2 = 0.1;
  return t;
}

void expect_finite(const PlanResult& r) {
  EXPECT_TRUE(r.position_m.allFinite());
  EXPECT_TRUE(r.velocity_mps.allFinite());
  EXPECT_TRUE(std::isfinite(r.criterion_value));
  EXPECT_TRUE(std::isfinite(r.hold_criterion_value));
  EXPECT_TRUE(std::isfinite(r.constraint_violation_m));
}

TEST(PlannerDegenerate, CollinearRangeSensorsLeaveTheLine) {
  // Target and every radar on the x axis: range information of rank 1 (singular without a prior).
  const ConstantNoiseModel noise({1.0, 0.1, 0.1, 0.1});
  const WaypointPlanner planner(base_config(), noise, nullptr);
  std::vector<PlannedRadar> others(2);
  others[0].geometry.state.position_m = Eigen::Vector3d(60, 0, 50);
  others[1].geometry.state.position_m = Eigen::Vector3d(120, 0, 50);
  for (auto& o : others) o.geometry.components = trk::kRangeBit;
  PlanningProblem pr;
  pr.self.state.position_m = Eigen::Vector3d(-60, 0, 50);
  pr.self.components = trk::kRangeBit;
  pr.others = others;
  pr.target = target_at(Eigen::Vector3d(0, 0, 50));  // prior 1e-12 /m^2: practically none
  const PlanResult r = planner.plan(pr);
  expect_finite(r);
  EXPECT_EQ(r.status, PlanStatus::kOptimised);
  EXPECT_GT(r.criterion_value, r.hold_criterion_value + 1.0) << "leaving the line must add information";
  EXPECT_GT(std::hypot(r.position_m.y(), r.position_m.z() - 50.0), 1.0);
}

TEST(PlannerDegenerate, TargetInsideABuildingClosesInWithoutInformation) {
  AxisAlignedBox b;
  b.min_m = Eigen::Vector3d(-10, -10, 0);
  b.max_m = Eigen::Vector3d(10, 10, 40);
  const BoxWorld world({b}, 1.0);
  const ArticleNoiseModel noise;
  const WaypointPlanner planner(base_config(), noise, &world);
  PlanningProblem pr;
  pr.self.state.position_m = Eigen::Vector3d(70, 10, 50);
  pr.self.components = trk::kAllComponentBits;
  pr.target = target_at(Eigen::Vector3d(0, 0, 20), 25.0);  // inside: nobody sees it
  // The blind plateau (header, step 5): no candidate informs, so the ground range decides; from rest
  // the whole reach a_max dt^2 = 2 m towards the target (tests/planning/test_planner_blind_plateau.cpp
  // has the flights).
  auto ground_range = [&](const Eigen::Vector3d& p) { return (p - pr.target.state.head<3>()).head<2>().norm(); };
  PlanResult r = planner.plan(pr);
  expect_finite(r);
  EXPECT_EQ(r.status, PlanStatus::kNoInformationGain);
  EXPECT_EQ(r.own_information_candidates, 0);
  EXPECT_EQ(planner.constraint_violation(pr, r.position_m).hard_m, 0.0);
  // The best direction is no candidate direction here; the pattern search ends within its last step
  // (refine_min_step_m = 0.01 m) of the optimum, where the ground range is stationary along the
  // reach's sphere, so its shortfall is second order: 0.01 m is a loose bound.
  EXPECT_NEAR(ground_range(pr.self.state.position_m) - ground_range(r.position_m), 2.0, 0.01);

  // Moving at 3 m/s across the line of sight with a_max dt = 2 m/s: still feasible, still closing in.
  pr.self.state.velocity_mps = Eigen::Vector3d(0, 3, 0);
  r = planner.plan(pr);
  expect_finite(r);
  EXPECT_EQ(r.status, PlanStatus::kNoInformationGain);
  EXPECT_EQ(planner.constraint_violation(pr, r.position_m).hard_m, 0.0);
  EXPECT_LT(ground_range(r.position_m), ground_range(pr.self.state.position_m));
}

TEST(PlannerDegenerate, NoFeasibleCandidateGivesLeastViolationMove) {
  // Predicted target 10 m away, safety 50 m, 1 m of motion per slot: no way out this slot.
  PlannerConfig c = base_config();
  c.max_speed_mps = 1.0;
  const ArticleNoiseModel noise;
  const WaypointPlanner planner(c, noise, nullptr);
  PlanningProblem pr;
  pr.self.state.position_m = Eigen::Vector3d(10, 0, 50);
  pr.self.components = trk::kRangeBit;
  pr.target = target_at(Eigen::Vector3d(0, 0, 50), 4.0);
  const PlanResult r = planner.plan(pr);
  expect_finite(r);
  EXPECT_EQ(r.status, PlanStatus::kInfeasible);
  EXPECT_GT(r.constraint_violation_m, 0.0);
  // The least violation is the furthest retreat the 1 m reach allows: 11 m from the target.
  EXPECT_NEAR((r.position_m - pr.target.state.head<3>()).norm(), 11.0, 0.05);
  EXPECT_LE((r.position_m - pr.self.state.position_m).norm(), 1.0);
}

TEST(PlannerDegenerate, UavFasterThanItsLimitsBrakesAsHardAsItCan) {
  const ArticleNoiseModel noise;
  const WaypointPlanner planner(base_config(), noise, nullptr);
  PlanningProblem pr;
  pr.self.state.position_m = Eigen::Vector3d(100, 0, 50);
  pr.self.state.velocity_mps = Eigen::Vector3d(20, 0, 0);  // > v_max + a_max dt = 7 m/s
  pr.self.components = trk::kRangeBit;
  pr.target = target_at(Eigen::Vector3d(0, 0, 50), 4.0);
  const PlanResult r = planner.plan(pr);
  expect_finite(r);
  EXPECT_EQ(r.status, PlanStatus::kInfeasible);
  EXPECT_NEAR(r.velocity_mps.norm(), 18.0, 1e-6);  // 20 - a_max dt
}

TEST(PlannerDegenerate, InvalidTargetHoldsAndInvalidOwnPoseThrows) {
  const ArticleNoiseModel noise;
  const WaypointPlanner planner(base_config(), noise, nullptr);
  PlanningProblem pr;
  pr.self.state.position_m = Eigen::Vector3d(0, 0, 50);
  pr.self.components = trk::kRangeBit;
  pr.target.state = StateVector::Constant(std::nan(""));
  PlanResult r = planner.plan(pr);
  expect_finite(r);
  EXPECT_EQ(r.status, PlanStatus::kInvalidTarget);
  EXPECT_EQ(r.position_m, pr.self.state.position_m);

  // A NaN in the prediction covariance: no prior, still a finite plan.
  pr.target = target_at(Eigen::Vector3d(80, 0, 20), 4.0);
  pr.target.covariance(1, 2) = std::nan("");
  r = planner.plan(pr);
  expect_finite(r);
  EXPECT_EQ(r.status, PlanStatus::kOptimised);

  pr.self.state.position_m.x() = std::nan("");
  EXPECT_THROW(planner.plan(pr), drn::InputError);
}

TEST(PlannerDegenerate, DeterministicForTheSameInput) {
  const ArticleNoiseModel noise;
  const WaypointPlanner a(base_config(), noise, nullptr), b(base_config(), noise, nullptr);
  std::vector<PlannedRadar> others(1);
  others[0].geometry.state.position_m = Eigen::Vector3d(30, 40, 50);
  others[0].geometry.components = trk::kRangeBit;
  PlanningProblem pr;
  pr.self.state.position_m = Eigen::Vector3d(-20, 60, 45);
  pr.self.state.velocity_mps = Eigen::Vector3d(1, -1, 0);
  pr.self.components = trk::kRangeBit;
  pr.others = others;
  pr.target = target_at(Eigen::Vector3d(0, 0, 20), 9.0);
  const PlanResult r1 = a.plan(pr), r2 = a.plan(pr), r3 = b.plan(pr);
  EXPECT_EQ(r1.position_m, r2.position_m);
  EXPECT_EQ(r1.position_m, r3.position_m);
  EXPECT_EQ(r1.criterion_value, r3.criterion_value);
}

TEST(PlannerDegenerate, InvalidConfigurationNamesTheField) {
  const ArticleNoiseModel noise;
  auto message = [&](PlannerConfig c) {
    try {
      WaypointPlanner p(c, noise, nullptr);
    } catch (const drn::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  PlannerConfig c = base_config();
  c.slot_s = 0.0;
  EXPECT_NE(message(c).find("slot_s"), std::string::npos);
  c = base_config();
  c.max_altitude_m = 5.0;
  EXPECT_NE(message(c).find("max_altitude_m"), std::string::npos);
  c = base_config();
  c.step_fractions = {0.5, 1.5};
  EXPECT_NE(message(c).find("step_fractions"), std::string::npos);
  c = base_config();
  c.max_speed_mps = std::nan("");
  EXPECT_NE(message(c).find("max_speed_mps"), std::string::npos);
}

// --- Infeasible inputs: the fallback (least worst violation within the vehicle's limits) ----------

// w(l') of the header, written here from the definitions: the largest shortfall of the safety
// distance and of the separations d_sep + r_j from kReachableSet neighbours.
double worst_violation(const Eigen::Vector3d& p, const Eigen::Vector3d& target, double d_safe,
                       const std::vector<PlannedRadar>& others, double d_sep) {
  double w = std::max(0.0, d_safe - (p - target).norm());
  for (const auto& o : others) {
    w = std::max(w, d_sep + o.position_uncertainty_m - (p - o.geometry.state.position_m).norm());
  }
  return w;
}

TEST(PlannerFallback, NeverWorsensTheWorstViolationAndNeverNaN) {
  // 400 random infeasible starts: inside the safety distance of a target standing still, some inside
  // the separation of other UAVs (kReachableSet, r_j up to 3 m), moving at up to v_max in any
  // direction, mid-band (so braking stays in the band: |v_z| <= 5 m/s brakes in 6.25 m). The
  // fallback ranks the vehicle's limits first, then w; braking is one of its candidates, so
  // w(chosen) <= w(brake), and brake == hold when |v| <= a dt: then it never worsens w.
  // Tolerance 1e-9 m: the planner brakes by a dt (1 - 1e-12), 1e-12 m from the braking point here.
  PlannerConfig c = base_config();
  c.target_max_speed_mps = 0.0;
  const ArticleNoiseModel noise;
  const WaypointPlanner planner(c, noise, nullptr);
  std::mt19937_64 rng(7);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53); };
  auto direction = [&]() {
    for (;;) {
      const Eigen::Vector3d d(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
      if (d.norm() > 0.1 && d.norm() <= 1.0) return Eigen::Vector3d(d.normalized());
    }
  };
  int infeasible = 0, hold_cases = 0, improved = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::Vector3d target(0, 0, 50);
    PlanningProblem pr;
    pr.self.state.position_m = target + direction() * uniform(2.0, 49.0);
    pr.self.state.position_m.z() = std::clamp(pr.self.state.position_m.z(), 30.0, 70.0);
    Eigen::Vector3d v = direction() * uniform(0.0, c.max_speed_mps);
    v.z() = std::clamp(v.z(), -5.0, 5.0);
    pr.self.state.velocity_mps = v;
    pr.self.components = trk::kRangeBit;
    std::vector<PlannedRadar> others(trial % 3);
    for (auto& o : others) {
      o.geometry.state.position_m = pr.self.state.position_m + direction() * uniform(0.5, 8.0);
      o.geometry.components = trk::kRangeBit;
      o.position_uncertainty_m = uniform(0.0, 3.0);
    }
    pr.others = others;
    pr.target = target_at(target, 4.0);
    const PlanResult r = planner.plan(pr);
    expect_finite(r);
    const Eigen::Vector3d p0 = pr.self.state.position_m, p1 = r.position_m;
    const double dt = c.slot_s;
    EXPECT_LE((p1 - p0).norm(), c.max_speed_mps * dt + 1e-12) << trial;
    EXPECT_LE(((p1 - p0) / dt - v).norm(), c.max_acceleration_mps2 * dt + 1e-12) << trial;
    EXPECT_GE(p1.z(), c.min_altitude_m);
    EXPECT_LE(p1.z(), c.max_altitude_m);
    const double dv = c.max_acceleration_mps2 * dt;
    const Eigen::Vector3d brake = v.norm() <= dv ? p0 : Eigen::Vector3d(p0 + v * ((1.0 - dv / v.norm()) * dt));
    const double w_chosen = worst_violation(p1, target, c.target_safety_distance_m, others, c.min_separation_m);
    const double w_brake = worst_violation(brake, target, c.target_safety_distance_m, others, c.min_separation_m);
    const double w_now = worst_violation(p0, target, c.target_safety_distance_m, others, c.min_separation_m);
    if (r.status == PlanStatus::kInfeasible) {
      ++infeasible;
      EXPECT_GT(r.constraint_violation_m, 0.0);
      EXPECT_NEAR(r.worst_violation_m, w_chosen, 1e-9) << trial;
    } else {
      EXPECT_LE(w_chosen, 1e-9) << trial << ": feasible means no shortfall";
    }
    EXPECT_LE(w_chosen, w_brake + 1e-9) << trial;
    if (v.norm() <= dv) {
      ++hold_cases;
      EXPECT_LE(w_chosen, w_now + 1e-9) << trial << ": could stop, so must not worsen";
    }
    if (w_chosen < w_now - 1e-9) ++improved;
  }
  std::printf("fallback: %d of 400 infeasible, %d could hold, %d reduced the worst violation\n", infeasible, hold_cases,
              improved);
  EXPECT_GT(infeasible, 100) << "the trials must mostly be infeasible to test the fallback";
}

TEST(PlannerFallback, TwoUavsInsideTheSeparationMoveApartUntilFeasible) {
  // Two UAVs at rest 0.5 m apart (d_sep 5 m), planning at once with the shared plane: each can move
  // a dt^2 = 2 m, so the first slot cannot restore 5 m (0.5 + 4 < 5): fallback, moving apart; the
  // second slot can (and must).
  const ArticleNoiseModel noise;
  const WaypointPlanner planner(base_config(), noise, nullptr);
  std::vector<NetworkMember> uavs(2);
  uavs[0].geometry.state.position_m = Eigen::Vector3d(100, 0, 50);
  uavs[1].geometry.state.position_m = Eigen::Vector3d(100, 0.5, 50);
  for (auto& u : uavs) u.geometry.components = trk::kRangeBit;
  const TargetPrediction target = target_at(Eigen::Vector3d(0, 0, 20), 25.0);
  std::vector<PlanResult> out(2);
  std::vector<PlannedRadar> scratch;
  double distance = 0.5;
  for (int k = 0; k < 4; ++k) {
    plan_network(planner, uavs, {}, target, NetworkPlanMode::kSimultaneous, out, scratch);
    for (auto& r : out) expect_finite(r);
    const double next = (out[0].position_m - out[1].position_m).norm();
    if (k == 0) {
      EXPECT_EQ(out[0].status, PlanStatus::kInfeasible);
      EXPECT_EQ(out[1].status, PlanStatus::kInfeasible);
      EXPECT_NEAR(next, 4.5, 1e-6) << "each moves its full 2 m straight away";
    } else {
      EXPECT_NE(out[0].status, PlanStatus::kInfeasible) << k;
      EXPECT_NE(out[1].status, PlanStatus::kInfeasible) << k;
      EXPECT_GE(next, 5.0) << k;
    }
    if (k <= 1) {
      EXPECT_GE(next, distance) << k << ": moving apart while out of the separation";
    }
    distance = next;
    for (int i = 0; i < 2; ++i) {
      uavs[i].geometry.state.position_m = out[i].position_m;
      uavs[i].geometry.state.velocity_mps = out[i].velocity_mps;
    }
  }
}

TEST(PlannerRecursiveFeasibility, FullSpeedAtAWallBrakesInTime) {
  // 10 m/s straight at a building 20 m ahead (a = 4 m/s^2: 12.5 m to stop, so the start meets L1),
  // with the target behind it pulling the UAV on: the look-ahead must stop it short, every slot
  // feasible, no flown segment into the (2 m inflated) building.
  PlannerConfig c = base_config();
  c.slot_s = 0.5;
  c.max_speed_mps = 10.0;
  c.max_acceleration_mps2 = 4.0;
  AxisAlignedBox b;
  b.min_m = Eigen::Vector3d(22, -30, 0);
  b.max_m = Eigen::Vector3d(40, 30, 90);
  const BoxWorld world({b}, 2.0);
  const ArticleNoiseModel noise;
  const WaypointPlanner planner(c, noise, &world);
  PlanningProblem pr;
  pr.self.state.position_m = Eigen::Vector3d(0, 0, 50);
  pr.self.state.velocity_mps = Eigen::Vector3d(10, 0, 0);
  pr.self.components = trk::kRangeBit;
  pr.target = target_at(Eigen::Vector3d(110, 0, 50), 25.0);
  for (int k = 0; k < 30; ++k) {
    const PlanResult r = planner.plan(pr);
    expect_finite(r);
    EXPECT_NE(r.status, PlanStatus::kInfeasible) << k;
    EXPECT_LE(r.tier, 1) << k;
    EXPECT_LT(r.position_m.x(), 20.0) << k << ": inside the clearance";
    pr.self.state.position_m = r.position_m;
    pr.self.state.velocity_mps = r.velocity_mps;
  }
}

TEST(PlannerRecursiveFeasibility, HeadOnPairNeverClosesInsideTheSeparation) {
  // Two UAVs flying at each other at 10 m/s each, 40 m apart (braking paths 15 m apart), the target
  // far to the side: both modes keep d_sep at every slot, without the fallback.
  PlannerConfig c = base_config();
  c.slot_s = 0.5;
  c.max_speed_mps = 10.0;
  c.max_acceleration_mps2 = 4.0;
  const ArticleNoiseModel noise;
  const WaypointPlanner planner(c, noise, nullptr);
  for (NetworkPlanMode mode : {NetworkPlanMode::kSimultaneous, NetworkPlanMode::kSequential}) {
    std::vector<NetworkMember> uavs(2);
    uavs[0].geometry.state = {Eigen::Vector3d(-20, 0, 50), Eigen::Vector3d(10, 0, 0)};
    uavs[1].geometry.state = {Eigen::Vector3d(20, 0, 50), Eigen::Vector3d(-10, 0, 0)};
    for (auto& u : uavs) u.geometry.components = trk::kRangeBit;
    const TargetPrediction t = target_at(Eigen::Vector3d(0, 200, 50), 25.0);
    std::vector<PlanResult> out(2);
    std::vector<PlannedRadar> scratch;
    for (int k = 0; k < 30; ++k) {
      plan_network(planner, uavs, {}, t, mode, out, scratch);
      for (const auto& r : out) {
        expect_finite(r);
        EXPECT_NE(r.status, PlanStatus::kInfeasible) << to_string(mode) << " slot " << k;
      }
      EXPECT_GE((out[0].position_m - out[1].position_m).norm(), c.min_separation_m) << to_string(mode) << " slot " << k;
      for (int i = 0; i < 2; ++i) {
        uavs[i].geometry.state.position_m = out[i].position_m;
        uavs[i].geometry.state.velocity_mps = out[i].velocity_mps;
      }
    }
  }
}

}  // namespace
