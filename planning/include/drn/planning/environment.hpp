#pragma once
// What the planner needs to know about the world: whether a radar sees the target (line of sight) and
// whether a UAV can fly a straight segment (obstacles). The simulator plugs its buildings in behind
// this interface; BoxWorld is a ready implementation for axis-aligned boxes (buildings), used by the
// tests and the benchmark and available to the simulator.
#include <span>
#include <vector>

#include <Eigen/Core>

namespace drn::planning {

class PlanningEnvironment {
 public:
  virtual ~PlanningEnvironment() = default;
  /// True if nothing blocks the straight path from the radar at sensor_m to the target at target_m
  /// (world ENU, m). A target inside an obstacle is seen by nobody.
  virtual bool line_of_sight(const Eigen::Vector3d& sensor_m, const Eigen::Vector3d& target_m) const = 0;
  /// True if a UAV flying the straight segment from_m -> to_m (both included) meets no obstacle.
  /// A segment that starts, ends or passes inside an obstacle is not free.
  virtual bool segment_is_free(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const = 0;
};

/// No obstacles: every line of sight is clear and every segment free.
class OpenSky final : public PlanningEnvironment {
 public:
  bool line_of_sight(const Eigen::Vector3d&, const Eigen::Vector3d&) const override { return true; }
  bool segment_is_free(const Eigen::Vector3d&, const Eigen::Vector3d&) const override { return true; }
};

/// Closed axis-aligned box [min_m, max_m] (world ENU, m).
struct AxisAlignedBox {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
  bool contains(const Eigen::Vector3d& p_m) const;
};

/// Slab test of the closed segment a -> b (a == b is a point test) against the box.
/// interior_only = false: the closed box (touching a face counts as meeting);
/// interior_only = true: the open box (a segment that only grazes a face, or ends on it, does not meet).
bool segment_intersects_box(const Eigen::Vector3d& a_m, const Eigen::Vector3d& b_m, const AxisAlignedBox& box,
                            bool interior_only = false);

/// Buildings as boxes. Flight segments keep `flight_clearance_m` from every box (segment_is_free tests
/// the closed boxes inflated by it); a line of sight is blocked only by a box's interior, so a radar
/// standing on a rooftop, or a target touching a wall, is still seen.
class BoxWorld final : public PlanningEnvironment {
 public:
  /// Throws drn::InputError if a box has min > max on some axis or a non-finite corner, or if
  /// flight_clearance_m is negative or not finite.
  explicit BoxWorld(std::vector<AxisAlignedBox> boxes, double flight_clearance_m = 0.0);
  bool line_of_sight(const Eigen::Vector3d& sensor_m, const Eigen::Vector3d& target_m) const override;
  bool segment_is_free(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m) const override;
  /// True if p_m lies inside (or on) a box, without clearance.
  bool inside_obstacle(const Eigen::Vector3d& p_m) const;
  std::span<const AxisAlignedBox> boxes() const { return boxes_; }

 private:
  std::vector<AxisAlignedBox> boxes_;
  std::vector<AxisAlignedBox> inflated_;
  double clearance_m_;
};

}  // namespace drn::planning
