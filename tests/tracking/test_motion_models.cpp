// Motion models: transition Jacobian against finite differences, Q against an independent numerical
// integral (NCV) and a Monte Carlo of the defining recursion (random walk), time consistency of NCV.
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "drn/tracking/motion_models.hpp"
#include "tracking_test_support.hpp"

namespace drn::tracking {
namespace {

TEST(MotionModels, TransitionJacobianMatchesFiniteDifferences) {
  test::Gaussian g(21);
  const NearlyConstantVelocityModel ncv(0.3);
  const RandomWalkModel rw(0.5);
  for (const MotionModel* m : {static_cast<const MotionModel*>(&ncv), static_cast<const MotionModel*>(&rw)}) {
    for (double dt : {0.0, 1e-3, 0.5, 3.0}) {
      const StateVector x = 20.0 * g.vector<kStateDim>();
      StateMatrix J;
      const StateVector y = m->predict(x, dt, &J);
      for (int k = 0; k < kStateDim; ++k) {
        // The prediction is linear, so a central difference has no truncation error; only rounding,
        // about eps |y| / h with h = 1e-3 -> below 1e-10 for |y| ~ 100.
        const double h = 1e-3;
        StateVector xp = x, xm = x;
        xp(k) += h;
        xm(k) -= h;
        const StateVector col = (m->predict(xp, dt) - m->predict(xm, dt)) / (xp(k) - xm(k));
        EXPECT_LT((col - J.col(k)).cwiseAbs().maxCoeff(), 1e-9) << m->name() << " dt " << dt << " col " << k;
      }
      EXPECT_LT((y - J * x).norm(), 1e-12);
      // Position integrates velocity.
      EXPECT_NEAR(y(0), x(0) + dt * x(3), 1e-12);
    }
  }
}

// Q(dt) = int_0^dt Phi(s) G diag(psd) G^T Phi(s)^T ds with Phi(s) = [I, s I; 0, I], G = [0; I],
// integrated by composite Simpson over 200 intervals (exact for this cubic integrand, so a comparison
// is limited by rounding only).
StateMatrix white_acceleration_noise_integral(const Eigen::Vector3d& psd, double dt) {
  StateMatrix integral = StateMatrix::Zero();
  const int n = 200;
  for (int i = 0; i <= n; ++i) {
    const double s = dt * i / n;
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    Eigen::Matrix<double, kStateDim, 3> PhiG = Eigen::Matrix<double, kStateDim, 3>::Zero();
    PhiG.topRows<3>() = s * Eigen::Matrix3d::Identity();
    PhiG.bottomRows<3>() = Eigen::Matrix3d::Identity();
    integral += w * PhiG * psd.asDiagonal() * PhiG.transpose();
  }
  return integral * (dt / (3.0 * n));
}

TEST(MotionModels, NcvProcessNoiseIsTheIntegralOfWhiteAcceleration) {
  // Isotropic density q: the integral above (the tolerance is rounding only).
  const double q = 0.7, dt = 2.5;
  const NearlyConstantVelocityModel ncv(q);
  EXPECT_LT((white_acceleration_noise_integral(Eigen::Vector3d::Constant(q), dt) - ncv.process_noise(dt)).cwiseAbs().maxCoeff(),
            1e-12);
}

TEST(MotionModels, NcvIsTimeConsistent) {
  const NearlyConstantVelocityModel ncv(0.4);
  const double a = 0.3, b = 1.1;
  const StateMatrix two_steps = ncv.transition(b) * ncv.process_noise(a) * ncv.transition(b).transpose() + ncv.process_noise(b);
  EXPECT_LT((two_steps - ncv.process_noise(a + b)).cwiseAbs().maxCoeff(), 1e-14);
}

// Separate vertical PSD: the same integral with the spectral density diag(q, q, q_z), and still
// time-consistent; equal PSDs give exactly the isotropic model.
TEST(MotionModels, NcvWithAVerticalPsdIsTheIntegralWithAnisotropicDensity) {
  const double q = 0.1, q_z = 0.001, dt = 1.7;
  const NearlyConstantVelocityModel ncv(q, q_z);
  EXPECT_LT((white_acceleration_noise_integral(Eigen::Vector3d(q, q, q_z), dt) - ncv.process_noise(dt)).cwiseAbs().maxCoeff(),
            1e-12);
  const double a = 0.3, b = 1.1;
  const StateMatrix two_steps = ncv.transition(b) * ncv.process_noise(a) * ncv.transition(b).transpose() + ncv.process_noise(b);
  EXPECT_LT((two_steps - ncv.process_noise(a + b)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_TRUE(NearlyConstantVelocityModel(0.3, 0.3).process_noise(dt) == NearlyConstantVelocityModel(0.3).process_noise(dt));
  EXPECT_THROW(NearlyConstantVelocityModel(0.1, -1.0), std::invalid_argument);
}

// The factory: NaN vertical noise is the isotropic model, a value gives that q_z; the random walk has
// no vertical noise, so a value with it is refused rather than ignored.
TEST(MotionModels, FactoryTakesTheVerticalPsdForNcvAndRefusesItForTheRandomWalk) {
  const double dt = 1.3;
  EXPECT_TRUE(make_motion_model(MotionModelKind::kNearlyConstantVelocity, 0.2)->process_noise(dt) ==
              NearlyConstantVelocityModel(0.2).process_noise(dt));
  EXPECT_TRUE(make_motion_model(MotionModelKind::kNearlyConstantVelocity, 0.2, 0.01)->process_noise(dt) ==
              NearlyConstantVelocityModel(0.2, 0.01).process_noise(dt));
  EXPECT_TRUE(make_motion_model(MotionModelKind::kRandomWalk, 0.5)->process_noise(dt) ==
              RandomWalkModel(0.5).process_noise(dt));
  EXPECT_THROW(make_motion_model(MotionModelKind::kRandomWalk, 0.5, 0.01), std::invalid_argument);
}

TEST(MotionModels, RandomWalkNoiseMatchesItsDefinitionByMonteCarlo) {
  // Simulate the definition: v += w, w ~ N(0, sigma^2 dt I); p += dt v. The sample covariance of N
  // draws has a standard error of sqrt((Q_ii Q_jj + Q_ij^2) / N) per entry; 5 of them is the tolerance.
  const double sigma = 0.8, dt = 0.5;
  const RandomWalkModel rw(sigma);
  const StateMatrix Q = rw.process_noise(dt);
  test::Gaussian g(22);
  const int N = 200000;
  StateMatrix C = StateMatrix::Zero();
  for (int i = 0; i < N; ++i) {
    StateVector x = StateVector::Zero();
    const Eigen::Vector3d w = sigma * std::sqrt(dt) * g.vector<3>();
    x.tail<3>() += w;
    x.head<3>() += dt * x.tail<3>();
    C += x * x.transpose();
  }
  C /= N;
  for (int i = 0; i < kStateDim; ++i)
    for (int j = 0; j < kStateDim; ++j) {
      const double se = std::sqrt((Q(i, i) * Q(j, j) + Q(i, j) * Q(i, j)) / N);
      EXPECT_NEAR(C(i, j), Q(i, j), 5.0 * se + 1e-15) << i << "," << j;
    }
  // One step of dt is not two of dt/2 for this discrete model (documented): position variance differs.
  const StateMatrix halves = rw.transition(dt / 2) * rw.process_noise(dt / 2) * rw.transition(dt / 2).transpose() +
                             rw.process_noise(dt / 2);
  EXPECT_GT(std::abs(halves(0, 0) - Q(0, 0)), 1e-3 * Q(0, 0));
}

TEST(MotionModels, RejectNegativeOrNonFiniteNoise) {
  EXPECT_THROW(NearlyConstantVelocityModel(-1.0), std::invalid_argument);
  EXPECT_THROW(RandomWalkModel(std::nan("")), std::invalid_argument);
  EXPECT_NO_THROW(NearlyConstantVelocityModel(0.0));
}

}  // namespace
}  // namespace drn::tracking
