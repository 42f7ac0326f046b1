#pragma once
// Fisher information of the target state x = [p; v] (world ENU) gathered by a set of radars, and the
// optimal-design criteria the planner maximises.
//
// One radar measuring the components of `mask` with independent Gaussian noise of variances
// var_c(d, RCS) contributes  sum_c  J_c^T J_c / var_c,  J_c = dh_c/dx  from drn::tracking's
// measurement models (the same h(x) and Jacobians as the EKF update; nothing is re-derived here).
// Components carry no information where:
//   - the line of sight from the radar to the target is blocked (environment callback),
//   - the noise model says the radar would not detect the target (e.g. SNR below threshold),
//   - the model is not differentiable there (target at the sensor, or straight above it for angles).
// The posterior information of a slot is the information of the predicted state (inverse of the
// EKF prediction covariance P(k+1|k)) plus the sum over radars: the inverse of the posterior
// covariance that a linearised update would produce (the Bayesian CRLB of the slot).
#include <span>

#include <Eigen/Core>

#include "drn/planning/environment.hpp"
#include "drn/planning/noise_models.hpp"
#include "drn/tracking/radar_measurement.hpp"
#include "drn/tracking/state.hpp"

namespace drn::planning {

using tracking::ComponentMask;
using tracking::SensorState;
using tracking::StateMatrix;
using tracking::StateVector;

/// A radar as the information computation sees it: where it is, how it moves, what it measures.
struct RadarGeometry {
  SensorState state;               ///< position (m) and velocity (m/s), world ENU
  ComponentMask components = 0;    ///< components it measures (tracking::kRangeBit | ...)
};

/// What the information takes from a radial-velocity (Doppler) component rr = u^T (v - v_s), with
/// u = (p - p_s) / r the line-of-sight unit vector and r = |p - p_s|:
///   kFull: the whole Jacobian [ (v - v_s - rr u)^T / r , u^T ], as the EKF uses it. Its position part
///     (the cross-range relative velocity over the range) rests on the velocity estimate, which a
///     fresh or manoeuvring track does not have.
///   kVelocityOnly: only d(rr)/dv = u^T, i.e. u u^T / var added to the velocity block: what the line
///     of sight tells about the target velocity, a function of the geometry (and the noise law) alone.
///   kNone: the component contributes nothing (the geometric components only).
enum class RadialVelocityInformation { kFull, kVelocityOnly, kNone };

/// Adds the information of one radar about the target state `target` to `info`. `environment` may be
/// null (open sky). Returns the number of components that contributed (0 = no information: blocked,
/// not detected or degenerate). Never throws; a non-finite input contributes nothing.
int add_radar_information(const StateVector& target, double rcs_m2, const RadarGeometry& radar,
                          const MeasurementNoiseModel& noise, const PlanningEnvironment* environment,
                          StateMatrix& info,
                          RadialVelocityInformation radial_velocity = RadialVelocityInformation::kFull);

/// Information of a Gaussian prior of covariance P: P^-1. P is symmetrised; eigen-directions with
/// variance <= 0 or not finite (a component the prior knows nothing about) get zero information, so
/// the result is always finite, symmetric and positive semi-definite. A P with a NaN gives zero.
StateMatrix information_from_covariance(const StateMatrix& P);

/// information_from_covariance(P_pred) + sum over radars of add_radar_information.
StateMatrix posterior_information(const StateVector& target, const StateMatrix& predicted_covariance,
                                  double rcs_m2, std::span<const RadarGeometry> radars,
                                  const MeasurementNoiseModel& noise, const PlanningEnvironment* environment,
                                  RadialVelocityInformation radial_velocity = RadialVelocityInformation::kFull);

/// Optimal-design criteria, all to be MAXIMISED, on an information matrix M:
///   kD: log det M                        (D-optimal: smallest confidence-ellipsoid volume)
///   kA: -trace(M^-1)                     (A-optimal: smallest mean squared error)
///   kE: lambda_min(M)                    (E-optimal: best worst direction)
enum class Criterion { kD, kA, kE };

/// Which part of the state the criterion looks at.
///   kPosition: the 3x3 marginal information of position, the Schur complement
///       M_p = J_pp - J_pv J_vv^+ J_vp,
///     i.e. the inverse of the position block of J^-1: the information about position when velocity is
///     unknown and estimated too. Not the bare block J_pp, which assumes velocity known and so
///     overstates what a tracker with a correlated prediction (any CV prediction) can achieve.
///     J_vv^+ is a pseudo-inverse, exact for a positive semi-definite J (range(J_vp) lies in
///     range(J_vv)); without a prior and without Doppler J_vv = 0 and M_p = J_pp.
///   kPositionVelocity: the full 6x6 information.
enum class InformationBlock { kPosition, kPositionVelocity };

/// Eigenvalues below this floor count as this floor in kD and kA, so a singular matrix gives a large
/// but finite penalty (never -inf or NaN) and singular candidates still compare. Units of the
/// information (1/m^2 for position); far below any information a real measurement or prior gives.
inline constexpr double kDefaultEigenvalueFloor = 1e-12;

/// The matrix the criterion is evaluated on: 3x3 position marginal or 6x6 (rows = 3 or 6).
using ReducedInformation = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
ReducedInformation reduce_information(const StateMatrix& info, InformationBlock block);

/// Criterion value of an information matrix (symmetric positive semi-definite expected; it is
/// symmetrised and negative eigenvalues from round-off are floored). Finite for any finite input.
double criterion_value(const ReducedInformation& m, Criterion c, double eigenvalue_floor = kDefaultEigenvalueFloor);

/// criterion_value(reduce_information(info, block), c, floor).
double evaluate_criterion(const StateMatrix& info, Criterion c, InformationBlock block,
                          double eigenvalue_floor = kDefaultEigenvalueFloor);

const char* to_string(Criterion c);
const char* to_string(InformationBlock b);
const char* to_string(RadialVelocityInformation r);

}  // namespace drn::planning
