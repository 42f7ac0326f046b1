#include "drn/planning/waypoint_planner.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>

#include "drn/data/errors.hpp"

namespace drn::planning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string num(double v) { return std::to_string(v); }

void check(bool ok, const char* key, double value, const char* expected) {
  if (!ok) throw ConfigError(std::string("planner config: ") + key + " = " + num(value) + ", expected " + expected);
}

// Margin by which repaired points are placed inside every constraint, so that the exact checks (with
// no tolerance) accept them despite round-off: 1 nm per metre of scale.
double margin_for(double scale_m) { return 1e-9 * (1.0 + std::abs(scale_m)); }

// Pushes p horizontally (keeping its altitude) out of the ball (centre c, radius r); `fallback_from` gives
// the push direction when p is straight above or below c.
void push_out_horizontally(Eigen::Vector3d& p, const Eigen::Vector3d& c, double r, const Eigen::Vector3d& fallback_from) {
  const double dz = p.z() - c.z();
  if (std::abs(dz) >= r) return;
  const double rh = std::sqrt(r * r - dz * dz);
  Eigen::Vector2d h = p.head<2>() - c.head<2>();
  const double n = h.norm();
  if (n >= rh) return;
  if (n > 0.0) {
    h *= rh / n;
  } else {
    Eigen::Vector2d f = fallback_from.head<2>() - c.head<2>();
    h = f.norm() > 0.0 ? Eigen::Vector2d(f * (rh / f.norm())) : Eigen::Vector2d(rh, 0.0);
  }
  p.head<2>() = c.head<2>() + h;
}

// Closest points of the closed segments p1 -> q1 and p2 -> q2 (clamped line parameters, handling
// degenerate segments; Ericson, Real-Time Collision Detection, 5.1.9). Returns their distance.
double closest_points(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2,
                      const Eigen::Vector3d& q2, Eigen::Vector3d& c1, Eigen::Vector3d& c2) {
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  if (a <= 0.0 && e <= 0.0) {
    s = t = 0.0;
  } else if (a <= 0.0) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 0.0) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > 0.0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  c1 = p1 + d1 * s;
  c2 = p2 + d2 * t;
  return (c1 - c2).norm();
}

double segment_distance(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2,
                        const Eigen::Vector3d& q2) {
  Eigen::Vector3d c1, c2;
  return closest_points(p1, q1, p2, q2, c1, c2);
}

// End of the straight (continuous) braking path of a vehicle at p with velocity v braking at a;
// p itself without an acceleration limit (it stops at once).
Eigen::Vector3d braking_end(const Eigen::Vector3d& p, const Eigen::Vector3d& v, double a) {
  if (!std::isfinite(a)) return p;
  return p + v * (v.norm() / (2.0 * a));
}

// L3 shortfall: the waypoints b_0 = p, b_1, ... of braking at a in slots of dt from velocity v
// (speed s_{k+1} = max(0, s_k - a dt), b_{k+1} = b_k + s_{k+1} dt v/|v|, up to and including the
// first at rest) must be d_safe + V dt (k + 1) from the target t: braking one slot on is the same
// sequence without b_0, and the target comes at most V dt nearer. A speed below 1e-9 a dt counts as
// stopped, so the braking move (which brakes by a dt (1 - 1e-12)) continues the old sequence exactly
// instead of adding a slot of creeping. Returns max_k (need_k - |b_k - t|), clamped at 0.
double target_reserve_shortfall(const Eigen::Vector3d& p, const Eigen::Vector3d& v, double a, double dt,
                                const Eigen::Vector3d& t, double base_m, double per_slot_m) {
  double shortfall = std::max(0.0, base_m + per_slot_m - (p - t).norm());
  double speed = v.norm();
  if (!std::isfinite(a) || !(speed > 0.0)) return shortfall;
  const Eigen::Vector3d u = v / speed;
  const double dv = a * dt;
  Eigen::Vector3d b = p;
  for (int k = 1; speed > 0.0 && k < 100000; ++k) {
    speed -= dv;
    if (speed <= 1e-9 * dv) {
      speed = 0.0;  // at rest at b from slot k on
    } else {
      b += u * (speed * dt);
    }
    shortfall = std::max(shortfall, base_m + per_slot_m * (k + 1) - (b - t).norm());
  }
  return shortfall;
}

// Escape score (tier 1): along a flee path from p with velocity v, accelerating at a towards the
// velocity v_max e, for long enough to reach full speed and more, the least of |b_k - t| - V dt k
// (m): a bound on the distance to a target that closes at most V dt per slot, whatever it does; the
// best over the flee directions e. It prefers being far and already moving away (where the braking
// reserve L3 would prefer stopping: a target that keeps coming makes standing still the worst place
// to be). Directions e: straight away from the target t; horizontally away at constant altitude; and,
// with obstacles, the horizontal directions 45, 90 and 135 degrees either side of that (sliding
// along a wall or round a block's corner). The path keeps to the altitude band as a vehicle would
// (the vertical goal speed limited to what can still be braked before the floor or ceiling, sharing
// the acceleration budget), and it cannot pass through a building: a slot whose segment is not free
// ends the path there (the vehicle stays at its last free point while the target keeps closing
// V dt per slot). Without that, a UAV at the altitude floor with a wall behind it scored fleeing
// straight through the wall, and the moves that could still get it out (along the wall) looked no
// better than holding; it sat cornered inside d_safe. Other UAVs are ignored here; H1-H6 and L1-L2
// are still enforced on the move itself.
double flee_margin(const Eigen::Vector3d& p, const Eigen::Vector3d& v, const Eigen::Vector3d& t, double v_max, double a,
                   double dt, double target_speed, double z_min, double z_max, const PlanningEnvironment* environment) {
  const double dv = std::isfinite(a) ? a * dt : 2.0 * v_max;
  const int slots = 2 + static_cast<int>(std::ceil(2.0 * v_max / dv));
  // Rotations of the horizontal away direction (rad): 0 only in open sky.
  static constexpr double kTurns[] = {0.0, M_PI / 4, -M_PI / 4, M_PI / 2, -M_PI / 2, 3 * M_PI / 4, -3 * M_PI / 4};
  const int n_modes = environment != nullptr ? 1 + static_cast<int>(std::size(kTurns)) : 2;
  double best = -kInf;
  bool any_blocked = false;
  for (int mode = 0; mode < n_modes; ++mode) {
    // The turned directions only when a straight one met a building: in the open the score (and so
    // every decision) is the old one, and the segment tests are paid only near walls.
    if (mode >= 2 && !any_blocked) break;  // modes 0 and 1 are the two straight directions
    Eigen::Vector3d away = p - t;
    if (mode >= 1) {
      away.z() = 0.0;
      const double turn = kTurns[mode - 1];
      const double cs = std::cos(turn), sn = std::sin(turn);
      away = Eigen::Vector3d(cs * away.x() - sn * away.y(), sn * away.x() + cs * away.y(), 0.0);
    }
    const double n = away.norm();
    if (!(n > 0.0)) continue;
    const Eigen::Vector3d goal0 = away * (v_max / n);
    Eigen::Vector3d b = p, u = v;
    double least = (b - t).norm();
    bool blocked = false;
    for (int k = 1; k <= slots; ++k) {
      if (!blocked) {
        Eigen::Vector3d goal = goal0;
        if (std::isfinite(a)) {
          goal.z() = std::clamp(goal.z(), -std::sqrt(2.0 * a * std::max(0.0, b.z() - z_min)),
                                std::sqrt(2.0 * a * std::max(0.0, z_max - b.z())));
        }
        Eigen::Vector3d du = goal - u;
        const double m = du.norm();
        if (m > dv) du *= dv / m;
        u += du;
        const Eigen::Vector3d next = b + u * dt;
        if (environment != nullptr && !environment->segment_is_free(b, next)) {
          blocked = true;  // stays at b from here on
        } else {
          b = next;
        }
      }
      least = std::min(least, (b - t).norm() - target_speed * dt * k);
    }
    any_blocked = any_blocked || blocked;
    best = std::max(best, least);
  }
  return std::isfinite(best) ? best : 0.0;
}

// Horizontal distance from p to the predicted target t (m): the closeness of the blind plateau
// (header, step 5). Horizontal, not slant: closing the slant range moves along the line of sight,
// which keeps the building that blocks it on the line (and first sinks to the altitude floor), while
// closing the ground range at the same altitude both shortens the range and steepens the line of
// sight over the roofs.
double ground_range_m(const Eigen::Vector3d& p, const Eigen::Vector3d& t) { return (p - t).head<2>().norm(); }

Eigen::Vector3d project_to_ball(const Eigen::Vector3d& q, const Eigen::Vector3d& c, double r) {
  const Eigen::Vector3d d = q - c;
  const double n = d.norm();
  if (n <= r) return q;
  return c + d * (r / n);
}

// Lexicographic order of two poses (position, then velocity): which of a pair of UAVs is "first"
// when both compute their shared plane, so they compute it from the same arguments in the same order.
bool pose_before(const SensorState& a, const SensorState& b) {
  for (int k = 0; k < 3; ++k) {
    if (a.position_m[k] != b.position_m[k]) return a.position_m[k] < b.position_m[k];
  }
  for (int k = 0; k < 3; ++k) {
    if (a.velocity_mps[k] != b.velocity_mps[k]) return a.velocity_mps[k] < b.velocity_mps[k];
  }
  return false;
}

}  // namespace

const char* to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::kOptimised: return "optimised";
    case PlanStatus::kNoInformationGain: return "no_information_gain";
    case PlanStatus::kInfeasible: return "infeasible";
    case PlanStatus::kInvalidTarget: return "invalid_target";
  }
  return "?";
}

const char* to_string(SeparationRule r) {
  switch (r) {
    case SeparationRule::kReachableSet: return "reachable_set";
    case SeparationRule::kSimultaneous: return "simultaneous";
    case SeparationRule::kDecidedBefore: return "decided_before";
    case SeparationRule::kDecidesAfter: return "decides_after";
  }
  return "?";
}

const char* to_string(NetworkPlanMode m) {
  switch (m) {
    case NetworkPlanMode::kSimultaneous: return "simultaneous";
    case NetworkPlanMode::kSequential: return "sequential";
    case NetworkPlanMode::kSimultaneousReachableSets: return "simultaneous_reachable_sets";
  }
  return "?";
}

// What one other UAV asks of this one, prepared once per plan.
struct OtherUav {
  SeparationRule rule = SeparationRule::kReachableSet;
  bool known = false;                             ///< finite pose given (else ignored)
  Eigen::Vector3d q = Eigen::Vector3d::Zero();    ///< given position (m)
  Eigen::Vector3d q_stop = Eigen::Vector3d::Zero();  ///< end of its braking path from the pose given
  double hard_radius_m = 0.0;                     ///< kReachableSet / kDecidedBefore: |l' - q| >= this
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  ///< kSimultaneous: unit normal of P_ij towards this UAV
  double offset_m = 0.0;                          ///< kSimultaneous: normal . m (m = the plane's point)
};

struct WaypointPlanner::Context {
  const PlanningProblem* problem = nullptr;
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();  ///< current position (m)
  Eigen::Vector3d v0 = Eigen::Vector3d::Zero();  ///< current velocity (m/s)
  StateMatrix base_info = StateMatrix::Zero();   ///< prior + other radars
  bool target_valid = false;
  Eigen::Vector3d target_m = Eigen::Vector3d::Zero();
  double target_speed_mps = 0.0;                 ///< V
  double speed_radius_m = 0.0;                   ///< v_max dt
  Eigen::Vector3d accel_center_m = Eigen::Vector3d::Zero();  ///< p0 + v0 dt
  double accel_radius_m = kInf;                  ///< a_max dt^2
  double brake_accel_mps2 = kInf;                ///< a of the braking paths (kInf: no look-ahead)
  Eigen::Vector3d sample_center_m = Eigen::Vector3d::Zero();
  double sample_radius_m = 0.0;
  std::span<const OtherUav> others;
};

namespace {
// Per-thread scratch for the per-other data: allocated once per thread (grows to the largest network).
std::vector<OtherUav>& other_scratch() {
  thread_local std::vector<OtherUav> v;
  return v;
}
}  // namespace

WaypointPlanner::WaypointPlanner(const PlannerConfig& c, const MeasurementNoiseModel& noise,
                                 const PlanningEnvironment* environment)
    : config_(c), noise_(&noise), environment_(environment) {
  check(std::isfinite(c.slot_s) && c.slot_s > 0.0, "slot_s", c.slot_s, "a finite value > 0 (s)");
  check(std::isfinite(c.max_speed_mps) && c.max_speed_mps > 0.0, "max_speed_mps", c.max_speed_mps,
        "a finite value > 0 (m/s)");
  check(c.max_acceleration_mps2 > 0.0, "max_acceleration_mps2", c.max_acceleration_mps2,
        "a value > 0 (m/s^2), or infinity for no limit");
  check(std::isfinite(c.min_altitude_m), "min_altitude_m", c.min_altitude_m, "a finite altitude (m)");
  check(std::isfinite(c.max_altitude_m) && c.max_altitude_m >= c.min_altitude_m, "max_altitude_m", c.max_altitude_m,
        "a finite altitude >= min_altitude_m (m)");
  check(std::isfinite(c.min_separation_m) && c.min_separation_m >= 0.0, "min_separation_m", c.min_separation_m,
        "a finite value >= 0 (m)");
  check(std::isfinite(c.target_safety_distance_m) && c.target_safety_distance_m >= 0.0, "target_safety_distance_m",
        c.target_safety_distance_m, "a finite value >= 0 (m)");
  check(std::isfinite(c.target_max_speed_mps) && c.target_max_speed_mps >= 0.0, "target_max_speed_mps",
        c.target_max_speed_mps, "a finite value >= 0 (m/s)");
  check(std::isfinite(c.eigenvalue_floor) && c.eigenvalue_floor > 0.0, "eigenvalue_floor", c.eigenvalue_floor,
        "a finite value > 0");
  check(c.sphere_directions >= 0, "sphere_directions", c.sphere_directions, "a count >= 0");
  check(c.ring_directions >= 0, "ring_directions", c.ring_directions, "a count >= 0");
  check(c.sphere_directions + c.ring_directions > 0, "sphere_directions + ring_directions",
        c.sphere_directions + c.ring_directions, "at least one candidate direction");
  check(!c.step_fractions.empty(), "step_fractions (size)", 0.0, "at least one step fraction");
  for (double f : c.step_fractions) check(std::isfinite(f) && f > 0.0 && f <= 1.0, "step_fractions", f, "values in (0, 1]");
  check(std::isfinite(c.refine_initial_step_fraction) && c.refine_initial_step_fraction > 0.0 &&
            c.refine_initial_step_fraction <= 1.0,
        "refine_initial_step_fraction", c.refine_initial_step_fraction, "a value in (0, 1]");
  check(std::isfinite(c.refine_min_step_m) && c.refine_min_step_m > 0.0, "refine_min_step_m", c.refine_min_step_m,
        "a finite value > 0 (m)");
  check(c.refine_max_evaluations >= 0, "refine_max_evaluations", c.refine_max_evaluations, "a count >= 0");
  check(std::isfinite(c.tie_tolerance) && c.tie_tolerance >= 0.0, "tie_tolerance", c.tie_tolerance,
        "a finite value >= 0");

  // Fibonacci sphere: z evenly spaced in (-1, 1), longitude advancing by the golden angle, so the
  // directions cover the sphere evenly for any count, in a fixed order.
  const double golden_angle = M_PI * (3.0 - std::sqrt(5.0));
  sphere_.reserve(static_cast<std::size_t>(c.sphere_directions));
  for (int i = 0; i < c.sphere_directions; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / c.sphere_directions;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * i;
    sphere_.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  ring_.reserve(static_cast<std::size_t>(c.ring_directions));
  for (int i = 0; i < c.ring_directions; ++i) {
    const double phi = 2.0 * M_PI * i / c.ring_directions;
    ring_.emplace_back(std::cos(phi), std::sin(phi), 0.0);
  }
}

void WaypointPlanner::make_context(const PlanningProblem& problem, Context& ctx) const {
  const SensorState& self = problem.self.state;
  if (!self.position_m.allFinite() || !self.velocity_mps.allFinite()) {
    throw InputError("planner: the UAV's own position (" + num(self.position_m.x()) + ", " + num(self.position_m.y()) +
                     ", " + num(self.position_m.z()) + ") or velocity is not finite; expected a finite pose");
  }
  const PlannerConfig& c = config_;
  const double dt = c.slot_s;
  ctx.problem = &problem;
  ctx.p0 = self.position_m;
  ctx.v0 = self.velocity_mps;
  ctx.speed_radius_m = c.max_speed_mps * dt;
  ctx.accel_center_m = ctx.p0 + ctx.v0 * dt;
  ctx.accel_radius_m = std::isfinite(c.max_acceleration_mps2) ? c.max_acceleration_mps2 * dt * dt : kInf;
  ctx.brake_accel_mps2 = c.keep_braking_distance ? c.max_acceleration_mps2 : kInf;
  if (ctx.accel_radius_m < ctx.speed_radius_m) {
    ctx.sample_center_m = ctx.accel_center_m;
    ctx.sample_radius_m = ctx.accel_radius_m;
  } else {
    ctx.sample_center_m = ctx.p0;
    ctx.sample_radius_m = ctx.speed_radius_m;
  }

  const TargetPrediction& t = problem.target;
  ctx.target_valid = t.state.allFinite() && std::isfinite(t.rcs_m2) && t.rcs_m2 > 0.0;
  ctx.target_m = ctx.target_valid ? Eigen::Vector3d(t.state.head<3>()) : Eigen::Vector3d::Zero();
  ctx.target_speed_mps = ctx.target_valid ? std::max(c.target_max_speed_mps, t.state.tail<3>().norm()) : 0.0;
  ctx.base_info = ctx.target_valid ? information_from_covariance(t.covariance) : StateMatrix::Zero();
  if (ctx.target_valid) {
    for (const PlannedRadar& o : problem.others) {
      add_radar_information(t.state, t.rcs_m2, o.geometry, *noise_, environment_, ctx.base_info, c.radial_velocity);
    }
  }

  const int n_others = static_cast<int>(problem.others.size());
  const int n_sep = problem.separation_count < 0 ? n_others : std::min(problem.separation_count, n_others);
  std::vector<OtherUav>& others = other_scratch();
  others.resize(static_cast<std::size_t>(n_sep));
  const double a = ctx.brake_accel_mps2;
  const Eigen::Vector3d own_stop = braking_end(ctx.p0, ctx.v0, a);
  for (int j = 0; j < n_sep; ++j) {
    const PlannedRadar& src = problem.others[static_cast<std::size_t>(j)];
    OtherUav& o = others[static_cast<std::size_t>(j)];
    o = OtherUav{};
    o.rule = src.separation_rule;
    o.known = src.geometry.state.position_m.allFinite();  // unknown position: nothing to keep away from
    if (!o.known) continue;
    o.q = src.geometry.state.position_m;
    const Eigen::Vector3d vj =
        src.geometry.state.velocity_mps.allFinite() ? Eigen::Vector3d(src.geometry.state.velocity_mps) : Eigen::Vector3d::Zero();
    o.q_stop = braking_end(o.q, vj, a);
    switch (o.rule) {
      case SeparationRule::kReachableSet:
        o.hard_radius_m = c.min_separation_m + std::max(0.0, src.position_uncertainty_m);
        break;
      case SeparationRule::kDecidedBefore:
        o.hard_radius_m = c.min_separation_m;
        break;
      case SeparationRule::kDecidesAfter:
        break;
      case SeparationRule::kSimultaneous: {
        // The shared plane: both UAVs pass the pair in the same (pose) order, so both get the same
        // closest points bit for bit, and opposite normals.
        SensorState other_pose{o.q, vj};
        const bool self_first = pose_before(self, other_pose) || !pose_before(other_pose, self);
        Eigen::Vector3d c_self, c_other, mid;
        if (self_first) {
          closest_points(ctx.p0, own_stop, o.q, o.q_stop, c_self, c_other);
          mid = 0.5 * (c_self + c_other);
        } else {
          closest_points(o.q, o.q_stop, ctx.p0, own_stop, c_other, c_self);
          mid = 0.5 * (c_other + c_self);
        }
        Eigen::Vector3d d = c_self - c_other;
        if (!(d.norm() > 0.0)) d = ctx.p0 - o.q;  // paths touch: already infeasible; any plane will do
        if (!(d.norm() > 0.0)) d = self_first ? Eigen::Vector3d::UnitX() : Eigen::Vector3d(-Eigen::Vector3d::UnitX());
        o.normal = d / d.norm();
        o.offset_m = o.normal.dot(mid);
        break;
      }
    }
  }
  ctx.others = others;
}

double WaypointPlanner::evaluate(const Context& ctx, const Eigen::Vector3d& p, int* own_components) const {
  StateMatrix info = ctx.base_info;
  int used = 0;
  if (ctx.target_valid) {
    RadarGeometry own = ctx.problem->self;
    own.state.position_m = p;
    own.state.velocity_mps = (p - ctx.p0) / config_.slot_s;
    used = add_radar_information(ctx.problem->target.state, ctx.problem->target.rcs_m2, own, *noise_, environment_,
                                 info, config_.radial_velocity);
  }
  if (own_components != nullptr) *own_components = used;
  return evaluate_criterion(info, config_.criterion, config_.block, config_.eigenvalue_floor);
}

ConstraintViolation WaypointPlanner::violation(const Context& ctx, const Eigen::Vector3d& p) const {
  const PlannerConfig& c = config_;
  ConstraintViolation out;
  const double dt = c.slot_s;
  const Eigen::Vector3d delta = p - ctx.p0;
  // H1-H2
  out.kinematic_m += std::max(0.0, delta.norm() - ctx.speed_radius_m);
  if (std::isfinite(ctx.accel_radius_m)) out.kinematic_m += std::max(0.0, (p - ctx.accel_center_m).norm() - ctx.accel_radius_m);
  // H3-H4
  out.vehicle_m += std::max(0.0, c.min_altitude_m - p.z()) + std::max(0.0, p.z() - c.max_altitude_m);
  if (environment_ != nullptr && !environment_->segment_is_free(ctx.p0, p)) out.vehicle_m += kBlockedSegmentViolation_m;
  // H5-H6
  double relative = 0.0;
  auto shortfall = [&](double s) {
    relative += s;
    out.worst_relative_m = std::max(out.worst_relative_m, s);
  };
  const double half_sep = 0.5 * c.min_separation_m;
  for (const OtherUav& o : ctx.others) {
    if (!o.known) continue;
    switch (o.rule) {
      case SeparationRule::kReachableSet:
      case SeparationRule::kDecidedBefore: shortfall(std::max(0.0, o.hard_radius_m - (p - o.q).norm())); break;
      case SeparationRule::kSimultaneous: shortfall(std::max(0.0, half_sep - (o.normal.dot(p) - o.offset_m))); break;
      case SeparationRule::kDecidesAfter: break;
    }
  }
  if (ctx.target_valid) shortfall(std::max(0.0, c.target_safety_distance_m - (p - ctx.target_m).norm()));
  out.hard_m = out.kinematic_m + out.vehicle_m + relative;

  // L1-L3 on the braking path from the new waypoint with the new velocity.
  const Eigen::Vector3d vel = delta / dt;
  const double a = ctx.brake_accel_mps2;
  const Eigen::Vector3d stop = braking_end(p, vel, a);
  if (stop != p) {
    out.braking_m += std::max(0.0, c.min_altitude_m - stop.z()) + std::max(0.0, stop.z() - c.max_altitude_m);
    if (environment_ != nullptr && !environment_->segment_is_free(p, stop)) out.braking_m += kBlockedBrakingViolation_m;
  }
  const double half_need = half_sep + kLookAheadMargin_m;
  const double need = c.min_separation_m + kLookAheadMargin_m;
  for (const OtherUav& o : ctx.others) {
    if (!o.known) continue;
    switch (o.rule) {
      case SeparationRule::kReachableSet: break;
      case SeparationRule::kSimultaneous: {
        const double side = std::min(o.normal.dot(p), o.normal.dot(stop)) - o.offset_m;
        out.braking_separation_m += std::max(0.0, half_need - side);
        break;
      }
      case SeparationRule::kDecidedBefore:
      case SeparationRule::kDecidesAfter:
        out.braking_separation_m += std::max(0.0, need - segment_distance(p, stop, o.q, o.q_stop));
        break;
    }
  }
  if (ctx.target_valid) {
    out.target_reserve_m = target_reserve_shortfall(p, vel, a, dt, ctx.target_m,
                                                    c.target_safety_distance_m + kLookAheadMargin_m,
                                                    ctx.target_speed_mps * dt);
  }
  return out;
}

Eigen::Vector3d WaypointPlanner::repair(const Context& ctx, const Eigen::Vector3d& q, bool push_out) const {
  const PlannerConfig& c = config_;
  Eigen::Vector3d p = q;
  const double r1 = std::max(0.0, ctx.speed_radius_m - margin_for(ctx.speed_radius_m));
  const bool accel_limited = std::isfinite(ctx.accel_radius_m);
  const double r2 = accel_limited ? std::max(0.0, ctx.accel_radius_m - margin_for(ctx.accel_radius_m)) : kInf;
  const double half_need = 0.5 * c.min_separation_m + kLookAheadMargin_m;
  for (int pass = 0; pass < 2; ++pass) {
    p.z() = std::clamp(p.z(), c.min_altitude_m, c.max_altitude_m);
    if (ctx.target_valid && push_out) {
      // The reserve at rest (L3 with n = 0): the least any waypoint needs.
      const double r = c.target_safety_distance_m + ctx.target_speed_mps * c.slot_s + kLookAheadMargin_m;
      push_out_horizontally(p, ctx.target_m, r + margin_for(r), ctx.p0);
    }
    for (const OtherUav& o : ctx.others) {
      if (!push_out || !o.known) continue;
      if (o.rule == SeparationRule::kSimultaneous) {
        const double h = half_need + margin_for(half_need);
        const double side = o.normal.dot(p) - o.offset_m;
        if (side < h) p += o.normal * (h - side);
      } else {
        const double r = o.rule == SeparationRule::kReachableSet ? o.hard_radius_m : c.min_separation_m + kLookAheadMargin_m;
        push_out_horizontally(p, o.q, r + margin_for(r), ctx.p0);
      }
    }
    // Exact projection onto the reachable set: speed ball B1(p0, r1) intersected with acceleration
    // ball B2(p0 + v0 dt, r2). For two balls: the point itself, else its projection on one ball if that
    // lies in the other, else the nearest point of the circle where the two spheres meet.
    const Eigen::Vector3d& c1 = ctx.p0;
    const Eigen::Vector3d& c2 = ctx.accel_center_m;
    const bool in1 = (p - c1).norm() <= r1;
    const bool in2 = !accel_limited || (p - c2).norm() <= r2;
    if (in1 && in2) continue;
    const Eigen::Vector3d q1 = project_to_ball(p, c1, r1);
    if (!accel_limited || (q1 - c2).norm() <= r2) { p = q1; continue; }
    const Eigen::Vector3d q2 = project_to_ball(p, c2, r2);
    if ((q2 - c1).norm() <= r1) { p = q2; continue; }
    const Eigen::Vector3d axis_v = c2 - c1;
    const double d = axis_v.norm();
    if (!(d > 0.0) || d > r1 + r2) {
      // Empty intersection (the UAV is faster than v_max + a_max dt): brake as hard as possible, the
      // point of the acceleration ball nearest the speed ball. Reported as infeasible by the check.
      p = d > 0.0 ? Eigen::Vector3d(c2 - axis_v * (r2 / d)) : c2;
      continue;
    }
    const Eigen::Vector3d axis = axis_v / d;
    const double a = (d * d + r1 * r1 - r2 * r2) / (2.0 * d);
    const double h = std::sqrt(std::max(0.0, r1 * r1 - a * a));
    const Eigen::Vector3d centre = c1 + axis * a;
    Eigen::Vector3d w = (p - centre) - (p - centre).dot(axis) * axis;
    if (!(w.norm() > 0.0)) {
      // On the axis: every point of the circle is nearest; take a fixed perpendicular (horizontal first).
      w = axis.cross(Eigen::Vector3d::UnitZ());
      if (!(w.norm() > 1e-12)) w = axis.cross(Eigen::Vector3d::UnitX());
    }
    p = centre + w.normalized() * h;
  }
  return p;
}

ConstraintViolation WaypointPlanner::constraint_violation(const PlanningProblem& problem,
                                                          const Eigen::Vector3d& next) const {
  Context ctx;
  make_context(problem, ctx);
  if (!next.allFinite()) {
    ConstraintViolation v;
    v.hard_m = v.kinematic_m = v.worst_relative_m = kInf;
    return v;
  }
  return violation(ctx, next);
}

double WaypointPlanner::criterion_at(const PlanningProblem& problem, const Eigen::Vector3d& position_m) const {
  Context ctx;
  make_context(problem, ctx);
  return evaluate(ctx, position_m);
}

namespace {
// Best point of one tier under the documented tie-break.
struct TierBest {
  bool have = false;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double score = 0.0;
  double value = 0.0;
  double disp = kInf;
  double min_value = kInf;
  double max_value = -kInf;
};
}  // namespace

PlanResult WaypointPlanner::plan(const PlanningProblem& problem) const {
  Context ctx;
  make_context(problem, ctx);
  const PlannerConfig& c = config_;
  auto tol = [&](double x) { return c.tie_tolerance * std::max(1.0, std::abs(x)); };
  constexpr double kDisplacementTie_m = 1e-9;

  PlanResult result;
  result.hold_criterion_value = evaluate(ctx, ctx.p0);

  // Tiers (see the header): 0 = H1-H6 and L1-L3 (score: criterion); 1 = L3 lost (score: minus its
  // shortfall: escape first); 2 = L1-L2 lost too (score: minus the look-ahead shortfall). A point
  // with a hard violation only competes in the fallback.
  constexpr int kTiers = 3;
  auto tier_of = [](const ConstraintViolation& v) {
    if (v.hard_m != 0.0) return kTiers;
    if (v.braking_m != 0.0 || v.braking_separation_m != 0.0) return 2;
    return v.target_reserve_m != 0.0 ? 1 : 0;
  };
  TierBest tiers[kTiers];
  // Tier 0 ranked by the closeness to the predicted target instead (score: minus the ground range),
  // used when no tier-0 candidate gets information from this UAV's own radar (the blind plateau).
  TierBest closest;
  int own_informative = 0;  // tier-0 candidates at which this UAV's own radar contributes
  Eigen::Vector3d least_p = ctx.p0;
  ConstraintViolation least_v;
  least_v.kinematic_m = kInf;  // the first candidate always wins
  double least_look = kInf, least_disp = kInf;
  int evaluations = 0;

  auto offer = [&](TierBest& t, const Eigen::Vector3d& p, double score, double value, double disp) {
    t.min_value = std::min(t.min_value, value);
    t.max_value = std::max(t.max_value, value);
    bool take = !t.have;
    if (!take) {
      if (score > t.score + tol(t.score)) take = true;
      else if (score >= t.score - tol(t.score) && disp < t.disp - kDisplacementTie_m) take = true;
    }
    if (take) {
      t.have = true;
      t.p = p;
      t.score = score;
      t.value = value;
      t.disp = disp;
    }
  };
  bool push_out = true;
  auto consider = [&](const Eigen::Vector3d& q, bool repair_first = true) {
    const Eigen::Vector3d p = repair_first ? repair(ctx, q, push_out) : q;
    ++evaluations;
    const ConstraintViolation viol = violation(ctx, p);
    const double disp = (p - ctx.p0).norm();
    const int tier = tier_of(viol);
    const double look = viol.braking_m + viol.braking_separation_m + viol.target_reserve_m;
    if (tier < kTiers) {
      // Without a valid target every feasible point is worth the same: only the displacement decides.
      int own_components = 0;
      const double value = ctx.target_valid ? evaluate(ctx, p, &own_components) : result.hold_criterion_value;
      if (tier == 0 && ctx.target_valid) {
        if (own_components > 0) ++own_informative;
        offer(closest, p, -ground_range_m(p, ctx.target_m), value, disp);
      }
      // Tier 1: run away (flee margin); tier 2: restore the braking path first (L1 before L2-L3).
      const double score =
          tier == 0 ? value
          : tier == 1
              // Once a tier-0 point exists tier 1 cannot be chosen: skip its (segment-testing) score.
              ? tiers[0].have ? 0.0
                              : flee_margin(p, (p - ctx.p0) / c.slot_s, ctx.target_m, c.max_speed_mps, c.max_acceleration_mps2,
                            c.slot_s, ctx.target_speed_mps, c.min_altitude_m, c.max_altitude_m, environment_)
              : -(1e6 * viol.braking_m + viol.braking_separation_m + viol.target_reserve_m);
      offer(tiers[tier], p, score, value, disp);
    } else {
      // Lexicographic: the vehicle's own limits, altitude and buildings, then its braking path (L1:
      // never trade a future crash for distance), the worst relative violation, the rest of the
      // look-ahead, the displacement.
      constexpr double e = 1e-12;
      auto less = [](double x, double y) { return x < y - e; };
      auto same = [](double x, double y) { return x <= y + e && y <= x + e; };
      bool take = false;
      if (less(viol.kinematic_m, least_v.kinematic_m)) take = true;
      else if (same(viol.kinematic_m, least_v.kinematic_m)) {
        if (less(viol.vehicle_m, least_v.vehicle_m)) take = true;
        else if (same(viol.vehicle_m, least_v.vehicle_m)) {
          if (less(viol.braking_m, least_v.braking_m)) take = true;
          else if (same(viol.braking_m, least_v.braking_m)) {
            if (less(viol.worst_relative_m, least_v.worst_relative_m)) take = true;
            else if (same(viol.worst_relative_m, least_v.worst_relative_m)) {
              if (less(look, least_look)) take = true;
              else if (same(look, least_look) && disp < least_disp - kDisplacementTie_m) take = true;
            }
          }
        }
      }
      if (take) {
        least_p = p;
        least_v = viol;
        least_look = look;
        least_disp = disp;
      }
    }
  };

  // Braking at (just under) a_max along the current velocity: the move the look-ahead keeps feasible.
  Eigen::Vector3d brake = ctx.p0;
  if (std::isfinite(c.max_acceleration_mps2)) {
    const double speed = ctx.v0.norm();
    const double dv = c.max_acceleration_mps2 * (1.0 - 1e-12) * c.slot_s;
    if (speed > dv) brake = ctx.p0 + ctx.v0 * ((1.0 - dv / speed) * c.slot_s);
  }
  // Hold and brake also as they are: repair pushes, which can cost the one point that was feasible.
  consider(ctx.p0, false);
  consider(brake, false);
  consider(ctx.p0);
  consider(brake);
  consider(ctx.accel_center_m);
  consider(ctx.sample_center_m);
  auto sample_pattern = [&]() {
    for (const Eigen::Vector3d& dir : sphere_) {
      for (double f : c.step_fractions) consider(ctx.sample_center_m + dir * (ctx.sample_radius_m * f));
    }
    for (const Eigen::Vector3d& dir : ring_) {
      for (double f : c.step_fractions) consider(ctx.sample_center_m + dir * (ctx.sample_radius_m * f));
    }
  };
  sample_pattern();
  bool any_tier = false;
  for (const TierBest& t : tiers) any_tier = any_tier || t.have;
  if (!any_tier) {
    // In trouble: pushing out of the safety and separation zones may push every candidate into an
    // obstacle. Try the pattern again with only the altitude and reachable-set projection.
    push_out = false;
    sample_pattern();
  }

  int chosen = 0;
  while (chosen < kTiers && !tiers[chosen].have) ++chosen;
  result.tier = chosen;
  if (chosen == kTiers) {
    result.position_m = least_p;
    result.status = PlanStatus::kInfeasible;
    result.constraint_violation_m = least_v.hard_m;
    result.worst_violation_m = least_v.worst_relative_m;
    result.braking_margin_kept = false;
    result.target_reserve_kept = false;
    result.separation_guard_kept = false;
    result.criterion_value = evaluate(ctx, least_p);
  } else {
    TierBest& best = tiers[chosen];
    result.braking_margin_kept = chosen <= 1;
    result.target_reserve_kept = chosen == 0;
    result.own_information_candidates = own_informative;
    // Pattern search within tier 0 on a score (the criterion, or the closeness): poll the six compass
    // steps, move to the best strict improvement, else halve the step.
    auto refine = [&](TierBest& from, auto&& score_of) {
      static const Eigen::Vector3d kPoll[6] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                               Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                                               Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
      double step = c.refine_initial_step_fraction * ctx.sample_radius_m;
      int refine_evals = 0;
      while (step >= c.refine_min_step_m && refine_evals + 6 <= c.refine_max_evaluations) {
        Eigen::Vector3d next_p = from.p;
        double next_score = from.score;
        bool improved = false;
        for (const Eigen::Vector3d& dir : kPoll) {
          const Eigen::Vector3d p = repair(ctx, from.p + dir * step);
          ++refine_evals;
          if (tier_of(violation(ctx, p)) != 0) continue;
          const double score = score_of(p);
          if (score > next_score + tol(next_score)) {
            next_p = p;
            next_score = score;
            improved = true;
          }
        }
        if (improved) {
          from.p = next_p;
          from.score = next_score;
        } else {
          step *= 0.5;
        }
      }
      evaluations += refine_evals;
    };
    if (!ctx.target_valid) {
      result.status = PlanStatus::kInvalidTarget;
    } else if (chosen > 0) {
      result.status = PlanStatus::kOptimised;  // escape: out of trouble before information
    } else if (own_informative == 0) {
      // Blind plateau (header, step 5): the criterion cannot tell the candidates apart, and the least
      // motion would hold the UAV there for good. Close the ground range instead; tier 0 keeps every
      // constraint, L3 stops the approach at the target reserve.
      refine(closest, [&](const Eigen::Vector3d& p) { return -ground_range_m(p, ctx.target_m); });
      best = closest;
      best.value = evaluate(ctx, best.p);
      result.status = PlanStatus::kNoInformationGain;
    } else if (best.max_value - best.min_value <= tol(best.max_value)) {
      result.status = PlanStatus::kNoInformationGain;
    } else {
      refine(best, [&](const Eigen::Vector3d& p) { return evaluate(ctx, p); });
      best.value = best.score;
      result.status = PlanStatus::kOptimised;
    }
    result.position_m = best.p;
    result.criterion_value = best.value;
  }
  result.velocity_mps = (result.position_m - ctx.p0) / c.slot_s;
  result.evaluations = evaluations;
  return result;
}

PlannedRadar predicted_radar(const RadarGeometry& last_known, double age_s, const PlannerConfig& config) {
  PlannedRadar out;
  out.geometry = last_known;
  out.separation_rule = SeparationRule::kReachableSet;
  const double T = std::max(0.0, age_s) + config.slot_s;
  const Eigen::Vector3d v = last_known.state.velocity_mps;
  out.geometry.state.position_m = last_known.state.position_m + v * T;
  const double by_speed = (config.max_speed_mps + v.norm()) * T;
  const double by_accel = std::isfinite(config.max_acceleration_mps2)
                              ? 0.5 * config.max_acceleration_mps2 * T * (T + config.slot_s)
                              : kInf;
  out.position_uncertainty_m = std::min(by_speed, by_accel);
  return out;
}

void plan_network(const WaypointPlanner& planner, std::span<const NetworkMember> uavs,
                  std::span<const RadarGeometry> fixed_radars, const TargetPrediction& target, NetworkPlanMode mode,
                  std::span<PlanResult> out, std::vector<PlannedRadar>& scratch) {
  if (out.size() != uavs.size()) {
    throw std::invalid_argument("plan_network: out has " + std::to_string(out.size()) + " entries for " +
                                std::to_string(uavs.size()) + " UAVs");
  }
  const std::size_t n = uavs.size();
  scratch.resize(n - (n > 0 ? 1 : 0) + fixed_radars.size());
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t k = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      PlannedRadar& o = scratch[k++];
      o.geometry = uavs[j].geometry;
      o.position_uncertainty_m = 0.0;
      switch (mode) {
        case NetworkPlanMode::kSimultaneous: o.separation_rule = SeparationRule::kSimultaneous; break;
        case NetworkPlanMode::kSequential:
          if (j < i) {
            o.geometry.state.position_m = out[j].position_m;
            o.geometry.state.velocity_mps = out[j].velocity_mps;
            o.separation_rule = SeparationRule::kDecidedBefore;
          } else {
            o.separation_rule = SeparationRule::kDecidesAfter;
          }
          break;
        case NetworkPlanMode::kSimultaneousReachableSets: o = predicted_radar(uavs[j].geometry, 0.0, planner.config()); break;
      }
    }
    for (const RadarGeometry& f : fixed_radars) {
      PlannedRadar& o = scratch[k++];
      o.geometry = f;
      o.position_uncertainty_m = 0.0;
      o.separation_rule = SeparationRule::kReachableSet;
    }
    PlanningProblem problem;
    problem.self = uavs[i].geometry;
    problem.others = std::span<const PlannedRadar>(scratch.data(), k);
    problem.target = target;
    problem.separation_count = static_cast<int>(n) - 1;
    out[i] = planner.plan(problem);
  }
}

}  // namespace drn::planning
