// Fisher information of the planner against a plain reference written here: the measurement
// functions h(x) coded from their definitions (radar_measurement.hpp conventions), Jacobians by
// central finite differences, and  I = sum_c J_c^T J_c / var_c. Criteria against matrices of known
// eigenvalues; the position marginal against the inverse of the position block of the covariance.
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "drn/planning/fisher_information.hpp"
#include "drn/planning/waypoint_planner.hpp"
#include "drn/tracking/measurement_models.hpp"

namespace {

using namespace drn::planning;
using drn::tracking::Component;
using drn::tracking::kAllComponentBits;
using drn::tracking::kAzimuthBit;
using drn::tracking::kRangeBit;

// h_c(x) from the definitions: d = p - s, range |d|, azimuth atan2(d_n, d_e), elevation
// atan2(d_u, rho), radial velocity d.(v - v_s)/|d|.
double h_reference(int c, const StateVector& x, const SensorState& s) {
  const Eigen::Vector3d d = x.head<3>() - s.position_m;
  const double rho = std::sqrt(d.x() * d.x() + d.y() * d.y());
  switch (c) {
    case 0: return d.norm();
    case 1: return std::atan2(d.y(), d.x());
    case 2: return std::atan2(d.z(), rho);
    default: return d.dot(x.tail<3>() - s.velocity_mps) / d.norm();
  }
}

Eigen::Matrix<double, 1, 6> jacobian_fd(int c, const StateVector& x, const SensorState& s) {
  // Step 1e-4 (m or m/s) at ranges of tens of metres: truncation ~ step^2 h''' / 6 ~ 1e-12 relative,
  // round-off ~ eps |h| / step ~ 1e-10 relative; the FIM comparison below allows 1e-7.
  constexpr double kStep = 1e-4;
  Eigen::Matrix<double, 1, 6> J;
  for (int k = 0; k < 6; ++k) {
    StateVector xp = x, xm = x;
    xp[k] += kStep;
    xm[k] -= kStep;
    double diff = h_reference(c, xp, s) - h_reference(c, xm, s);
    if (c == 1) diff = std::remainder(diff, 2.0 * M_PI);  // azimuth wraps at +-pi
    J[k] = diff / (2.0 * kStep);
  }
  return J;
}

StateMatrix fim_reference(const StateVector& x, const SensorState& s, drn::tracking::ComponentMask mask,
                          const ComponentVariances& var) {
  StateMatrix I = StateMatrix::Zero();
  for (int c = 0; c < 4; ++c) {
    if (!(mask & (1u << c))) continue;
    const auto J = jacobian_fd(c, x, s);
    I += J.transpose() * J / var[c];
  }
  return I;
}

TEST(FisherInformation, MatchesFiniteDifferenceReferenceAtRandomGeometries) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-80.0, 80.0), vel(-5.0, 5.0);
  const ArticleNoiseModel noise;
  for (int trial = 0; trial < 50; ++trial) {
    StateVector x;
    x << pos(rng), pos(rng), 20.0 + 0.2 * pos(rng), vel(rng), vel(rng), vel(rng);
    RadarGeometry radar;
    radar.state.position_m = Eigen::Vector3d(pos(rng), pos(rng), 50.0 + 0.2 * pos(rng));
    radar.state.velocity_mps = Eigen::Vector3d(vel(rng), vel(rng), vel(rng));
    radar.components = kAllComponentBits;
    const double rcs = 0.1;
    StateMatrix info = StateMatrix::Zero();
    ASSERT_EQ(add_radar_information(x, rcs, radar, noise, nullptr, info), 4);
    // Reference variances from the article's formula, written out here.
    const double d = (x.head<3>() - radar.state.position_m).norm();
    const double sigma_r = 0.001 * d * d / std::sqrt(rcs);
    const double sigma_b = 10.0 * M_PI / 180.0;
    const ComponentVariances var{sigma_r * sigma_r, sigma_b * sigma_b, sigma_b * sigma_b, 0.1 * 0.1};
    const StateMatrix ref = fim_reference(x, radar.state, kAllComponentBits, var);
    EXPECT_LE((info - ref).cwiseAbs().maxCoeff(), 1e-7 * ref.cwiseAbs().maxCoeff()) << "trial " << trial;
  }
}

TEST(FisherInformation, RangeAndBearingExplicitFormulaIn2D) {
  // Range: I_pp = u u^T / sigma^2. Azimuth in the horizontal plane: I_pp = u_perp u_perp^T / (sigma^2 rho^2).
  const ConstantNoiseModel noise({2.0, 0.05, 0.05, 0.1});
  StateVector x = StateVector::Zero();
  x.head<3>() << 10.0, -5.0, 30.0;
  RadarGeometry radar;
  radar.state.position_m = Eigen::Vector3d(10.0 + 30.0, -5.0 + 40.0, 30.0);  // rho = 50
  radar.components = kRangeBit;
  StateMatrix info = StateMatrix::Zero();
  ASSERT_EQ(add_radar_information(x, 1.0, radar, noise, nullptr, info), 1);
  const Eigen::Vector3d u(-0.6, -0.8, 0.0);  // from the radar to the target
  EXPECT_LE((info.topLeftCorner<3, 3>() - u * u.transpose() / 4.0).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(info.bottomRows<3>().cwiseAbs().maxCoeff(), 0.0);

  radar.components = kAzimuthBit;
  info.setZero();
  ASSERT_EQ(add_radar_information(x, 1.0, radar, noise, nullptr, info), 1);
  const Eigen::Vector3d u_perp(0.8, -0.6, 0.0);
  const Eigen::Matrix3d expected = u_perp * u_perp.transpose() / (0.05 * 0.05 * 50.0 * 50.0);
  EXPECT_LE((info.topLeftCorner<3, 3>() - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.norm());
}

TEST(FisherInformation, RadialVelocityTermsFullVelocityOnlyAndNone) {
  // The radial velocity rr = u.(v - v_s) tells about the velocity through d(rr)/dv = u^T, u the
  // line-of-sight unit vector (here (-0.6, -0.8, 0) x 0.8 + (0, 0, 0.6) of the 3-4-5 geometry below),
  // so velocity-only information is u u^T / var in the velocity block and nothing else.
  const ConstantNoiseModel noise({2.0, 0.05, 0.05, 0.2});
  StateVector x;
  x << 10.0, -5.0, 10.0, 1.2, -0.4, 0.1;
  RadarGeometry radar;
  radar.state.position_m = Eigen::Vector3d(10.0 + 24.0, -5.0 + 32.0, 10.0 - 30.0);  // r = 50
  radar.state.velocity_mps = Eigen::Vector3d(0.5, 2.0, -1.0);
  radar.components = drn::tracking::kRadialVelocityBit;
  const Eigen::Vector3d u(-0.48, -0.64, 0.6);
  StateMatrix info = StateMatrix::Zero();
  ASSERT_EQ(add_radar_information(x, 1.0, radar, noise, nullptr, info, RadialVelocityInformation::kVelocityOnly), 1);
  const Eigen::Matrix3d expected = u * u.transpose() / (0.2 * 0.2);
  EXPECT_LE((info.bottomRightCorner<3, 3>() - expected).cwiseAbs().maxCoeff(), 1e-13 * expected.norm());
  EXPECT_EQ(info.topRows<3>().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((info.bottomLeftCorner<3, 3>().cwiseAbs().maxCoeff()), 0.0);

  // kFull: the finite-difference reference, whose velocity block is the same u u^T / var and whose
  // position block is not zero here (the target moves across the line of sight).
  StateMatrix full = StateMatrix::Zero();
  ASSERT_EQ(add_radar_information(x, 1.0, radar, noise, nullptr, full, RadialVelocityInformation::kFull), 1);
  const StateMatrix ref = fim_reference(x, radar.state, drn::tracking::kRadialVelocityBit, {4.0, 0.0025, 0.0025, 0.04});
  EXPECT_LE((full - ref).cwiseAbs().maxCoeff(), 1e-7 * ref.cwiseAbs().maxCoeff());
  EXPECT_LE((full.bottomRightCorner<3, 3>() - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.norm());
  EXPECT_GT((full.topLeftCorner<3, 3>().norm()), 1e-3 * expected.norm());

  // kNone: nothing; with range too, exactly the range's information.
  info.setZero();
  EXPECT_EQ(add_radar_information(x, 1.0, radar, noise, nullptr, info, RadialVelocityInformation::kNone), 0);
  EXPECT_EQ(info.cwiseAbs().maxCoeff(), 0.0);
  radar.components = drn::tracking::kRadialVelocityBit | kRangeBit;
  StateMatrix range_only = StateMatrix::Zero();
  ASSERT_EQ(add_radar_information(x, 1.0, radar, noise, nullptr, info, RadialVelocityInformation::kNone), 1);
  RadarGeometry ranging = radar;
  ranging.components = kRangeBit;
  ASSERT_EQ(add_radar_information(x, 1.0, ranging, noise, nullptr, range_only), 1);
  EXPECT_EQ((info - range_only).cwiseAbs().maxCoeff(), 0.0);

  // posterior_information passes the choice on.
  const RadarGeometry radars[] = {radar};
  const StateMatrix prior = StateMatrix::Identity();
  const StateMatrix post =
      posterior_information(x, prior, 1.0, radars, noise, nullptr, RadialVelocityInformation::kVelocityOnly);
  StateMatrix expected_post = StateMatrix::Identity() + range_only;
  expected_post.bottomRightCorner<3, 3>() += expected;
  EXPECT_LE((post - expected_post).cwiseAbs().maxCoeff(), 1e-12 * expected_post.norm());
}

TEST(FisherInformation, PlannerCriterionCountsDopplerVelocityInformationWhenConfigured) {
  // With a diagonal prior and the velocity-only Doppler term, J_pv = 0, so the 6x6 log det splits into
  // log det M_p + log det J_vv, and the Doppler of the UAV at p adds, by the matrix determinant lemma,
  //   log(1 + u^T J_vv0^-1 u / var)   (J_vv0: prior velocity information, u: line of sight from p).
  const ConstantNoiseModel noise({2.0, 0.05, 0.05, 0.1});
  PlannerConfig cfg;
  cfg.block = InformationBlock::kPositionVelocity;
  PlanningProblem problem;
  problem.self.state.position_m = Eigen::Vector3d(0.0, 0.0, 60.0);
  problem.self.components = kRangeBit | drn::tracking::kRadialVelocityBit;
  problem.target.state << 40.0, 0.0, 10.0, 1.0, 0.5, 0.0;
  problem.target.covariance = StateMatrix::Zero();
  problem.target.covariance.diagonal() << 4.0, 4.0, 1.0, 0.04, 0.04, 0.001;  // vertical velocity well known
  const Eigen::Vector3d p(-20.0, 30.0, 45.0);
  const Eigen::Vector3d u = (problem.target.state.head<3>() - p).normalized();
  const Eigen::Vector3d jvv0_inv(0.04, 0.04, 0.001);
  const double lemma = std::log1p(u.cwiseProduct(u).dot(jvv0_inv) / (0.1 * 0.1));
  cfg.radial_velocity = RadialVelocityInformation::kNone;
  const double without = WaypointPlanner(cfg, noise, nullptr).criterion_at(problem, p);
  cfg.radial_velocity = RadialVelocityInformation::kVelocityOnly;
  const double with = WaypointPlanner(cfg, noise, nullptr).criterion_at(problem, p);
  // log det of 6x6 matrices with entries up to 1e3: round-off ~1e-13 absolute.
  EXPECT_NEAR(with - without, lemma, 1e-9) << "lemma " << lemma;
  // The lower line of sight (more horizontal: the poorly known horizontal velocity) gains more.
  const Eigen::Vector3d low(-60.0, 30.0, 20.0);
  PlannerConfig none_cfg = cfg;
  none_cfg.radial_velocity = RadialVelocityInformation::kNone;
  EXPECT_GT(WaypointPlanner(cfg, noise, nullptr).criterion_at(problem, low) -
                WaypointPlanner(none_cfg, noise, nullptr).criterion_at(problem, low),
            with - without);
}

class BlockEverything final : public PlanningEnvironment {
 public:
  bool line_of_sight(const Eigen::Vector3d&, const Eigen::Vector3d&) const override { return false; }
  bool segment_is_free(const Eigen::Vector3d&, const Eigen::Vector3d&) const override { return true; }
};

TEST(FisherInformation, NoInformationWithoutLineOfSightOrDetection) {
  StateVector x = StateVector::Zero();
  RadarGeometry radar;
  radar.state.position_m = Eigen::Vector3d(50.0, 0.0, 10.0);
  radar.components = kAllComponentBits;
  const ArticleNoiseModel noise;
  const BlockEverything wall;
  StateMatrix info = StateMatrix::Zero();
  EXPECT_EQ(add_radar_information(x, 0.1, radar, noise, &wall, info), 0);
  EXPECT_EQ(info.cwiseAbs().maxCoeff(), 0.0);

  // SNR model with a detection threshold: SNR = 1000 (50/d)^4 falls below 10 beyond
  // d = 50 * 100^(1/4) = 158.1 m.
  SnrNoiseParameters p;
  p.min_detection_snr = 10.0;
  const SnrNoiseModel snr_noise(p);
  radar.state.position_m = Eigen::Vector3d(150.0, 0.0, 0.0);
  EXPECT_EQ(add_radar_information(x, 0.1, radar, snr_noise, nullptr, info), 4);
  info.setZero();
  radar.state.position_m = Eigen::Vector3d(170.0, 0.0, 0.0);
  EXPECT_EQ(add_radar_information(x, 0.1, radar, snr_noise, nullptr, info), 0);
  EXPECT_EQ(info.cwiseAbs().maxCoeff(), 0.0);
}

TEST(FisherInformation, DegenerateComponentCostsOnlyItsOwnInformation) {
  // Target straight above the radar: azimuth and elevation are not differentiable, range still is.
  StateVector x = StateVector::Zero();
  x.head<3>() << 0.0, 0.0, 60.0;
  RadarGeometry radar;
  radar.state.position_m = Eigen::Vector3d(0.0, 0.0, 10.0);
  radar.components = kAllComponentBits;
  const ConstantNoiseModel noise({1.0, 0.1, 0.1, 0.1});
  StateMatrix info = StateMatrix::Zero();
  EXPECT_EQ(add_radar_information(x, 1.0, radar, noise, nullptr, info), 2);  // range + radial velocity
  EXPECT_TRUE(info.allFinite());
  EXPECT_NEAR(info(2, 2), 1.0, 1e-12);  // range along z with sigma 1 m
}

TEST(FisherInformation, InformationFromCovariance) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  StateMatrix A;
  for (int i = 0; i < 36; ++i) A(i) = g(rng);
  const StateMatrix P = A * A.transpose() + 0.5 * StateMatrix::Identity();
  const StateMatrix I = information_from_covariance(P);
  EXPECT_LE((I * P - StateMatrix::Identity()).cwiseAbs().maxCoeff(), 1e-10);

  // A prior that knows nothing along some directions (rank 3): pseudo-inverse, finite.
  Eigen::Matrix<double, 6, 3> B;
  for (int i = 0; i < 18; ++i) B(i) = g(rng);
  const StateMatrix P3 = B * B.transpose();
  const StateMatrix I3 = information_from_covariance(P3);
  EXPECT_TRUE(I3.allFinite());
  EXPECT_LE((P3 * I3 * P3 - P3).cwiseAbs().maxCoeff(), 1e-9 * P3.cwiseAbs().maxCoeff());

  StateMatrix bad = P;
  bad(2, 3) = std::nan("");
  EXPECT_EQ(information_from_covariance(bad).cwiseAbs().maxCoeff(), 0.0);
}

TEST(FisherInformation, PositionMarginalIsInverseOfPositionCovarianceBlock) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g;
  StateMatrix A;
  for (int i = 0; i < 36; ++i) A(i) = g(rng);
  const StateMatrix J = A * A.transpose() + 0.1 * StateMatrix::Identity();
  const Eigen::Matrix3d expected = J.inverse().topLeftCorner<3, 3>().inverse();
  const ReducedInformation M = reduce_information(J, InformationBlock::kPosition);
  ASSERT_EQ(M.rows(), 3);
  EXPECT_LE((M - expected).cwiseAbs().maxCoeff(), 1e-9 * expected.cwiseAbs().maxCoeff());
  EXPECT_EQ(reduce_information(J, InformationBlock::kPositionVelocity).rows(), 6);

  // No velocity information at all (range-only radars, no prior): the marginal is J_pp.
  StateMatrix Jp = StateMatrix::Zero();
  Jp.topLeftCorner<3, 3>() = J.topLeftCorner<3, 3>();
  EXPECT_LE((reduce_information(Jp, InformationBlock::kPosition) - Jp.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff(),
            1e-14);
}

TEST(FisherInformation, CriteriaOnMatricesOfKnownEigenvalues) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g;
  for (int n : {3, 6}) {
    Eigen::MatrixXd A(n, n);
    for (int i = 0; i < n * n; ++i) A(i) = g(rng);
    const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(A).householderQ();
    Eigen::VectorXd lambda(n);
    for (int i = 0; i < n; ++i) lambda[i] = 0.3 + 1.7 * i;
    const ReducedInformation M = Q * lambda.asDiagonal() * Q.transpose();
    double logdet = 0.0, trace_inv = 0.0;
    for (int i = 0; i < n; ++i) {
      logdet += std::log(lambda[i]);
      trace_inv += 1.0 / lambda[i];
    }
    EXPECT_NEAR(criterion_value(M, Criterion::kD), logdet, 1e-12 * n);
    EXPECT_NEAR(criterion_value(M, Criterion::kA), -trace_inv, 1e-12 * n);
    EXPECT_NEAR(criterion_value(M, Criterion::kE), 0.3, 1e-12);
  }
}

TEST(FisherInformation, SingularInformationGivesFiniteCriteria) {
  StateMatrix info = StateMatrix::Zero();
  info(0, 0) = 1.0;  // one range direction known, nothing else
  for (Criterion c : {Criterion::kD, Criterion::kA, Criterion::kE}) {
    for (InformationBlock b : {InformationBlock::kPosition, InformationBlock::kPositionVelocity}) {
      const double v = evaluate_criterion(info, c, b);
      EXPECT_TRUE(std::isfinite(v)) << to_string(c) << " " << to_string(b);
    }
  }
  // More information never scores lower, even when singular: (1, 0, 0) < (1, 1, 0) in D.
  StateMatrix more = info;
  more(1, 1) = 1.0;
  EXPECT_GT(evaluate_criterion(more, Criterion::kD, InformationBlock::kPosition),
            evaluate_criterion(info, Criterion::kD, InformationBlock::kPosition));
  StateMatrix nan_info = info;
  nan_info(1, 1) = std::nan("");
  EXPECT_TRUE(std::isfinite(evaluate_criterion(nan_info, Criterion::kD, InformationBlock::kPosition)));
}

TEST(FisherInformation, PosteriorIsPriorPlusSumOverRadars) {
  StateVector x = StateVector::Zero();
  x.head<3>() << 5.0, 5.0, 20.0;
  StateMatrix P = StateMatrix::Identity() * 4.0;
  const ArticleNoiseModel noise;
  std::vector<RadarGeometry> radars(3);
  radars[0].state.position_m = Eigen::Vector3d(60.0, 0.0, 50.0);
  radars[0].components = kRangeBit;
  radars[1].state.position_m = Eigen::Vector3d(-40.0, 30.0, 50.0);
  radars[1].components = kAzimuthBit | drn::tracking::kElevationBit;
  radars[2].state.position_m = Eigen::Vector3d(0.0, -70.0, 40.0);
  radars[2].components = kAllComponentBits;
  StateMatrix expected = StateMatrix::Identity() * 0.25;
  for (const auto& r : radars) add_radar_information(x, 0.1, r, noise, nullptr, expected);
  const StateMatrix got = posterior_information(x, P, 0.1, radars, noise, nullptr);
  EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff());
}

}  // namespace
