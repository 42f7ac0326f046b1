#include "drn/tracking/chi_square.hpp"

#include <cmath>
#include <limits>

#include "drn/math/incomplete_gamma.hpp"

namespace drn::tracking {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Regularised lower incomplete gamma P(a, x), a > 0, x >= 0 (drn/math/incomplete_gamma.hpp).
double regularized_lower_gamma(double a, double x) {
  double p = 0.0, q = 1.0;
  math::regularized_gamma(a, x, p, q);
  return p;
}
}  // namespace

double chi_square_cdf(double x, double dof) {
  if (!(dof > 0.0) || !(x >= 0.0) || !std::isfinite(dof)) return kNaN;
  if (std::isinf(x)) return 1.0;
  return regularized_lower_gamma(0.5 * dof, 0.5 * x);
}

double chi_square_quantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0) || !(dof > 0.0) || !std::isfinite(dof)) return kNaN;
  // Bracket [lo, hi] with cdf(lo) < p < cdf(hi), start from the Wilson-Hilferty approximation, then
  // Newton steps that fall back to bisection whenever they leave the bracket.
  double lo = 0.0, hi = std::max(1.0, dof);
  while (chi_square_cdf(hi, dof) < p) hi *= 2.0;
  // Wilson-Hilferty with the normal quantile from a rational approximation is only a start point.
  const double t = std::sqrt(-2.0 * std::log(p < 0.5 ? p : 1.0 - p));
  double z = t - (2.515517 + 0.802853 * t + 0.010328 * t * t) / (1.0 + 1.432788 * t + 0.189269 * t * t +
                                                                      0.001308 * t * t * t);
  if (p < 0.5) z = -z;
  const double c = 2.0 / (9.0 * dof);
  double x = dof * std::pow(std::max(1.0 - c + z * std::sqrt(c), 1e-3), 3.0);
  if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
  const double a = 0.5 * dof;
  for (int it = 0; it < 200; ++it) {
    const double f = chi_square_cdf(x, dof) - p;
    if (f < 0.0) lo = x; else hi = x;
    const double log_pdf = (a - 1.0) * std::log(0.5 * x) - 0.5 * x - std::lgamma(a) - std::log(2.0);
    const double pdf = std::exp(log_pdf);
    double next = (pdf > 0.0 && std::isfinite(pdf)) ? x - f / pdf : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - x) <= 1e-14 * std::max(1.0, x)) return next;
    x = next;
  }
  return x;
}

}  // namespace drn::tracking
