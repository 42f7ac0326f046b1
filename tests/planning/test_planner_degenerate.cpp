// Degenerate inputs: each has a defined outcome, finite numbers, and the status that names it.
#include <cmath>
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

TEST(PlannerDegenerate, TargetInsideABuildingHoldsPosition) {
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
  PlanResult r = planner.plan(pr);
  expect_finite(r);
  EXPECT_EQ(r.status, PlanStatus::kNoInformationGain);
  EXPECT_EQ(r.position_m, pr.self.state.position_m);
  EXPECT_EQ(r.velocity_mps, Eigen::Vector3d::Zero());

  // Moving at 3 m/s with a_max dt = 2 m/s, holding is impossible: the least motion that is feasible,
  // braking at a_max (1 m/s left, 1 m of displacement) or less.
  pr.self.state.velocity_mps = Eigen::Vector3d(0, 3, 0);
  r = planner.plan(pr);
  expect_finite(r);
  EXPECT_EQ(r.status, PlanStatus::kNoInformationGain);
  EXPECT_EQ(planner.constraint_violation(pr, r.position_m).hard_m, 0.0);
  EXPECT_LE((r.position_m - pr.self.state.position_m).norm(), 1.0 + 1e-6);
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

}  // namespace
