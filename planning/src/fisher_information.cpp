#include "drn/planning/fisher_information.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "drn/tracking/measurement_models.hpp"

namespace drn::planning {

using tracking::Component;
using tracking::kNumComponents;

int add_radar_information(const StateVector& target, double rcs_m2, const RadarGeometry& radar,
                          const MeasurementNoiseModel& noise, const PlanningEnvironment* environment,
                          StateMatrix& info) {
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
                                  const PlanningEnvironment* environment) {
  StateMatrix info = information_from_covariance(predicted_covariance);
  for (const RadarGeometry& r : radars) add_radar_information(target, rcs_m2, r, noise, environment, info);
  return info;
}

ReducedInformation reduce_information(const StateMatrix& info, InformationBlock block) {
  if (block == InformationBlock::kPositionVelocity) return info;
  const Eigen::Matrix3d Jpp = info.topLeftCorner<3, 3>();
  const Eigen::Matrix3d Jpv = info.topRightCorner<3, 3>();
  const Eigen::Matrix3d Jvv = 0.5 * (info.bottomRightCorner<3, 3>() + info.bottomRightCorner<3, 3>().transpose());
  // Pseudo-inverse of J_vv by eigen-decomposition: velocity directions without information drop out.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(Jvv);
  const Eigen::Vector3d& mu = eig.eigenvalues();
  const double cutoff = std::max(mu.cwiseAbs().maxCoeff() * 1e-12, 1e-300);
  Eigen::Vector3d inv = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    if (mu[i] > cutoff) inv[i] = 1.0 / mu[i];
  }
  const Eigen::Matrix3d Jvv_pinv = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
  Eigen::Matrix3d M = Jpp - Jpv * Jvv_pinv * Jpv.transpose();
  return 0.5 * (M + M.transpose());
}

namespace {
template <int N>
double criterion_fixed(const Eigen::Matrix<double, N, N>& m, Criterion c, double floor) {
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
    return criterion_fixed<3>(m, c, floor);
  }
  const StateMatrix m = 0.5 * (m_in + m_in.transpose());
  return criterion_fixed<6>(m, c, floor);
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

}  // namespace drn::planning
