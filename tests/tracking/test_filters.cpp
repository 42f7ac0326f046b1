// EKF and UKF: the update against a plain textbook implementation, health as values (invalid inputs
// rejected and counted with the state untouched), angle wrapping, degenerate geometry.
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "drn/tracking/filter.hpp"
#include "drn/tracking/measurement_models.hpp"
#include "tracking_test_support.hpp"

namespace drn::tracking {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::unique_ptr<StateFilter> make(FilterKind kind, EkfOptions ekf = {}) {
  return make_filter(kind, std::make_unique<NearlyConstantVelocityModel>(0.5), ekf);
}
constexpr EkfOptions kFirstOrder{false, false};

StateVector initial_state() {
  StateVector x;
  x << 20.0, 30.0, 15.0, 1.0, -0.5, 0.2;
  return x;
}
StateMatrix initial_covariance() {
  StateMatrix P = StateMatrix::Zero();
  P.diagonal() << 9.0, 9.0, 4.0, 1.0, 1.0, 0.25;
  P(0, 3) = P(3, 0) = 0.5;
  return P;
}

RadarMeasurement full_measurement(double time_s) {
  test::Gaussian g(31);
  SensorState s = test::fixed_sensor(-10.0, 5.0, 50.0);
  s.velocity_mps << 2.0, 0.0, -0.5;
  StateVector truth = initial_state();
  truth.head<3>() += Eigen::Vector3d(1.0, -1.5, 0.5);
  return test::measure(truth, s, 3, time_s, kAllComponentBits, test::Sigmas{0.5, 0.01, 0.05}, g);
}

bool same_bits(const StateFilter& a, const StateVector& x, const StateMatrix& P, double t) {
  return std::memcmp(a.state().data(), x.data(), sizeof(double) * kStateDim) == 0 &&
         std::memcmp(a.covariance().data(), P.data(), sizeof(double) * kStateDim * kStateDim) == 0 &&
         a.time_s() == t;
}

class FilterTest : public ::testing::TestWithParam<FilterKind> {};

TEST_P(FilterTest, InvalidMeasurementsAreRejectedCountedAndLeaveTheStateUntouched) {
  auto f = make(GetParam());
  ASSERT_TRUE(f->initialize(initial_state(), initial_covariance(), 1.0));
  const RadarMeasurement good = full_measurement(1.5);
  std::vector<RadarMeasurement> bad;
  for (double v : {kNaN, kInf, -kInf}) {
    RadarMeasurement z = good;
    z.value[1] = v;
    bad.push_back(z);
  }
  for (double var : {0.0, -1.0, kNaN, kInf}) {
    RadarMeasurement z = good;
    z.variance[3] = var;
    bad.push_back(z);
  }
  RadarMeasurement z = good;
  z.sensor.position_m(2) = kNaN;
  bad.push_back(z);
  z = good;
  z.components = 0;
  bad.push_back(z);
  z = good;
  z.time_s = kInf;
  bad.push_back(z);
  const StateVector x0 = f->state();
  const StateMatrix P0 = f->covariance();
  for (std::size_t i = 0; i < bad.size(); ++i) {
    EXPECT_EQ(f->update(bad[i]), UpdateStatus::kInvalidMeasurement) << i;
    EXPECT_TRUE(same_bits(*f, x0, P0, 1.0)) << i;
    EXPECT_EQ(f->health().last_fault_bits, kFaultInvalidMeasurement);
  }
  EXPECT_EQ(f->health().rejected_invalid, bad.size());
  EXPECT_EQ(f->health().updates_applied, 0u);
  EXPECT_EQ(f->health().predictions, 0u);  // not even predicted to the bad measurement's time
  EXPECT_EQ(f->update(good), UpdateStatus::kApplied);
  EXPECT_EQ(f->health().last_fault_bits, kFaultNone);
}

TEST_P(FilterTest, OutOfOrderAndDegenerateAreRefusedWithStateUntouched) {
  auto f = make(GetParam());
  ASSERT_TRUE(f->initialize(initial_state(), initial_covariance(), 2.0));
  const StateVector x0 = f->state();
  const StateMatrix P0 = f->covariance();
  EXPECT_EQ(f->update(full_measurement(1.0)), UpdateStatus::kOutOfOrder);
  EXPECT_TRUE(same_bits(*f, x0, P0, 2.0));
  // Sensor straight below the target's mean: azimuth is undefined there. The measurement is later
  // than the filter, so the refused update must also undo its prediction.
  RadarMeasurement z = full_measurement(2.5);
  const StateVector ahead = f->motion_model().transition(0.5) * x0;
  z.sensor.position_m = ahead.head<3>() - Eigen::Vector3d(0.0, 0.0, 30.0);
  const UpdateStatus s = f->update(z);
  if (GetParam() == FilterKind::kEkf) {
    EXPECT_EQ(s, UpdateStatus::kDegenerateGeometry);
  } else {
    EXPECT_NE(s, UpdateStatus::kInvalidMeasurement);  // UKF: sigma points are off-axis, may apply
  }
  if (s != UpdateStatus::kApplied) {
    EXPECT_TRUE(same_bits(*f, x0, P0, 2.0));
  }
  EXPECT_EQ(f->health().rejected_out_of_order, 1u);
}

TEST_P(FilterTest, AzimuthResidualIsWrappedAcrossPi) {
  // Target nearly due West of the sensor (azimuth ~ +pi); the measurement is 0.02 rad away across the
  // cut, at -pi + 0.01. Unwrapped, the residual would be ~ -2 pi and throw the state far away.
  auto f = make(GetParam());
  StateVector x = StateVector::Zero();
  x.head<3>() << -50.0 * std::cos(0.01), 50.0 * std::sin(0.01), 0.0;  // az = pi - 0.01
  StateMatrix P = StateMatrix::Identity();
  ASSERT_TRUE(f->initialize(x, P, 0.0));
  RadarMeasurement z;
  z.sensor_id = 0;
  z.time_s = 0.0;
  z.set(Component::kAzimuth, -std::numbers::pi + 0.01, 1e-4);
  Innovation inn;
  ASSERT_EQ(f->innovation(z, inn), UpdateStatus::kApplied);
  EXPECT_NEAR(inn.nu(0), 0.02, 1e-6);
  ASSERT_EQ(f->update(z), UpdateStatus::kApplied);
  // The update moves the target ~ 50 m * 0.02 = 1 m clockwise-from-above (towards -y), not metres away.
  EXPECT_LT((f->state().head<3>() - x.head<3>()).norm(), 1.5);
  EXPECT_LT(f->state()(1), x(1));
}

TEST_P(FilterTest, PredictionThatOverflowsIsRefusedAndStateKept) {
  auto f = make(GetParam());
  StateMatrix P = 1e307 * StateMatrix::Identity();
  ASSERT_TRUE(f->initialize(initial_state(), P, 0.0));
  EXPECT_FALSE(f->predict(10.0));  // F P F^T has 1e307 + 100 * 1e307 = inf
  EXPECT_EQ(f->time_s(), 0.0);
  EXPECT_EQ(f->covariance(), P);
  EXPECT_EQ(f->health().prediction_faults, 1u);
  EXPECT_EQ(f->health().last_fault_bits, kFaultPredictionNotSpd);
}

// The covariance and the innovation covariance are symmetrised after every step, so they must be
// symmetric bit for bit, not only to round-off: F P F^T, the Joseph form and the sigma-point sums are
// not exactly symmetric in floating point, and an in-place M = (M + M^T) / 2 reads elements it has
// already overwritten (aliasing) and leaves them unequal. Correlated, unround numbers make the
// round-off asymmetry appear; the check is exact (==), the only tolerance that a symmetrisation allows.
template <typename Matrix>
int asymmetric_pairs(const Matrix& m) {
  int n = 0;
  for (int i = 0; i < m.rows(); ++i)
    for (int j = i + 1; j < m.cols(); ++j) n += (m(i, j) != m(j, i)) ? 1 : 0;
  return n;
}

TEST_P(FilterTest, CovarianceAndInnovationCovarianceAreExactlySymmetric) {
  auto f = make(GetParam());
  // A full, correlated covariance: A A^T + I with A of unround entries (symmetric by construction).
  StateMatrix A;
  for (int i = 0; i < kStateDim; ++i)
    for (int j = 0; j < kStateDim; ++j) A(i, j) = std::sin(1.3 * i + 0.7 * j + 0.1) * (1.0 + 0.37 * j);
  StateMatrix P0 = A * A.transpose() + StateMatrix::Identity();
  P0 = (0.5 * (P0 + P0.transpose())).eval();
  ASSERT_TRUE(f->initialize(initial_state(), P0, 1.0));
  int covariance_pairs = 0;
  int innovation_pairs = 0;
  for (int step = 0; step < 20; ++step) {
    const double t = 1.0 + 0.73 * (step + 1);
    ASSERT_TRUE(f->predict(t)) << step;
    covariance_pairs += asymmetric_pairs(f->covariance());
    const RadarMeasurement z = full_measurement(t);
    Innovation inn;
    ASSERT_EQ(f->innovation(z, inn), UpdateStatus::kApplied) << step;
    innovation_pairs += asymmetric_pairs(inn.S.topLeftCorner(inn.dim, inn.dim));
    ASSERT_EQ(f->update(z), UpdateStatus::kApplied) << step;
    covariance_pairs += asymmetric_pairs(f->covariance());
  }
  EXPECT_EQ(covariance_pairs, 0);
  EXPECT_EQ(innovation_pairs, 0);
}

INSTANTIATE_TEST_SUITE_P(Both, FilterTest, ::testing::Values(FilterKind::kEkf, FilterKind::kUkf),
                         [](const auto& info) { return info.param == FilterKind::kEkf ? "Ekf" : "Ukf"; });

TEST(Ekf, UpdateMatchesTextbookKalmanEquations) {
  // Plain reference: predict with F, Q written here; K = P H^T (H P H^T + R)^-1 and P - K H P (the
  // standard form, algebraically equal to Joseph's for the optimal gain). H from the models, whose
  // Jacobians are tested separately.
  auto f = make(FilterKind::kEkf, kFirstOrder);
  ASSERT_TRUE(f->initialize(initial_state(), initial_covariance(), 0.0));
  const RadarMeasurement z = full_measurement(0.5);
  const double dt = 0.5, q = 0.5;
  Eigen::Matrix<double, 6, 6> F = Eigen::Matrix<double, 6, 6>::Identity();
  F.topRightCorner<3, 3>() = dt * Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();
  Q.topLeftCorner<3, 3>() = q * dt * dt * dt / 3 * Eigen::Matrix3d::Identity();
  Q.topRightCorner<3, 3>() = Q.bottomLeftCorner<3, 3>() = q * dt * dt / 2 * Eigen::Matrix3d::Identity();
  Q.bottomRightCorner<3, 3>() = q * dt * Eigen::Matrix3d::Identity();
  const Eigen::Matrix<double, 6, 1> xp = F * initial_state();
  const Eigen::Matrix<double, 6, 6> Pp = F * initial_covariance() * F.transpose() + Q;
  MeasurementVector h;
  MeasurementJacobian H;
  ASSERT_TRUE(predict_measurement(xp, z.sensor, z.components, h, &H));
  Eigen::Vector4d nu;
  for (int i = 0; i < 4; ++i) nu(i) = z.value[i] - h(i);
  nu(1) = std::remainder(nu(1), 2 * std::numbers::pi);
  const Eigen::Matrix4d R = Eigen::Vector4d(z.variance[0], z.variance[1], z.variance[2], z.variance[3]).asDiagonal();
  const Eigen::Matrix<double, 4, 6> Hf = H;
  const Eigen::Matrix4d S = Hf * Pp * Hf.transpose() + R;
  const Eigen::Matrix<double, 6, 4> K = Pp * Hf.transpose() * S.inverse();
  const Eigen::Matrix<double, 6, 1> x_ref = xp + K * nu;
  const Eigen::Matrix<double, 6, 6> P_ref = Pp - K * Hf * Pp;
  ASSERT_EQ(f->update(z), UpdateStatus::kApplied);
  EXPECT_LT((f->state() - x_ref).norm(), 1e-9 * x_ref.norm());
  EXPECT_LT((f->covariance() - P_ref).norm(), 1e-9 * P_ref.norm());
  EXPECT_TRUE(is_symmetric_positive_definite(f->covariance()));
}

TEST(Ekf, SecondOrderUpdateMatchesTheGaussianSecondOrderEquations) {
  // Reference written here: Hessians H2_i by second differences of the plain formulas (test support),
  // h_i += 1/2 tr(H2_i P), S = H P H^T + R + [1/2 tr(H2_i P H2_j P)], K = P H^T S^-1, P - K S K^T.
  // The Hessian differences are good to ~1e-7 relative (see test_measurement_models.cpp), and the
  // second-order terms are a fraction of S here, so the state and covariance agree to 1e-6 relative.
  auto f = make(FilterKind::kEkf, EkfOptions{true, false});
  const StateVector x = initial_state();
  const StateMatrix P = 25.0 * initial_covariance();  // a fresh track: the curvature terms matter
  ASSERT_TRUE(f->initialize(x, P, 0.5));
  const RadarMeasurement z = full_measurement(0.5);
  MeasurementVector h;
  MeasurementJacobian H;
  ASSERT_TRUE(predict_measurement(x, z.sensor, z.components, h, &H));
  std::array<StateMatrix, 4> H2P;
  const double eps4 = std::pow(std::numeric_limits<double>::epsilon(), 0.25);
  for (int c = 0; c < 4; ++c) {
    const auto comp = static_cast<Component>(c);
    StateMatrix H2;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        const double hi = eps4 * (i < 3 ? 30.0 : 3.0), hj = eps4 * (j < 3 ? 30.0 : 3.0);
        auto at = [&](double si, double sj) {
          StateVector y = x;
          y(i) += si * hi;
          y(j) += sj * hj;
          return wrap_angle(test::true_value(comp, y, z.sensor) - test::true_value(comp, x, z.sensor));
        };
        H2(i, j) = (at(1, 1) - at(1, -1) - at(-1, 1) + at(-1, -1)) / (4.0 * hi * hj);
      }
    H2P[static_cast<std::size_t>(c)] = H2 * P;
    h(c) += 0.5 * H2P[static_cast<std::size_t>(c)].trace();
  }
  Eigen::Vector4d nu;
  for (int i = 0; i < 4; ++i) nu(i) = z.value[i] - h(i);
  nu(1) = std::remainder(nu(1), 2 * std::numbers::pi);
  Eigen::Matrix4d S = Eigen::Vector4d(z.variance[0], z.variance[1], z.variance[2], z.variance[3]).asDiagonal();
  const Eigen::Matrix<double, 4, 6> Hf = H;
  S += Hf * P * Hf.transpose();
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) S(a, b) += 0.5 * (H2P[static_cast<std::size_t>(a)] * H2P[static_cast<std::size_t>(b)]).trace();
  const Eigen::Matrix<double, 6, 4> K = P * Hf.transpose() * S.inverse();
  const StateVector x_ref = x + K * nu;
  const StateMatrix P_ref = P - K * S * K.transpose();
  ASSERT_EQ(f->update(z), UpdateStatus::kApplied);
  EXPECT_LT((f->state() - x_ref).norm(), 1e-6 * x_ref.norm());
  EXPECT_LT((f->covariance() - P_ref).norm(), 1e-6 * P_ref.norm());
  // The curvature term is not negligible in this case (else the test would not test it).
  auto first = make(FilterKind::kEkf, kFirstOrder);
  ASSERT_TRUE(first->initialize(x, P, 0.5));
  ASSERT_EQ(first->update(z), UpdateStatus::kApplied);
  EXPECT_GT((first->covariance() - P_ref).norm(), 1e-3 * P_ref.norm());
}

TEST(Ekf, StagedDopplerEqualsGeometryThenDopplerAsTwoUpdates) {
  auto staged = make(FilterKind::kEkf, EkfOptions{true, true});
  auto two = make(FilterKind::kEkf, EkfOptions{true, false});
  const StateMatrix P = 25.0 * initial_covariance();
  ASSERT_TRUE(staged->initialize(initial_state(), P, 0.5));
  ASSERT_TRUE(two->initialize(initial_state(), P, 0.5));
  const RadarMeasurement z = full_measurement(0.5);
  RadarMeasurement geometry = z, doppler = z;
  geometry.components = kRangeBit | kBearingBits;
  doppler.components = kRadialVelocityBit;
  ASSERT_EQ(staged->update(z), UpdateStatus::kApplied);
  ASSERT_EQ(two->update(geometry), UpdateStatus::kApplied);
  ASSERT_EQ(two->update(doppler), UpdateStatus::kApplied);
  EXPECT_LT((staged->state() - two->state()).norm(), 1e-12 * two->state().norm());
  EXPECT_LT((staged->covariance() - two->covariance()).norm(), 1e-12 * two->covariance().norm());
  // ... and its gate uses the joint innovation at the prior (4 components).
  auto fresh = make(FilterKind::kEkf, EkfOptions{true, true});
  ASSERT_TRUE(fresh->initialize(initial_state(), P, 0.5));
  Innovation inn;
  ASSERT_EQ(fresh->innovation(z, inn), UpdateStatus::kApplied);
  EXPECT_EQ(inn.dim, 4);
}

TEST(Ukf, AgreesWithEkfWhenTheMeasurementIsNearlyLinear) {
  // With sigma = 1 mm at r ~ 50 m the models' second-order terms are sigma / r ~ 2e-5 relative (a bias of
  // sigma^2 / r ~ 2e-8 m in the predicted range): the filters must agree to 1e-3 sigma in the state and
  // 1e-3 relative in the covariance (50 times those effects).
  StateMatrix P = 1e-6 * StateMatrix::Identity();
  // The EKF with one joint update (the staged one re-linearises the Doppler at the updated state,
  // which the UKF does not do).
  auto ekf = make(FilterKind::kEkf, EkfOptions{true, false});
  auto ukf = make(FilterKind::kUkf);
  ASSERT_TRUE(ekf->initialize(initial_state(), P, 0.0));
  ASSERT_TRUE(ukf->initialize(initial_state(), P, 0.0));
  RadarMeasurement z = full_measurement(0.0);
  z.variance = {1e-6, 1e-8, 1e-8, 1e-6};
  ASSERT_EQ(ekf->update(z), UpdateStatus::kApplied);
  ASSERT_EQ(ukf->update(z), UpdateStatus::kApplied);
  EXPECT_LT((ekf->state() - ukf->state()).norm(), 1e-3 * 1e-3);
  EXPECT_LT((ekf->covariance() - ukf->covariance()).norm(), 1e-3 * ekf->covariance().norm());
}

TEST(Filter, SpdCheckRejectsBrokenCovariances) {
  StateMatrix P = StateMatrix::Identity();
  EXPECT_TRUE(is_symmetric_positive_definite(P));
  P(0, 0) = -1.0;
  EXPECT_FALSE(is_symmetric_positive_definite(P));
  P = StateMatrix::Identity();
  P(0, 1) = 0.5;  // not symmetric
  EXPECT_FALSE(is_symmetric_positive_definite(P));
  P = StateMatrix::Identity();
  P(2, 2) = kNaN;
  EXPECT_FALSE(is_symmetric_positive_definite(P));
  P = StateMatrix::Identity();
  P(0, 1) = P(1, 0) = 1.0;  // singular
  EXPECT_FALSE(is_symmetric_positive_definite(P));
  auto f = make(FilterKind::kEkf);
  EXPECT_FALSE(f->initialize(initial_state(), P, 0.0));
  EXPECT_FALSE(f->initialized());
  EXPECT_EQ(f->update(full_measurement(0.0)), UpdateStatus::kNotInitialized);
}

}  // namespace
}  // namespace drn::tracking
