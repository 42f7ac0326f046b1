#include "drn/tracking/filter.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "drn/tracking/measurement_models.hpp"

namespace drn::tracking {

namespace {

// M = (M + M^T) / 2 through a temporary. Written as one assignment, Eigen evaluates the expression lazily
// into M while reading M^T, so the later elements average with already averaged ones and the result is
// not symmetric (aliasing).
template <typename Matrix>
void symmetrize(Matrix& m) {
  const Matrix sym = 0.5 * (m + m.transpose());
  m = sym;
}
constexpr double kTimeTolerance_s = 1e-6;

// Relative asymmetry allowed before the explicit symmetrisation hides a real defect (a bug upstream
// produces O(1) asymmetry; round-off in F P F^T or the Joseph form stays near 1e-16 relative).
constexpr double kSymmetryTolerance = 1e-9;

bool innovation_spd(const MeasurementMatrix& S) {
  if (!S.allFinite()) return false;
  Eigen::LLT<MeasurementMatrix> llt(S);
  return llt.info() == Eigen::Success;
}
}  // namespace

const char* to_string(UpdateStatus s) {
  switch (s) {
    case UpdateStatus::kApplied: return "applied";
    case UpdateStatus::kNotInitialized: return "filter not initialised";
    case UpdateStatus::kInvalidMeasurement: return "invalid measurement";
    case UpdateStatus::kDegenerateGeometry: return "degenerate geometry";
    case UpdateStatus::kOutOfOrder: return "measurement older than the filter time";
    case UpdateStatus::kNotPositiveDefinite: return "covariance not positive definite";
  }
  return "?";
}

bool is_symmetric_positive_definite(const StateMatrix& P) {
  if (!P.allFinite()) return false;
  const double scale = P.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return false;
  if ((P - P.transpose()).cwiseAbs().maxCoeff() > kSymmetryTolerance * scale) return false;
  Eigen::LLT<StateMatrix> llt(P);
  return llt.info() == Eigen::Success;
}

StateFilter::StateFilter(std::unique_ptr<MotionModel> motion) : motion_(std::move(motion)) {
  if (!motion_) throw std::invalid_argument("StateFilter needs a motion model");
}
StateFilter::StateFilter(const StateFilter& o)
    : motion_(o.motion_->clone()), x_(o.x_), P_(o.P_), time_s_(o.time_s_), initialized_(o.initialized_),
      health_(o.health_) {}
StateFilter& StateFilter::operator=(const StateFilter& o) {
  if (this != &o) {
    motion_ = o.motion_->clone();
    x_ = o.x_;
    P_ = o.P_;
    time_s_ = o.time_s_;
    initialized_ = o.initialized_;
    health_ = o.health_;
  }
  return *this;
}

bool StateFilter::initialize(const StateVector& x, const StateMatrix& P, double time_s) {
  if (!x.allFinite() || !std::isfinite(time_s)) return false;
  const StateMatrix Ps = 0.5 * (P + P.transpose());
  if (!is_symmetric_positive_definite(Ps)) return false;
  x_ = x;
  P_ = Ps;
  time_s_ = time_s;
  initialized_ = true;
  return true;
}

bool StateFilter::predict(double to_time_s) {
  if (!initialized_ || !std::isfinite(to_time_s) || to_time_s < time_s_) return false;
  const double dt = to_time_s - time_s_;
  if (dt == 0.0) return true;
  const StateMatrix F = motion_->transition(dt);
  StateMatrix P = F * P_ * F.transpose() + motion_->process_noise(dt);
  symmetrize(P);
  const StateVector x = F * x_;
  ++health_.predictions;
  if (!x.allFinite() || !is_symmetric_positive_definite(P)) {
    ++health_.prediction_faults;
    health_.last_fault_bits = kFaultPredictionNotSpd;
    return false;
  }
  x_ = x;
  P_ = P;
  time_s_ = to_time_s;
  health_.last_fault_bits = kFaultNone;
  return true;
}

bool StateFilter::project_onto_constraint(const RowJacobian& a, double value) {
  if (!initialized_ || !std::isfinite(value) || !a.allFinite()) return false;
  const StateVector Pa = P_ * a.transpose();
  const double s = a.dot(Pa);
  if (!(s > 0.0)) return false;
  const StateVector x = x_ + Pa * ((value - a.dot(x_)) / s);
  if (!x.allFinite()) return false;
  x_ = x;
  return true;
}

UpdateStatus StateFilter::innovation(const RadarMeasurement& z, Innovation& out) const {
  if (!initialized_) return UpdateStatus::kNotInitialized;
  if (check_measurement(z) != MeasurementFault::kNone) return UpdateStatus::kInvalidMeasurement;
  const UpdateStatus s = compute_update(z, out, nullptr, nullptr);
  return s;
}

UpdateStatus StateFilter::update(const RadarMeasurement& z, Innovation* used) {
  if (!initialized_) return UpdateStatus::kNotInitialized;
  if (check_measurement(z) != MeasurementFault::kNone) {
    ++health_.rejected_invalid;
    health_.last_fault_bits = kFaultInvalidMeasurement;
    return UpdateStatus::kInvalidMeasurement;
  }
  if (z.time_s < time_s_ - kTimeTolerance_s) {
    ++health_.rejected_out_of_order;
    health_.last_fault_bits = kFaultOutOfOrder;
    return UpdateStatus::kOutOfOrder;
  }
  // Work on a copy so that a refused update (after a successful prediction) leaves the state as it
  // was before the call.
  const StateVector x_before = x_;
  const StateMatrix P_before = P_;
  const double t_before = time_s_;
  if (z.time_s > time_s_ && !predict(z.time_s)) return UpdateStatus::kNotPositiveDefinite;
  Innovation inn;
  StateVector x_new;
  StateMatrix P_new;
  UpdateStatus s = compute_update(z, inn, &x_new, &P_new);
  if (s == UpdateStatus::kApplied) {
    symmetrize(P_new);
    if (!x_new.allFinite() || !is_symmetric_positive_definite(P_new)) s = UpdateStatus::kNotPositiveDefinite;
  }
  if (s != UpdateStatus::kApplied) {
    x_ = x_before;
    P_ = P_before;
    time_s_ = t_before;
    if (s == UpdateStatus::kDegenerateGeometry) {
      ++health_.rejected_degenerate;
      health_.last_fault_bits = kFaultDegenerateGeometry;
    } else {
      ++health_.rejected_not_spd;
      health_.last_fault_bits = kFaultCovarianceNotSpd;
    }
    return s;
  }
  x_ = x_new;
  P_ = P_new;
  if (used) *used = inn;
  ++health_.updates_applied;
  health_.last_fault_bits = kFaultNone;
  return UpdateStatus::kApplied;
}

// ---------------------------------------------------------------------------------------------- EKF

std::unique_ptr<StateFilter> ExtendedKalmanFilter::clone() const {
  return std::make_unique<ExtendedKalmanFilter>(*this);
}

namespace {
// One EKF update of the components `mask` of z at (x, P). Fills the innovation (nu, S, d2) and, if
// x_new, the updated state. With second_order, the predicted measurement and S carry the Gaussian
// second-order terms (see EkfOptions).
UpdateStatus ekf_stage(const StateVector& x, const StateMatrix& P, const RadarMeasurement& z_full, ComponentMask mask,
                       bool second_order, Innovation& out, StateVector* x_new, StateMatrix* P_new) {
  RadarMeasurement z = z_full;
  z.components = mask;
  MeasurementVector h;
  MeasurementJacobian H;
  if (!predict_measurement(x, z.sensor, mask, h, &H)) return UpdateStatus::kDegenerateGeometry;
  MeasurementMatrix R = noise_covariance(z);
  const int m = static_cast<int>(h.rows());
  if (second_order) {
    std::array<StateMatrix, kMaxMeasurementDim> H2P;
    int row = 0;
    StateMatrix H2;
    for (int c = 0; c < kNumComponents; ++c) {
      if (!(mask & (1u << c))) continue;
      if (!component_hessian(static_cast<Component>(c), x, z.sensor, H2)) return UpdateStatus::kDegenerateGeometry;
      H2P[static_cast<std::size_t>(row)] = H2 * P;
      h(row) += 0.5 * H2P[static_cast<std::size_t>(row)].trace();
      ++row;
    }
    for (int a = 0; a < m; ++a)
      for (int b = 0; b <= a; ++b) {
        const double t = 0.5 * (H2P[static_cast<std::size_t>(a)] * H2P[static_cast<std::size_t>(b)]).trace();
        R(a, b) += t;
        if (a != b) R(b, a) += t;
      }
  }
  out.dim = m;
  out.nu = measurement_residual(measured_values(z), h, mask);
  const GainMatrix PHt = P * H.transpose();
  out.S = H * PHt + R;
  symmetrize(out.S);
  if (!innovation_spd(out.S)) return UpdateStatus::kNotPositiveDefinite;
  Eigen::LLT<MeasurementMatrix> llt(out.S);
  out.mahalanobis2 = out.nu.dot(llt.solve(out.nu));
  if (!x_new) return UpdateStatus::kApplied;
  // K = P H^T S^-1  <=>  K^T = S^-1 (P H^T)^T  (S symmetric).
  const GainMatrix K = llt.solve(PHt.transpose()).transpose();
  *x_new = x + K * out.nu;
  const StateMatrix IKH = StateMatrix::Identity() - K * H;
  *P_new = IKH * P * IKH.transpose() + K * R * K.transpose();
  return UpdateStatus::kApplied;
}
}  // namespace

UpdateStatus ExtendedKalmanFilter::compute_update(const RadarMeasurement& z, Innovation& out,
                                                  StateVector* x_new, StateMatrix* P_new) const {
  const StateVector& x = state();
  const StateMatrix& P = covariance();
  const ComponentMask geometry = z.components & static_cast<ComponentMask>(~kRadialVelocityBit);
  const bool staged = options_.doppler_after_geometry && (z.components & kRadialVelocityBit) && geometry != 0;
  // The joint innovation at the prior serves the gate; a single-stage update also uses it.
  const UpdateStatus s = ekf_stage(x, P, z, z.components, options_.second_order, out, staged ? nullptr : x_new,
                                   staged ? nullptr : P_new);
  if (s != UpdateStatus::kApplied || !x_new || !staged) return s;
  Innovation stage;
  StateVector x1;
  StateMatrix P1;
  const UpdateStatus s1 = ekf_stage(x, P, z, geometry, options_.second_order, stage, &x1, &P1);
  if (s1 != UpdateStatus::kApplied) return s1;
  symmetrize(P1);
  return ekf_stage(x1, P1, z, kRadialVelocityBit, options_.second_order, stage, x_new, P_new);
}

// ---------------------------------------------------------------------------------------------- UKF

UnscentedKalmanFilter::UnscentedKalmanFilter(std::unique_ptr<MotionModel> motion, UnscentedParameters params)
    : StateFilter(std::move(motion)), params_(params) {
  if (!(params_.alpha > 0.0) || !std::isfinite(params_.beta) || !(kStateDim + params_.kappa > 0.0))
    throw std::invalid_argument("UnscentedParameters: need alpha > 0, finite beta and n + kappa > 0");
}

std::unique_ptr<StateFilter> UnscentedKalmanFilter::clone() const {
  return std::make_unique<UnscentedKalmanFilter>(*this);
}

UpdateStatus UnscentedKalmanFilter::compute_update(const RadarMeasurement& z, Innovation& out,
                                                   StateVector* x_new, StateMatrix* P_new) const {
  constexpr int n = kStateDim;
  constexpr int kPoints = 2 * n + 1;
  const StateVector& x = state();
  const StateMatrix& P = covariance();
  const double a2 = params_.alpha * params_.alpha;
  const double lambda = a2 * (n + params_.kappa) - n;
  const double wm0 = lambda / (n + lambda);
  const double wc0 = wm0 + (1.0 - a2 + params_.beta);
  const double wi = 1.0 / (2.0 * (n + lambda));

  Eigen::LLT<StateMatrix> llt_p((n + lambda) * P);
  if (llt_p.info() != Eigen::Success) return UpdateStatus::kNotPositiveDefinite;
  const StateMatrix L = llt_p.matrixL();

  const int m = component_count(z.components);
  Eigen::Matrix<double, kStateDim, kPoints> X;
  Eigen::Matrix<double, Eigen::Dynamic, kPoints, 0, kMaxMeasurementDim, kPoints> Z(m, kPoints);
  X.col(0) = x;
  for (int i = 0; i < n; ++i) {
    X.col(1 + i) = x + L.col(i);
    X.col(1 + n + i) = x - L.col(i);
  }
  MeasurementVector h;
  for (int k = 0; k < kPoints; ++k) {
    if (!predict_measurement(X.col(k), z.sensor, z.components, h)) return UpdateStatus::kDegenerateGeometry;
    Z.col(k) = h;
  }
  // Mean of the predicted measurement: angles averaged as wrapped deviations from the central point,
  // so sigma points straddling azimuth +-pi do not average to 0.
  const MeasurementVector z0 = Z.col(0);
  MeasurementVector dz_mean = MeasurementVector::Zero(m);
  for (int k = 1; k < kPoints; ++k) dz_mean += wi * measurement_residual(Z.col(k), z0, z.components);
  const MeasurementVector z_mean = z0 + dz_mean;

  out.dim = m;
  out.S = noise_covariance(z);
  Eigen::Matrix<double, kStateDim, Eigen::Dynamic, 0, kStateDim, kMaxMeasurementDim> Pxz =
      Eigen::Matrix<double, kStateDim, Eigen::Dynamic, 0, kStateDim, kMaxMeasurementDim>::Zero(n, m);
  for (int k = 0; k < kPoints; ++k) {
    const double w = (k == 0) ? wc0 : wi;
    const MeasurementVector dz = measurement_residual(Z.col(k), z_mean, z.components);
    out.S.noalias() += w * dz * dz.transpose();
    Pxz.noalias() += w * (X.col(k) - x) * dz.transpose();
  }
  symmetrize(out.S);
  if (!innovation_spd(out.S)) return UpdateStatus::kNotPositiveDefinite;
  out.nu = measurement_residual(measured_values(z), z_mean, z.components);
  Eigen::LLT<MeasurementMatrix> llt(out.S);
  out.mahalanobis2 = out.nu.dot(llt.solve(out.nu));
  if (!x_new) return UpdateStatus::kApplied;
  const GainMatrix K = llt.solve(Pxz.transpose()).transpose();
  *x_new = x + K * out.nu;
  *P_new = P - K * out.S * K.transpose();
  return UpdateStatus::kApplied;
}

std::unique_ptr<StateFilter> make_filter(FilterKind kind, std::unique_ptr<MotionModel> motion, EkfOptions ekf) {
  if (kind == FilterKind::kUkf) return std::make_unique<UnscentedKalmanFilter>(std::move(motion));
  return std::make_unique<ExtendedKalmanFilter>(std::move(motion), ekf);
}

}  // namespace drn::tracking
