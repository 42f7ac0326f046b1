#include "drn/planning/environment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "drn/data/errors.hpp"

namespace drn::planning {

bool AxisAlignedBox::contains(const Eigen::Vector3d& p_m) const {
  return (p_m.array() >= min_m.array()).all() && (p_m.array() <= max_m.array()).all();
}

bool segment_intersects_box(const Eigen::Vector3d& a_m, const Eigen::Vector3d& b_m, const AxisAlignedBox& box,
                            bool interior_only) {
  // Parametrise the segment as a + t (b - a), t in [0, 1], and clip t by the three slabs.
  const Eigen::Vector3d d = b_m - a_m;
  double t_enter = -std::numeric_limits<double>::infinity();
  double t_exit = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double lo = box.min_m[i], hi = box.max_m[i], a = a_m[i];
    if (d[i] == 0.0) {  // parallel to this slab: inside it or never
      const bool inside = interior_only ? (a > lo && a < hi) : (a >= lo && a <= hi);
      if (!inside) return false;
      continue;
    }
    double t1 = (lo - a) / d[i], t2 = (hi - a) / d[i];
    if (t1 > t2) std::swap(t1, t2);
    t_enter = std::max(t_enter, t1);
    t_exit = std::min(t_exit, t2);
  }
  if (interior_only) {
    // The open box meets the segment iff the open interval (t_enter, t_exit) meets [0, 1].
    return t_enter < t_exit && t_enter < 1.0 && t_exit > 0.0;
  }
  return std::max(t_enter, 0.0) <= std::min(t_exit, 1.0);
}

BoxWorld::BoxWorld(std::vector<AxisAlignedBox> boxes, double flight_clearance_m)
    : boxes_(std::move(boxes)), clearance_m_(flight_clearance_m) {
  if (!(std::isfinite(flight_clearance_m) && flight_clearance_m >= 0.0)) {
    throw InputError("BoxWorld: flight_clearance_m = " + std::to_string(flight_clearance_m) +
                     ", expected a finite value >= 0");
  }
  inflated_.reserve(boxes_.size());
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    const AxisAlignedBox& b = boxes_[i];
    if (!b.min_m.allFinite() || !b.max_m.allFinite() || (b.min_m.array() > b.max_m.array()).any()) {
      throw InputError("BoxWorld: box " + std::to_string(i) + " has min (" + std::to_string(b.min_m.x()) + ", " +
                       std::to_string(b.min_m.y()) + ", " + std::to_string(b.min_m.z()) + ") and max (" +
                       std::to_string(b.max_m.x()) + ", " + std::to_string(b.max_m.y()) + ", " +
                       std::to_string(b.max_m.z()) + "), expected finite corners with min <= max on every axis");
    }
    AxisAlignedBox g = b;
    g.min_m.array() -= flight_clearance_m;
    g.max_m.array() += flight_clearance_m;
    inflated_.push_back(g);
  }
}

bool BoxWorld::line_of_sight(const Eigen::Vector3d& sensor_m, const Eigen::Vector3d& target_m) const {
  if (!sensor_m.allFinite() || !target_m.allFinite()) return false;
  for (const AxisAlignedBox& b : boxes_) {
    if (segment_intersects_box(sensor_m, target_m, b, /*interior_only=*/true)) return false;
  }
  return true;
}

bool BoxWorld::segment_is_free(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const {
  if (!from_m.allFinite() || !to_m.allFinite()) return false;
  for (const AxisAlignedBox& b : inflated_) {
    if (segment_intersects_box(from_m, to_m, b, /*interior_only=*/false)) return false;
  }
  return true;
}

bool BoxWorld::inside_obstacle(const Eigen::Vector3d& p_m) const {
  return std::any_of(boxes_.begin(), boxes_.end(), [&](const AxisAlignedBox& b) { return b.contains(p_m); });
}

}  // namespace drn::planning
