#include "drn/sim/world.hpp"

#include <cmath>
#include <numbers>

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

std::vector<TargetSample> target_random_walk(const TargetSettings& s, const World& world, double slot_s, int slots,
                                             std::mt19937_64& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-std::numbers::pi, std::numbers::pi);
  std::vector<TargetSample> out(static_cast<std::size_t>(slots));
  Eigen::Vector3d p = s.start_m;
  double heading = uniform(rng);
  const double step = s.speed_mps * slot_s;
  auto free = [&](const Eigen::Vector3d& q) {
    return q.x() >= s.bounds_min_m[0] && q.x() <= s.bounds_max_m[0] && q.y() >= s.bounds_min_m[1] &&
           q.y() <= s.bounds_max_m[1] && !world.blocked_point(q, s.building_clearance_m);
  };
  for (int k = 0; k < slots; ++k) {
    heading += s.heading_noise_rad_per_sqrt_s * std::sqrt(slot_s) * gauss(rng);
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    constexpr double kTurn = std::numbers::pi / 12.0;  // 15 deg
    // First pass: the next step and a look-ahead point kLookAheadSteps steps on must be free, so the
    // target starts turning before a wall and turns gradually (a sharp turn would be a velocity jump
    // no tracker model expects). Second pass: only the next step (a dead end).
    constexpr double kLookAheadSteps = 4.0;
    bool found = false;
    for (int pass = 0; pass < 2 && !found; ++pass) {
      for (int m = 0; m <= 12 && !found; ++m) {
        for (int sign : {+1, -1}) {
          if (m == 0 && sign < 0) continue;
          const double h = heading + sign * m * kTurn;
          const Eigen::Vector3d d(std::cos(h), std::sin(h), 0.0);
          if (free(p + step * d) && (pass == 1 || free(p + kLookAheadSteps * step * d))) {
            heading = h;
            v = s.speed_mps * d;
            found = true;
            break;
          }
        }
      }
    }
    heading = std::remainder(heading, 2.0 * std::numbers::pi);
    out[static_cast<std::size_t>(k)] = {k * slot_s, p, v};
    p += v * slot_s;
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
