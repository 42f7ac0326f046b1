#pragma once
// The simulated world: buildings as boxes, line of sight by segment-box slab tests, and the target's
// random walk through the streets.
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "drn/planning/environment.hpp"
#include "drn/sim/scenario.hpp"

namespace drn::sim {

/// Buildings and the queries the radars, the planner and the target need. Line of sight is blocked by
/// a building's interior only (a radar on a roof or a target touching a wall is still seen); flight
/// segments keep `flight_clearance_m` from every building. Immutable, shared by threads.
class World final : public planning::PlanningEnvironment {
 public:
  World(const std::vector<Building>& buildings, double flight_clearance_m);
  bool line_of_sight(const Eigen::Vector3d& a_m, const Eigen::Vector3d& b_m) const override;
  bool segment_is_free(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const override;
  /// True if p is within `clearance_m` of a building (or inside one) or below the ground.
  bool blocked_point(const Eigen::Vector3d& p_m, double clearance_m) const;
  const std::vector<Building>& buildings() const { return buildings_; }

 private:
  std::vector<Building> buildings_;
  planning::BoxWorld boxes_;
};

/// One sample of the true target state.
struct TargetSample {
  double time_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
};

/// The article's target: a random walk at constant speed. Each slot the heading (horizontal direction)
/// takes a Gaussian increment N(0, sigma^2 dt) and the target moves speed * dt along it at its constant
/// altitude. A heading whose next step, or whose point 4 steps ahead, would enter a building (closer
/// than the clearance) or leave the bounds is turned instead by the smallest multiple of 15 deg (left
/// first, then right) that is free, so the target walks the streets and turns gradually at corners
/// (then only the next step is required free); with no free direction it stops for that slot.
/// velocity_mps of sample k is the velocity over [t_k, t_k+1] (constant speed), of the last sample the
/// previous one's. Deterministic for the generator's state.
std::vector<TargetSample> target_random_walk(const TargetSettings& settings, const World& world, double slot_s,
                                             int slots, std::mt19937_64& rng);

/// Splitmix64: derives independent seeds (per run, per stream) from one seed.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream);

}  // namespace drn::sim
