#pragma once
// Information-seeking navigation of one UAV radar (the article's equation (1)): from its local view
// (its own pose, the other radars' last known poses, its predicted target state), a UAV picks its next
// waypoint l' = l_i(k+1) to maximise a criterion C of the posterior information of the target,
//   l' = argmax C( I_prior(P(k+1|k)) + sum_{j != i} I_j(l_j) + I_i(l') ),
// subject to a constraint set built to be RECURSIVELY FEASIBLE: whenever a UAV's state meets it, a
// move exists that meets it again (braking), for every UAV of the network at once.
//
// Notation: l, v = current position and velocity; v' = (l' - l) / dt; dt = slot_s; a = a_max;
// B(l', v') = the braking path, the straight segment from l' to l' + v' |v'| / (2a) (the continuous
// stopping distance; braking at a in slots of dt stays on it, each slot's braking path inside the
// last, since (s - a dt) dt + (s - a dt)^2 / (2a) = (s^2 - a^2 dt^2) / (2a) <= s^2 / (2a));
// b_k(l', v') = the waypoints of braking at a in slots of dt: b_0 = l', speed s_{k+1} =
// max(0, s_k - a dt), b_{k+1} = b_k + s_{k+1} dt v'/|v'|, up to the first at rest (all on B);
// T = predicted target position (problem.target);
// V = max(target_max_speed_mps, |predicted target velocity|); eps = kLookAheadMargin_m.
//
// HARD constraints (the ones promised; PlanResult::status != kInfeasible means every one holds,
// with no tolerance):
//   H1 speed        |l' - l| <= v_max dt
//   H2 acceleration |v' - v| <= a_max dt
//   H3 altitude     z_min <= l'_z <= z_max
//   H4 buildings    the flown segment l -> l' is free (PlanningEnvironment::segment_is_free)
//   H5 separation   per other UAV j, by its PlannedRadar::separation_rule (q_j = its given position):
//                   kSimultaneous  (j plans this slot from exactly the pose given, with this rule):
//                                  l' lies on this UAV's side of the plane P_ij, at least d_sep / 2
//                                  from it. P_ij is the perpendicular bisector of the closest points
//                                  of the two CURRENT braking paths, computed from the pair in a
//                                  canonical order so both UAVs get the same plane; j keeps its own
//                                  side, so the new waypoints (and the whole flown segments) are
//                                  >= d_sep apart whatever j chooses among its own feasible moves.
//                   kDecidedBefore (j has already chosen; geometry = its new waypoint and velocity):
//                                  |l' - q_j| >= d_sep.
//                   kDecidesAfter  (j decides later this slot and sees this choice): none here (it
//                                  keeps away itself); only L2 below, which keeps its braking open.
//                   kReachableSet  (j's next waypoint is only known to lie within r_j =
//                                  position_uncertainty_m of q_j, e.g. an old report, see
//                                  predicted_radar): |l' - q_j| >= d_sep + r_j, the reserved zone.
//   H6 safety       |l' - T| >= d_safe.
// LOOK-AHEAD constraints (the invariant that makes H1-H6 recursively feasible):
//   L1 the braking path B(l', v') is free of buildings and its end is inside the altitude band;
//   L2 kSimultaneous: all of B(l', v') is >= d_sep / 2 + eps from P_ij on this UAV's side;
//      kDecidedBefore: dist(B(l', v'), B(q_j, v_j)) >= d_sep + eps (j's new braking path);
//      kDecidesAfter:  dist(B(l', v'), B(q_j, v_j)) >= d_sep + eps (j's current braking path);
//      kReachableSet:  nothing (j's behaviour is not known: no promise is possible);
//   L3 target reserve: |b_k(l', v') - T| >= d_safe + V dt (k + 1) + eps for every k.
// Why it is recursively feasible: if (l, v) met L1-L3 last slot, braking at a_max (l' on B(l, v),
// v' = v - min(|v|, a dt) v/|v|) meets H1-H4 (on the old braking path, speed and acceleration in
// bounds) and L1 (its path inside the old one); H5/L2: the braking paths of all UAVs are pairwise
// >= d_sep + 2 eps apart (kSimultaneous: each on its side of the plane; sequential: checked pairwise)
// and the bisector of two sets that far apart leaves each >= d_sep / 2 + eps on its side, so
// braking is inside again; H6/L3: when the predicted target moves at most V dt per slot (the
// assumption behind V), b_{k+1} is >= d_safe + V dt (k + 1) from the new T; braking's waypoints are
// the old b_1, b_2, ..., so that is H6 for its waypoint b_1 and L3 for its sequence. Only at rest does braking
// stop helping against a target that keeps coming: there L3 needs a retreat (moving away at >= V),
// which exists in open space (v_max > V) but not in a dead end (a courtyard, under the altitude
// floor); then the escape tier below runs away while H1-H6 still hold for n + 1 more slots. So
// H1-H5 are guaranteed for every UAV of a network that starts meeting L1-L2 and plans with the same
// rule from exact poses; H6 is guaranteed while the target cannot corner a UAV (measured in
// tests/planning/test_planner_constraints.cpp: 0 of 36000 UAV-steps around a random-walk target in a
// city of blocks up to 70 m, 6 of 108000 on 30 other seeds (one UAV parked by tier 0 at the target
// reserve in front of a block, too far from its corner to get round it), reported kInfeasible; a
// target chasing the nearest UAV corners one more often, always reported kInfeasible);
// with kReachableSet neighbours nothing is guaranteed about them (see the fallback).
//
// Solver (deterministic; no allocation per call once a thread has planned for a network that large):
//   1. Candidates, in a fixed order: hold and brake unrepaired, then repaired: hold, brake, coast
//      (l + v dt), the centre of the sampling ball, sphere_directions Fibonacci-sphere directions x
//      the step fractions, ring_directions horizontal directions x the step fractions. The sampling
//      ball is the smaller of the speed ball (centre l, radius v_max dt) and the acceleration ball
//      (centre l + v dt, radius a_max dt^2); it covers the reachable set.
//   2. Repair: altitude clipped; pushed horizontally out of the safety sphere (radius d_safe + V dt,
//      the at-rest reserve) and the separation spheres, onto this UAV's side of each plane P_ij;
//      projected exactly onto the reachable set; twice over; points end 1e-9 m/m inside what repair
//      enforces. If no candidate meets H1-H6, the pattern is tried again without the pushes.
//   3. Tiers, the first non-empty one is used:
//      0 = H1-H6 and L1-L3: the most informative point, refined;
//      1 = H1-H6 and L1-L2 (target reserve lost: escape): the best flee margin, the least distance
//          to the target, less V dt per slot, along a flee path from the candidate (accelerating
//          away from the target, in 3-D or horizontally, within the altitude band; a path stops
//          at the first building it meets, and when one of those two does, horizontal directions
//          turned 45, 90, 135 degrees either side are tried too, so a UAV against a wall slides
//          along it instead of scoring a flight through it; other UAVs not modelled there); a
//          stopped UAV near a target that keeps coming must run;
//      2 = H1-H6 only (the look-ahead was already broken, e.g. an infeasible start, or a
//          kReachableSet neighbour): least L1 shortfall first, then least L2 + L3, then least motion;
//      otherwise the fallback below.
//   4. Pattern search in tier 0 (compass steps +-x, +-y, +-z, repaired, staying in tier 0) from the
//      best candidate: move to the best strict improvement, else halve the step, from
//      refine_initial_step_fraction * (ball radius) down to refine_min_step_m, at most
//      refine_max_evaluations trials.
//   5. Blind plateau (tier 0, valid target, and this UAV's own radar gives no information from ANY
//      tier-0 candidate: the target is out of its line of sight or beyond its detection range from
//      everywhere it can reach this slot; add_radar_information is all-or-nothing, so the criterion
//      is the same, the neighbours' and the prior's, at every candidate). The tier-0 score becomes the
//      closeness -|l'_xy - T_xy|, minus the GROUND range (same candidates, same tie-break, same
//      pattern search), i.e. the closest horizontal approach to the predicted target that meets
//      H1-H6 and L1-L3; ties (vertical moves) go to the least motion, so the UAV keeps its altitude.
//      Why: the least motion would hold the UAV there for good (at rest its reach, a_max dt^2, is
//      smallest, and the criterion never points out of the plateau), while closing the ground range
//      shortens the range (beyond detection) and, for a radar above the roofs, steepens the line of
//      sight over the building that hides the target. (Closing the slant range instead moves along
//      the blocked line of sight, keeping its elevation, and first sinks to the altitude floor.) L3
//      stops the approach at the target reserve (about d_safe + V dt at rest). Lexicographic on
//      purpose: it changes no decision where any candidate sees the target (a surrogate information
//      mixed into the criterion would, and would need a noise law where the model says there is no
//      detection).
//   Tie-break: a candidate replaces the best if its score exceeds the best by more than
//   tie_tolerance * max(1, |best|); within that, the one with the shorter displacement wins (by more
//   than 1e-9 m), and otherwise the earlier in the fixed order stays. So equal scores resolve to the
//   least motion: hold when hold is feasible (a blind UAV already at its closest approach holds).
// Fallback when no candidate meets H1-H6 (the inputs are infeasible: the UAV starts inside d_safe or
// inside another's separation, faster than v_max + a dt, or with a blocked braking path), status
// kInfeasible: the candidate that first keeps the vehicle's own limits (least H1-H2 violation: 0
// unless it starts faster than v_max + a dt), then least H3-H4 violation, then least L1 shortfall
// (never trade a crash into a building next slot for distance now), then the least WORST
// relative violation w(l') = max(0, d_safe - |l' - T|, max_j (H5 shortfall of j)) (m; the move that
// reduces the worst violation fastest), then least look-ahead shortfall, then least motion. Since
// hold and brake are candidates, w(l') <= w(brake), i.e. <= w(l) whenever the UAV can stop within
// the slot (|v| <= a dt) and its H3-H4 and L1 are met: it never worsens the violation it can avoid.
// Other outcomes (never NaN):
//   - this UAV sees the target from no tier-0 candidate (step 5; e.g. it is inside a building, or
//     behind one as seen from here): the closest approach, status kNoInformationGain,
//     own_information_candidates 0;
//   - every tier-0 candidate gives the same criterion although the own radar contributes (the
//     information is negligible against the prior, to tie_tolerance): the least motion, status
//     kNoInformationGain, no refinement;
//   - target prediction not finite: no information, no safety constraint, least feasible motion;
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
  /// V (m/s): how far the predicted target position may move between two plans, per second (its
  /// speed plus the filter's corrections); the planner uses max(V, |predicted velocity|). 3 m/s:
  /// twice the article's 1.5 m/s target. 0 for a target known to stand still.
  double target_max_speed_mps = 3.0;
  /// false: no look-ahead (L1-L3 see the UAV as stopping at once; nothing recursive is promised).
  bool keep_braking_distance = true;
  Criterion criterion = Criterion::kD;
  InformationBlock block = InformationBlock::kPosition;
  /// What a radar's radial-velocity component contributes (RadialVelocityInformation; kFull = the
  /// EKF's Jacobian). kVelocityOnly with kPositionVelocity: the planner also seeks line-of-sight
  /// directions that tell the target velocity; only sensible with a Doppler error that grows with the
  /// range (a constant one makes that information free at any distance: ArticleNoiseParameters).
  RadialVelocityInformation radial_velocity = RadialVelocityInformation::kFull;
  double eigenvalue_floor = kDefaultEigenvalueFloor;
  int sphere_directions = 48;                ///< Fibonacci-sphere directions (>= 0)
  int ring_directions = 16;                  ///< horizontal directions (>= 0)
  std::vector<double> step_fractions{1.0 / 3.0, 2.0 / 3.0, 1.0};  ///< of the sampling-ball radius, in (0, 1]
  double refine_initial_step_fraction = 0.25;  ///< of the sampling-ball radius, in (0, 1]
  double refine_min_step_m = 0.01;           ///< pattern search stops below this step (m), > 0
  int refine_max_evaluations = 120;          ///< >= 0 (0 = no refinement)
  double tie_tolerance = 1e-9;               ///< relative, >= 0
};

/// How the separation from another UAV is kept (H5 and L2 in the header comment).
enum class SeparationRule {
  kReachableSet,   ///< its next waypoint lies within position_uncertainty_m of the position given
  kSimultaneous,   ///< it plans this slot, with this rule, from exactly the pose given (shared plane)
  kDecidedBefore,  ///< pose given = its new waypoint and velocity, already chosen this slot
  kDecidesAfter,   ///< it decides later this slot from the pose given and sees this UAV's choice
};
const char* to_string(SeparationRule r);

/// Another radar of the network as this UAV last heard of it.
struct PlannedRadar {
  RadarGeometry geometry;               ///< last known position/velocity and sensing
  /// kReachableSet only: radius r_j around geometry's position in which its next waypoint lies (m).
  double position_uncertainty_m = 0.0;
  SeparationRule separation_rule = SeparationRule::kReachableSet;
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
  kOptimised,          ///< H1-H6 met (best of its tier; tier 0 refined)
  kNoInformationGain,  ///< tier 0 with a flat criterion: closest approach to the target if the UAV's own
                       ///< radar sees it from no candidate, else (equal values) least motion
  kInfeasible,         ///< no candidate meets H1-H6: the fallback (least worst violation) returned
  kInvalidTarget,      ///< target prediction not finite: treated as unknown, least feasible motion
};
const char* to_string(PlanStatus s);

struct PlanResult {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  ///< next waypoint l_i(k+1) (world ENU, m)
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  ///< (position - current) / dt
  PlanStatus status = PlanStatus::kOptimised;
  double criterion_value = 0.0;       ///< criterion at the chosen waypoint (finite)
  double hold_criterion_value = 0.0;  ///< criterion if it held position (whether or not hold is feasible)
  double constraint_violation_m = 0.0;  ///< H1-H6 violation (hard_m) of the waypoint; 0 unless kInfeasible
  double worst_violation_m = 0.0;     ///< w(waypoint) (see the fallback); 0 unless kInfeasible
  int tier = 0;                       ///< 0-2 as in the header comment; 3 = fallback (kInfeasible)
  bool braking_margin_kept = true;    ///< L1-L2 met (tier <= 1)
  bool target_reserve_kept = true;    ///< L3 met too (tier 0)
  bool separation_guard_kept = true;  ///< H5 met (kept for older callers; false only when kInfeasible)
  int evaluations = 0;                ///< candidates and refinement trials evaluated
  /// Tier-0 candidates (before refinement) at which this UAV's own radar gives information about the
  /// predicted target; 0 in tier 0 with a valid target = the blind plateau (closest approach, see the
  /// header comment). 0 as well in the other tiers and with an invalid target (not counted there).
  int own_information_candidates = 0;
};

/// How far a waypoint is from the constraints (m; each term the distance by which a constraint is
/// missed, summed; see the header comment). hard_m == 0 <=> H1-H6 all met.
struct ConstraintViolation {
  double hard_m = 0.0;                 ///< H1-H6
  double kinematic_m = 0.0;            ///< H1-H2, part of hard_m
  double vehicle_m = 0.0;              ///< H3-H4, part of hard_m (a blocked segment: kBlockedSegmentViolation_m)
  double worst_relative_m = 0.0;       ///< w: the largest single H5/H6 shortfall
  double braking_m = 0.0;              ///< L1 (a blocked braking path: kBlockedBrakingViolation_m)
  double braking_separation_m = 0.0;   ///< L2
  double target_reserve_m = 0.0;       ///< L3
};

/// Margin by which the look-ahead L2-L3 is kept beyond what H5-H6 need next slot (m), so that
/// round-off in recomputing planes and paths never turns the braking move infeasible.
inline constexpr double kLookAheadMargin_m = 1e-6;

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
  /// Criterion at p; *own_components (if given) = the components this UAV's own radar contributed there.
  double evaluate(const Context& ctx, const Eigen::Vector3d& p, int* own_components = nullptr) const;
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
  kSimultaneous,  ///< all decide at once from the current poses (the article's local view): kSimultaneous rule
  kSequential,    ///< in index order, each sees the waypoints chosen by those before it (coordinated)
  kSimultaneousReachableSets,  ///< all at once, each keeping d_sep + r from the others' reachable
                               ///< sets (predicted_radar): no plane agreement, no recursive promise
};
const char* to_string(NetworkPlanMode m);

struct NetworkMember {
  RadarGeometry geometry;  ///< current pose and sensing of UAV i
};

/// Plans uavs[i] for all i into out[i] (out.size() == uavs.size(), else std::invalid_argument).
/// `fixed_radars` contribute information only (no separation). The other UAVs are seen as:
///   kSimultaneous: at their current poses, SeparationRule::kSimultaneous;
///   kSequential: those before i at their new waypoints (kDecidedBefore), those after at their current
///     poses (kDecidesAfter);
///   kSimultaneousReachableSets: predicted_radar(pose, 0, config) (kReachableSet).
/// The first two keep H1-H5 for the whole network from one slot to the next (header comment).
/// `scratch` is reused between calls to avoid allocation.
void plan_network(const WaypointPlanner& planner, std::span<const NetworkMember> uavs,
                  std::span<const RadarGeometry> fixed_radars, const TargetPrediction& target,
                  NetworkPlanMode mode, std::span<PlanResult> out, std::vector<PlannedRadar>& scratch);

}  // namespace drn::planning
