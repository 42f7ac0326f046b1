#pragma once
// Target state of the tracker: position and velocity in the world ENU frame.
//   x = [p_east_m, p_north_m, p_up_m, v_east_mps, v_north_mps, v_up_mps]
// Fixed-size Eigen types, so that nothing on the per-step path allocates.
#include <Eigen/Core>

namespace drn::tracking {

inline constexpr int kStateDim = 6;         ///< [p; v], 3-D
inline constexpr int kMaxMeasurementDim = 4;  ///< range, azimuth, elevation, radial velocity

using StateVector = Eigen::Matrix<double, kStateDim, 1>;
using StateMatrix = Eigen::Matrix<double, kStateDim, kStateDim>;

/// Stacked measurement quantities: at most kMaxMeasurementDim rows, stored inline (no heap).
using MeasurementVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxMeasurementDim, 1>;
using MeasurementMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxMeasurementDim, kMaxMeasurementDim>;
using MeasurementJacobian = Eigen::Matrix<double, Eigen::Dynamic, kStateDim, 0, kMaxMeasurementDim, kStateDim>;
using GainMatrix = Eigen::Matrix<double, kStateDim, Eigen::Dynamic, 0, kStateDim, kMaxMeasurementDim>;
/// Jacobian of one scalar measurement with respect to the state.
using RowJacobian = Eigen::Matrix<double, 1, kStateDim>;

inline Eigen::Vector3d position_of(const StateVector& x) { return x.head<3>(); }
inline Eigen::Vector3d velocity_of(const StateVector& x) { return x.tail<3>(); }

}  // namespace drn::tracking
