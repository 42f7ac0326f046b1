#include "drn/planning/fisher_information.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "drn/tracking/measurement_models.hpp"

namespace drn::planning {

using tracking::Component;
using tracking::kNumComponents;

int add_radar_information(const StateVector& target, double rcs_m2, const RadarGeometry& radar,
                          const MeasurementNoiseModel& noise, const PlanningEnvironment* environment,
                          StateMatrix& info, RadialVelocityInformation radial_velocity) {
  if (radar.components == 0 || !target.allFinite() || !radar.state.position_m.allFinite() ||
      !radar.state.velocity_mps.allFinite() || !(std::isfinite(rcs_m2) && rcs_m2 > 0.0)) {
    return 0;
  }
  const Eigen::Vector3d target_position = target.head<3>();
  const double range_m = (target_position - radar.state.position_m).norm();
  if (environment != nullptr && !environment->line_of_sight(radar.state.position_m, target_position)) return 0;
  ComponentVariances variance{};
  if (!noise.variances(range_m, rcs_m2, variance)) return 0;
  // One component at a time, so that a component degenerate here (azimuth straight above the radar)
  // costs only its own information, as the measurement models ask of a planner.
  int used = 0;
  for (int c = 0; c < kNumComponents; ++c) {
    const auto bit = tracking::component_bit(static_cast<Component>(c));
    if ((radar.components & bit) == 0) continue;
    if (bit == tracking::kRadialVelocityBit && radial_velocity != RadialVelocityInformation::kFull) {
      if (radial_velocity == RadialVelocityInformation::kNone) continue;
      // d(rr)/dv = u^T. Same refusals as the measurement model: no direction at the sensor itself,
      // no information from a variance that is not positive and finite.
      const double var = variance[static_cast<int>(Component::kRadialVelocity)];
      if (!(range_m >= tracking::kMinRange_m) || !(var > 0.0) || !std::isfinite(var)) continue;
      const Eigen::Vector3d u = (target_position - radar.state.position_m) / range_m;
      info.bottomRightCorner<3, 3>().noalias() += (u / var) * u.transpose();
      ++used;
      continue;
    }
    if (tracking::add_fisher_information(target, radar.state, bit, variance, info)) ++used;
  }
  return used;
}

StateMatrix information_from_covariance(const StateMatrix& P) {
  if (!P.allFinite()) return StateMatrix::Zero();
  const StateMatrix S = 0.5 * (P + P.transpose());
  Eigen::SelfAdjointEigenSolver<StateMatrix> eig(S);
  if (eig.info() != Eigen::Success) return StateMatrix::Zero();
  const auto& lambda = eig.eigenvalues();
  // Directions whose variance is not meaningfully positive (relative to the largest, or absolutely)
  // are unknown to the prior: zero information there rather than an enormous or negative one.
  const double cutoff = std::max(lambda.cwiseAbs().maxCoeff() * 1e-14, 1e-300);
  Eigen::Matrix<double, 6, 1> inv = Eigen::Matrix<double, 6, 1>::Zero();
  for (int i = 0; i < 6; ++i) {
    if (lambda[i] > cutoff) inv[i] = 1.0 / lambda[i];
  }
  StateMatrix info = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
  return 0.5 * (info + info.transpose());
}

StateMatrix posterior_information(const StateVector& target, const StateMatrix& predicted_covariance, double rcs_m2,
                                  std::span<const RadarGeometry> radars, const MeasurementNoiseModel& noise,
                                  const PlanningEnvironment* environment, RadialVelocityInformation radial_velocity) {
  StateMatrix info = information_from_covariance(predicted_covariance);
  for (const RadarGeometry& r : radars) add_radar_information(target, rcs_m2, r, noise, environment, info, radial_velocity);
  return info;
}

namespace {

// Cholesky factor A = L L^T of a symmetric 3x3 matrix (lower triangle read) and L^-1, written out:
// the planner evaluates a few hundred candidates per UAV and slot, and a general eigen-solver there
// was a quarter of `drn reproduce` (perf). False if a pivot is not positive (A not positive
// definite to working precision); the callers then take the eigen-decomposition path.
struct Cholesky3 {
  double l00, l10, l11, l20, l21, l22;  // L
  double i00, i10, i11, i20, i21, i22;  // L^-1 (lower triangular too)
  /// trace(A^-1) = ||L^-1||_F^2, since A^-1 = L^-T L^-1.
  double trace_inverse() const {
    return i00 * i00 + i10 * i10 + i11 * i11 + i20 * i20 + i21 * i21 + i22 * i22;
  }
};

bool cholesky3(const Eigen::Matrix3d& a, Cholesky3& f) {
  if (!(a(0, 0) > 0.0)) return false;
  f.l00 = std::sqrt(a(0, 0));
  f.l10 = a(1, 0) / f.l00;
  f.l20 = a(2, 0) / f.l00;
  const double d11 = a(1, 1) - f.l10 * f.l10;
  if (!(d11 > 0.0)) return false;
  f.l11 = std::sqrt(d11);
  f.l21 = (a(2, 1) - f.l20 * f.l10) / f.l11;
  const double d22 = a(2, 2) - f.l20 * f.l20 - f.l21 * f.l21;
  if (!(d22 > 0.0)) return false;
  f.l22 = std::sqrt(d22);
  f.i00 = 1.0 / f.l00;
  f.i11 = 1.0 / f.l11;
  f.i22 = 1.0 / f.l22;
  f.i10 = -f.l10 * f.i00 * f.i11;
  f.i21 = -f.l21 * f.i11 * f.i22;
  f.i20 = -(f.l20 * f.i00 + f.l21 * f.i10) * f.i22;
  return std::isfinite(f.trace_inverse());
}

// J_vv is inverted by Cholesky only when no eigenvalue can be near the pseudo-inverse cutoff
// (1e-12 of the largest): cond(J_vv) <= trace(J_vv) trace(J_vv^-1) <= 1e10 keeps the smallest
// eigenvalue >= 1e-10 of the largest, and the eigen-solver's absolute error (a few eps times the
// largest) cannot move it below 1e-12 of it, so the eigen path would have kept every direction and
// computed the same inverse up to round-off.
constexpr double kCholeskyConditionBound = 1e10;

Eigen::Matrix3d pseudo_inverse_by_eigen(const Eigen::Matrix3d& Jvv) {
  // Pseudo-inverse of J_vv by eigen-decomposition: velocity directions without information drop out.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(Jvv);
  const Eigen::Vector3d& mu = eig.eigenvalues();
  const double cutoff = std::max(mu.cwiseAbs().maxCoeff() * 1e-12, 1e-300);
  Eigen::Vector3d inv = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    if (mu[i] > cutoff) inv[i] = 1.0 / mu[i];
  }
  return eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace

ReducedInformation reduce_information(const StateMatrix& info, InformationBlock block) {
  if (block == InformationBlock::kPositionVelocity) return info;
  const Eigen::Matrix3d Jpp = info.topLeftCorner<3, 3>();
  const Eigen::Matrix3d Jpv = info.topRightCorner<3, 3>();
  const Eigen::Matrix3d Jvv = 0.5 * (info.bottomRightCorner<3, 3>() + info.bottomRightCorner<3, 3>().transpose());
  Cholesky3 f;
  if (cholesky3(Jvv, f) && Jvv.trace() * f.trace_inverse() <= kCholeskyConditionBound) {
    // J_pv J_vv^-1 J_vp = W^T W with W = L^-1 J_vp: symmetric by construction.
    Eigen::Matrix3d Linv;
    Linv << f.i00, 0.0, 0.0, f.i10, f.i11, 0.0, f.i20, f.i21, f.i22;
    const Eigen::Matrix3d W = Linv * Jpv.transpose();
    Eigen::Matrix3d M = Jpp - W.transpose() * W;
    return 0.5 * (M + M.transpose());
  }
  const Eigen::Matrix3d Jvv_pinv = pseudo_inverse_by_eigen(Jvv);
  Eigen::Matrix3d M = Jpp - Jpv * Jvv_pinv * Jpv.transpose();
  return 0.5 * (M + M.transpose());
}

namespace {
// The reference path: all eigenvalues, each floored. Taken where the closed forms below do not apply.
template <int N>
double criterion_by_eigen(const Eigen::Matrix<double, N, N>& m, Criterion c, double floor) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(m, Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) return c == Criterion::kD ? N * std::log(floor) : (c == Criterion::kA ? -N / floor : 0.0);
  const auto& lambda = eig.eigenvalues();  // ascending
  switch (c) {
    case Criterion::kD: {
      double s = 0.0;
      for (int i = 0; i < N; ++i) s += std::log(std::max(lambda[i], floor));
      return s;
    }
    case Criterion::kA: {
      double s = 0.0;
      for (int i = 0; i < N; ++i) s += 1.0 / std::max(lambda[i], floor);
      return -s;
    }
    case Criterion::kE:
      return std::max(lambda[0], 0.0);
  }
  return 0.0;
}

// D and A without eigenvalues: log det M = 2 sum log L_ii and trace(M^-1) = ||L^-1||_F^2 from the
// Cholesky factor. They equal the floored eigenvalue sums when no eigenvalue is below the floor,
// which 1 / trace(M^-1) <= lambda_min guarantees; otherwise (or if M is not positive definite to
// working precision) the eigen path decides.
double criterion_3x3(const Eigen::Matrix3d& m, Criterion c, double floor) {
  // E keeps the iterative solver: Eigen's closed-form computeDirect was tried and its smallest
  // eigenvalue is off by up to ~1e-3 of the largest on ill-conditioned matrices (and 1e-13
  // relative at cond ~1e3), far beyond the iterative solver's round-off (test_criterion_closed_forms).
  if (c == Criterion::kE) return criterion_by_eigen<3>(m, c, floor);
  Cholesky3 f;
  if (cholesky3(m, f)) {
    const double trace_inv = f.trace_inverse();
    if (1.0 / trace_inv > floor) {
      if (c == Criterion::kA) return -trace_inv;
      const double diag_product = f.l00 * f.l11 * f.l22;
      if (std::isnormal(diag_product)) return 2.0 * std::log(diag_product);
    }
  }
  return criterion_by_eigen<3>(m, c, floor);
}

double criterion_6x6(const StateMatrix& m, Criterion c, double floor) {
  if (c != Criterion::kE) {
    // Same reasoning as criterion_3x3 with Eigen's Cholesky.
    Eigen::LLT<StateMatrix> llt(m);
    if (llt.info() == Eigen::Success) {
      StateMatrix Linv = StateMatrix::Identity();
      llt.matrixL().solveInPlace(Linv);
      const double trace_inv = Linv.squaredNorm();
      const auto L_diag = llt.matrixLLT().diagonal();
      if (std::isfinite(trace_inv) && L_diag.minCoeff() > 0.0 && 1.0 / trace_inv > floor) {
        if (c == Criterion::kA) return -trace_inv;
        return 2.0 * L_diag.array().log().sum();
      }
    }
  }
  return criterion_by_eigen<6>(m, c, floor);
}
}  // namespace

double criterion_value(const ReducedInformation& m_in, Criterion c, double eigenvalue_floor) {
  const double floor = eigenvalue_floor > 0.0 ? eigenvalue_floor : kDefaultEigenvalueFloor;
  const int n = static_cast<int>(m_in.rows());
  if (!m_in.allFinite() || (n != 3 && n != 6) || m_in.cols() != n) {
    // Not an information matrix we can read: the worst value a singular matrix could have.
    return c == Criterion::kD ? n * std::log(floor) : (c == Criterion::kA ? -n / floor : 0.0);
  }
  if (n == 3) {
    const Eigen::Matrix3d m = 0.5 * (m_in + m_in.transpose());
    return criterion_3x3(m, c, floor);
  }
  const StateMatrix m = 0.5 * (m_in + m_in.transpose());
  return criterion_6x6(m, c, floor);
}

double evaluate_criterion(const StateMatrix& info, Criterion c, InformationBlock block, double eigenvalue_floor) {
  return criterion_value(reduce_information(info, block), c, eigenvalue_floor);
}

const char* to_string(Criterion c) {
  switch (c) {
    case Criterion::kD: return "D";
    case Criterion::kA: return "A";
    case Criterion::kE: return "E";
  }
  return "?";
}

const char* to_string(InformationBlock b) {
  switch (b) {
    case InformationBlock::kPosition: return "position";
    case InformationBlock::kPositionVelocity: return "position_velocity";
  }
  return "?";
}

const char* to_string(RadialVelocityInformation r) {
  switch (r) {
    case RadialVelocityInformation::kFull: return "full";
    case RadialVelocityInformation::kVelocityOnly: return "velocity_only";
    case RadialVelocityInformation::kNone: return "none";
  }
  return "?";
}

}  // namespace drn::planning
