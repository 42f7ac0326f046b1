#pragma once
// The simulated world: buildings as boxes, line of sight by segment-box slab tests, and the target's
// random walk through the streets.
#include <cstdint>
#include <random>
#include <string>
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

/// The article's target: a random walk at constant speed and altitude, smooth at all times. Each slot
/// the heading (horizontal direction) takes a Gaussian increment N(0, sigma^2 dt) (the wander); if the
/// look-ahead stretch along it (look_ahead_m, sampled every step) is not free (a wall closer than the
/// clearance, the bounds), the target picks the nearest heading (5 deg grid, the side of its last
/// avoidance turn first) whose stretch is free and turns towards it by the fraction step / (free
/// distance left) of the heading error: gently when the wall is far, harder as it nears (a soft
/// reflection). The total turn of a slot never exceeds max_turn_rate_deg_per_s * dt, and the target
/// only takes steps after which one of its two circles of turning at that limit is free (inside the
/// bounds, clear of every building), the turn nearest the desired one; from such a state the limit turn
/// towards the free circle is always available, so it never needs a sharper turn or a stop (no abrupt
/// turn, whatever the walls). velocity_mps of sample k is the target's velocity at t_k: the speed along
/// the tangent of the smooth path through the samples, whose heading bisects the steps before and after
/// sample k (settings.sample_velocity "tangent"; "next_step": the velocity of the step over
/// [t_k, t_k+1], the previous convention). The path is the same either way. Deterministic for the
/// generator's state. Throws
/// drn::InputError naming `where` (e.g. "scenarios/x.json: target") if no heading at the start has a
/// free turning circle (see check_target_start).
std::vector<TargetSample> target_random_walk(const TargetSettings& settings, const World& world, double slot_s,
                                             int slots, std::mt19937_64& rng, const std::string& where = "target");

/// Throws drn::InputError naming `where` if no heading at settings.start_m leaves the target a free
/// circle of turning at its rate limit (radius step / (2 sin(max_turn / 2)), step = speed * slot_s):
/// such a start cannot be steered without abrupt turns. A target with zero speed always passes.
void check_target_start(const TargetSettings& settings, const std::vector<Building>& buildings, double slot_s,
                        const std::string& where);

/// Splitmix64: derives independent seeds (per run, per stream) from one seed.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream);

}  // namespace drn::sim
