#pragma once
// The state-filter interface shared by the EKF and the UKF. Health is reported as values: no method
// on the per-step path throws. A measurement update is committed only if the measurement is valid, the
// geometry is not degenerate, the innovation covariance is positive definite and the updated state
// covariance is finite, symmetric and positive definite; otherwise the state is left exactly as it was
// and the reason is returned and counted.
#include <cstdint>
#include <memory>

#include "drn/tracking/motion_models.hpp"
#include "drn/tracking/radar_measurement.hpp"
#include "drn/tracking/state.hpp"

namespace drn::tracking {

enum class UpdateStatus : std::uint8_t {
  kApplied = 0,
  kNotInitialized,        ///< initialize() was never called
  kInvalidMeasurement,    ///< check_measurement() failed (NaN/inf value, variance <= 0, ...)
  kDegenerateGeometry,    ///< a requested component is not differentiable at the state
  kOutOfOrder,            ///< measurement older than the filter time (use the Tracker's re-filter)
  kNotPositiveDefinite,   ///< innovation or updated covariance not SPD / not finite
};
const char* to_string(UpdateStatus s);

/// Fault bits of the most recent operation (0 = healthy).
enum FilterFault : std::uint32_t {
  kFaultNone = 0,
  kFaultInvalidMeasurement = 1u << 0,
  kFaultDegenerateGeometry = 1u << 1,
  kFaultInnovationNotSpd = 1u << 2,
  kFaultCovarianceNotSpd = 1u << 3,
  kFaultPredictionNotSpd = 1u << 4,
  kFaultOutOfOrder = 1u << 5,
};

/// Counters since construction (replays by the Tracker count again: they are filter operations).
struct FilterHealth {
  std::uint64_t predictions = 0;
  std::uint64_t updates_applied = 0;
  std::uint64_t rejected_invalid = 0;      ///< NaN/inf values, non-positive variances, bad masks
  std::uint64_t rejected_degenerate = 0;
  std::uint64_t rejected_not_spd = 0;      ///< updates refused because a covariance broke
  std::uint64_t rejected_out_of_order = 0;
  std::uint64_t prediction_faults = 0;     ///< predictions refused (state kept) because P broke
  std::uint32_t last_fault_bits = kFaultNone;
};

/// Innovation of a measurement at the current state: nu = z - h (angles wrapped), S, and the squared
/// Mahalanobis distance nu^T S^-1 nu (for gating).
struct Innovation {
  MeasurementVector nu;
  MeasurementMatrix S;
  double mahalanobis2 = 0.0;
  int dim = 0;
};

/// True if P is finite, symmetric to round-off and has a Cholesky factor (positive definite).
bool is_symmetric_positive_definite(const StateMatrix& P);

class StateFilter {
 public:
  explicit StateFilter(std::unique_ptr<MotionModel> motion);
  StateFilter(const StateFilter& other);
  StateFilter& operator=(const StateFilter& other);
  virtual ~StateFilter() = default;
  virtual std::unique_ptr<StateFilter> clone() const = 0;
  virtual const char* name() const = 0;

  /// Sets the state (mean, covariance, time). Returns false (and changes nothing) if x is not finite or
  /// P is not SPD.
  bool initialize(const StateVector& x, const StateMatrix& P, double time_s);
  bool initialized() const { return initialized_; }

  /// Predicts to to_time_s (>= time_s(); an earlier time is a no-op returning false). The same linear
  /// prediction F P F^T + Q serves both filters (the motion models are linear, where the unscented
  /// transform is exact). Returns false, keeping the state, if the predicted covariance is not SPD.
  bool predict(double to_time_s);

  /// Validates z, predicts to z.time_s if it is later than the filter time, then updates.
  /// z.time_s earlier than the filter time (by more than 1 us) is refused with kOutOfOrder.
  /// If `used` is given and the update is applied, it receives the innovation at the prior (the
  /// joint one, also for the staged EKF update): what the IMM's model likelihood needs.
  UpdateStatus update(const RadarMeasurement& z, Innovation* used = nullptr);

  /// Moves the mean onto the plane a x = value along P a^T (the covariance-weighted projection of
  /// constrained Kalman filtering: correlated components follow), keeping P (conservative: the
  /// constraint is an inequality, active only when violated). Returns false, state unchanged, if
  /// a P a^T is not positive or the result is not finite.
  bool project_onto_constraint(const RowJacobian& a, double value);

  /// Innovation of z against the current state (no time check, no change). Not kApplied on failure.
  UpdateStatus innovation(const RadarMeasurement& z, Innovation& out) const;

  const StateVector& state() const { return x_; }
  const StateMatrix& covariance() const { return P_; }
  double time_s() const { return time_s_; }
  const FilterHealth& health() const { return health_; }
  const MotionModel& motion_model() const { return *motion_; }

 protected:
  /// Filter-specific innovation and gain at the current state; called with a validated z.
  /// On kApplied, fills out (nu, S) and the proposed x_new, P_new (not yet checked).
  virtual UpdateStatus compute_update(const RadarMeasurement& z, Innovation& out, StateVector* x_new,
                                      StateMatrix* P_new) const = 0;

 private:
  std::unique_ptr<MotionModel> motion_;
  StateVector x_ = StateVector::Zero();
  StateMatrix P_ = StateMatrix::Identity();
  double time_s_ = 0.0;
  bool initialized_ = false;
  FilterHealth health_;
};

/// Options of the EKF's measurement update (both on by default; both off is the textbook first-order EKF).
struct EkfOptions {
  /// Gaussian second-order terms (Bar-Shalom, Li, Kirubarajan, sec. 10.3.3): with H2_i the Hessian of
  /// component i, the predicted measurement gains the bias 1/2 tr(H2_i P) and the innovation covariance
  /// the curvature term 1/2 tr(H2_i P H2_j P). Why: the radial velocity u.(v - v_s) is bilinear in
  /// position and velocity; with a position sigma of ~10 m, a velocity sigma of ~5 m/s (a fresh track)
  /// and r = 50 m its linearisation error is ~1 m/s, ten times the 0.1 m/s Doppler sigma, and a
  /// first-order EKF trusts the Doppler far too much (overconfident covariance, diverging tracks). The
  /// term vanishes as P shrinks, so a converged track gets the full Doppler accuracy.
  bool second_order = true;
  /// A measurement with radial velocity and geometric components (range, angles) is applied in two
  /// sequential stages: geometry first, then the radial velocity re-linearised at the updated state
  /// (exact for a linear model with independent noise; here it evaluates the Doppler's Jacobian at
  /// the better position). Gating still uses the joint innovation at the prior.
  bool doppler_after_geometry = true;
};

/// Extended Kalman filter: linearised measurement update in Joseph form,
///   K = P H^T S^-1, x+ = x + K nu, P+ = (I - K H) P (I - K H)^T + K R' K^T, symmetrised,
/// with R' = R plus the second-order curvature term when EkfOptions::second_order.
class ExtendedKalmanFilter final : public StateFilter {
 public:
  explicit ExtendedKalmanFilter(std::unique_ptr<MotionModel> motion, EkfOptions options = {})
      : StateFilter(std::move(motion)), options_(options) {}
  std::unique_ptr<StateFilter> clone() const override;
  const char* name() const override { return "ekf"; }
  const EkfOptions& options() const { return options_; }

 protected:
  UpdateStatus compute_update(const RadarMeasurement& z, Innovation& out, StateVector* x_new,
                              StateMatrix* P_new) const override;

 private:
  EkfOptions options_;
};

/// Scaled unscented transform parameters (Van der Merwe). Defaults alpha = 1, beta = 2, kappa = 0:
/// sigma points at +-sqrt(6) sigma, all weights of the mean non-negative (W0 = 0).
struct UnscentedParameters {
  double alpha = 1.0;
  double beta = 2.0;
  double kappa = 0.0;
};

/// Unscented Kalman filter: measurement update through 2n+1 sigma points of the current (x, P); angle
/// components averaged as wrapped deviations from the central point. P+ = P - K S K^T, symmetrised.
class UnscentedKalmanFilter final : public StateFilter {
 public:
  explicit UnscentedKalmanFilter(std::unique_ptr<MotionModel> motion, UnscentedParameters params = {});
  std::unique_ptr<StateFilter> clone() const override;
  const char* name() const override { return "ukf"; }

 protected:
  UpdateStatus compute_update(const RadarMeasurement& z, Innovation& out, StateVector* x_new,
                              StateMatrix* P_new) const override;

 private:
  UnscentedParameters params_;
};

enum class FilterKind { kEkf, kUkf };
/// The filter of `kind`; `ekf` options apply to the EKF only.
std::unique_ptr<StateFilter> make_filter(FilterKind kind, std::unique_ptr<MotionModel> motion,
                                         EkfOptions ekf = {});

}  // namespace drn::tracking
