// The blind plateau: a UAV whose own radar sees the target from none of the waypoints it can reach
// (no line of sight, or beyond detection), so the information criterion is the same at every
// candidate. The planner must not hold still there (the least motion would keep it blind for good):
// it closes the ground range to the predicted target, every hard constraint still met (header of
// waypoint_planner.hpp, step 5). Found in signal mode (README, "NEES per sensing in signal mode"):
// a UAV that stopped behind a block lost its track once the neighbours flew out of radio range.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "drn/planning/waypoint_planner.hpp"

namespace {

using namespace drn::planning;
namespace trk = drn::tracking;

// The simulation's UAV limits (scenarios/default.json): reach from rest a_max dt^2 = 2 m.
PlannerConfig uav_config() {
  PlannerConfig c;
  c.slot_s = 1.0;
  c.max_speed_mps = 5.0;
  c.max_acceleration_mps2 = 2.0;
  c.min_altitude_m = 35.0;
  c.max_altitude_m = 60.0;
  c.min_separation_m = 5.0;
  c.target_safety_distance_m = 50.0;
  c.target_max_speed_mps = 3.0;
  return c;
}

// Detection up to max_range_m with constant sigmas: the reference for "beyond detection" (the
// planner's all-or-nothing information, written out here independently of the library's models).
class RangeLimitedNoise final : public MeasurementNoiseModel {
 public:
  explicit RangeLimitedNoise(double max_range_m) : max_range_m_(max_range_m) {}
  bool variances(double range_m, double, ComponentVariances& v) const override {
    v = {1.0, 0.01, 0.01, 0.01};
    return range_m <= max_range_m_;
  }

 private:
  double max_range_m_;
};

TargetPrediction target_at(const Eigen::Vector3d& p) {
  TargetPrediction t;
  t.state.head<3>() = p;
  t.covariance = StateMatrix::Identity() * 4.0;
  t.rcs_m2 = 0.1;
  return t;
}

double ground_range(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).head<2>().norm(); }

// The hard constraints checked from their definitions, not through the planner's own violation().
void expect_hard_constraints(const PlannerConfig& c, const PlanningEnvironment* world, const Eigen::Vector3d& from,
                             const Eigen::Vector3d& v_from, const Eigen::Vector3d& to, const Eigen::Vector3d& target,
                             int slot) {
  const Eigen::Vector3d v = (to - from) / c.slot_s;
  EXPECT_LE(v.norm(), c.max_speed_mps) << "H1, slot " << slot;
  EXPECT_LE((v - v_from).norm(), c.max_acceleration_mps2 * c.slot_s) << "H2, slot " << slot;
  EXPECT_GE(to.z(), c.min_altitude_m) << "H3, slot " << slot;
  EXPECT_LE(to.z(), c.max_altitude_m) << "H3, slot " << slot;
  if (world != nullptr) {
    EXPECT_TRUE(world->segment_is_free(from, to)) << "H4, slot " << slot;
  }
  EXPECT_GE((to - target).norm(), c.target_safety_distance_m) << "H6, slot " << slot;
}

struct Flight {
  int slots_blind = 0;            ///< slots planned with own_information_candidates == 0
  int first_informative_slot = -1;  ///< first slot whose plan had an informative candidate
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
};

// Flies the UAV with its own plans, target standing still, until a plan has an informative candidate
// (or max_slots). A fixed radar that sees the target gives the prior-plus-neighbour information the
// blind UAV would otherwise live on.
Flight fly_until_it_sees(const WaypointPlanner& planner, const PlanningEnvironment* world, const Eigen::Vector3d& start,
                         const Eigen::Vector3d& target, trk::ComponentMask sensing, int max_slots) {
  std::vector<PlannedRadar> others(1);
  others[0].geometry.state.position_m = Eigen::Vector3d(60, 0, 25);
  others[0].geometry.components = trk::kRangeBit | trk::kAzimuthBit | trk::kElevationBit;
  Flight f;
  f.position = start;
  for (int k = 0; k < max_slots; ++k) {
    PlanningProblem pr;
    pr.self.state.position_m = f.position;
    pr.self.state.velocity_mps = f.velocity;
    pr.self.components = sensing;
    pr.others = others;
    pr.separation_count = 0;  // the fixed radar: information only
    pr.target = target_at(target);
    const PlanResult r = planner.plan(pr);
    EXPECT_NE(r.status, PlanStatus::kInfeasible) << "slot " << k;
    EXPECT_EQ(planner.constraint_violation(pr, r.position_m).hard_m, 0.0) << "slot " << k;
    expect_hard_constraints(planner.config(), world, f.position, f.velocity, r.position_m, target, k);
    if (r.own_information_candidates > 0) {
      f.first_informative_slot = k;
      return f;
    }
    ++f.slots_blind;
    EXPECT_EQ(r.status, PlanStatus::kNoInformationGain) << "slot " << k;
    EXPECT_TRUE(r.target_reserve_kept) << "slot " << k;  // tier 0: the closeness never costs a constraint
    f.position = r.position_m;
    f.velocity = r.velocity_mps;
  }
  return f;
}

TEST(PlannerBlindPlateau, UavBehindABuildingMovesTowardsTheTargetInsteadOfHolding) {
  // Target at 10 m in a street, a 26 m block between it and a UAV at 40 m altitude, 100 m away. The
  // line of sight from altitude z passes the block's near edge x = -50 at 10 + (z - 10) * 50 / r, clear
  // of the roof (26 m) only for (z - 10) / r > 0.32. The altitude band is capped at the UAV's 40 m (so
  // climbing cannot open the view, and the bound below needs no sampling argument): clear only for a
  // ground range r < 93.75 m. By H1-H2 alone, from rest, the candidates of slot 0 reach r >= 98 m and
  // those of slot 1 r >= 100 - 2 - 4 = 94 m: blind for two slots whatever the planner does.
  PlannerConfig c = uav_config();
  c.max_altitude_m = 40.0;
  AxisAlignedBox block;
  block.min_m = Eigen::Vector3d(-70, -20, 0);
  block.max_m = Eigen::Vector3d(-50, 20, 26);
  const BoxWorld world({block}, 3.0);
  const ConstantNoiseModel noise({1.0, 0.01, 0.01, 0.01});
  const WaypointPlanner planner(c, noise, &world);
  const Eigen::Vector3d target(0, 0, 10), start(-100, 0, 40);
  const trk::ComponentMask sensing = trk::kRangeBit | trk::kAzimuthBit | trk::kElevationBit;

  // The stuck case as it is: no line of sight from anywhere in the 2 m reach (checked on a grid).
  for (double dx = -2; dx <= 2; dx += 0.25)
    for (double dy = -2; dy <= 2; dy += 0.25)
      for (double dz = -2; dz <= 0; dz += 0.25) {
        const Eigen::Vector3d d(dx, dy, dz);
        if (d.norm() <= c.max_acceleration_mps2 * c.slot_s * c.slot_s) {
          ASSERT_FALSE(world.line_of_sight(start + d, target)) << "not the blind case at " << d.transpose();
        }
      }

  std::vector<PlannedRadar> others(1);
  others[0].geometry.state.position_m = Eigen::Vector3d(60, 0, 25);
  others[0].geometry.components = sensing;
  PlanningProblem pr;
  pr.self.state.position_m = start;
  pr.self.components = sensing;
  pr.others = others;
  pr.separation_count = 0;
  pr.target = target_at(target);
  const PlanResult r = planner.plan(pr);
  EXPECT_EQ(r.status, PlanStatus::kNoInformationGain);
  EXPECT_EQ(r.own_information_candidates, 0);
  EXPECT_EQ(r.tier, 0);
  // The old rule held still here (least motion), and would have for ever. Now: the closest ground
  // approach, the whole 2 m reach straight at the target (a candidate direction of the ring; the
  // repair keeps it 1e-9 m/m inside the ball), at the same altitude (a vertical component only costs
  // displacement).
  EXPECT_GE(ground_range(start, target) - ground_range(r.position_m, target), 2.0 - 1e-6)
      << "moved to " << r.position_m.transpose();
  EXPECT_NEAR(r.position_m.z(), start.z(), 1e-6);
  EXPECT_EQ(planner.constraint_violation(pr, r.position_m).hard_m, 0.0);
  expect_hard_constraints(c, &world, start, Eigen::Vector3d::Zero(), r.position_m, target, 0);

  // Flown on: approaching at a_max dt = 2 m/s more per slot up to v_max = 5 m/s (r = 98, 94, then
  // 89 m at full step), the plan of slot 2 (0-based) has informative candidates: the earliest H1-H2
  // allow (above), so it lost no slot. The look-ahead (L3) does not bind this far out.
  const Flight f = fly_until_it_sees(planner, &world, start, target, sensing, 20);
  EXPECT_EQ(f.first_informative_slot, 2);
}

TEST(PlannerBlindPlateau, UavBeyondDetectionRangeClosesIn) {
  // Open sky, detection up to 150 m: a UAV at a ground range of 200 m, 30 m above the target (slant
  // 202.24 m), detects it from no candidate. By H1-H2 alone, from rest, a candidate of slot k >= 1 is
  // at most 2 + 4 + 5 (k - 1) m from the start, so none is within 150 m before k = 11 (51 m < 52.24 m
  // at k = 10). Closing the ground range at full acceleration (198, 194, 189, ..., 199 - 5 k m at
  // 40 m) the waypoint of slot 11 is at a slant of sqrt(144^2 + 30^2) = 147.1 m: detected then, the
  // earliest possible.
  const PlannerConfig c = uav_config();
  const RangeLimitedNoise noise(150.0);
  const WaypointPlanner planner(c, noise, nullptr);
  const Eigen::Vector3d target(0, 0, 10), start(-200, 0, 40);
  const Flight f = fly_until_it_sees(planner, nullptr, start, target, trk::kRangeBit, 30);
  EXPECT_EQ(f.first_informative_slot, 11);
  EXPECT_EQ(f.slots_blind, 11);
}

TEST(PlannerBlindPlateau, ApproachStopsAtTheTargetReserveAndHoldsThere) {
  // Target inside a building: nobody ever sees it. The UAV closes in until the target reserve (L3)
  // stops it, then holds (equal closeness: the least motion). At rest L3 asks d_safe + V dt = 53 m;
  // to move at all with a speed s <= a dt (stopping within a slot, at b_1 = b_0) it asks
  // d_safe + 2 V dt = 56 m at the new waypoint. So it ends at rest between 53 m and 56 m (plus the
  // pattern search's last step, refine_min_step_m), never inside d_safe.
  const PlannerConfig c = uav_config();
  AxisAlignedBox b;
  b.min_m = Eigen::Vector3d(-10, -10, 0);
  b.max_m = Eigen::Vector3d(10, 10, 30);
  const BoxWorld world({b}, 3.0);
  const ConstantNoiseModel noise({1.0, 0.01, 0.01, 0.01});
  const WaypointPlanner planner(c, noise, &world);
  const Eigen::Vector3d target(0, 0, 20);
  const Flight f = fly_until_it_sees(planner, &world, Eigen::Vector3d(90, 10, 50), target, trk::kAllComponentBits, 80);
  EXPECT_EQ(f.first_informative_slot, -1);
  EXPECT_EQ(f.slots_blind, 80);
  EXPECT_LT(f.velocity.norm(), 1e-6) << "still moving after 80 slots";
  const double d = (f.position - target).norm();
  EXPECT_GE(d, c.target_safety_distance_m + c.target_max_speed_mps * c.slot_s);
  EXPECT_LE(d, c.target_safety_distance_m + 2.0 * c.target_max_speed_mps * c.slot_s + c.refine_min_step_m);
}

}  // namespace
