#include "drn/planning/waypoint_planner.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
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

// Distance from point c to the closed segment a -> b.
double distance_to_segment(const Eigen::Vector3d& c, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double L2 = ab.squaredNorm();
  const double t = L2 > 0.0 ? std::clamp((c - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
  return (a + t * ab - c).norm();
}

// Distance between the closed segments p1 -> q1 and p2 -> q2 (closest points by clamped line
// parameters, handling degenerate segments; Ericson, Real-Time Collision Detection, 5.1.9).
double segment_distance(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2,
                        const Eigen::Vector3d& q2) {
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  if (a <= 0.0 && e <= 0.0) return r.norm();
  if (a <= 0.0) {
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
  return ((p1 + d1 * s) - (p2 + d2 * t)).norm();
}

// End of the straight braking path of a vehicle at p with velocity v braking at a (m/s^2).
Eigen::Vector3d braking_end(const Eigen::Vector3d& p, const Eigen::Vector3d& v, double a) {
  return p + v * (v.norm() / (2.0 * a));
}

Eigen::Vector3d project_to_ball(const Eigen::Vector3d& q, const Eigen::Vector3d& c, double r) {
  const Eigen::Vector3d d = q - c;
  const double n = d.norm();
  if (n <= r) return q;
  return c + d * (r / n);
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

struct WaypointPlanner::Context {
  const PlanningProblem* problem = nullptr;
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();  ///< current position (m)
  Eigen::Vector3d v0 = Eigen::Vector3d::Zero();  ///< current velocity (m/s)
  StateMatrix base_info = StateMatrix::Zero();   ///< prior + other radars
  bool target_valid = false;
  Eigen::Vector3d target_m = Eigen::Vector3d::Zero();
  double speed_radius_m = 0.0;                   ///< v_max dt
  Eigen::Vector3d accel_center_m = Eigen::Vector3d::Zero();  ///< p0 + v0 dt
  double accel_radius_m = kInf;                  ///< a_max dt^2
  Eigen::Vector3d sample_center_m = Eigen::Vector3d::Zero();
  double sample_radius_m = 0.0;
  int separation_count = 0;
};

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
  const double dt = config_.slot_s;
  ctx.problem = &problem;
  ctx.p0 = self.position_m;
  ctx.v0 = self.velocity_mps;
  ctx.speed_radius_m = config_.max_speed_mps * dt;
  ctx.accel_center_m = ctx.p0 + ctx.v0 * dt;
  ctx.accel_radius_m = std::isfinite(config_.max_acceleration_mps2) ? config_.max_acceleration_mps2 * dt * dt : kInf;
  if (ctx.accel_radius_m < ctx.speed_radius_m) {
    ctx.sample_center_m = ctx.accel_center_m;
    ctx.sample_radius_m = ctx.accel_radius_m;
  } else {
    ctx.sample_center_m = ctx.p0;
    ctx.sample_radius_m = ctx.speed_radius_m;
  }
  const int n_others = static_cast<int>(problem.others.size());
  ctx.separation_count = problem.separation_count < 0 ? n_others : std::min(problem.separation_count, n_others);

  const TargetPrediction& t = problem.target;
  ctx.target_valid = t.state.allFinite() && std::isfinite(t.rcs_m2) && t.rcs_m2 > 0.0;
  ctx.target_m = ctx.target_valid ? Eigen::Vector3d(t.state.head<3>()) : Eigen::Vector3d::Zero();
  ctx.base_info = ctx.target_valid ? information_from_covariance(t.covariance) : StateMatrix::Zero();
  if (ctx.target_valid) {
    for (const PlannedRadar& o : problem.others) {
      add_radar_information(t.state, t.rcs_m2, o.geometry, *noise_, environment_, ctx.base_info);
    }
  }
}

double WaypointPlanner::evaluate(const Context& ctx, const Eigen::Vector3d& p) const {
  StateMatrix info = ctx.base_info;
  if (ctx.target_valid) {
    RadarGeometry own = ctx.problem->self;
    own.state.position_m = p;
    own.state.velocity_mps = (p - ctx.p0) / config_.slot_s;
    add_radar_information(ctx.problem->target.state, ctx.problem->target.rcs_m2, own, *noise_, environment_, info);
  }
  return evaluate_criterion(info, config_.criterion, config_.block, config_.eigenvalue_floor);
}

ConstraintViolation WaypointPlanner::violation(const Context& ctx, const Eigen::Vector3d& p) const {
  const PlannerConfig& c = config_;
  ConstraintViolation out;
  double& v = out.hard_m;
  const Eigen::Vector3d delta = p - ctx.p0;
  out.kinematic_m += std::max(0.0, delta.norm() - ctx.speed_radius_m);
  if (std::isfinite(ctx.accel_radius_m)) {
    out.kinematic_m += std::max(0.0, (p - ctx.accel_center_m).norm() - ctx.accel_radius_m);
  }
  v += out.kinematic_m;
  v += std::max(0.0, c.min_altitude_m - p.z()) + std::max(0.0, p.z() - c.max_altitude_m);
  for (int j = 0; j < ctx.separation_count; ++j) {
    const PlannedRadar& o = ctx.problem->others[static_cast<std::size_t>(j)];
    if (!o.geometry.state.position_m.allFinite()) continue;  // unknown position: nothing to keep away from
    const double dist = (p - o.geometry.state.position_m).norm();
    const double hard = o.plans_after ? 0.0 : std::max(0.0, c.min_separation_m - dist);
    v += hard;
    out.guard_m += std::max(0.0, c.min_separation_m + std::max(0.0, o.position_uncertainty_m) - dist) - hard;
  }
  if (ctx.target_valid) v += std::max(0.0, c.target_safety_distance_m - (p - ctx.target_m).norm());
  if (environment_ != nullptr && !environment_->segment_is_free(ctx.p0, p)) v += kBlockedSegmentViolation_m;
  if (c.keep_braking_distance && std::isfinite(c.max_acceleration_mps2)) {
    // The braking look-ahead keeps the invariant "every UAV's braking path is clear of obstacles, in
    // the altitude band, d_safe from the target and d_sep from every other UAV's braking path": braking
    // is then a feasible move for everyone at once, and each new braking path lies inside the last.
    double& b = out.braking_m;
    const double a = c.max_acceleration_mps2;
    const Eigen::Vector3d vel = delta / c.slot_s;
    const Eigen::Vector3d stop = braking_end(p, vel, a);
    if (vel.squaredNorm() > 0.0) {
      b += std::max(0.0, c.min_altitude_m - stop.z()) + std::max(0.0, stop.z() - c.max_altitude_m);
      if (environment_ != nullptr && !environment_->segment_is_free(p, stop)) b += kBlockedBrakingViolation_m;
      if (ctx.target_valid) {
        // The target keeps moving while the UAV brakes (|v| / a) and until the next plan (dt).
        const double target_speed = ctx.problem->target.state.tail<3>().norm();
        const double need = c.target_safety_distance_m + target_speed * (vel.norm() / a + c.slot_s);
        b += std::max(0.0, need - distance_to_segment(ctx.target_m, p, stop));
      }
    }
    for (int j = 0; j < ctx.separation_count; ++j) {
      const PlannedRadar& o = ctx.problem->others[static_cast<std::size_t>(j)];
      const SensorState& os = o.geometry.state;
      if (!os.position_m.allFinite() || !os.velocity_mps.allFinite()) continue;
      const double need = c.min_separation_m + std::max(0.0, o.position_uncertainty_m);
      const double dist = segment_distance(p, stop, os.position_m, braking_end(os.position_m, os.velocity_mps, a));
      out.braking_separation_m += std::max(0.0, need - dist);
    }
  }
  return out;
}

Eigen::Vector3d WaypointPlanner::repair(const Context& ctx, const Eigen::Vector3d& q, bool push_out) const {
  const PlannerConfig& c = config_;
  Eigen::Vector3d p = q;
  const double r1 = std::max(0.0, ctx.speed_radius_m - margin_for(ctx.speed_radius_m));
  const bool accel_limited = std::isfinite(ctx.accel_radius_m);
  const double r2 = accel_limited ? std::max(0.0, ctx.accel_radius_m - margin_for(ctx.accel_radius_m)) : kInf;
  for (int pass = 0; pass < 2; ++pass) {
    p.z() = std::clamp(p.z(), c.min_altitude_m, c.max_altitude_m);
    if (ctx.target_valid && push_out) {
      const double r = c.target_safety_distance_m;
      push_out_horizontally(p, ctx.target_m, r + margin_for(r), ctx.p0);
    }
    for (int j = 0; push_out && j < ctx.separation_count; ++j) {
      const PlannedRadar& o = ctx.problem->others[static_cast<std::size_t>(j)];
      if (!o.geometry.state.position_m.allFinite()) continue;
      const double r = c.min_separation_m + std::max(0.0, o.position_uncertainty_m);
      push_out_horizontally(p, o.geometry.state.position_m, r + margin_for(r), ctx.p0);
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
  if (!next.allFinite()) return ConstraintViolation{kInf, kInf};
  return violation(ctx, next);
}

double WaypointPlanner::criterion_at(const PlanningProblem& problem, const Eigen::Vector3d& position_m) const {
  Context ctx;
  make_context(problem, ctx);
  return evaluate(ctx, position_m);
}

namespace {
// Best point of one feasibility tier under the documented tie-break.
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

  // Feasibility tiers (see the header): 0 = every constraint; 1 = without the braking-path separation
  // from other UAVs; 2 = also without the separation guard r_j; 3 = hard constraints only, where the
  // point of least look-ahead and guard violation is taken (getting out of trouble before seeking
  // information). A point with a hard violation is in no tier and only competes for the least
  // violation, kinematic violation first (the vehicle cannot break its own limits).
  constexpr int kTiers = 4;
  auto tier_of = [](const ConstraintViolation& v) {
    if (v.hard_m != 0.0) return kTiers;
    if (v.braking_m != 0.0) return 3;
    if (v.guard_m != 0.0) return 2;
    return v.braking_separation_m != 0.0 ? 1 : 0;
  };
  TierBest tiers[kTiers];
  Eigen::Vector3d least_p = ctx.p0;
  double least_kin = kInf, least_viol = kInf, least_soft = kInf, least_disp = kInf;
  int evaluations = 0;

  // `score` ranks (the criterion in tiers 0-2, minus the soft violation in tier 3); `value` is the
  // criterion reported.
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
    if (tier < kTiers) {
      // Without a valid target every feasible point is worth the same: only the displacement decides.
      const double value = ctx.target_valid ? evaluate(ctx, p) : result.hold_criterion_value;
      if (tier == 3) {
        offer(tiers[3], p, -(viol.braking_m + viol.guard_m + viol.braking_separation_m), value, disp);
      } else {
        for (int t = tier; t < 3; ++t) offer(tiers[t], p, value, value, disp);
      }
    } else {
      // Lexicographic: kinematic violation, hard violation, look-ahead and guard violation, displacement.
      const double soft = viol.guard_m + viol.braking_m + viol.braking_separation_m;
      constexpr double e = 1e-12;
      bool take = false;
      if (viol.kinematic_m < least_kin - e) take = true;
      else if (viol.kinematic_m <= least_kin + e) {
        if (viol.hard_m < least_viol - e) take = true;
        else if (viol.hard_m <= least_viol + e) {
          if (soft < least_soft - e) take = true;
          else if (soft <= least_soft + e && disp < least_disp - kDisplacementTie_m) take = true;
        }
      }
      if (take) {
        least_p = p;
        least_kin = viol.kinematic_m;
        least_viol = viol.hard_m;
        least_soft = soft;
        least_disp = disp;
      }
    }
  };

  // Braking at (just under) a_max along the current velocity: the move the look-ahead keeps feasible.
  Eigen::Vector3d brake = ctx.p0;
  if (std::isfinite(c.max_acceleration_mps2)) {
    const double speed = ctx.v0.norm();
    const double dv = c.max_acceleration_mps2 * (1.0 - 1e-9) * c.slot_s;
    if (speed > dv) brake = ctx.p0 + ctx.v0 * ((1.0 - dv / speed) * c.slot_s);
  }
  // Hold and brake also as they are: repair pushes out of the guard spheres too, which can cost a
  // lower tier the one point that was feasible there.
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
    // In trouble: pushing out of the safety and separation spheres may push every candidate into an
    // obstacle. Try the pattern again with only the altitude and reachable-set projection.
    push_out = false;
    sample_pattern();
  }

  int chosen = 0;
  while (chosen < kTiers && !tiers[chosen].have) ++chosen;
  if (chosen == kTiers) {
    result.position_m = least_p;
    result.status = PlanStatus::kInfeasible;
    result.constraint_violation_m = least_viol;
    result.braking_margin_kept = false;
    result.separation_guard_kept = false;
    result.criterion_value = evaluate(ctx, least_p);
  } else {
    TierBest& best = tiers[chosen];
    result.braking_margin_kept = chosen == 0;
    result.separation_guard_kept = chosen <= 1;
    if (chosen == 3) {
      result.status = ctx.target_valid ? PlanStatus::kOptimised : PlanStatus::kInvalidTarget;
    } else if (!ctx.target_valid || best.max_value - best.min_value <= tol(best.max_value)) {
      result.status = ctx.target_valid ? PlanStatus::kNoInformationGain : PlanStatus::kInvalidTarget;
    } else {
      // Pattern search within the tier: poll the six compass steps, move to the best strict
      // improvement, else halve the step.
      static const Eigen::Vector3d kPoll[6] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                               Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                                               Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
      double step = c.refine_initial_step_fraction * ctx.sample_radius_m;
      int refine_evals = 0;
      while (step >= c.refine_min_step_m && refine_evals + 6 <= c.refine_max_evaluations) {
        Eigen::Vector3d next_p = best.p;
        double next_value = best.value;
        bool improved = false;
        for (const Eigen::Vector3d& dir : kPoll) {
          const Eigen::Vector3d p = repair(ctx, best.p + dir * step);
          ++refine_evals;
          const ConstraintViolation viol = violation(ctx, p);
          if (tier_of(viol) > chosen) continue;
          const double value = evaluate(ctx, p);
          if (value > next_value + tol(next_value)) {
            next_p = p;
            next_value = value;
            improved = true;
          }
        }
        if (improved) {
          best.p = next_p;
          best.value = next_value;
          best.score = next_value;
        } else {
          step *= 0.5;
        }
      }
      evaluations += refine_evals;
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
                  bool guard_reachable_sets, std::span<PlanResult> out, std::vector<PlannedRadar>& scratch) {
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
      if (mode == NetworkPlanMode::kSequential && j < i) {
        o.geometry = uavs[j].geometry;
        o.geometry.state.position_m = out[j].position_m;
        o.geometry.state.velocity_mps = out[j].velocity_mps;
        o.position_uncertainty_m = 0.0;
        o.plans_after = false;
      } else if (mode == NetworkPlanMode::kSequential) {
        // Decides later and will see this UAV's choice; its braking path (from its current pose) is
        // what this UAV must leave clear.
        o.geometry = uavs[j].geometry;
        o.position_uncertainty_m = 0.0;
      } else if (guard_reachable_sets) {
        o = predicted_radar(uavs[j].geometry, 0.0, planner.config());
      } else {
        o.geometry = uavs[j].geometry;
        o.position_uncertainty_m = 0.0;
      }
      o.plans_after = mode == NetworkPlanMode::kSequential && j > i;
    }
    for (const RadarGeometry& f : fixed_radars) {
      PlannedRadar& o = scratch[k++];
      o.geometry = f;
      o.position_uncertainty_m = 0.0;
      o.plans_after = false;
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
