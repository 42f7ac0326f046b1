// Chi-square CDF and quantile against published table values and closed forms.
#include <cmath>

#include <gtest/gtest.h>

#include "drn/tracking/chi_square.hpp"

namespace drn::tracking {
namespace {

TEST(ChiSquare, QuantilesMatchTables) {
  // Values from standard chi-square tables, to six decimals.
  EXPECT_NEAR(chi_square_quantile(0.95, 1), 3.841459, 1e-6);
  EXPECT_NEAR(chi_square_quantile(0.99, 1), 6.634897, 1e-6);
  EXPECT_NEAR(chi_square_quantile(0.95, 3), 7.814728, 1e-6);
  EXPECT_NEAR(chi_square_quantile(0.99, 4), 13.276704, 1e-6);
  EXPECT_NEAR(chi_square_quantile(0.975, 6), 14.449375, 1e-6);
  EXPECT_NEAR(chi_square_quantile(0.025, 6), 1.237344, 1e-6);
  EXPECT_NEAR(chi_square_quantile(0.999, 6), 22.457744, 1e-6);
}

TEST(ChiSquare, TwoDofIsExponential) {
  for (double p : {0.01, 0.5, 0.95, 0.999}) EXPECT_NEAR(chi_square_quantile(p, 2), -2.0 * std::log(1.0 - p), 1e-10);
}

TEST(ChiSquare, EvenDofCdfMatchesPoissonSum) {
  // For dof = 2m: P(X > x) = exp(-x/2) sum_{j<m} (x/2)^j / j!, summed in logs for m = 300.
  for (int m : {3, 300}) {
    for (double x : {0.5 * m, 2.0 * m, 2.2 * m}) {
      double log_term = -0.5 * x, tail = 0.0;
      for (int j = 0; j < m; ++j) {
        tail += std::exp(log_term);
        log_term += std::log(0.5 * x) - std::log(j + 1.0);
      }
      EXPECT_NEAR(chi_square_cdf(x, 2.0 * m), 1.0 - tail, 1e-12) << "dof " << 2 * m << " x " << x;
    }
  }
}

TEST(ChiSquare, QuantileInvertsCdf) {
  for (double dof : {1.0, 2.0, 4.0, 6.0, 600.0, 6000.0})
    for (double p : {0.001, 0.025, 0.5, 0.975, 0.999})
      EXPECT_NEAR(chi_square_cdf(chi_square_quantile(p, dof), dof), p, 1e-10) << dof << " " << p;
}

TEST(ChiSquare, InvalidArgumentsGiveNaN) {
  EXPECT_TRUE(std::isnan(chi_square_quantile(0.0, 3)));
  EXPECT_TRUE(std::isnan(chi_square_quantile(0.5, 0)));
  EXPECT_TRUE(std::isnan(chi_square_cdf(-1.0, 3)));
}

}  // namespace
}  // namespace drn::tracking
