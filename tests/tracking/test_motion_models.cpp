// Motion models: transition Jacobian against finite differences, Q against an independent numerical
// integral (NCV) and a Monte Carlo of the defining recursion (random walk), time consistency of NCV;
// the coordinated turn against an RK4 integration of its ODE, a circle, the NCV limit and its Q integral.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <Eigen/Eigenvalues>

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


// ---- Coordinated turn with a known rate (motion_models.hpp) ----
namespace ct_ref {
// Right-hand side of the rotating-velocity ODE: dp/dt = v, dv_h/dt = w J v_h, dv_z/dt = 0.
StateVector rhs(const StateVector& x, double w) {
  StateVector d = StateVector::Zero();
  d.head<3>() = x.tail<3>();
  d(3) = -w * x(4);
  d(4) = w * x(3);
  return d;
}
// Classical RK4 with n steps: an independent numerical reference for F (error ~ (w h)^4 per step).
StateVector integrate(StateVector x, double w, double dt, int n = 2000) {
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    const StateVector k1 = rhs(x, w), k2 = rhs(x + 0.5 * h * k1, w), k3 = rhs(x + 0.5 * h * k2, w), k4 = rhs(x + h * k3, w);
    x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}
StateMatrix numerical_transition(double w, double dt, int n = 2000) {
  StateMatrix F;
  for (int c = 0; c < kStateDim; ++c) F.col(c) = integrate(StateVector::Unit(c), w, dt, n);
  return F;
}
}  // namespace ct_ref

TEST(MotionModels, CoordinatedTurnTransitionIntegratesTheRotatingVelocityOde) {
  // RK4 with 2000 steps: global error ~ (w h)^4 w dt ~ 1e-16; the tolerance 1e-10 is rounding of
  // 2000 steps on entries up to dt = 20.
  for (double w : {0.14, -0.14, 0.5, 1e-4}) {
    for (double dt : {0.0, 1e-3, 1.0, 7.0, 20.0}) {
      const CoordinatedTurnModel ct(w, 0.01, 0.001);
      const double err = (ct.transition(dt) - ct_ref::numerical_transition(w, dt)).cwiseAbs().maxCoeff();
      EXPECT_LT(err, 1e-10) << "w " << w << " dt " << dt;
    }
  }
}

TEST(MotionModels, CoordinatedTurnAtZeroRateIsNcv) {
  // omega = 0: exactly the NCV transition and noise (q, q_z). Tiny omega (series branch): the
  // difference is the physical first-order turn, at most |w| dt max(1, dt)^2 (F's sin(w dt) ~ w dt,
  // (1 - cos)/w ~ w dt^2 / 2, Q_pv's q w dt^3 / 6), so it vanishes linearly in w.
  const NearlyConstantVelocityModel ncv(0.03, 0.001);
  for (double w : {0.0, 1e-9, -1e-6}) {
    const CoordinatedTurnModel ct(w, 0.03, 0.001);
    for (double dt : {0.0, 0.5, 3.0}) {
      const double bound = w == 0.0 ? 1e-15 : 1.0001 * std::abs(w) * dt * std::max(1.0, dt) * std::max(1.0, dt);
      EXPECT_LE((ct.transition(dt) - ncv.transition(dt)).cwiseAbs().maxCoeff(), bound) << w << " " << dt;
      EXPECT_LE((ct.process_noise(dt) - ncv.process_noise(dt)).cwiseAbs().maxCoeff(), bound) << w << " " << dt;
    }
  }
}

TEST(MotionModels, CoordinatedTurnPredictsAPointOnTheCircleExactly) {
  // A target on a circle of radius r = v / w around c (counter-clockwise for w > 0, clockwise for
  // w < 0): after dt its position is c + r (cos(a + w dt), sin(a + w dt)) for w > 0 (phase a), its
  // velocity tangential. Closed form of the circle, not of F; tolerance: rounding on 10 m.
  const double v = 1.5;
  for (double w : {8.0 * std::numbers::pi / 180.0, -8.0 * std::numbers::pi / 180.0}) {
    const double r = v / std::abs(w), sgn = w > 0 ? 1.0 : -1.0, a = 0.7;
    const Eigen::Vector2d c(12.0, -4.0);
    auto on_circle = [&](double t) {
      const double ang = a + w * t;
      StateVector x;
      x << c.x() + r * std::cos(ang), c.y() + r * std::sin(ang), 20.0, -sgn * v * std::sin(ang), sgn * v * std::cos(ang), 0.0;
      return x;
    };
    const CoordinatedTurnModel ct(w, 0.01, 0.001);
    for (double dt : {0.5, 1.0, 22.5, 45.0}) {
      const StateVector pred = ct.predict(on_circle(0.0), dt);
      EXPECT_LT((pred - on_circle(dt)).cwiseAbs().maxCoeff(), 1e-12) << w << " " << dt;
    }
  }
}

TEST(MotionModels, CoordinatedTurnProcessNoiseIsTheIntegralAndPsd) {
  // Q = int_0^dt Phi(s) G diag(q, q, q_z) G^T Phi(s)^T ds with Phi(s) from the RK4 reference (not the
  // closed form), Simpson with 200 intervals (error ~ (w dt)^4 / 200^4 relative, < 1e-10).
  const double q = 0.01, q_z = 0.001;
  for (double w : {0.14, -0.14, 0.6}) {
    for (double dt : {0.3, 1.0, 5.0}) {
      const CoordinatedTurnModel ct(w, q, q_z);
      StateMatrix integral = StateMatrix::Zero();
      const int n = 200;
      for (int i = 0; i <= n; ++i) {
        const double s = dt * i / n;
        const double wt = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
        const StateMatrix Phi = ct_ref::numerical_transition(w, s, 200);
        const Eigen::Matrix<double, kStateDim, 3> PhiG = Phi.rightCols<3>();
        integral += wt * PhiG * Eigen::Vector3d(q, q, q_z).asDiagonal() * PhiG.transpose();
      }
      integral *= dt / (3.0 * n);
      const StateMatrix Q = ct.process_noise(dt);
      EXPECT_LT((Q - integral).cwiseAbs().maxCoeff(), 1e-10 * std::max(1.0, Q.cwiseAbs().maxCoeff())) << w << " " << dt;
      EXPECT_EQ(Q, Q.transpose());
      // Positive semi-definite: smallest eigenvalue not below -rounding (1e-15 of the largest).
      const Eigen::SelfAdjointEigenSolver<StateMatrix> es(Q);
      EXPECT_GE(es.eigenvalues().minCoeff(), -1e-15 * es.eigenvalues().maxCoeff()) << w << " " << dt;
      EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << "a full-rank integral for dt > 0";
    }
  }
}

TEST(MotionModels, CoordinatedTurnIsTimeConsistent) {
  const CoordinatedTurnModel ct(0.14, 0.02, 0.001);
  const double a = 0.3, b = 1.1;
  EXPECT_LT((ct.transition(b) * ct.transition(a) - ct.transition(a + b)).cwiseAbs().maxCoeff(), 1e-14);
  const StateMatrix two_steps = ct.transition(b) * ct.process_noise(a) * ct.transition(b).transpose() + ct.process_noise(b);
  EXPECT_LT((two_steps - ct.process_noise(a + b)).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(MotionModels, CoordinatedTurnRejectsBadArguments) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(CoordinatedTurnModel(nan, 0.01, 0.001), std::invalid_argument);
  EXPECT_THROW(CoordinatedTurnModel(inf, 0.01, 0.001), std::invalid_argument);
  EXPECT_THROW(CoordinatedTurnModel(0.1, -0.01, 0.001), std::invalid_argument);
  EXPECT_THROW(CoordinatedTurnModel(0.1, 0.01, nan), std::invalid_argument);
  EXPECT_NO_THROW(CoordinatedTurnModel(-0.1, 0.0, 0.0));
}

}  // namespace
}  // namespace drn::tracking
