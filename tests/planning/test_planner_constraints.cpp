// Long seeded runs of six UAV radars in a city of box buildings, chasing a random-walk target: every
// waypoint the planner returns is checked here, with code independent of the planner's, against the
// constraints (speed, acceleration, altitude band, pairwise separation of the new waypoints, safety
// distance from the predicted target, flight segments clear of the buildings with their clearance).
// Every waypoint the planner reports feasible must meet them all. The planner is a one-slot look-ahead
// and cannot promise feasibility for ever (a target approaching a UAV hemmed in by a building, two
// UAVs deciding at once): the rate of slots it reports infeasible (least-bad move) is measured and
// bounded here at 1 %; measured on these seeds: see the printed lines (0 to 0.5 %).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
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

struct Violations {
  int speed = 0, accel = 0, altitude = 0, separation = 0, safety = 0, building = 0;
  int infeasible_status = 0, steps = 0, look_ahead_given_up = 0, guard_given_up = 0;
  int total() const { return speed + accel + altitude + separation + safety + building; }
};

// Independent obstacle check: points every 2 cm along the segment, tested against the inflated boxes.
bool segment_hits_inflated_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const std::vector<AxisAlignedBox>& boxes,
                               double clearance) {
  const int n = 1 + static_cast<int>((b - a).norm() / 0.02);
  for (int k = 0; k <= n; ++k) {
    const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(k) / n);
    for (const auto& box : boxes) {
      if ((p.array() >= box.min_m.array() - clearance).all() && (p.array() <= box.max_m.array() + clearance).all()) return true;
    }
  }
  return false;
}

Violations run_city(std::uint64_t seed, NetworkPlanMode mode, int slots) {
  Rng rng(seed);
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
  const WaypointPlanner planner(cfg, noise, &world);

  const trk::ComponentMask masks[] = {trk::kRangeBit, trk::kBearingBits, trk::kRangeBit | trk::kRadialVelocityBit,
                                      trk::kAllComponentBits};
  const trk::ComponentMask mask = masks[seed % 4];

  // Target: random walk at 1.5 m/s at 5..30 m altitude, starting at a corner of the city.
  Eigen::Vector3d target(110.0, 110.0, 15.0);
  double heading = rng.uniform(0, 2 * M_PI);
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();  // estimation error of the prediction, slowly varying

  // UAVs: uniform in a 30 m sphere centred 50 m up, clear of the buildings and 5 m apart.
  std::vector<NetworkMember> uavs(6);
  for (std::size_t i = 0; i < uavs.size(); ++i) {
    for (;;) {
      const Eigen::Vector3d p(rng.uniform(-30, 30), rng.uniform(-30, 30), 50.0 + rng.uniform(-30, 30));
      if ((p - Eigen::Vector3d(0, 0, 50)).norm() > 30.0 || p.z() < cfg.min_altitude_m) continue;
      if (segment_hits_inflated_box(p, p, boxes, kClearance)) continue;
      bool ok = true;
      for (std::size_t j = 0; j < i; ++j) ok = ok && (uavs[j].geometry.state.position_m - p).norm() >= 5.0;
      if (!ok) continue;
      uavs[i].geometry.state.position_m = p;
      uavs[i].geometry.components = mask;
      break;
    }
  }

  Violations v;
  std::vector<PlanResult> out(uavs.size());
  std::vector<PlannedRadar> scratch;
  const double dt = cfg.slot_s;
  for (int k = 0; k < slots; ++k) {
    heading += rng.uniform(-0.5, 0.5);
    target += 1.5 * dt * Eigen::Vector3d(std::cos(heading), std::sin(heading), rng.uniform(-0.3, 0.3));
    target.z() = std::clamp(target.z(), 5.0, 30.0);
    if (std::abs(target.x()) > 140.0 || std::abs(target.y()) > 140.0) heading += M_PI;  // stay in town
    for (int a = 0; a < 3; ++a) bias[a] = std::clamp(bias[a] + rng.uniform(-0.2, 0.2), -5.0, 5.0);
    TargetPrediction pred;
    pred.state.head<3>() = target + bias;
    pred.state.tail<3>() = 1.5 * Eigen::Vector3d(std::cos(heading), std::sin(heading), 0.0);
    pred.covariance = StateMatrix::Identity();
    pred.covariance.diagonal() << 9, 9, 9, 1, 1, 1;
    pred.rcs_m2 = 0.1;

    plan_network(planner, uavs, {}, pred, mode, /*guard_reachable_sets=*/true, out, scratch);
    const Eigen::Vector3d tp = pred.state.head<3>();
    for (std::size_t i = 0; i < uavs.size(); ++i) {
      const Eigen::Vector3d p0 = uavs[i].geometry.state.position_m, v0 = uavs[i].geometry.state.velocity_mps;
      const Eigen::Vector3d p1 = out[i].position_m;
      ++v.steps;
      // A step the planner reports as infeasible is allowed to miss a constraint (it is the least-bad
      // move, and says so); every other step must meet them all.
      if (out[i].status == PlanStatus::kInfeasible) {
        ++v.infeasible_status;
        continue;
      }
      if (!out[i].braking_margin_kept) ++v.look_ahead_given_up;
      if (!out[i].separation_guard_kept) ++v.guard_given_up;
      if (!p1.allFinite()) { ++v.speed; continue; }
      if ((p1 - p0).norm() > cfg.max_speed_mps * dt) ++v.speed;
      if (((p1 - p0) / dt - v0).norm() > cfg.max_acceleration_mps2 * dt) ++v.accel;
      if (p1.z() < cfg.min_altitude_m || p1.z() > cfg.max_altitude_m) ++v.altitude;
      if ((p1 - tp).norm() < cfg.target_safety_distance_m) ++v.safety;
      if (segment_hits_inflated_box(p0, p1, boxes, kClearance)) ++v.building;
      for (std::size_t j = 0; j < i; ++j) {
        if ((out[j].position_m - p1).norm() < cfg.min_separation_m) ++v.separation;
      }
    }
    for (std::size_t i = 0; i < uavs.size(); ++i) {
      uavs[i].geometry.state.position_m = out[i].position_m;
      uavs[i].geometry.state.velocity_mps = out[i].velocity_mps;
    }
  }
  return v;
}

void report(const char* name, const Violations& v) {
  std::printf("%s: %d UAV-steps, violations speed %d accel %d altitude %d separation %d safety %d building %d; "
              "reported infeasible %d, look-ahead given up %d, guard given up %d\n",
              name, v.steps, v.speed, v.accel, v.altitude, v.separation, v.safety, v.building, v.infeasible_status,
              v.look_ahead_given_up, v.guard_given_up);
}

TEST(PlannerConstraints, SequentialNetworkNeverViolatesAConstraint) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const Violations v = run_city(seed, NetworkPlanMode::kSequential, 250);
    report(("sequential seed " + std::to_string(seed)).c_str(), v);
    EXPECT_EQ(v.total(), 0) << "seed " << seed;
    EXPECT_LE(v.infeasible_status, v.steps / 100) << "seed " << seed;
  }
}

TEST(PlannerConstraints, SimultaneousNetworkWithReachableSetGuardNeverViolatesAConstraint) {
  for (std::uint64_t seed : {5u, 6u, 7u, 8u}) {
    const Violations v = run_city(seed, NetworkPlanMode::kSimultaneous, 250);
    report(("simultaneous seed " + std::to_string(seed)).c_str(), v);
    EXPECT_EQ(v.total(), 0) << "seed " << seed;
    EXPECT_LE(v.infeasible_status, v.steps / 100) << "seed " << seed;
  }
}

}  // namespace
