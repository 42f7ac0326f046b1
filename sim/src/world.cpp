#include "drn/sim/world.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>

#include "drn/data/errors.hpp"

namespace drn::sim {

namespace {
std::vector<planning::AxisAlignedBox> to_boxes(const std::vector<Building>& buildings) {
  std::vector<planning::AxisAlignedBox> boxes;
  boxes.reserve(buildings.size());
  for (const Building& b : buildings) boxes.push_back({b.min_m, b.max_m});
  return boxes;
}
}  // namespace

World::World(const std::vector<Building>& buildings, double flight_clearance_m)
    : buildings_(buildings), boxes_(to_boxes(buildings), flight_clearance_m) {}

bool World::line_of_sight(const Eigen::Vector3d& a_m, const Eigen::Vector3d& b_m) const {
  return boxes_.line_of_sight(a_m, b_m);
}

bool World::segment_is_free(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const {
  return boxes_.segment_is_free(from_m, to_m);
}

bool World::blocked_point(const Eigen::Vector3d& p_m, double clearance_m) const {
  if (p_m.z() < 0.0) return true;
  for (const Building& b : buildings_) {
    const bool inside = (p_m.array() >= b.min_m.array() - clearance_m).all() &&
                        (p_m.array() <= b.max_m.array() + clearance_m).all();
    if (inside) return true;
  }
  return false;
}

namespace {

// The target's steering geometry for one scenario. Positions are sampled once per slot; between two
// samples the target flies straight, so "turning at the rate limit" is a polygon with sides of one step
// and exterior angles of max_turn, all of whose vertices lie on one circle (radius
// step / (2 sin(max_turn / 2))). A state (position p, heading h of the step that reached p) is
// VIABLE when one of its two such circles (turning left or right at the limit from h) is free: the
// target can then circle there forever, and if it takes the limit turn towards that side the next
// state's circle is the same circle, so it stays viable. Taking only viable steps therefore never
// needs a turn above the limit (no abrupt turn, no stop), whatever is in front of it.
struct Steering {
  const TargetSettings& s;
  const World& world;
  double step_m;
  double max_turn_rad;      ///< per slot, at most pi
  double circle_radius_m;   ///< of the limit-turn polygon's vertices

  bool point_free(const Eigen::Vector3d& q) const {
    return q.x() >= s.bounds_min_m[0] && q.x() <= s.bounds_max_m[0] && q.y() >= s.bounds_min_m[1] &&
           q.y() <= s.bounds_max_m[1] && !world.blocked_point(q, s.building_clearance_m);
  }
  // The horizontal circle (centre c, radius r, at c's altitude) inside the bounds and clear of every
  // building's box grown by the clearance (closed, as blocked_point). A circle meets a closed rectangle
  // iff the rectangle's nearest point is within r of the centre and its farthest corner is not.
  bool circle_free(const Eigen::Vector3d& c, double r) const {
    if (c.z() < 0.0) return false;
    if (c.x() - r < s.bounds_min_m[0] || c.x() + r > s.bounds_max_m[0] || c.y() - r < s.bounds_min_m[1] ||
        c.y() + r > s.bounds_max_m[1])
      return false;
    const double g = s.building_clearance_m;
    for (const Building& b : world.buildings()) {
      if (c.z() < b.min_m.z() - g || c.z() > b.max_m.z() + g) continue;
      const double x0 = b.min_m.x() - g, x1 = b.max_m.x() + g, y0 = b.min_m.y() - g, y1 = b.max_m.y() + g;
      const double nx = std::max({x0 - c.x(), 0.0, c.x() - x1}), ny = std::max({y0 - c.y(), 0.0, c.y() - y1});
      const double fx = std::max(c.x() - x0, x1 - c.x()), fy = std::max(c.y() - y0, y1 - c.y());
      if (nx * nx + ny * ny <= r * r && fx * fx + fy * fy >= r * r) return false;
    }
    return true;
  }
  // Centre of the circle the target follows from (p, h) turning by side * max_turn every slot: the
  // vertex p sees its centre at right angles to the mean of the incoming and outgoing headings.
  Eigen::Vector3d turn_centre(const Eigen::Vector3d& p, double h, int side) const {
    const double a = h + side * (0.5 * max_turn_rad + 0.5 * std::numbers::pi);
    return p + circle_radius_m * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  }
  /// 0 if (p, h) is not viable, else the side (+1 left, -1 right) whose circle is free, `prefer` first.
  int viable_side(const Eigen::Vector3d& p, double h, int prefer) const {
    for (int side : {prefer, -prefer})
      if (circle_free(turn_centre(p, h, side), circle_radius_m)) return side;
    return 0;
  }
};

Steering make_steering(const TargetSettings& s, const World& world, double slot_s) {
  const double step = s.speed_mps * slot_s;
  const double max_turn = std::min(s.max_turn_rate_deg_per_s * std::numbers::pi / 180.0 * slot_s, std::numbers::pi);
  return {s, world, step, max_turn, step / (2.0 * std::sin(0.5 * max_turn))};
}

// A start heading whose state is viable, searched from `h0` in 1 deg steps either way; NaN if none.
double viable_start_heading(const Steering& st, double h0, int& side) {
  constexpr double kStep = std::numbers::pi / 180.0;
  for (int m = 0; m <= 180; ++m)
    for (int sign : {+1, -1}) {
      const double h = h0 + sign * m * kStep;
      if ((side = st.viable_side(st.s.start_m, h, +1)) != 0) return h;
    }
  return std::numeric_limits<double>::quiet_NaN();
}

[[noreturn]] void throw_no_room(const Steering& st, const std::string& where) {
  std::ostringstream msg;
  msg << where << ".start_m: no heading leaves the target room for its turning circle (radius "
      << st.circle_radius_m << " m at speed_mps " << st.s.speed_mps << " and max_turn_rate_deg_per_s "
      << st.s.max_turn_rate_deg_per_s << ") inside the bounds and building_clearance_m " << st.s.building_clearance_m
      << " m from every building; expected a start with that room (a wider street, a higher turn rate or a "
         "lower speed)";
  throw InputError(msg.str());
}

}  // namespace

void check_target_start(const TargetSettings& s, const std::vector<Building>& buildings, double slot_s,
                        const std::string& where) {
  if (s.speed_mps * slot_s <= 0.0) return;  // a target that does not move needs no room to turn
  const World world(buildings, 0.0);
  const Steering st = make_steering(s, world, slot_s);
  int side = 0;
  if (std::isnan(viable_start_heading(st, 0.0, side))) throw_no_room(st, where);
}

std::vector<TargetSample> target_random_walk(const TargetSettings& s, const World& world, double slot_s, int slots,
                                             std::mt19937_64& rng, const std::string& where) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-std::numbers::pi, std::numbers::pi);
  std::vector<TargetSample> out(static_cast<std::size_t>(slots));
  Eigen::Vector3d p = s.start_m;
  const double drawn_heading = uniform(rng);
  const double step = s.speed_mps * slot_s;
  if (step <= 0.0) {  // a hovering target
    for (int k = 0; k < slots; ++k) out[static_cast<std::size_t>(k)] = {k * slot_s, p, Eigen::Vector3d::Zero()};
    return out;
  }
  const Steering st = make_steering(s, world, slot_s);
  int circle_side = 0;  // the side whose limit-turn circle is free from the current state
  double heading = viable_start_heading(st, drawn_heading, circle_side);
  if (std::isnan(heading)) throw_no_room(st, where);
  // The look-ahead, in steps along an arc (at least one).
  const int arc_steps = std::max(1, static_cast<int>(std::ceil(s.look_ahead_m / step - 1e-9)));
  constexpr int kRates = 8;  // candidate turns: max_turn * j / kRates, j = -kRates .. kRates, and the wander
  std::array<double, 2 * kRates + 2> candidates{};
  // Side of the last avoidance turn: at equal deviation the target keeps turning that way, so it does
  // not dither left-right in front of a wall.
  int turn_side = +1;
  // Steps of the constant-turn arc from (p, heading) turning by `turn` every slot that are free, up to
  // arc_steps (sampled at every step's end, as the path itself).
  auto free_arc_steps = [&](double turn) {
    Eigen::Vector3d q = p;
    double h = heading;
    for (int i = 0; i < arc_steps; ++i) {
      h += turn;
      q += step * Eigen::Vector3d(std::cos(h), std::sin(h), 0.0);
      if (!st.point_free(q)) return i;
    }
    return arc_steps;
  };
  for (int k = 0; k < slots; ++k) {
    // The wander: the heading's random walk, within the rate limit.
    const double wander = s.heading_noise_rad_per_sqrt_s * std::sqrt(slot_s) * gauss(rng);
    const double preferred = std::clamp(wander, -st.max_turn_rad, st.max_turn_rad);
    // The avoidance, early and soft: the target looks along the arcs it could fly at a constant turn
    // rate (the wander's and 2 kRates + 1 rates across the limit) and flies the one nearest the wander
    // that is free for the whole look-ahead; a wall seen at the look-ahead's end is avoided by a gentle
    // curve, which tightens only if the wall comes nearer. If no arc is free that far, the one free the
    // longest. Every candidate must also leave the target a free circle of turning at the limit
    // (viability, see Steering); the limit turn towards the current free circle always does, and is
    // taken if round-off rejects every candidate.
    candidates[0] = preferred;
    for (int j = -kRates; j <= kRates; ++j)
      candidates[static_cast<std::size_t>(j + kRates + 1)] = st.max_turn_rad * j / kRates;
    std::sort(candidates.begin() + 1, candidates.end(), [&](double x, double y) {
      const double dx = std::abs(x - preferred), dy = std::abs(y - preferred);
      return dx != dy ? dx < dy : x * turn_side > y * turn_side;
    });
    double turn = circle_side * st.max_turn_rad;
    int next_side = circle_side, best_free = -1;
    for (double t : candidates) {
      const int n_free = free_arc_steps(t);
      if (n_free <= best_free) continue;
      const double h = heading + t;
      const int side = st.viable_side(p + step * Eigen::Vector3d(std::cos(h), std::sin(h), 0.0), h, circle_side);
      if (side == 0) continue;
      turn = t;
      next_side = side;
      best_free = n_free;
      if (n_free == arc_steps) break;
    }
    if (turn != preferred && turn != 0.0) turn_side = turn > 0.0 ? +1 : -1;
    // The sample's velocity: the tangent at p of the smooth path through the samples, whose heading
    // bisects the headings of the step that reached p and the step about to be flown (the tangent at
    // the middle point of the circle through three consecutive samples). That is the target's velocity
    // at t_k, which its Doppler shows and an estimator at t_k estimates; the step's own velocity, the
    // mean over [t_k, t_k+1], holds the turn the target makes after t_k as well ("next_step").
    const bool next_step = s.sample_velocity == TargetSettings::SampleVelocity::kNextStep;
    const double sample_heading = next_step ? heading + turn : heading + 0.5 * turn;
    heading = std::remainder(heading + turn, 2.0 * std::numbers::pi);
    circle_side = next_side;
    const Eigen::Vector3d step_v = s.speed_mps * Eigen::Vector3d(std::cos(heading), std::sin(heading), 0.0);
    const Eigen::Vector3d v = s.speed_mps * Eigen::Vector3d(std::cos(sample_heading), std::sin(sample_heading), 0.0);
    out[static_cast<std::size_t>(k)] = {k * slot_s, p, v};
    p += step_v * slot_s;
  }
  return out;
}

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace drn::sim
