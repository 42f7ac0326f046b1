#include "drn/tracking/initiation.hpp"

#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "drn/tracking/measurement_models.hpp"

namespace drn::tracking {

namespace {
constexpr ComponentMask kPositionBits = kRangeBit | kAzimuthBit | kElevationBit;

// Normal equations of the position-only problem at p: A = sum J^T W J, b = sum J^T W nu, chi2.
bool normal_equations(std::span<const RadarMeasurement> zs, const Eigen::Vector3d& p, const HeightPrior& height,
                      Eigen::Matrix3d& A, Eigen::Vector3d& b, double& chi2, int& rows) {
  A.setZero();
  b.setZero();
  chi2 = 0.0;
  rows = 0;
  if (height.sigma_m > 0.0) {  // the prior as one more scalar measurement of p_up (not counted in rows)
    const double w = 1.0 / (height.sigma_m * height.sigma_m);
    const double nu = height.height_m - p.z();
    A(2, 2) += w;
    b(2) += w * nu;
    chi2 += w * nu * nu;
  }
  StateVector x = StateVector::Zero();
  x.head<3>() = p;
  for (const RadarMeasurement& z0 : zs) {
    RadarMeasurement z = z0;
    z.components = static_cast<ComponentMask>(z0.components & kPositionBits);
    if (z.components == 0) continue;
    MeasurementVector h;
    MeasurementJacobian J;
    if (!predict_measurement(x, z.sensor, z.components, h, &J)) return false;
    const MeasurementVector nu = measurement_residual(measured_values(z), h, z.components);
    const MeasurementMatrix R = noise_covariance(z);
    const MeasurementVector w = R.diagonal().cwiseInverse();
    const Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxMeasurementDim, 3> Jp = J.leftCols<3>();
    A.noalias() += Jp.transpose() * w.asDiagonal() * Jp;
    b.noalias() += Jp.transpose() * w.asDiagonal() * nu;
    chi2 += nu.dot(w.asDiagonal() * nu);
    rows += static_cast<int>(h.rows());
  }
  return true;
}

bool well_conditioned(const Eigen::Matrix3d& A) {
  if (!A.allFinite()) return false;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = es.eigenvalues();
  return ev(2) > 0.0 && ev(0) > 1e-12 * ev(2);
}
}  // namespace

std::optional<PositionFix> refine_position(std::span<const RadarMeasurement> zs, const Eigen::Vector3d& start,
                                           int max_iterations, HeightPrior height) {
  const int prior_rows = height.sigma_m > 0.0 ? 1 : 0;
  Eigen::Vector3d p = start;
  Eigen::Matrix3d A;
  Eigen::Vector3d b;
  double chi2 = 0.0;
  int rows = 0;
  if (!p.allFinite() || !normal_equations(zs, p, height, A, b, chi2, rows) || rows + prior_rows < 3 ||
      !well_conditioned(A))
    return std::nullopt;
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::Vector3d step = A.ldlt().solve(b);
    if (!step.allFinite()) return std::nullopt;
    // Step halving keeps Gauss-Newton from overshooting far from the solution (ranges are strongly
    // nonlinear within a few metres of a sensor).
    double scale = 1.0;
    bool improved = false;
    Eigen::Matrix3d A_try;
    Eigen::Vector3d b_try;
    double chi2_try = 0.0;
    int rows_try = 0;
    for (int half = 0; half < 30; ++half, scale *= 0.5) {
      const Eigen::Vector3d p_try = p + scale * step;
      if (normal_equations(zs, p_try, height, A_try, b_try, chi2_try, rows_try) && chi2_try <= chi2) {
        improved = true;
        p = p_try;
        break;
      }
    }
    if (!improved) break;
    const double moved = scale * step.norm();
    A = A_try;
    b = b_try;
    chi2 = chi2_try;
    if (!well_conditioned(A)) return std::nullopt;
    if (moved < 1e-9 * (1.0 + p.norm())) break;
  }
  PositionFix fix;
  fix.position_m = p;
  fix.covariance_m2 = A.inverse();
  fix.covariance_m2 = 0.5 * (fix.covariance_m2 + fix.covariance_m2.transpose()).eval();
  fix.residual_chi2 = chi2;
  fix.residual_dof = rows + prior_rows - 3;
  return fix;
}

std::optional<PositionFix> locate_range_bearing(const RadarMeasurement& z) {
  const ComponentMask need = kRangeBit | kAzimuthBit | kElevationBit;
  if ((z.components & need) != need || check_measurement(z) != MeasurementFault::kNone) return std::nullopt;
  const double r = z.value[0], az = z.value[1], el = z.value[2];
  const Eigen::Vector3d u(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  return refine_position(std::span<const RadarMeasurement>(&z, 1), z.sensor.position_m + r * u);
}

std::optional<PositionFix> multilaterate(std::span<const RadarMeasurement> zs, double altitude_hint_m) {
  std::vector<RadarMeasurement> ranges;
  for (const RadarMeasurement& z : zs) {
    if (!z.has(Component::kRange) || check_measurement(z) != MeasurementFault::kNone) continue;
    RadarMeasurement r = z;
    r.components = kRangeBit;
    ranges.push_back(r);
  }
  const int n = static_cast<int>(ranges.size());
  if (n < 3) return std::nullopt;
  // Centre on the mean sensor position c; with q = p - c, s' = s - c (sum s' = 0):
  //   |q|^2 - 2 s'_i.q + |s'_i|^2 = r_i^2.  Subtracting the mean equation removes |q|^2:
  //   -2 s'_i.q = (r_i^2 - |s'_i|^2) - mean(r^2 - |s'|^2),   and   |q|^2 = mean(r^2 - |s'|^2).
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& z : ranges) c += z.sensor.position_m;
  c /= n;
  Eigen::MatrixXd A(n, 3);
  Eigen::VectorXd rhs(n);
  double mean_k = 0.0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d s = ranges[i].sensor.position_m - c;
    A.row(i) = -2.0 * s.transpose();
    rhs(i) = ranges[i].value[0] * ranges[i].value[0] - s.squaredNorm();
    mean_k += rhs(i);
  }
  mean_k /= n;
  rhs.array() -= mean_k;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv(0) > 0.0) || sv(1) < 1e-6 * sv(0)) return std::nullopt;  // sensors (nearly) collinear
  const Eigen::Vector3d normal = svd.matrixV().col(2);
  Eigen::Vector3d q;
  if (sv(2) < 1e-3 * sv(0)) {
    // Coplanar: solve in the plane, then the offset t along the normal from |q|^2 = mean_k.
    Eigen::Vector3d coeff = svd.matrixU().transpose() * rhs;
    q = svd.matrixV().col(0) * coeff(0) / sv(0) + svd.matrixV().col(1) * coeff(1) / sv(1);
    q -= normal * normal.dot(q);
    q += normal * std::sqrt(std::max(0.0, mean_k - q.squaredNorm()));
  } else {
    q = svd.solve(rhs);
  }
  // Both mirror images about the sensors' best-fit plane (they coincide for a target in the plane).
  const Eigen::Vector3d q_mirror = q - 2.0 * normal * normal.dot(q);
  std::optional<PositionFix> best;
  for (const Eigen::Vector3d& start : {q, q_mirror}) {
    std::optional<PositionFix> fix = refine_position(ranges, c + start);
    if (!fix) continue;
    if (!best) {
      best = fix;
      continue;
    }
    const double d_chi2 = fix->residual_chi2 - best->residual_chi2;
    const bool closer = std::abs(fix->position_m.z() - altitude_hint_m) < std::abs(best->position_m.z() - altitude_hint_m);
    if (d_chi2 < -1.0 || (std::abs(d_chi2) <= 1.0 && closer)) best = fix;
  }
  return best;
}

std::optional<PositionFix> triangulate(std::span<const RadarMeasurement> zs) {
  std::vector<RadarMeasurement> bearings;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const RadarMeasurement& z : zs) {
    if ((z.components & kBearingBits) != kBearingBits || check_measurement(z) != MeasurementFault::kNone) continue;
    RadarMeasurement a = z;
    a.components = kBearingBits;
    bearings.push_back(a);
    const double az = z.value[1], el = z.value[2];
    const Eigen::Vector3d u(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    // Perpendicular projector of this line of sight: minimise sum |(I - u u^T)(p - s)|^2.
    const Eigen::Matrix3d M = Eigen::Matrix3d::Identity() - u * u.transpose();
    A += M;
    b += M * z.sensor.position_m;
  }
  if (bearings.size() < 2 || !well_conditioned(A)) return std::nullopt;
  const Eigen::Vector3d p0 = A.ldlt().solve(b);
  return refine_position(bearings, p0);
}

std::optional<PositionFix> triangulate_azimuths(std::span<const RadarMeasurement> zs, HeightPrior height) {
  if (!(height.sigma_m > 0.0) || !std::isfinite(height.height_m)) return std::nullopt;
  std::vector<RadarMeasurement> azimuths;
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  for (const RadarMeasurement& z : zs) {
    if (!z.has(Component::kAzimuth) || check_measurement(z) != MeasurementFault::kNone) continue;
    RadarMeasurement a = z;
    a.components = kAzimuthBit;
    azimuths.push_back(a);
    // Normal of the vertical plane of this azimuth: n . (p - s) = 0 in the horizontal plane.
    const Eigen::Vector2d n(-std::sin(z.value[1]), std::cos(z.value[1]));
    A += n * n.transpose();
    b += n * n.dot(z.sensor.position_m.head<2>());
  }
  if (azimuths.size() < 2) return std::nullopt;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(A, Eigen::EigenvaluesOnly);
  if (!(es.eigenvalues()(0) > 1e-9 * es.eigenvalues()(1))) return std::nullopt;  // parallel azimuths
  const Eigen::Vector2d xy = A.ldlt().solve(b);
  return refine_position(azimuths, Eigen::Vector3d(xy.x(), xy.y(), height.height_m), 20, height);
}

}  // namespace drn::tracking
