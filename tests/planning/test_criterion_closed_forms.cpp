// The criteria and the position marginal by Cholesky / closed forms against the eigen-decomposition
// path they replaced (written out here as the reference: all eigenvalues from Eigen's iterative
// solver, each floored; J_vv^+ from its eigenvectors), on random SPD matrices of known spectrum with
// condition numbers from 1 to 1e12 and smallest eigenvalues on both sides of the floor.
//
// Tolerances: both paths are backward stable, so each eigenvalue they see is off by at most
// ~k eps lambda_max (k a small multiple of n). Then
//   log det:        |delta| <= sum_i k eps lambda_max / lambda_i        <= k n eps cond
//   trace(M^-1):    |delta| <= sum_i k eps lambda_max / lambda_i^2      <= k n eps cond trace(M^-1)
//   lambda_min:     |delta| <= k eps lambda_max
// with k = 16 n (a factor of a few over the usual Householder / QR constants). Where the floor binds
// for the reference (lambda_i near 1e-12) the floored value is the comparison, with the same bound.
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "drn/planning/fisher_information.hpp"

namespace {

using namespace drn::planning;
constexpr double kEps = std::numeric_limits<double>::epsilon();

template <int N>
double reference_criterion(const Eigen::Matrix<double, N, N>& m_in, Criterion c, double floor) {
  const Eigen::Matrix<double, N, N> m = 0.5 * (m_in + m_in.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(m, Eigen::EigenvaluesOnly);
  const auto& lambda = eig.eigenvalues();
  double s = 0.0;
  switch (c) {
    case Criterion::kD:
      for (int i = 0; i < N; ++i) s += std::log(std::max(lambda[i], floor));
      return s;
    case Criterion::kA:
      for (int i = 0; i < N; ++i) s += 1.0 / std::max(lambda[i], floor);
      return -s;
    case Criterion::kE:
      return std::max(lambda[0], 0.0);
  }
  return 0.0;
}

template <int N>
Eigen::Matrix<double, N, N> random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix<double, N, N> a;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) a(i, j) = g(rng);
  return Eigen::HouseholderQR<Eigen::Matrix<double, N, N>>(a).householderQ();
}

// Eigenvalues log-uniform in [lambda_max / cond, lambda_max]; the extremes are always present so
// that the condition number is the one drawn.
template <int N>
Eigen::Matrix<double, N, 1> random_spectrum(std::mt19937_64& rng, double lambda_max, double cond) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::Matrix<double, N, 1> lambda;
  lambda[0] = lambda_max / cond;
  lambda[N - 1] = lambda_max;
  for (int i = 1; i < N - 1; ++i) lambda[i] = lambda_max * std::pow(cond, -u(rng));
  return lambda;
}

template <int N>
void check_criteria_against_eigen(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double floor = kDefaultEigenvalueFloor;
  const double k = 16.0 * N;
  int above_floor = 0, at_floor = 0, ill_conditioned = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const double lambda_max = std::pow(10.0, -4.0 + 10.0 * u(rng));  // 1e-4 .. 1e6 (1/m^2 and so on)
    const double cond = std::pow(10.0, 12.0 * u(rng));                // 1 .. 1e12
    const Eigen::Matrix<double, N, 1> lambda = random_spectrum<N>(rng, lambda_max, cond);
    const Eigen::Matrix<double, N, N> Q = random_rotation<N>(rng);
    const Eigen::Matrix<double, N, N> M = Q * lambda.asDiagonal() * Q.transpose();
    // Condition number the bounds see: the floor caps it for the reference.
    const double lambda_min_seen = std::max(lambda.minCoeff(), floor);
    const double cond_seen = lambda_max / lambda_min_seen;
    (lambda.minCoeff() > 10.0 * floor ? above_floor : at_floor)++;
    if (cond > 1e8) ++ill_conditioned;

    const double d_ref = reference_criterion<N>(M, Criterion::kD, floor);
    const double d_new = criterion_value(M, Criterion::kD, floor);
    EXPECT_NEAR(d_new, d_ref, k * N * kEps * cond_seen + 1e-13 * std::abs(d_ref))
        << "trial " << trial << " lambda_max " << lambda_max << " cond " << cond;

    const double a_ref = reference_criterion<N>(M, Criterion::kA, floor);
    const double a_new = criterion_value(M, Criterion::kA, floor);
    EXPECT_NEAR(a_new, a_ref, k * N * kEps * cond_seen * std::abs(a_ref))
        << "trial " << trial << " lambda_max " << lambda_max << " cond " << cond;

    const double e_ref = reference_criterion<N>(M, Criterion::kE, floor);
    const double e_new = criterion_value(M, Criterion::kE, floor);
    EXPECT_NEAR(e_new, e_ref, k * kEps * lambda_max) << "trial " << trial << " cond " << cond;
  }
  // The draw covers both the closed-form paths and the fallback (floor binding), and ill-conditioned
  // matrices; otherwise the comparison would say little.
  EXPECT_GT(above_floor, 1000);
  EXPECT_GT(at_floor, 50);
  EXPECT_GT(ill_conditioned, 500);
}

TEST(CriterionClosedForms, Criteria3x3MatchEigenDecomposition) { check_criteria_against_eigen<3>(20261218); }
TEST(CriterionClosedForms, Criteria6x6MatchEigenDecomposition) { check_criteria_against_eigen<6>(20261219); }

// Exactly singular and semi-definite matrices, and a negative eigenvalue from round-off: the floor
// decides, identically to the reference (the closed forms must not take these).
TEST(CriterionClosedForms, SingularAndIndefiniteFallBackToTheFloor) {
  const double floor = kDefaultEigenvalueFloor;
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix3d Q = random_rotation<3>(rng);
    const Eigen::Vector3d lambda(trial % 3 == 0 ? 0.0 : -1e-15, trial % 2 == 0 ? 0.0 : 2.0, 5.0);
    const Eigen::Matrix3d M = Q * lambda.asDiagonal() * Q.transpose();
    for (Criterion c : {Criterion::kD, Criterion::kA, Criterion::kE}) {
      const double ref = reference_criterion<3>(M, c, floor);
      // The floored value (log 1e-12 = -27.6, 1 / 1e-12) moves by the eigenvalues' round-off only
      // through the unfloored eigenvalues: relative 1e-12.
      EXPECT_NEAR(criterion_value(M, c, floor), ref, 1e-12 * std::max(1.0, std::abs(ref)) + 64.0 * kEps * 5.0)
          << "trial " << trial << " criterion " << to_string(c);
    }
  }
}

// The position marginal J_pp - J_pv J_vv^+ J_vp by Cholesky against the eigen pseudo-inverse, on
// random information matrices J = Q diag(lambda) Q^T (6x6). Error bound: J_vv^-1 is off by
// ~k eps cond(J_vv) / lambda_min(J_vv) in norm, so the product by ~that times |J_pv|^2; plus the
// round-off of the subtraction, k eps |J_pp|.
TEST(CriterionClosedForms, PositionMarginalMatchesEigenPseudoInverse) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double k = 16.0 * 3;
  for (int trial = 0; trial < 3000; ++trial) {
    const double lambda_max = std::pow(10.0, -2.0 + 8.0 * u(rng));
    const double cond = std::pow(10.0, 11.0 * u(rng));
    const StateMatrix Q = random_rotation<6>(rng);
    const Eigen::Matrix<double, 6, 1> lambda = random_spectrum<6>(rng, lambda_max, cond);
    const StateMatrix J = Q * lambda.asDiagonal() * Q.transpose();

    const Eigen::Matrix3d Jpp = J.topLeftCorner<3, 3>();
    const Eigen::Matrix3d Jpv = J.topRightCorner<3, 3>();
    const Eigen::Matrix3d Jvv = 0.5 * (J.bottomRightCorner<3, 3>() + J.bottomRightCorner<3, 3>().transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(Jvv);
    const Eigen::Vector3d mu = eig.eigenvalues();
    const double cutoff = std::max(mu.cwiseAbs().maxCoeff() * 1e-12, 1e-300);
    Eigen::Vector3d inv = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i)
      if (mu[i] > cutoff) inv[i] = 1.0 / mu[i];
    const Eigen::Matrix3d pinv = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
    Eigen::Matrix3d ref = Jpp - Jpv * pinv * Jpv.transpose();
    ref = 0.5 * (ref + ref.transpose());

    const ReducedInformation got = reduce_information(J, InformationBlock::kPosition);
    ASSERT_EQ(got.rows(), 3);
    const double mu_min = std::max(mu.minCoeff(), cutoff);
    const double cond_vv = mu.maxCoeff() / mu_min;
    const double tol = k * kEps * (Jpp.norm() + cond_vv * Jpv.squaredNorm() / mu_min);
    EXPECT_LE((got - ref).cwiseAbs().maxCoeff(), tol) << "trial " << trial << " cond(J_vv) " << cond_vv;
  }
}

}  // namespace
