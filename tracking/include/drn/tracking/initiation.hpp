#pragma once
// Position fixes for track initiation from a few first detections, built on the measurement models
// (position part of their Jacobians): range + bearing from one radar, ranges from three or more radars
// (multilateration), bearings from two or more radars (triangulation). Each returns the fix with its
// covariance (J^T R^-1 J)^-1 at the solution and the chi-square of the residuals. These run once per
// initiation, not per step, and may allocate.
#include <optional>
#include <span>

#include <Eigen/Core>

#include "drn/tracking/radar_measurement.hpp"

namespace drn::tracking {

struct PositionFix {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();      ///< ENU (m)
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Identity();  ///< (m^2)
  double residual_chi2 = 0.0;  ///< sum of squared normalised residuals at the solution
  int residual_dof = 0;        ///< number of scalar measurements - 3
};

/// Optional Gaussian prior on the height (up coordinate), for sensing that cannot see it.
struct HeightPrior {
  double height_m = 0.0;
  double sigma_m = 0.0;  ///< <= 0: no prior
};

/// Gauss-Newton refinement of a position from the range / azimuth / elevation components of zs
/// (radial velocity ignored; all zs treated as simultaneous), with an optional height prior. Starts at
/// `position_m`, at most max_iterations steps. Returns nullopt if the normal matrix is singular (too
/// few or collinear constraints) or the iteration meets a degenerate geometry.
std::optional<PositionFix> refine_position(std::span<const RadarMeasurement> zs, const Eigen::Vector3d& position_m,
                                           int max_iterations = 20, HeightPrior height = {});

/// Position from one measurement holding range, azimuth and elevation: s + r u(az, el), refined.
std::optional<PositionFix> locate_range_bearing(const RadarMeasurement& z);

/// Multilateration from the range components of zs (>= 3 distinct sensor positions). Linearised least
/// squares on differences of squared ranges gives the start; when the sensors are (nearly) coplanar,
/// as three UAVs always are, that system leaves the offset along the plane normal free and the two
/// mirror solutions are both tried: Gauss-Newton from each, the lower residual wins, and within a
/// residual difference of 1 (chi-square units, no evidence either way) the one whose height is
/// closer to altitude_hint_m.
std::optional<PositionFix> multilaterate(std::span<const RadarMeasurement> zs, double altitude_hint_m);

/// Triangulation from the azimuth+elevation components of zs (>= 2 sensors, non-parallel lines of
/// sight): the least-squares point closest to all lines of sight, then Gauss-Newton on the angles.
std::optional<PositionFix> triangulate(std::span<const RadarMeasurement> zs);

/// Horizontal triangulation from azimuth-only measurements (>= 2 sensors, non-parallel): the
/// least-squares crossing of the vertical planes of the azimuths, the height taken from the prior (its
/// sigma becomes the fix's vertical uncertainty), then Gauss-Newton on the azimuths and the prior.
std::optional<PositionFix> triangulate_azimuths(std::span<const RadarMeasurement> zs, HeightPrior height);

}  // namespace drn::tracking
