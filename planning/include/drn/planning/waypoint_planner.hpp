#pragma once
// Information-seeking navigation of one UAV radar (the article's equation (1)): from its local view
// (its own pose, the other radars' last known poses, its predicted target state), a UAV picks its next
// waypoint l_i(k+1) to maximise a criterion C of the posterior information of the target,
//   l_i(k+1)* = argmax C( I_prior(P(k+1|k)) + sum_{j != i} I_j(l_j) + I_i(l_i(k+1)) )
// subject to:
//   kinematics  |l - l_i| <= v_max dt  and  |(l - l_i)/dt - v_i| <= a_max dt   (one slot of dt),
//   altitude    z_min <= l_z <= z_max,
//   separation  |l - l_j| >= d_sep for every other UAV j, and (guard) >= d_sep + r_j, r_j: how far j
//               may be from the position given, PlannedRadar::position_uncertainty_m,
//   safety      |l - p_target| >= d_safe (3-D, from the predicted target position),
//   obstacles   the segment l_i -> l is free (environment callback),
//   braking     (keep_braking_distance, a look-ahead) the straight braking path from l with the new
//               velocity, |v|^2 / (2 a_max) long, is free, inside the altitude band, d_safe +
//               |v_target| (|v| / a_max + dt) from the predicted target (it moves while the UAV
//               brakes), and d_sep + r_j from the braking path of every other UAV (from its given
//               position and velocity, same a_max). While this holds for all, braking at a_max is a
//               feasible move for every UAV at once (each new braking path lies inside the last), so
//               nothing that stands still, and no UAV that keeps to the same rule, can trap a UAV.
//
// Solver (deterministic, no allocation per call):
//   1. Candidates, in a fixed order: hold and brake unrepaired, then repaired: hold (l = l_i), brake
//      (decelerate at a_max along v_i), coast
//      (l = l_i + v_i dt), the centre of the sampling ball, then sphere_directions Fibonacci-sphere
//      directions x the step fractions, then ring_directions horizontal directions x the step
//      fractions. The sampling ball is the smaller of the speed ball (centre l_i, radius v_max dt) and
//      the acceleration ball (centre l_i + v_i dt, radius a_max dt^2); it covers the reachable set.
//   2. Each candidate is repaired (altitude clipped; pushed horizontally out of the safety and
//      separation spheres; projected exactly onto the reachable set; twice over) and then checked
//      exactly, with no tolerance: repair places points 1e-9 m/m inside the constraints it enforces and
//      puts candidates on the active constraints, where the optimum usually lies. If no candidate is
//      feasible, the pattern is tried again without the pushes (they can push into obstacles).
//   3. Feasibility tiers, the first non-empty one is used: 0 = every constraint; 1 = without the
//      braking-path separation from other UAVs (braking_margin_kept = false); 2 = also without the
//      separation guard r_j, i.e. d_sep from the others' given positions only (separation_guard_kept =
//      false); 3 = the hard constraints only: there the point of least look-ahead and guard violation
//      is taken, not the most informative one (out of trouble first), and not refined. The best
//      candidate of tiers 0-2 is refined within its tier.
//   4. Pattern search (compass steps +-x, +-y, +-z, each repaired and checked, staying in the tier)
//      from the best candidate: move to the best strict improvement of the six, else halve the step,
//      from refine_initial_step_fraction * (ball radius) down to refine_min_step_m, at most
//      refine_max_evaluations trials.
//   Tie-break: a candidate replaces the best if its value exceeds the best by more than
//   tie_tolerance * max(1, |best|); within that tolerance the one with the shorter displacement wins
//   (by more than 1e-9 m), and otherwise the earlier in the fixed order stays. Refinement accepts only
//   strict improvements (by more than the tolerance). So equal-information choices (a target nobody
//   can see) resolve to the least motion: hold when hold is feasible.
// Fallbacks (never NaN):
//   - no candidate meets the hard constraints: the candidate of least kinematic violation (0 unless the
//     UAV starts faster than v_max + a_max dt), then least hard violation (metres; a blocked segment
//     counts kBlockedSegmentViolation_m), then least look-ahead and guard violation, then displacement,
//     then order; status kInfeasible, PlanResult::constraint_violation_m (the hard violation) > 0;
//   - every feasible candidate gives the same criterion (nobody sees the target, e.g. it is inside a
//     building): the least motion, status kNoInformationGain, no refinement;
//   - target prediction not finite: no information, no safety sphere; least feasible motion;
//     status kInvalidTarget;
//   - a UAV's own pose not finite: drn::InputError (a caller bug, not a geometry).
#include <span>
#include <vector>

#include <Eigen/Core>

#include "drn/planning/environment.hpp"
#include "drn/planning/fisher_information.hpp"
#include "drn/planning/noise_models.hpp"

namespace drn::planning {

struct PlannerConfig {
  double slot_s = 1.0;                       ///< dt between waypoints (s)
  double max_speed_mps = 10.0;               ///< v_max (m/s)
  double max_acceleration_mps2 = 4.0;        ///< a_max (m/s^2); +infinity = no acceleration limit
  double min_altitude_m = 10.0;              ///< z_min (m, ENU up)
  double max_altitude_m = 120.0;             ///< z_max (m)
  double min_separation_m = 5.0;             ///< d_sep between UAVs (m)
  double target_safety_distance_m = 50.0;    ///< d_safe from the predicted target (m), the article's 50 m
  bool keep_braking_distance = true;         ///< see the braking constraint above (needs finite a_max)
  Criterion criterion = Criterion::kD;
  InformationBlock block = InformationBlock::kPosition;
  double eigenvalue_floor = kDefaultEigenvalueFloor;
  int sphere_directions = 48;                ///< Fibonacci-sphere directions (>= 0)
  int ring_directions = 16;                  ///< horizontal directions (>= 0)
  std::vector<double> step_fractions{1.0 / 3.0, 2.0 / 3.0, 1.0};  ///< of the sampling-ball radius, in (0, 1]
  double refine_initial_step_fraction = 0.25;  ///< of the sampling-ball radius, in (0, 1]
  double refine_min_step_m = 0.01;           ///< pattern search stops below this step (m), > 0
  int refine_max_evaluations = 120;          ///< >= 0 (0 = no refinement)
  double tie_tolerance = 1e-9;               ///< relative, >= 0
};

/// Another radar of the network as this UAV last heard of it.
struct PlannedRadar {
  RadarGeometry geometry;               ///< last known position/velocity and sensing
  double position_uncertainty_m = 0.0;  ///< radius around the last known position it may be in (m)
  /// True if that UAV decides after this one within the slot and sees this one's choice (kSequential):
  /// then keeping away is its job too, and the separation from it is only a guard (tiers 0-1), not a
  /// hard constraint.
  bool plans_after = false;
};

/// The target as predicted for the time of the next measurements, s(k+1|k), and its covariance.
struct TargetPrediction {
  StateVector state = StateVector::Zero();
  StateMatrix covariance = StateMatrix::Identity();
  double rcs_m2 = 0.1;
};

struct PlanningProblem {
  RadarGeometry self;                  ///< this UAV now: position, velocity (used by the limits), sensing
  std::span<const PlannedRadar> others;  ///< other radars (UAVs and fixed), last known
  TargetPrediction target;
  /// Which of `others` are UAVs the separation applies to (others[j] with j < separation_count);
  /// the remaining ones (fixed radars) only contribute information. Default: all.
  int separation_count = -1;
};

enum class PlanStatus {
  kOptimised,          ///< best feasible waypoint found (and refined)
  kNoInformationGain,  ///< every feasible candidate gives the same criterion: least motion (hold if feasible)
  kInfeasible,         ///< no candidate satisfies every constraint: least-violation move returned
  kInvalidTarget,      ///< target prediction not finite: treated as unknown, least feasible motion
};
const char* to_string(PlanStatus s);

struct PlanResult {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  ///< next waypoint l_i(k+1) (world ENU, m)
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  ///< (position - current) / dt
  PlanStatus status = PlanStatus::kOptimised;
  double criterion_value = 0.0;       ///< criterion at the chosen waypoint (finite)
  double hold_criterion_value = 0.0;  ///< criterion if it held position (whether or not hold is feasible)
  double constraint_violation_m = 0.0;  ///< 0 unless kInfeasible
  bool braking_margin_kept = true;    ///< false if the braking look-ahead had to be given up this slot
  bool separation_guard_kept = true;  ///< false if only d_sep (without the r_j guard) could be kept
  int evaluations = 0;                ///< candidates and refinement trials evaluated
};

/// How far a waypoint is from satisfying the constraints (m; each term the distance by which a
/// constraint is missed, summed). hard_m: kinematics, altitude, separation d_sep from the others'
/// given positions, safety, obstacles; guard_m: the extra separation by the others' uncertainty radii
/// r_j; braking_m and braking_separation_m: the braking look-ahead.
struct ConstraintViolation {
  double hard_m = 0.0;
  double kinematic_m = 0.0;            ///< the speed and acceleration part of hard_m
  double guard_m = 0.0;
  double braking_m = 0.0;              ///< look-ahead: altitude, obstacles, target
  double braking_separation_m = 0.0;   ///< look-ahead: other UAVs' braking paths
};

/// Violation charged to a candidate whose segment meets an obstacle (m). Large, so any move that
/// stays clear of buildings is preferred, whatever else it violates.
inline constexpr double kBlockedSegmentViolation_m = 1e3;
/// Violation charged when only the braking path meets an obstacle (m).
inline constexpr double kBlockedBrakingViolation_m = 1e2;

class WaypointPlanner {
 public:
  /// `noise` and `environment` are borrowed and must outlive the planner; environment may be null
  /// (open sky). Throws drn::ConfigError naming the field if the configuration is invalid.
  WaypointPlanner(const PlannerConfig& config, const MeasurementNoiseModel& noise,
                  const PlanningEnvironment* environment);

  /// Solves one UAV's problem. Deterministic; const, so one planner serves many UAVs and threads.
  PlanResult plan(const PlanningProblem& problem) const;

  /// Constraint violation (m) of moving from problem.self to next_position_m (hard_m == 0: feasible).
  ConstraintViolation constraint_violation(const PlanningProblem& problem, const Eigen::Vector3d& next_position_m) const;

  /// Criterion of the posterior information if this UAV were at position_m (velocity from the move).
  double criterion_at(const PlanningProblem& problem, const Eigen::Vector3d& position_m) const;

  const PlannerConfig& config() const { return config_; }

 private:
  struct Context;
  void make_context(const PlanningProblem& problem, Context& ctx) const;
  double evaluate(const Context& ctx, const Eigen::Vector3d& p) const;
  ConstraintViolation violation(const Context& ctx, const Eigen::Vector3d& p) const;
  Eigen::Vector3d repair(const Context& ctx, const Eigen::Vector3d& p, bool push_out = true) const;

  PlannerConfig config_;
  const MeasurementNoiseModel* noise_;
  const PlanningEnvironment* environment_;
  std::vector<Eigen::Vector3d> sphere_;  ///< unit directions, fixed order
  std::vector<Eigen::Vector3d> ring_;
};

/// Where another UAV, last known as `last_known` age_s seconds ago (>= 0), may be at the next waypoint
/// time, assuming it has this planner's limits: centred on its coasting position
/// p + v (age_s + dt), within radius min(a_max T (T + dt) / 2, (v_max + |v|) T), T = age_s + dt
/// (the first bounds the effect of per-slot velocity changes of at most a_max dt, the second the
/// speed limit). Keeping d_sep from this ball keeps d_sep from wherever that UAV goes.
PlannedRadar predicted_radar(const RadarGeometry& last_known, double age_s, const PlannerConfig& config);

/// Every UAV of a network planned from one shared view (the same target prediction for all).
enum class NetworkPlanMode {
  kSimultaneous,  ///< all decide at once from the current poses (the article's local view)
  kSequential,    ///< in index order, each sees the waypoints chosen by those before it (coordinated)
};

struct NetworkMember {
  RadarGeometry geometry;  ///< current pose and sensing of UAV i
};

/// Plans uavs[i] for all i into out[i] (out.size() == uavs.size(), else std::invalid_argument).
/// `fixed_radars` contribute information only (no separation). The other UAVs are seen as:
///   kSequential, already planned this slot: at their new waypoints, exactly;
///   kSequential, planning later in the slot: at their current poses, plans_after = true (only their
///     braking paths are kept clear: they see this UAV's choice and keep away themselves);
///   otherwise, guard_reachable_sets = true: predicted_radar(pose, 0, config) (coasting position, with
///     the radius of their reachable set: the separation then holds between the new waypoints
///     whatever those UAVs choose);
///   otherwise, guard_reachable_sets = false: at their current poses, exactly (the article's local
///     view; the separation holds against the poses each UAV planned from, not necessarily between
///     the new waypoints).
/// `scratch` is reused between calls to avoid allocation.
void plan_network(const WaypointPlanner& planner, std::span<const NetworkMember> uavs,
                  std::span<const RadarGeometry> fixed_radars, const TargetPrediction& target,
                  NetworkPlanMode mode, bool guard_reachable_sets, std::span<PlanResult> out,
                  std::vector<PlannedRadar>& scratch);

}  // namespace drn::planning
