// World: line of sight through the city (segment-box slab tests) against hand-made cases, and the
// target's random walk statistics.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "drn/data/errors.hpp"
#include "drn/sim/world.hpp"

namespace drn::sim {
namespace {

World one_box() {
  return World({Building{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(10, 10, 20)}}, 0.0);
}

TEST(WorldLineOfSight, HandCases) {
  const World w = one_box();
  // Straight through the middle of the box: blocked.
  EXPECT_FALSE(w.line_of_sight({-5, 5, 5}, {15, 5, 5}));
  // Passing beside the box (y = 12 > 10): clear.
  EXPECT_TRUE(w.line_of_sight({-5, 12, 5}, {15, 12, 5}));
  // Over the roof (z = 21 > 20): clear; under the roof line: blocked.
  EXPECT_TRUE(w.line_of_sight({-5, 5, 21}, {15, 5, 21}));
  EXPECT_FALSE(w.line_of_sight({-5, 5, 19}, {15, 5, 19}));
  // Diagonal from a UAV high above one side to a street point on the other side: the segment from
  // (-10, 5, 60) to (20, 5, 10) is at z = 60 - 50 (x + 10)/30 : at x = 0, z = 43.3 and at x = 10,
  // z = 26.7, both above the 20 m roof: clear.
  EXPECT_TRUE(w.line_of_sight({-10, 5, 60}, {20, 5, 10}));
  // From (-10, 5, 30) to (20, 5, 10): z(x) = 30 - 20 (x + 10)/30; z(0) = 23.3, z(5) = 20 -> enters
  // the roof at x = 5 and stays inside until x = 10 (z = 16.7): blocked.
  EXPECT_FALSE(w.line_of_sight({-10, 5, 30}, {20, 5, 10}));
  // A segment that ends before reaching the box: clear.
  EXPECT_TRUE(w.line_of_sight({-20, 5, 5}, {-1, 5, 5}));
  // A radar on the roof (on the face) looking up and away: clear (the face is not the interior).
  EXPECT_TRUE(w.line_of_sight({5, 5, 20}, {30, 30, 40}));
  // A corner grazed exactly (x = 10, y = 10 edge) at z = 5: the open interior is not entered.
  EXPECT_TRUE(w.line_of_sight({0, 20, 5}, {20, 0, 5}));
  // Just inside the corner: blocked.
  EXPECT_FALSE(w.line_of_sight({0, 19.8, 5}, {19.8, 0, 5}));
}

TEST(WorldLineOfSight, DefaultCityStreetsAndBlocks) {
  const World w(default_city(), 0.0);
  // Along the street between block columns (x in [-48, -12]): clear end to end at 10 m.
  EXPECT_TRUE(w.line_of_sight({-30, -80, 10}, {-30, 80, 10}));
  // Across the 24 m south-centre block (x in [-12, 12], y in [-72, -48], 24 m high) at 10 m: blocked;
  // 30 m up: clear.
  EXPECT_FALSE(w.line_of_sight({-25, -60, 10}, {25, -60, 10}));
  EXPECT_TRUE(w.line_of_sight({-25, -60, 30}, {25, -60, 30}));
  // Across the open centre square at 10 m: clear.
  EXPECT_TRUE(w.line_of_sight({-25, 0, 10}, {25, 0, 10}));
}

TEST(WorldBlockedPoint, ClearanceAndGround) {
  const World w = one_box();
  EXPECT_TRUE(w.blocked_point({5, 5, 5}, 0.0));
  EXPECT_FALSE(w.blocked_point({12, 5, 5}, 1.0));
  EXPECT_TRUE(w.blocked_point({12, 5, 5}, 2.5));
  EXPECT_TRUE(w.blocked_point({50, 50, -0.1}, 0.0));
}

// Heading (rad) of step k, from sample k to sample k + 1: the path the target flies. (A sample's
// velocity is the path's tangent at the sample, which bisects the steps before and after it.)
double step_heading(const std::vector<TargetSample>& walk, std::size_t k) {
  const Eigen::Vector3d d = walk[k + 1].position_m - walk[k].position_m;
  return std::atan2(d.y(), d.x());
}

// Turn (rad) of the path at sample k, from step k-1 to step k (1 <= k <= size - 2).
double step_turn(const std::vector<TargetSample>& walk, std::size_t k) {
  return std::remainder(step_heading(walk, k) - step_heading(walk, k - 1), 2 * std::numbers::pi);
}

// Random walk in open space: every step has length speed * dt (constant speed), the altitude stays,
// and the heading increments of the steps are N(0, sigma^2 dt): their sample variance over n steps
// lies within the two-sided 99.9 % band of a chi-square(n) / n, approximated by 1 +- 3.29 sqrt(2/n)
// (n = 4000). (Increments of the sample velocities, the tangents, are means of two consecutive
// increments, with half the variance: they would fail this test.)
TEST(TargetRandomWalk, SpeedAndHeadingIncrementStatistics) {
  TargetSettings s;
  s.start_m = {0, 0, 10};
  s.bounds_min_m = {-1e6, -1e6};
  s.bounds_max_m = {1e6, 1e6};
  s.speed_mps = 1.5;
  s.heading_noise_rad_per_sqrt_s = 0.2;
  // The rate limit bounds the whole heading change of a slot (wander included); here it is set to 180 deg
  // per slot (22 sigma of the 8.1 deg increments), so the increments are the wander's alone.
  s.max_turn_rate_deg_per_s = 360.0;
  const World open({}, 0.0);
  std::mt19937_64 rng(7);
  const double dt = 0.5;
  const int n = 4001;
  const auto walk = target_random_walk(s, open, dt, n, rng);
  double sum2 = 0.0, sum = 0.0;
  for (int k = 1; k < n; ++k) {
    const Eigen::Vector3d step = walk[k].position_m - walk[k - 1].position_m;
    ASSERT_NEAR(step.norm(), 1.5 * dt, 1e-9);
    ASSERT_NEAR(walk[k].position_m.z(), 10.0, 1e-12);
    ASSERT_NEAR(walk[k - 1].velocity_mps.norm(), 1.5, 1e-12);
    if (k >= 2) {
      const double dh = step_turn(walk, static_cast<std::size_t>(k - 1));
      sum += dh;
      sum2 += dh * dh;
    }
  }
  const int m = n - 2;
  const double var = sum2 / m;
  const double expected = 0.2 * 0.2 * dt;
  EXPECT_NEAR(var / expected, 1.0, 3.29 * std::sqrt(2.0 / m));
  // Mean increment: zero within 3.29 standard errors.
  EXPECT_NEAR(sum / m, 0.0, 3.29 * std::sqrt(expected / m));
}

// In the default city the walk never enters a building (with its clearance) nor leaves the bounds, flies
// at constant speed (never stops) and never turns faster than its rate limit (8 deg per 1 s slot; the
// previous steering turned at once, by up to 65 deg in a slot, when its next step was blocked, and its
// wander was added on top of the limit turn). Round-off allowance 1e-9 rad.
TEST(TargetRandomWalk, StaysInTheStreetsWithinTheTurnRateLimit) {
  const Scenario sc;
  const World w(sc.buildings, 0.0);
  const double max_turn = sc.target.max_turn_rate_deg_per_s * std::numbers::pi / 180.0;
  double largest = 0.0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    std::mt19937_64 rng(seed);
    const auto walk = target_random_walk(sc.target, w, 1.0, 300, rng);
    for (std::size_t k = 0; k < walk.size(); ++k) {
      const TargetSample& t = walk[k];
      ASSERT_FALSE(w.blocked_point(t.position_m, sc.target.building_clearance_m - 1e-9));
      ASSERT_GE(t.position_m.x(), sc.target.bounds_min_m[0]);
      ASSERT_LE(t.position_m.x(), sc.target.bounds_max_m[0]);
      ASSERT_GE(t.position_m.y(), sc.target.bounds_min_m[1]);
      ASSERT_LE(t.position_m.y(), sc.target.bounds_max_m[1]);
      ASSERT_NEAR(t.velocity_mps.norm(), sc.target.speed_mps, 1e-12) << "seed " << seed << " slot " << k;
      if (k > 0 && k + 1 < walk.size()) {
        largest = std::max(largest, std::abs(step_turn(walk, k)));
        ASSERT_LE(std::abs(step_turn(walk, k)), max_turn + 1e-9) << "seed " << seed << " slot " << k;
      }
    }
  }
  // The limit is reached (the avoidance does use it), so the check above is not vacuous.
  EXPECT_GT(largest, 0.9 * max_turn);
}

// A closed corridor 26 m wide (the bounds; no buildings): the target must U-turn at each end. The circle
// of turning at 8 deg per 1.5 m step has radius 1.5 / (2 sin 4 deg) = 10.75 m, so a U-turn needs 21.5 m
// of the 26: possible, but only if it is started early and on the right side. The previous steering
// (look 20 m ahead along the heading, turn at the limit, at once if the next step was blocked) turned
// abruptly at the ends. 600 slots = 900 m, about eight U-turns per walk.
TEST(TargetRandomWalk, UTurnsInAClosedCorridorWithinTheTurnRateLimit) {
  TargetSettings s;
  s.start_m = {50.0, 13.0, 10.0};
  s.bounds_min_m = {0.0, 0.0};
  s.bounds_max_m = {100.0, 26.0};
  const World open({}, 0.0);
  const double max_turn = s.max_turn_rate_deg_per_s * std::numbers::pi / 180.0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    std::mt19937_64 rng(seed);
    const auto walk = target_random_walk(s, open, 1.0, 600, rng);
    int reversals = 0;
    for (std::size_t k = 1; k < walk.size(); ++k) {
      const Eigen::Vector3d& p = walk[k].position_m;
      ASSERT_TRUE(p.x() >= 0.0 && p.x() <= 100.0 && p.y() >= 0.0 && p.y() <= 26.0) << "seed " << seed << " slot " << k;
      if (k + 1 < walk.size()) {
        ASSERT_LE(std::abs(step_turn(walk, k)), max_turn + 1e-9) << "seed " << seed << " slot " << k;
      }
      if (walk[k].velocity_mps.x() * walk[k - 1].velocity_mps.x() < 0.0) ++reversals;
    }
    EXPECT_GE(reversals, 4) << "seed " << seed;  // it does fly end to end
  }
}

// Soft reflection: in front of a straight wall (the bound x = 100 m, nothing else, no wander) the first
// avoidance turn is at most half the limit. It is made when the straight look-ahead (14 steps = 21 m for
// look_ahead_m 20) first meets the wall, i.e. the wall is at least 19.5 m ahead; the arc turning away at
// 4 deg per step reaches at most sum_{i=1..14} 1.5 cos(beta + 4i deg) towards the wall (17.5 m head-on,
// less at any incidence beta, while 19.5 cos(beta) is available up to beta = 85 deg), so it is free. The
// previous steering turned at the limit (plus the wander) as soon as the look-ahead was blocked.
TEST(TargetRandomWalk, FirstAvoidanceTurnAtAWallIsGentle) {
  TargetSettings s;
  s.start_m = {0.0, 0.0, 10.0};
  s.bounds_min_m = {-1e4, -1e4};
  s.bounds_max_m = {100.0, 1e4};
  s.heading_noise_rad_per_sqrt_s = 0.0;
  const World open({}, 0.0);
  const double max_turn = s.max_turn_rate_deg_per_s * std::numbers::pi / 180.0;
  int walks_turning = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    std::mt19937_64 rng(seed);
    const auto walk = target_random_walk(s, open, 1.0, 200, rng);
    for (std::size_t k = 1; k + 1 < walk.size(); ++k) {
      const double turn = std::abs(step_turn(walk, k));
      if (turn == 0.0) continue;
      ++walks_turning;
      EXPECT_LE(turn, 0.5 * max_turn + 1e-12) << "seed " << seed << " slot " << k;
      break;
    }
  }
  EXPECT_GE(walks_turning, 10);  // about half the start headings face the wall (cos > 0.5 reaches it in 200 s)
}

// A sample's velocity is the target's velocity at the sample's time: speed along the tangent of the
// smooth path through the samples, which bisects the steps before and after the sample (the tangent at
// the middle point of the circle through three consecutive samples). The previous convention gave each
// sample the velocity of the step flown after it (the mean over [t_k, t_k+1]), which holds the turn
// made after t_k: half a turn (up to 4 deg at the limit) off the tangent, so this test fails on it; it
// stays reachable as target.sample_velocity "next_step", with the same path (same draws). Default city,
// 20 seeds x 300 slots; round-off allowance 1e-9 rad / 1e-9 m.
TEST(TargetRandomWalk, SampleVelocityIsTheTangentOfThePathThroughTheSamples) {
  const Scenario sc;
  ASSERT_EQ(sc.target.sample_velocity, TargetSettings::SampleVelocity::kTangent);
  const World w(sc.buildings, 0.0);
  TargetSettings next_step = sc.target;
  next_step.sample_velocity = TargetSettings::SampleVelocity::kNextStep;
  int turning = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed), rng_next(seed);
    const auto walk = target_random_walk(sc.target, w, 1.0, 300, rng);
    const auto old = target_random_walk(next_step, w, 1.0, 300, rng_next);
    ASSERT_EQ(walk.size(), old.size());
    for (std::size_t k = 0; k < walk.size(); ++k) {
      ASSERT_NEAR((walk[k].position_m - old[k].position_m).norm(), 0.0, 1e-9) << "seed " << seed << " slot " << k;
      ASSERT_NEAR(walk[k].velocity_mps.norm(), sc.target.speed_mps, 1e-12);
      if (k + 1 < walk.size()) {
        // "next_step": the step's own velocity.
        const Eigen::Vector3d step = walk[k + 1].position_m - walk[k].position_m;
        ASSERT_NEAR((old[k].velocity_mps - step).norm(), 0.0, 1e-9) << "seed " << seed << " slot " << k;
      }
      if (k == 0 || k + 1 >= walk.size()) continue;
      const double turn = step_turn(walk, k);
      if (std::abs(turn) > 4.0 * std::numbers::pi / 180.0) ++turning;
      const double bisector = step_heading(walk, k - 1) + 0.5 * turn;
      const double h = std::atan2(walk[k].velocity_mps.y(), walk[k].velocity_mps.x());
      ASSERT_NEAR(std::remainder(h - bisector, 2 * std::numbers::pi), 0.0, 1e-9) << "seed " << seed << " slot " << k;
    }
  }
  // Turns above 4 deg (2 deg between the conventions) are common, so the check above is not vacuous.
  EXPECT_GT(turning, 300);
}

// No heading at the start leaves room for the limit-turn circle: a clear error, not abrupt turns. The
// 20 m corridor is narrower than the 21.5 m circle at 8 deg/s; at 45 deg/s (radius 1.96 m) it has room.
TEST(TargetRandomWalk, StartWithoutRoomToTurnIsRejected) {
  TargetSettings s;
  s.start_m = {50.0, 10.0, 10.0};
  s.bounds_min_m = {0.0, 0.0};
  s.bounds_max_m = {100.0, 20.0};
  const World open({}, 0.0);
  std::mt19937_64 rng(1);
  EXPECT_THROW(target_random_walk(s, open, 1.0, 10, rng), InputError);
  EXPECT_THROW(check_target_start(s, {}, 1.0, "test"), InputError);
  s.max_turn_rate_deg_per_s = 45.0;
  EXPECT_NO_THROW(check_target_start(s, {}, 1.0, "test"));
  EXPECT_EQ(target_random_walk(s, open, 1.0, 10, rng).size(), 10u);
}

}  // namespace
}  // namespace drn::sim
