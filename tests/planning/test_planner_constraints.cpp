// Long seeded runs of six UAV radars moving at once in a city of box buildings, around a moving
// target: every waypoint the planner returns is checked here, with code independent of the planner's,
// against the hard constraints of waypoint_planner.hpp:
//   H1 speed |l' - l| <= v_max dt, H2 acceleration |v' - v| <= a_max dt, H3 altitude band,
//   H4 flown segment clear of every building inflated by the clearance (sampled every 2 cm),
//   H5 pairwise separation of the new waypoints >= d_sep (every pair), and, for the simultaneous
//      (shared-plane) mode, >= d_sep at every instant of the slot along the straight flown segments,
//   H6 distance from the predicted target >= d_safe.
// The constraint set is recursively feasible (header comment): starting from a state that meets the
// look-ahead, no step may violate H1-H5 and the look-ahead L1-L2 may never be lost (tier 2); both are
// asserted to be zero over 10 seeds x 300 slots x 6 UAVs per mode (36000 UAV-steps in all). H6 is
// promised only while the target cannot corner a UAV: in this city (blocks up to 70 m, altitude
// floor 15 m) a UAV at rest at the target reserve with a wall behind it and the floor below can be
// cornered even by the random walk, so an H6 shortfall must be a reported fallback (kInfeasible),
// never silent. In these 20 seeds there is none since the escape tier's flee paths stop at buildings
// (asserted; before, simultaneous seed 2 had 1 cornered step: its flee score ran through a block).
// Seeds 101-130 of the same city, both modes, 108000 UAV-steps (the long variant of the seed-range
// test below): 8 cornered steps before that change, 6 after (one UAV of simultaneous seed 130, parked
// at the target reserve in front of a block, 8.7 m from its corner); H1-H5 and the look-ahead 0. The target-reserve escape (tier 1)
// is allowed and counted. The premise behind the target reserve, that the predicted target moves at
// most V dt per slot, is asserted on the test's own target. A last test lets the target chase the
// nearest UAV (beyond the article): there H6 is lost more often, and it is asserted that it never is
// silently and that H1-H5 still hold.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drn/planning/waypoint_planner.hpp"

namespace {

using namespace drn::planning;
namespace trk = drn::tracking;

// Seeded uniform numbers from raw 64-bit draws (std::uniform_real_distribution differs between
// standard libraries; this does not).
struct Rng {
  std::mt19937_64 engine;
  explicit Rng(std::uint64_t seed) : engine(seed) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(engine() >> 11) * 0x1.0p-53); }
};

struct Tally {
  int speed = 0, accel = 0, altitude = 0, separation = 0, separation_in_flight = 0, safety = 0, building = 0;
  int non_finite = 0, infeasible_status = 0, look_ahead_lost = 0, escapes = 0, steps = 0;
  int unflagged = 0;  ///< violations on a step not reported kInfeasible
  double worst_safety_shortfall_m = 0.0;
  double min_separation_m = 1e300, min_target_distance_m = 1e300;
  int violations() const { return speed + accel + altitude + separation + separation_in_flight + safety + building + non_finite; }
};

bool point_in_inflated_box(const Eigen::Vector3d& p, const std::vector<AxisAlignedBox>& boxes, double clearance) {
  for (const auto& box : boxes) {
    if ((p.array() >= box.min_m.array() - clearance).all() && (p.array() <= box.max_m.array() + clearance).all()) return true;
  }
  return false;
}

// Independent obstacle check: points every 2 cm along the segment, tested against the inflated boxes.
bool segment_hits_inflated_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const std::vector<AxisAlignedBox>& boxes,
                               double clearance) {
  const int n = 1 + static_cast<int>((b - a).norm() / 0.02);
  for (int k = 0; k <= n; ++k) {
    if (point_in_inflated_box(a + (b - a) * (static_cast<double>(k) / n), boxes, clearance)) return true;
  }
  return false;
}

// Least distance between two UAVs flying a0 -> a1 and b0 -> b1 at constant velocity in the same slot:
// the relative position r(t) = r0 + t (r1 - r0), t in [0, 1], is nearest the origin at the clamped
// minimiser of a quadratic.
double min_distance_in_flight(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, const Eigen::Vector3d& b0,
                              const Eigen::Vector3d& b1) {
  const Eigen::Vector3d r0 = a0 - b0, dr = (a1 - b1) - r0;
  const double dd = dr.squaredNorm();
  const double t = dd > 0.0 ? std::clamp(-r0.dot(dr) / dd, 0.0, 1.0) : 0.0;
  return (r0 + t * dr).norm();
}

struct CityRun {
  std::uint64_t seed;
  NetworkPlanMode mode;
  int slots;
  double target_speed_mps = 1.5;  ///< the article's random walk
  bool chase = false;             ///< the target heads for the nearest UAV instead of walking at random
};

Tally run_city(const CityRun& run) {
  Rng rng(run.seed);
  constexpr double kClearance = 2.0;
  std::vector<AxisAlignedBox> boxes;
  for (int ix = -1; ix <= 1; ++ix) {
    for (int iy = -1; iy <= 1; ++iy) {
      AxisAlignedBox b;
      const double cx = 70.0 * ix + rng.uniform(-10, 10), cy = 70.0 * iy + rng.uniform(-10, 10);
      const double hx = rng.uniform(8, 20), hy = rng.uniform(8, 20);
      b.min_m = Eigen::Vector3d(cx - hx, cy - hy, 0.0);
      b.max_m = Eigen::Vector3d(cx + hx, cy + hy, rng.uniform(20, 70));
      boxes.push_back(b);
    }
  }
  const BoxWorld world(boxes, kClearance);
  const ArticleNoiseModel noise;
  PlannerConfig cfg;
  cfg.slot_s = 0.5;
  cfg.max_speed_mps = 10.0;
  cfg.max_acceleration_mps2 = 4.0;
  cfg.min_altitude_m = 15.0;
  cfg.max_altitude_m = 100.0;
  cfg.min_separation_m = 5.0;
  cfg.target_safety_distance_m = 50.0;
  // Per slot the prediction moves by the target's step plus the change of its estimation error
  // (below: at most 0.2 m per axis, 0.35 m in all): (1.5 * 1.05 * 0.5 + 0.35) / 0.5 = 2.3 m/s for the
  // random walk (1.05: the vertical wobble), V = target speed + 0.8 m/s covers it; asserted each slot.
  cfg.target_max_speed_mps = run.target_speed_mps * 1.05 + 0.8;
  const WaypointPlanner planner(cfg, noise, &world);
  const double dt = cfg.slot_s;

  const trk::ComponentMask masks[] = {trk::kRangeBit, trk::kBearingBits, trk::kRangeBit | trk::kRadialVelocityBit,
                                      trk::kAllComponentBits};
  const trk::ComponentMask mask = masks[run.seed % 4];

  // Target at 5..30 m altitude, starting at a corner of the city.
  Eigen::Vector3d target(110.0, 110.0, 15.0);
  double heading = rng.uniform(0, 2 * M_PI);
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();  // estimation error of the prediction, slowly varying

  // UAVs at rest, uniform in a 30 m sphere centred 50 m up, clear of the buildings, and 5.01 m apart
  // (the look-ahead needs d_sep + 1e-6 between braking paths, here points).
  std::vector<NetworkMember> uavs(6);
  for (std::size_t i = 0; i < uavs.size(); ++i) {
    for (;;) {
      const Eigen::Vector3d p(rng.uniform(-30, 30), rng.uniform(-30, 30), 50.0 + rng.uniform(-30, 30));
      if ((p - Eigen::Vector3d(0, 0, 50)).norm() > 30.0 || p.z() < cfg.min_altitude_m) continue;
      if (point_in_inflated_box(p, boxes, kClearance)) continue;
      bool ok = true;
      for (std::size_t j = 0; j < i; ++j) ok = ok && (uavs[j].geometry.state.position_m - p).norm() >= 5.01;
      if (!ok) continue;
      uavs[i].geometry.state.position_m = p;
      uavs[i].geometry.components = mask;
      break;
    }
  }

  Tally v;
  std::vector<PlanResult> out(uavs.size());
  std::vector<PlannedRadar> scratch;
  Eigen::Vector3d last_prediction = target;
  bool have_last = false;
  for (int k = 0; k < run.slots; ++k) {
    Eigen::Vector3d step_dir;
    if (run.chase) {
      // Head for the nearest UAV (3-D, within the target's altitude band below).
      Eigen::Vector3d nearest = uavs[0].geometry.state.position_m;
      for (const auto& u : uavs) {
        if ((u.geometry.state.position_m - target).norm() < (nearest - target).norm()) nearest = u.geometry.state.position_m;
      }
      step_dir = (nearest - target).normalized();
    } else {
      heading += rng.uniform(-0.5, 0.5);
      step_dir = Eigen::Vector3d(std::cos(heading), std::sin(heading), rng.uniform(-0.3, 0.3));
    }
    target += run.target_speed_mps * dt * step_dir;
    target.z() = std::clamp(target.z(), 5.0, run.chase ? 60.0 : 30.0);
    if (std::abs(target.x()) > 140.0 || std::abs(target.y()) > 140.0) heading += M_PI;  // stay in town
    for (int a = 0; a < 3; ++a) bias[a] = std::clamp(bias[a] + rng.uniform(-0.2, 0.2), -5.0, 5.0);
    TargetPrediction pred;
    pred.state.head<3>() = target + bias;
    pred.state.tail<3>() = run.target_speed_mps * step_dir;
    pred.covariance = StateMatrix::Identity();
    pred.covariance.diagonal() << 9, 9, 9, 1, 1, 1;
    pred.rcs_m2 = 0.1;
    const Eigen::Vector3d tp = pred.state.head<3>();
    const double V = std::max(cfg.target_max_speed_mps, pred.state.tail<3>().norm());
    if (have_last) {
      EXPECT_LE((tp - last_prediction).norm(), V * dt) << "the premise of the target reserve";
    }
    last_prediction = tp;
    have_last = true;

    plan_network(planner, uavs, {}, pred, run.mode, out, scratch);
    for (std::size_t i = 0; i < uavs.size(); ++i) {
      const Eigen::Vector3d p0 = uavs[i].geometry.state.position_m, v0 = uavs[i].geometry.state.velocity_mps;
      const Eigen::Vector3d p1 = out[i].position_m;
      ++v.steps;
      if (out[i].status == PlanStatus::kInfeasible) ++v.infeasible_status;
      if (out[i].tier == 2) ++v.look_ahead_lost;
      if (out[i].tier == 1) ++v.escapes;
      if (!p1.allFinite() || !out[i].velocity_mps.allFinite()) { ++v.non_finite; continue; }
      if ((p1 - p0).norm() > cfg.max_speed_mps * dt) ++v.speed;
      if (((p1 - p0) / dt - v0).norm() > cfg.max_acceleration_mps2 * dt) ++v.accel;
      if (p1.z() < cfg.min_altitude_m || p1.z() > cfg.max_altitude_m) ++v.altitude;
      const double dist_t = (p1 - tp).norm();
      v.min_target_distance_m = std::min(v.min_target_distance_m, dist_t);
      if (dist_t < cfg.target_safety_distance_m) {
        ++v.safety;
        if (out[i].status != PlanStatus::kInfeasible) ++v.unflagged;
        v.worst_safety_shortfall_m = std::max(v.worst_safety_shortfall_m, cfg.target_safety_distance_m - dist_t);
      }
      if (segment_hits_inflated_box(p0, p1, boxes, kClearance)) ++v.building;
      for (std::size_t j = 0; j < i; ++j) {
        const double d = (out[j].position_m - p1).norm();
        v.min_separation_m = std::min(v.min_separation_m, d);
        if (d < cfg.min_separation_m) ++v.separation;
        if (run.mode == NetworkPlanMode::kSimultaneous &&
            min_distance_in_flight(p0, p1, uavs[j].geometry.state.position_m, out[j].position_m) < cfg.min_separation_m) {
          ++v.separation_in_flight;
        }
      }
    }
    for (std::size_t i = 0; i < uavs.size(); ++i) {
      uavs[i].geometry.state.position_m = out[i].position_m;
      uavs[i].geometry.state.velocity_mps = out[i].velocity_mps;
    }
  }
  return v;
}

void report(const std::string& name, const Tally& v) {
  std::printf("%s: %d UAV-steps, violations speed %d accel %d altitude %d separation %d (in flight %d) safety %d "
              "building %d non-finite %d; infeasible %d, look-ahead lost %d, target-reserve escapes %d; "
              "closest pair %.3f m, closest to target %.3f m\n",
              name.c_str(), v.steps, v.speed, v.accel, v.altitude, v.separation, v.separation_in_flight, v.safety,
              v.building, v.non_finite, v.infeasible_status, v.look_ahead_lost, v.escapes, v.min_separation_m,
              v.min_target_distance_m);
}

void expect_clean(const std::string& name, const Tally& v) {
  report(name, v);
  EXPECT_EQ(v.violations() - v.safety, 0) << name << ": H1-H5";
  EXPECT_EQ(v.unflagged, 0) << name << ": an H6 shortfall not reported kInfeasible";
  EXPECT_EQ(v.infeasible_status, v.safety) << name << ": a fallback for anything but a cornered UAV";
  EXPECT_EQ(v.look_ahead_lost, 0) << name;
  // H6 too, in these 20 seeds: the one cornered step of simultaneous seed 2 (the escape tier fleeing
  // into a block) is gone since the flee paths stop at buildings.
  EXPECT_EQ(v.safety, 0) << name << ": cornered (H6)";
}

TEST(PlannerConstraints, SimultaneousNetworkKeepsEveryConstraintInALongRandomisedRun) {
  Tally all;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Tally v = run_city({seed, NetworkPlanMode::kSimultaneous, 300});
    expect_clean("simultaneous seed " + std::to_string(seed), v);
    all.steps += v.steps;
    all.safety += v.safety;
  }
  std::printf("simultaneous: %d UAV-steps in all, %d of them cornered (reported kInfeasible)\n", all.steps, all.safety);
}

TEST(PlannerConstraints, SequentialNetworkKeepsEveryConstraintInALongRandomisedRun) {
  Tally all;
  for (std::uint64_t seed = 11; seed <= 20; ++seed) {
    const Tally v = run_city({seed, NetworkPlanMode::kSequential, 300});
    expect_clean("sequential seed " + std::to_string(seed), v);
    all.steps += v.steps;
    all.safety += v.safety;
  }
  std::printf("sequential: %d UAV-steps in all, %d of them cornered (reported kInfeasible)\n", all.steps, all.safety);
}

TEST(PlannerConstraints, TargetChasingTheNearestUavCanCornerOneButNeverSilently) {
  // Beyond the article (its target walks at random): a target that heads straight for the nearest UAV
  // at 3 m/s, up to 60 m altitude, ignoring the buildings. In open space the escape tier outruns it
  // (v_max = 10 m/s); a UAV pinned between a wall, the altitude floor and a target diving at it is in
  // a dead end a one-slot planner cannot see (header: H6 holds while the target cannot corner a UAV).
  // Asserted: H1-H5 never violated, nothing NaN, and every H6 shortfall is a reported fallback
  // (kInfeasible), never silent. The shortfalls are printed.
  Tally all;
  for (NetworkPlanMode mode : {NetworkPlanMode::kSimultaneous, NetworkPlanMode::kSequential}) {
    for (std::uint64_t seed = 21; seed <= 22; ++seed) {
      CityRun run{seed, mode, 300, 3.0, true};
      const Tally v = run_city(run);
      const std::string name = std::string("chase ") + to_string(mode) + " seed " + std::to_string(seed);
      report(name, v);
      EXPECT_EQ(v.violations() - v.safety, 0) << name;
      EXPECT_EQ(v.unflagged, 0) << name;
      all.steps += v.steps;
      all.safety += v.safety;
      all.worst_safety_shortfall_m = std::max(all.worst_safety_shortfall_m, v.worst_safety_shortfall_m);
    }
  }
  std::printf("chase: %d UAV-steps, %d inside d_safe (all flagged), worst shortfall %.2f m\n", all.steps, all.safety,
              all.worst_safety_shortfall_m);
}

// Cornered count over a range of seeds of the same city, both modes: every step is checked as in the
// tests above; the counts (H6 shortfalls = cornered steps, look-ahead lost, H1-H5) are printed per
// seed. Seeds 101-130 (108000 UAV-steps) are the long variant, run with DRN_PLANNER_LONG_SEEDS=1
// (several minutes on a loaded machine); the suite runs seeds 101-106.
Tally run_seed_range(std::uint64_t first, std::uint64_t last) {
  Tally all;
  for (NetworkPlanMode mode : {NetworkPlanMode::kSimultaneous, NetworkPlanMode::kSequential}) {
    for (std::uint64_t seed = first; seed <= last; ++seed) {
      const Tally v = run_city({seed, mode, 300});
      const std::string name = std::string(to_string(mode)) + " seed " + std::to_string(seed);
      if (v.safety > 0 || v.violations() > 0 || v.look_ahead_lost > 0) report(name, v);
      all.steps += v.steps;
      all.safety += v.safety;
      all.unflagged += v.unflagged;
      all.look_ahead_lost += v.look_ahead_lost;
      all.infeasible_status += v.infeasible_status;
      all.escapes += v.escapes;
      all.speed += v.speed;
      all.accel += v.accel;
      all.altitude += v.altitude;
      all.separation += v.separation;
      all.separation_in_flight += v.separation_in_flight;
      all.building += v.building;
      all.non_finite += v.non_finite;
      all.worst_safety_shortfall_m = std::max(all.worst_safety_shortfall_m, v.worst_safety_shortfall_m);
    }
  }
  std::printf("seeds %d-%d, both modes: %d UAV-steps, cornered (inside d_safe) %d, worst %.3f m, look-ahead lost %d, "
              "H1-H5 %d, infeasible %d, target-reserve escapes %d\n",
              static_cast<int>(first), static_cast<int>(last), all.steps, all.safety, all.worst_safety_shortfall_m,
              all.look_ahead_lost, all.violations() - all.safety, all.infeasible_status, all.escapes);
  return all;
}

TEST(PlannerConstraints, EscapeAlongAWallInsteadOfIntoIt) {
  // Sequential seed 129: with flee paths that ignored buildings (tier 1 scored fleeing through a
  // block), a UAV was cornered for 2 steps (closest 49.63 m from the target); with flee paths that
  // stop at buildings it gets out. Fails on the old escape score, passes on the new.
  const Tally v = run_city({129, NetworkPlanMode::kSequential, 300});
  expect_clean("sequential seed 129", v);
}

TEST(PlannerConstraints, OtherSeedsOfTheCityCountCorneredSteps) {
  // Seeds 101-130, both modes (108000 UAV-steps, about 1-3 min): only with DRN_PLANNER_LONG_SEEDS=1.
  // The suite runs 121-130 (36000 UAV-steps). Asserted: H1-H5 = 0, the look-ahead never lost, every
  // H6 shortfall a reported fallback, and no more cornered steps than measured when the flee paths
  // learned about buildings (101-130: 6, all simultaneous seed 130, a UAV parked by tier 0 at the
  // target reserve against the face of a block towards the target, 8.7 m from its corner, so no
  // one-slot escape outruns the bound V dt per slot; before: 8). A regression bound, not a promise.
  const bool long_run = std::getenv("DRN_PLANNER_LONG_SEEDS") != nullptr;
  const Tally all = run_seed_range(long_run ? 101 : 121, 130);
  EXPECT_EQ(all.violations() - all.safety, 0) << "H1-H5";
  EXPECT_EQ(all.look_ahead_lost, 0);
  EXPECT_EQ(all.unflagged, 0);
  EXPECT_EQ(all.infeasible_status, all.safety);
  EXPECT_LE(all.safety, 6) << "cornered steps";
}

}  // namespace
