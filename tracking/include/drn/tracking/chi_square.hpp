#pragma once
// Chi-square distribution, for gates and consistency tests. Plain double-precision implementations of
// the regularised incomplete gamma function (series / continued fraction) and a safeguarded Newton
// solve for the quantile; accurate to ~1e-10 relative for dof up to ~1e5.

namespace drn::tracking {

/// P(X <= x) for X ~ chi-square(dof); dof > 0, x >= 0. Returns NaN for invalid arguments.
double chi_square_cdf(double x, double dof);

/// The x with chi_square_cdf(x, dof) = probability; 0 < probability < 1, dof > 0. NaN if invalid.
double chi_square_quantile(double probability, double dof);

}  // namespace drn::tracking
