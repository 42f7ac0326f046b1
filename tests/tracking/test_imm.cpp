// Interacting multiple model (tracking/imm.hpp): the mode transition matrix against closed forms, the
// mixing / model-matched prediction / mode-probability / combination formulas against a plain
// implementation written here (scalar-like loops, closed-form Pi, likelihood by determinant), one mode
// equal to the plain filter bit for bit, the mode probabilities on a straight and on a turning target,
// and NEES consistency on a target that switches modes as the IMM assumes.
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "drn/tracking/chi_square.hpp"
#include "drn/tracking/imm.hpp"
#include "drn/tracking/tracker.hpp"
#include "tracking_test_support.hpp"

namespace drn::tracking {
namespace {

ModeVector modes(double a, double b) {
  ModeVector v(2);
  v << a, b;
  return v;
}

// Two-state chain: p_12(dt) = l1 / (l1 + l2) (1 - exp(-(l1 + l2) dt)) (Kolmogorov forward equation).
TEST(ImmTransition, TwoModesMatchTheClosedForm) {
  const double tau1 = 20.0, tau2 = 8.0, l1 = 1.0 / tau1, l2 = 1.0 / tau2;
  for (double dt : {0.0, 0.3, 1.0, 7.5, 60.0}) {
    const ModeMatrix Pi = mode_transition_matrix(modes(tau1, tau2), dt);
    const double e = std::exp(-(l1 + l2) * dt);
    const double p12 = l1 / (l1 + l2) * (1.0 - e), p21 = l2 / (l1 + l2) * (1.0 - e);
    EXPECT_NEAR(Pi(0, 1), p12, 1e-14) << dt;
    EXPECT_NEAR(Pi(1, 0), p21, 1e-14) << dt;
    EXPECT_NEAR(Pi(0, 0), 1.0 - p12, 1e-14) << dt;
    EXPECT_NEAR(Pi(1, 1), 1.0 - p21, 1e-14) << dt;
  }
  // Chapman-Kolmogorov: Pi(a) Pi(b) = Pi(a + b).
  const ModeMatrix ab = mode_transition_matrix(modes(tau1, tau2), 0.7) * mode_transition_matrix(modes(tau1, tau2), 2.2);
  EXPECT_LT((ab - mode_transition_matrix(modes(tau1, tau2), 2.9)).cwiseAbs().maxCoeff(), 1e-14);
  // Stationary distribution proportional to the sojourn times, and invariant under Pi.
  const ModeVector st = stationary_mode_probabilities(modes(tau1, tau2));
  EXPECT_NEAR(st(0), tau1 / (tau1 + tau2), 1e-15);
  const ModeVector moved = mode_transition_matrix(modes(tau1, tau2), 3.0).transpose() * st;
  EXPECT_LT((moved - st).cwiseAbs().maxCoeff(), 1e-14);
}

// Three modes with one rate l, jumps equally likely: p_ii = 1/3 + 2/3 exp(-3 l dt / 2).
TEST(ImmTransition, ThreeEqualModesMatchTheClosedForm) {
  ModeVector tau(3);
  tau << 5.0, 5.0, 5.0;
  const double dt = 2.0;
  const ModeMatrix Pi = mode_transition_matrix(tau, dt);
  const double pii = 1.0 / 3.0 + 2.0 / 3.0 * std::exp(-1.5 * dt / 5.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(Pi(i, i), pii, 1e-14);
    EXPECT_NEAR(Pi.row(i).sum(), 1.0, 1e-14);
    for (int j = 0; j < 3; ++j) {
      if (j != i) {
        EXPECT_NEAR(Pi(i, j), (1.0 - pii) / 2.0, 1e-14);
      }
    }
  }
}

std::vector<std::unique_ptr<StateFilter>> two_ekfs(double q_low, double q_high) {
  std::vector<std::unique_ptr<StateFilter>> m;
  m.push_back(make_filter(FilterKind::kEkf, std::make_unique<NearlyConstantVelocityModel>(q_low)));
  m.push_back(make_filter(FilterKind::kEkf, std::make_unique<NearlyConstantVelocityModel>(q_high)));
  return m;
}

// One mixing + prediction + update cycle recomputed by hand from the models' states before it.
TEST(Imm, CycleMatchesAPlainImplementation) {
  const double q[2] = {0.002, 0.3};
  const double tau[2] = {20.0, 8.0};
  ImmFilter imm(two_ekfs(q[0], q[1]), modes(tau[0], tau[1]), modes(0.6, 0.4));
  StateVector x0;
  x0 << 10.0, -5.0, 20.0, 1.2, 0.8, 0.0;
  StateMatrix P0 = StateMatrix::Zero();
  P0.diagonal() << 9.0, 9.0, 4.0, 1.0, 1.0, 0.25;
  ASSERT_TRUE(imm.initialize(x0, P0, 0.0));
  test::Gaussian g(901);
  const test::Sigmas sig{0.5, 0.02, 0.1};
  const SensorState radar = test::fixed_sensor(60.0, 10.0, 45.0);
  StateVector truth = x0;
  truth(3) += 0.7;  // the models' estimates start off the truth, so the cycles separate them
  // Two cycles so that the models' states differ, then the checked cycle.
  for (int k = 1; k <= 2; ++k)
    ASSERT_EQ(imm.update(test::measure(truth, radar, 0, k * 1.0, kRangeBit | kBearingBits | kRadialVelocityBit, sig, g)),
              UpdateStatus::kApplied);
  const double t_prev = imm.time_s(), dt = 1.5, t = t_prev + dt;
  StateVector xs[2] = {imm.model(0).state(), imm.model(1).state()};
  StateMatrix Ps[2] = {imm.model(0).covariance(), imm.model(1).covariance()};
  const double mu[2] = {imm.mode_probabilities()(0), imm.mode_probabilities()(1)};
  ASSERT_GT((xs[0] - xs[1]).norm(), 1e-3);
  EXPECT_NEAR(mu[0] + mu[1], 1.0, 1e-15);

  // Plain mixing with the closed-form two-state Pi.
  const double l1 = 1.0 / tau[0], l2 = 1.0 / tau[1], e = std::exp(-(l1 + l2) * dt);
  const double Pi[2][2] = {{1.0 - l1 / (l1 + l2) * (1.0 - e), l1 / (l1 + l2) * (1.0 - e)},
                           {l2 / (l1 + l2) * (1.0 - e), 1.0 - l2 / (l1 + l2) * (1.0 - e)}};
  double c[2];
  StateVector xm[2];
  StateMatrix Pm[2];
  for (int j = 0; j < 2; ++j) {
    c[j] = Pi[0][j] * mu[0] + Pi[1][j] * mu[1];
    const double w0 = Pi[0][j] * mu[0] / c[j], w1 = Pi[1][j] * mu[1] / c[j];
    xm[j] = w0 * xs[0] + w1 * xs[1];
    Pm[j] = w0 * (Ps[0] + (xs[0] - xm[j]) * (xs[0] - xm[j]).transpose()) +
            w1 * (Ps[1] + (xs[1] - xm[j]) * (xs[1] - xm[j]).transpose());
    // Model-matched NCV prediction, written out: F = [I dt I; 0 I], Q = q [dt^3/3, dt^2/2; dt^2/2, dt].
    StateMatrix F = StateMatrix::Identity(), Q = StateMatrix::Zero();
    for (int a = 0; a < 3; ++a) {
      F(a, a + 3) = dt;
      Q(a, a) = q[j] * dt * dt * dt / 3.0;
      Q(a, a + 3) = Q(a + 3, a) = q[j] * dt * dt / 2.0;
      Q(a + 3, a + 3) = q[j] * dt;
    }
    xm[j] = F * xm[j];
    Pm[j] = F * Pm[j] * F.transpose() + Q;
  }
  ASSERT_TRUE(imm.predict(t));
  for (int j = 0; j < 2; ++j) {
    EXPECT_LT((imm.model(j).state() - xm[j]).norm(), 1e-12 * xm[j].norm()) << j;
    EXPECT_LT((imm.model(j).covariance() - Pm[j]).norm(), 1e-12 * Pm[j].norm()) << j;
    EXPECT_NEAR(imm.mode_probabilities()(j), c[j], 1e-15) << j;
  }

  // Update: each model by its own EKF from the predicted state; mode probabilities from the
  // likelihoods N(nu; 0, S) by determinant; combination.
  const RadarMeasurement z = test::measure(truth, radar, 0, t, kRangeBit | kBearingBits | kRadialVelocityBit, sig, g);
  double w[2];
  StateVector xu[2];
  StateMatrix Pu[2];
  for (int j = 0; j < 2; ++j) {
    auto f = make_filter(FilterKind::kEkf, std::make_unique<NearlyConstantVelocityModel>(q[j]));
    ASSERT_TRUE(f->initialize(xm[j], Pm[j], t));
    Innovation inn;
    ASSERT_EQ(f->innovation(z, inn), UpdateStatus::kApplied);
    ASSERT_EQ(f->update(z), UpdateStatus::kApplied);
    xu[j] = f->state();
    Pu[j] = f->covariance();
    const double L = std::exp(-0.5 * inn.nu.dot(inn.S.inverse() * inn.nu)) /
                     std::sqrt(std::pow(2.0 * std::numbers::pi, inn.dim) * inn.S.determinant());
    w[j] = c[j] * L;
  }
  ASSERT_EQ(imm.update(z), UpdateStatus::kApplied);
  const double mu_new[2] = {w[0] / (w[0] + w[1]), w[1] / (w[0] + w[1])};
  const StateVector xc = mu_new[0] * xu[0] + mu_new[1] * xu[1];
  const StateMatrix Pc = mu_new[0] * (Pu[0] + (xu[0] - xc) * (xu[0] - xc).transpose()) +
                         mu_new[1] * (Pu[1] + (xu[1] - xc) * (xu[1] - xc).transpose());
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(imm.mode_probabilities()(j), mu_new[j], 1e-9) << j;
  EXPECT_NEAR(imm.mode_probabilities().sum(), 1.0, 1e-15);
  EXPECT_LT((imm.state() - xc).norm(), 1e-9 * xc.norm());
  EXPECT_LT((imm.covariance() - Pc).norm(), 1e-9 * Pc.norm());
  // The gate uses the combined estimate: its innovation equals a filter's at (xc, Pc).
  auto fc = make_filter(FilterKind::kEkf, std::make_unique<NearlyConstantVelocityModel>(q[0]));
  ASSERT_TRUE(fc->initialize(xc, Pc, t));
  const RadarMeasurement z2 = test::measure(truth, test::fixed_sensor(-40.0, 50.0, 50.0), 1, t, kRangeBit, sig, g);
  Innovation a, b;
  ASSERT_EQ(fc->innovation(z2, a), UpdateStatus::kApplied);
  ASSERT_EQ(imm.innovation(z2, b), UpdateStatus::kApplied);
  EXPECT_NEAR(a.mahalanobis2, b.mahalanobis2, 1e-9 * (1.0 + a.mahalanobis2));
}

// One mode: mixing and combination are the identity, so the IMM is the plain filter, bit for bit
// (predictions, updates at new and at equal times, the altitude projection).
TEST(Imm, OneModeEqualsThePlainFilterBitForBit) {
  for (FilterKind kind : {FilterKind::kEkf, FilterKind::kUkf}) {
    std::vector<std::unique_ptr<StateFilter>> m;
    m.push_back(make_filter(kind, std::make_unique<NearlyConstantVelocityModel>(0.05)));
    ImmFilter imm(std::move(m), ModeVector::Constant(1, 10.0), ModeVector::Constant(1, 1.0));
    auto plain = make_filter(kind, std::make_unique<NearlyConstantVelocityModel>(0.05));
    StateVector x0;
    x0 << 0.0, 0.0, 20.0, 1.5, 0.5, 0.0;
    StateMatrix P0 = 16.0 * StateMatrix::Identity();
    ASSERT_TRUE(imm.initialize(x0, P0, 0.0));
    ASSERT_TRUE(plain->initialize(x0, P0, 0.0));
    test::Gaussian g(902);
    const test::Sigmas sig{1.0, 0.02, 0.1};
    const std::vector<SensorState> radars = {test::fixed_sensor(70, 0, 55), test::fixed_sensor(-35, 60, 40)};
    for (int k = 1; k <= 30; ++k) {
      const double t = 0.7 * k;
      for (int s = 0; s < 2; ++s) {  // two sensors at the same time: the second update has dt = 0
        const RadarMeasurement z = test::measure(x0, radars[s], s, t, kRangeBit | kBearingBits | kRadialVelocityBit, sig, g);
        ASSERT_EQ(imm.update(z), plain->update(z));
      }
      if (k % 5 == 0) {
        ASSERT_TRUE(imm.predict(t + 0.2));
        ASSERT_TRUE(plain->predict(t + 0.2));
        RowJacobian a = RowJacobian::Zero();
        a(2) = 1.0;
        ASSERT_TRUE(imm.project_onto_constraint(a, 19.0));
        ASSERT_TRUE(plain->project_onto_constraint(a, 19.0));
      }
      ASSERT_TRUE(imm.state() == plain->state()) << k << " " << (imm.state() - plain->state()).transpose() << " t " << imm.time_s() - plain->time_s() << " mu " << imm.mode_probabilities()(0) << " kind " << (int)kind;
      ASSERT_TRUE(imm.covariance() == plain->covariance()) << k;
      ASSERT_EQ(imm.mode_probabilities()(0), 1.0);
    }
  }
}

// A target flying straight, then turning at 8 deg/s (the simulated target's rate limit) for 90 deg,
// then straight again, seen by four radars (range, bearing, Doppler) every second.
struct TurnRun {
  std::vector<double> t, mu_manoeuvre;
};

TurnRun run_turning_target() {
  TrackerConfig cfg;
  cfg.imm = true;
  cfg.motion_noise = 0.002;
  cfg.imm_manoeuvre_motion_noise = 0.2;
  Tracker tr(cfg);
  const double speed = 1.5, rate = 8.0 * std::numbers::pi / 180.0;
  const double t_turn = 40.0, t_turn_end = t_turn + (std::numbers::pi / 2.0) / rate;
  test::Gaussian g(903);
  const test::Sigmas sig{0.3, 0.01, 0.1};
  const std::vector<SensorState> radars = {test::fixed_sensor(70, 0, 55), test::fixed_sensor(-35, 60, 40),
                                           test::fixed_sensor(-35, -60, 65), test::fixed_sensor(5, 10, 90)};
  // Exact coordinated-turn truth, integrated in closed form.
  Eigen::Vector3d p(-30.0, -20.0, 20.0);
  double heading = 0.0;
  StateVector x;
  TurnRun out;
  for (int k = 0; k <= 80; ++k) {
    const double t = k;
    x << p, speed * std::cos(heading), speed * std::sin(heading), 0.0;
    if (k == 0) {
      StateMatrix P0 = StateMatrix::Zero();
      P0.diagonal() << 4, 4, 4, 0.25, 0.25, 0.01;
      tr.start_from_cue(x, P0, 0.0);
    } else {
      for (int s = 0; s < 4; ++s) tr.add(test::measure(x, radars[s], s, t, kAllComponentBits, sig, g));
      tr.step(t);
    }
    out.t.push_back(t);
    out.mu_manoeuvre.push_back(tr.filter().mode_probabilities()(1));
    // Advance one second: straight or turning.
    const bool turning = t + 0.5 >= t_turn && t + 0.5 < t_turn_end;
    if (!turning) {
      p += Eigen::Vector3d(speed * std::cos(heading), speed * std::sin(heading), 0.0);
    } else {
      const double h1 = heading + rate;
      p += Eigen::Vector3d(speed / rate * (std::sin(h1) - std::sin(heading)), speed / rate * (std::cos(heading) - std::cos(h1)), 0.0);
      heading = h1;
    }
  }
  return out;
}

TEST(Imm, StraightFlightMakesTheStraightModeDominantATurnRaisesTheManoeuvreMode) {
  const TurnRun r = run_turning_target();
  double straight_max = 0.0, turn_max = 0.0;
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    EXPECT_GE(r.mu_manoeuvre[k], 0.0);
    EXPECT_LE(r.mu_manoeuvre[k], 1.0);
    if (r.t[k] >= 25.0 && r.t[k] <= 40.0) straight_max = std::max(straight_max, r.mu_manoeuvre[k]);
    if (r.t[k] > 40.0 && r.t[k] <= 52.0) turn_max = std::max(turn_max, r.mu_manoeuvre[k]);
  }
  std::printf("[ IMM turn ] manoeuvre-mode probability: stationary %.3f, max straight (25-40 s) %.3f, max turn (40-52 s) %.3f\n",
              8.0 / 28.0, straight_max, turn_max);
  // Straight: the data push the manoeuvre mode well below its stationary 8/28 = 0.29.
  EXPECT_LT(straight_max, 0.15);
  // Turn: the manoeuvre mode takes over.
  EXPECT_GT(turn_max, 0.5);
}

// NEES on a target that switches between the two NCV modes as the IMM assumes (a jump-Markov linear
// system sampled exactly: the mode chain with Pi(dt), then the mode's NCV transition and noise).
// The IMM's combined estimate is the mixture's first two moments; for a matched model its NEES has
// mean 6, so over independent runs (one sample at the last step of each) the sum is close to
// chi-square(6 runs). The mixture is not Gaussian, so the two-sided 99 % interval of
// chi-square(6 runs) / runs is the bound (and the measured mean is printed).
TEST(Imm, NeesOnAModeSwitchingTargetInsideTheChiSquareInterval) {
  constexpr int kRuns = 150, kSteps = 60;
  constexpr double kDt = 1.0;
  const double q[2] = {0.002, 0.2};
  const ModeVector tau = modes(20.0, 8.0);
  const ModeMatrix Pi = mode_transition_matrix(tau, kDt);
  const NearlyConstantVelocityModel m0(q[0]), m1(q[1]);
  const test::Sigmas sig{1.0, 2.0 * std::numbers::pi / 180.0, 0.1};
  const std::vector<SensorState> radars = {test::fixed_sensor(70, 0, 55), test::fixed_sensor(-35, 60, 40),
                                           test::fixed_sensor(-35, -60, 65)};
  StateMatrix P0 = StateMatrix::Zero();
  P0.diagonal() << 9, 9, 9, 0.5, 0.5, 0.5;
  double nees_sum = 0.0, manoeuvre_share = 0.0;
  for (int run = 0; run < kRuns; ++run) {
    test::Gaussian g(5000 + static_cast<std::uint64_t>(run));
    std::vector<std::unique_ptr<StateFilter>> models = two_ekfs(q[0], q[1]);
    ImmFilter imm(std::move(models), tau, stationary_mode_probabilities(tau));
    StateVector truth;
    truth << 0.0, 0.0, 20.0, 1.5, 0.5, 0.0;
    ASSERT_TRUE(imm.initialize(test::sample(truth, P0, g), P0, 0.0));
    int mode = g.uniform() < stationary_mode_probabilities(tau)(0) ? 0 : 1;
    for (int k = 1; k <= kSteps; ++k) {
      mode = g.uniform() < Pi(mode, 0) ? 0 : 1;
      manoeuvre_share += mode;
      truth = test::propagate_truth(mode == 0 ? static_cast<const MotionModel&>(m0) : m1, truth, kDt, g);
      for (std::size_t s = 0; s < radars.size(); ++s)
        ASSERT_EQ(imm.update(test::measure(truth, radars[s], static_cast<int>(s), k * kDt, kRangeBit | kBearingBits, sig, g)),
                  UpdateStatus::kApplied);
    }
    nees_sum += test::nees(truth, imm.state(), imm.covariance());
  }
  const double anees = nees_sum / kRuns;
  const double lo = chi_square_quantile(0.005, 6.0 * kRuns) / kRuns, hi = chi_square_quantile(0.995, 6.0 * kRuns) / kRuns;
  std::printf("[ IMM NEES ] mean %.3f in [%.3f, %.3f] (%d runs, manoeuvre share of the truth %.2f)\n", anees, lo, hi, kRuns,
              manoeuvre_share / (kRuns * kSteps));
  EXPECT_GT(anees, lo);
  EXPECT_LT(anees, hi);
}

TEST(Imm, BadArgumentsAreRefused) {
  EXPECT_THROW(ImmFilter(two_ekfs(0.01, 0.1), modes(20.0, -1.0), modes(0.5, 0.5)), std::invalid_argument);
  EXPECT_THROW(ImmFilter(two_ekfs(0.01, 0.1), modes(20.0, 8.0), modes(0.7, 0.7)), std::invalid_argument);
  EXPECT_THROW(ImmFilter(two_ekfs(0.01, 0.1), ModeVector::Constant(1, 1.0), modes(0.5, 0.5)), std::invalid_argument);
  TrackerConfig c;
  c.imm = true;
  c.imm_manoeuvre_sojourn_s = 0.0;
  EXPECT_NE(c.check().find("imm_manoeuvre_sojourn_s"), std::string::npos);
}


// The fixed-turn-rate IMM's chain: straight tau 8 s, two turns tau 4 s each, a mode left towards the
// other two equally. Reference: the Kolmogorov forward equation dPi/dt = Pi Lambda integrated by RK4
// from Pi(0) = I (1000 steps, error ~ (|Lambda| h)^4 ~ 1e-15).
TEST(ImmTransition, StraightAndTwoTurnModesMatchTheKolmogorovEquation) {
  ModeVector tau(3);
  tau << 8.0, 4.0, 4.0;
  Eigen::Matrix3d L;
  L << -1.0 / 8, 1.0 / 16, 1.0 / 16, 1.0 / 8, -1.0 / 4, 1.0 / 8, 1.0 / 8, 1.0 / 8, -1.0 / 4;
  for (double dt : {0.0, 1.0, 4.0, 30.0}) {
    Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
    const int n = 1000;
    const double h = dt / n;
    for (int i = 0; i < n; ++i) {
      const Eigen::Matrix3d k1 = P * L, k2 = (P + 0.5 * h * k1) * L, k3 = (P + 0.5 * h * k2) * L, k4 = (P + h * k3) * L;
      P += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    const ModeMatrix Pi = mode_transition_matrix(tau, dt);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(Pi.row(i).sum(), 1.0, 1e-14) << dt;
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(Pi(i, j), P(i, j), 1e-13) << i << j << " dt " << dt;
    }
    // The turns are symmetric: straight -> left = straight -> right.
    EXPECT_NEAR(Pi(0, 1), Pi(0, 2), 1e-15);
  }
  const ModeVector st = stationary_mode_probabilities(tau);
  EXPECT_NEAR(st(0), 0.5, 1e-15);
  EXPECT_NEAR(st(1), 0.25, 1e-15);
}

// A target that flies the simulated target's dead-end U-turns: straight 15 s, a 180 deg turn left at
// 8 deg/s (22.5 s), straight 15 s, 180 deg right, straight 15 s, seen by three radars (range, bearing)
// every second. The NCV IMM (the scenario's parameters: q 0.002 / 0.1, tau 8 / 4 s) lags through
// each long turn; the fixed-turn-rate IMM (turns at +-8 deg/s, q 0.01) follows it. Property: over 12
// seeds the horizontal-velocity RMSE (t >= 10 s) of the CT IMM is below 0.85 of the NCV IMM's
// (measured 0.382 / 0.502 = 0.76, printed; without the turn modes the ratio is 1, so the test fails).
double uturn_velocity_rmse(bool turn_modes, std::uint64_t seed) {
  TrackerConfig cfg;
  cfg.imm = true;
  cfg.motion_noise = 0.002;
  cfg.vertical_motion_noise = 0.001;
  cfg.imm_manoeuvre_motion_noise = 0.1;
  cfg.imm_straight_sojourn_s = 8.0;
  cfg.imm_manoeuvre_sojourn_s = 4.0;
  if (turn_modes) {
    cfg.imm_turn_rate_rad_per_s = 8.0 * std::numbers::pi / 180.0;
    cfg.imm_turn_motion_noise = 0.01;
  }
  Tracker tr(cfg);
  const double speed = 1.5, rate = 8.0 * std::numbers::pi / 180.0, t_u = std::numbers::pi / rate;
  // Phases: (duration, signed turn rate).
  const std::pair<double, double> phases[] = {{15, 0}, {t_u, rate}, {15, 0}, {t_u, -rate}, {15, 0}};
  test::Gaussian g(seed);
  const test::Sigmas sig{2.0, 0.03, 0.1};
  const std::vector<SensorState> radars = {test::fixed_sensor(70, 0, 55), test::fixed_sensor(-35, 60, 40),
                                           test::fixed_sensor(-35, -60, 65)};
  const CoordinatedTurnModel left(rate, 0.0, 0.0), right(-rate, 0.0, 0.0);
  const NearlyConstantVelocityModel straight(0.0);
  StateVector x;
  x << -20.0, -10.0, 20.0, speed, 0.0, 0.0;
  StateMatrix P0 = StateMatrix::Zero();
  P0.diagonal() << 4, 4, 4, 0.25, 0.25, 0.01;
  tr.start_from_cue(x, P0, 0.0);
  double t = 0.0, se = 0.0;
  int n = 0;
  for (const auto& [duration, w] : phases) {
    const MotionModel& m = w > 0 ? static_cast<const MotionModel&>(left) : w < 0 ? static_cast<const MotionModel&>(right) : straight;
    const int steps = static_cast<int>(std::lround(duration));
    const double dt = duration / steps;  // the truth is propagated exactly (noise-free model: F only)
    for (int k = 0; k < steps; ++k) {
      x = m.predict(x, dt);
      t += dt;
      for (std::size_t s = 0; s < radars.size(); ++s)
        tr.add(test::measure(x, radars[s], static_cast<int>(s), t, kRangeBit | kBearingBits, sig, g));
      tr.step(t);
      if (t >= 10.0) {
        se += (tr.estimate().x.segment<2>(3) - x.segment<2>(3)).squaredNorm();
        ++n;
      }
    }
  }
  return std::sqrt(se / n);
}

TEST(Imm, TurnModesTrackConstantRateUTurnsWithLowerVelocityErrorThanTheNcvImm) {
  double se_ncv = 0.0, se_ct = 0.0;
  constexpr int kSeeds = 12;
  for (int s = 0; s < kSeeds; ++s) {
    const double a = uturn_velocity_rmse(false, 700 + s), b = uturn_velocity_rmse(true, 700 + s);
    se_ncv += a * a;
    se_ct += b * b;
  }
  const double ncv = std::sqrt(se_ncv / kSeeds), ct = std::sqrt(se_ct / kSeeds);
  std::printf("[ IMM CT ] horizontal velocity RMSE on U-turns: NCV IMM %.3f m/s, CT IMM %.3f m/s (ratio %.2f)\n", ncv, ct,
              ct / ncv);
  EXPECT_LT(ct, 0.85 * ncv);
}

// NEES of the fixed-turn-rate IMM with the default scenario's parameters (NCV straight q 0.002, turns
// at +-8 deg/s q 0.01, vertical q 0.001 in all three, sojourn 8 / 4 / 4 s) on a target that does what
// the IMM assumes: a jump-Markov system sampled exactly (the mode chain with Pi(dt), then the mode's
// own transition and process noise), ranges only (2 cm) from six radars above the target, as in the
// modes study. It separates the filter's machinery (mixing, CT transition and Q, second-order EKF
// terms, moment matching) from the simulated target's mismatch with the model: the modes study reads
// a mean NEES of 3.8 where this reads 5.97 (1000 runs). Bound: the two-sided 99 % interval of
// chi-square(6 runs) / runs (one sample per run, at the last step; the mixture is not Gaussian, hence
// 99 %, as the NCV test above). Without the spread-of-means term in the combined covariance the mean
// is 6.80 and the test fails. With centimetre ranges the estimate rests mostly on the measurements, so
// it does not resolve modest errors of Q or of the chain (twice the CT velocity q: 5.89; the chain at
// half its rate: 6.13); the formula tests above (MotionModels.CoordinatedTurn*, ImmTransition.*) do.
TEST(Imm, TurnModeImmIsConsistentOnATargetThatSwitchesAsItAssumes) {
  constexpr int kRuns = 1000, kSteps = 60;
  constexpr double kDt = 1.0;
  const double w = 8.0 * std::numbers::pi / 180.0;
  ModeVector tau(3);
  tau << 8.0, 4.0, 4.0;
  const ModeMatrix Pi = mode_transition_matrix(tau, kDt);
  const NearlyConstantVelocityModel straight(0.002, 0.001);
  const CoordinatedTurnModel left(w, 0.01, 0.001), right(-w, 0.01, 0.001);
  const MotionModel* truth_model[3] = {&straight, &left, &right};
  const test::Sigmas sig{0.02, 0.01, 0.1};
  const std::vector<SensorState> radars = {test::fixed_sensor(40, 0, 45),   test::fixed_sensor(-20, 35, 50),
                                           test::fixed_sensor(-20, -35, 40), test::fixed_sensor(0, 45, 60),
                                           test::fixed_sensor(30, -30, 35),  test::fixed_sensor(-45, 5, 55)};
  StateMatrix P0 = StateMatrix::Zero();
  P0.diagonal() << 1, 1, 1, 0.25, 0.25, 0.01;
  double nees_sum = 0.0;
  int turning = 0;
  for (int run = 0; run < kRuns; ++run) {
    test::Gaussian g(9000 + static_cast<std::uint64_t>(run));
    std::vector<std::unique_ptr<StateFilter>> models;
    models.push_back(make_filter(FilterKind::kEkf, std::make_unique<NearlyConstantVelocityModel>(straight)));
    models.push_back(make_filter(FilterKind::kEkf, std::make_unique<CoordinatedTurnModel>(left)));
    models.push_back(make_filter(FilterKind::kEkf, std::make_unique<CoordinatedTurnModel>(right)));
    ImmFilter imm(std::move(models), tau, stationary_mode_probabilities(tau));
    StateVector truth;
    truth << 0.0, 0.0, 10.0, 1.5, 0.0, 0.0;
    ASSERT_TRUE(imm.initialize(test::sample(truth, P0, g), P0, 0.0));
    const ModeVector st = stationary_mode_probabilities(tau);
    auto draw = [&](auto row) {
      const double u = g.uniform();
      return u < row(0) ? 0 : u < row(0) + row(1) ? 1 : 2;
    };
    int mode = draw(st);
    for (int k = 1; k <= kSteps; ++k) {
      mode = draw(Pi.row(mode));
      turning += mode != 0;
      truth = test::propagate_truth(*truth_model[mode], truth, kDt, g);
      for (std::size_t s = 0; s < radars.size(); ++s)
        ASSERT_EQ(imm.update(test::measure(truth, radars[s], static_cast<int>(s), k * kDt, kRangeBit, sig, g)),
                  UpdateStatus::kApplied);
    }
    nees_sum += test::nees(truth, imm.state(), imm.covariance());
  }
  const double anees = nees_sum / kRuns;
  const double lo = chi_square_quantile(0.005, 6.0 * kRuns) / kRuns, hi = chi_square_quantile(0.995, 6.0 * kRuns) / kRuns;
  std::printf("[ IMM CT NEES ] mean %.3f in [%.3f, %.3f] (%d runs, turning share of the truth %.2f)\n", anees, lo, hi,
              kRuns, static_cast<double>(turning) / (kRuns * kSteps));
  EXPECT_GT(anees, lo);
  EXPECT_LT(anees, hi);
}

TEST(Imm, TurnModeConfigIsChecked) {
  TrackerConfig c;
  c.imm = true;
  c.imm_turn_rate_rad_per_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(c.check().find("imm_turn_rate_rad_per_s"), std::string::npos);
  c.imm_turn_rate_rad_per_s = -0.1;
  EXPECT_NE(c.check().find("imm_turn_rate_rad_per_s"), std::string::npos);
  c.imm_turn_rate_rad_per_s = 0.14;
  c.imm_turn_motion_noise = -1.0;
  EXPECT_NE(c.check().find("imm_turn_motion_noise"), std::string::npos);
  c.imm_turn_motion_noise = 0.01;
  EXPECT_EQ(c.check(), "");
  const Tracker tr(c);
  EXPECT_EQ(tr.filter().mode_count(), 3);
  EXPECT_STREQ(tr.filter().model(1).motion_model().name(), "coordinated_turn");
}

}  // namespace
}  // namespace drn::tracking
