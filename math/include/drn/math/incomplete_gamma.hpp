#pragma once
// Regularised incomplete gamma functions, shared by CFAR thresholds (detection) and chi-square
// gates (tracking). Header-only: drn::math carries no code of its own.
#include <cmath>

namespace drn::math {

/// P(a, x) and Q(a, x) = 1 - P for a > 0, x >= 0, each computed directly in the region where it is
/// small so that tails keep their relative precision: the series
/// sum_{n>=0} x^n / (a (a+1) ... (a+n)) for x < a + 1 (converges fast there), otherwise Q from its
/// continued fraction evaluated by the modified Lentz method.
inline void regularized_gamma(double a, double x, double& p, double& q) {
  if (x <= 0.0) {
    p = 0.0;
    q = 1.0;
    return;
  }
  const double log_prefactor = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1.0) {
    double ap = a, del = 1.0 / a, sum = del;
    for (int i = 0; i < 100000; ++i) {
      ap += 1.0;
      del *= x / ap;
      sum += del;
      if (std::abs(del) < std::abs(sum) * 1e-16) break;
    }
    p = sum * std::exp(log_prefactor);
    q = 1.0 - p;
    return;
  }
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-16) break;
  }
  q = std::exp(log_prefactor) * h;
  p = 1.0 - q;
}

}  // namespace drn::math
