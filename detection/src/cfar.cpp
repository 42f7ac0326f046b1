// 2-D CFAR (see cfar.hpp for the window, the noise model and the complexity).
#include "drn/detection/cfar.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <sstream>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "drn/data/errors.hpp"
#include "drn/math/incomplete_gamma.hpp"

namespace drn {

CfarKind parse_cfar_kind(const std::string& text) {
  if (text == "ca") return CfarKind::kCellAveraging;
  if (text == "go") return CfarKind::kGreatestOf;
  if (text == "so") return CfarKind::kSmallestOf;
  if (text == "os") return CfarKind::kOrderStatistic;
  throw ConfigError("CFAR kind '" + text + "' is not known; expected one of ca, go, so, os");
}

std::string to_string(CfarKind kind) {
  switch (kind) {
    case CfarKind::kCellAveraging: return "ca";
    case CfarKind::kGreatestOf: return "go";
    case CfarKind::kSmallestOf: return "so";
    case CfarKind::kOrderStatistic: return "os";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// Special functions (double precision).
namespace {

// Regularised incomplete gamma functions P(a, x) and Q(a, x) = 1 - P (drn/math/incomplete_gamma.hpp).
void incomplete_gamma(double a, double x, double& p, double& q) { math::regularized_gamma(a, x, p, q); }

double gamma_q(double a, double x) {
  double p, q;
  incomplete_gamma(a, x, p, q);
  return q;
}

// Survival function of Gamma(K, 1): P(X > x). Integer K: exact finite sum.
double gamma_survival(int k, double x) {
  if (x <= 0.0) return 1.0;
  if (k == 1) return std::exp(-x);
  if (k <= 32 && x < 600.0) {
    double term = std::exp(-x), sum = term;
    for (int j = 1; j < k; ++j) {
      term *= x / j;
      sum += term;
    }
    return sum;
  }
  return gamma_q(k, x);
}

// Composite Simpson's rule on [lo, mid] and [mid, hi], `intervals` (even) sub-intervals each:
// abscissae and weights. The integrands are Q_K(alpha K w) f(w): the survival factor falls off on a
// scale 1/alpha, which can be far finer than the density's width (small Pfa, small halves), so the
// first segment [lo, lo + ~100/alpha] gets its own fine grid.
void simpson_grid(double lo, double mid, double hi, int intervals, std::vector<double>& x, std::vector<double>& w) {
  x.clear();
  w.clear();
  auto segment = [&](double a, double b) {
    const double h = (b - a) / intervals;
    for (int i = 0; i <= intervals; ++i) {
      const double wi = h / 3.0 * ((i == 0 || i == intervals) ? 1.0 : (i % 2 ? 4.0 : 2.0));
      if (i == 0 && !x.empty()) {
        w.back() += wi;  // node shared with the previous segment
        continue;
      }
      x.push_back(a + h * i);
      w.push_back(wi);
    }
  };
  if (mid > lo && mid < hi) {
    segment(lo, mid);
    segment(mid, hi);
  } else {
    segment(lo, hi);
  }
}

double refine_mid(double lo, double hi, double alpha_guess) {
  return std::min(lo + 100.0 / alpha_guess, lo + 0.5 * (hi - lo));
}

// Pfa(alpha) is decreasing; find alpha with Pfa(alpha) = target by geometric bisection.
double solve_alpha(const std::function<double(double)>& pfa_of, double target) {
  double lo = 1e-9, hi = 1.0;
  while (pfa_of(hi) > target) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e12) throw ConfigError("CFAR: no threshold factor reaches Pfa " + std::to_string(target));
  }
  for (int i = 0; i < 60; ++i) {
    const double mid = std::sqrt(lo * hi);
    if (pfa_of(mid) > target) lo = mid; else hi = mid;
    if (hi / lo < 1.0 + 1e-10) break;
  }
  return std::sqrt(lo * hi);
}

// Density (on a Simpson grid in w, normalised to mean 1) of max/min of two independent half means
// U ~ Gamma(m1, 1/m1), V ~ Gamma(m2, 1/m2). Returns weights c_i = simpson_w_i * f_W(w_i).
struct GoSoGrid {
  std::vector<double> w, c;
};
GoSoGrid go_so_grid(int n_near, int n_far, int channels, bool greatest_of, double alpha_guess) {
  const double m1 = static_cast<double>(n_near) * channels, m2 = static_cast<double>(n_far) * channels;
  const double sigma = 1.0 / std::sqrt(std::min(m1, m2));
  const double lo = std::max(0.0, 1.0 - 15.0 * sigma);
  const double hi = 1.0 + 15.0 * sigma + 20.0 * sigma * sigma;
  GoSoGrid g;
  std::vector<double> sw;
  simpson_grid(lo, refine_mid(lo, hi, alpha_guess), hi, 2000, g.w, sw);
  g.c.resize(g.w.size());
  auto log_pdf = [](double m, double w) {
    return m * std::log(m) + (m - 1.0) * std::log(w) - m * w - std::lgamma(m);
  };
  for (std::size_t i = 0; i < g.w.size(); ++i) {
    const double w = g.w[i];
    double fu = 0, fv = 0;
    if (w > 0) {
      fu = std::exp(log_pdf(m1, w));
      fv = std::exp(log_pdf(m2, w));
    } else {
      fu = (m1 == 1.0) ? 1.0 : 0.0;
      fv = (m2 == 1.0) ? 1.0 : 0.0;
    }
    double pu, qu, pv, qv;
    incomplete_gamma(m1, m1 * w, pu, qu);
    incomplete_gamma(m2, m2 * w, pv, qv);
    const double f = greatest_of ? fu * pv + pu * fv : fu * qv + qu * fv;
    g.c[i] = sw[i] * f;
  }
  return g;
}

// Order statistic X_(k) of N cells Gamma(K, 1/K) (mean 1): Simpson grid of its density.
struct OsGrid {
  std::vector<double> y, c;
};
double gamma_quantile(int k, double p) {
  // Inverse of P(K, K y) in y (mean-1 scaling), by bisection.
  double lo = 0.0, hi = 1.0;
  auto cdf = [&](double y) { double pp, qq; incomplete_gamma(k, k * y, pp, qq); return pp; };
  while (cdf(hi) < p) hi *= 2.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (cdf(mid) < p) lo = mid; else hi = mid;
    if (hi - lo < 1e-14 * hi) break;
  }
  return 0.5 * (lo + hi);
}
OsGrid os_grid(int n, int k, int channels, double alpha_guess) {
  const double p = static_cast<double>(k) / (n + 1.0);
  const double sdp = std::sqrt(p * (1.0 - p) / (n + 2.0));
  const double p_lo = p - 15.0 * sdp, p_hi = p + 15.0 * sdp;
  const double y_lo = p_lo <= 0.0 ? 0.0 : gamma_quantile(channels, p_lo);
  const double y_hi = gamma_quantile(channels, p_hi >= 1.0 - 1e-15 ? 1.0 - 1e-15 : p_hi);
  OsGrid g;
  std::vector<double> sw;
  simpson_grid(y_lo, alpha_guess > 0 ? refine_mid(y_lo, y_hi, alpha_guess) : y_lo, y_hi, 2000, g.y, sw);
  g.c.resize(g.y.size());
  const double K = channels;
  const double log_coef = std::lgamma(n + 1.0) - std::lgamma(static_cast<double>(k)) - std::lgamma(n - k + 1.0);
  for (std::size_t i = 0; i < g.y.size(); ++i) {
    const double y = g.y[i];
    if (y <= 0.0) {
      // density at 0 is non-zero only for K = 1 and k = 1: N * f(0) = N.
      g.c[i] = (channels == 1 && k == 1) ? sw[i] * n : 0.0;
      continue;
    }
    double pp, qq;
    incomplete_gamma(K, K * y, pp, qq);
    if (pp <= 0.0 || qq <= 0.0) {
      g.c[i] = 0.0;
      continue;
    }
    const double log_f = K * std::log(K) + (K - 1.0) * std::log(y) - K * y - std::lgamma(K);
    const double log_d = log_coef + (k - 1.0) * std::log(pp) + (n - k) * std::log(qq) + log_f;
    g.c[i] = sw[i] * std::exp(log_d);
  }
  return g;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Threshold factors.

double cfar_ca_pfa(double alpha, int n_train, int channels) {
  // X ~ Gamma(K), S ~ Gamma(NK): P(X > t S), t = alpha / N: negative-binomial sum.
  const double t = alpha / n_train;
  const double m = static_cast<double>(n_train) * channels;
  double sum = 0.0;
  for (int j = 0; j < channels; ++j) {
    const double log_term = std::lgamma(m + j) - std::lgamma(m) - std::lgamma(j + 1.0) +
                            j * std::log(t) - (m + j) * std::log1p(t);
    sum += std::exp(log_term);
  }
  return sum;
}

double cfar_ca_alpha(double pfa, int n_train, int channels) {
  if (channels == 1) return n_train * (std::pow(pfa, -1.0 / n_train) - 1.0);
  return solve_alpha([&](double a) { return cfar_ca_pfa(a, n_train, channels); }, pfa);
}

double cfar_go_so_pfa(double alpha, int n_near, int n_far, int channels, bool greatest_of) {
  if (n_near == 0 || n_far == 0) return cfar_ca_pfa(alpha, std::max(n_near, n_far), channels);
  const GoSoGrid g = go_so_grid(n_near, n_far, channels, greatest_of, alpha);
  double sum = 0.0;
  for (std::size_t i = 0; i < g.w.size(); ++i) sum += g.c[i] * gamma_survival(channels, alpha * channels * g.w[i]);
  return sum;
}

double cfar_go_so_alpha(double pfa, int n_near, int n_far, int channels, bool greatest_of) {
  if (n_near == 0 || n_far == 0) return cfar_ca_alpha(pfa, std::max(n_near, n_far), channels);
  // Start from CA on the smaller half, then solve twice, each time with the fine grid segment
  // placed for the latest factor.
  double alpha = cfar_ca_alpha(pfa, std::min(n_near, n_far), channels);
  for (int pass = 0; pass < 2; ++pass) {
    const GoSoGrid g = go_so_grid(n_near, n_far, channels, greatest_of, alpha);
    alpha = solve_alpha(
        [&](double a) {
          double sum = 0.0;
          for (std::size_t i = 0; i < g.w.size(); ++i) sum += g.c[i] * gamma_survival(channels, a * channels * g.w[i]);
          return sum;
        },
        pfa);
  }
  return alpha;
}

double cfar_os_pfa_numeric(double alpha, int n_train, int k, int channels) {
  const OsGrid g = os_grid(n_train, k, channels, alpha);
  double sum = 0.0;
  for (std::size_t i = 0; i < g.y.size(); ++i) sum += g.c[i] * gamma_survival(channels, alpha * channels * g.y[i]);
  return sum;
}

double cfar_os_pfa(double alpha, int n_train, int k, int channels) {
  if (channels != 1) return cfar_os_pfa_numeric(alpha, n_train, k, channels);
  double log_p = 0.0;
  for (int i = 0; i < k; ++i) log_p += std::log((n_train - i) / (n_train - i + alpha));
  return std::exp(log_p);
}

double cfar_os_alpha(double pfa, int n_train, int k, int channels) {
  double alpha = solve_alpha([&](double a) { return cfar_os_pfa(a, n_train, k, 1); }, pfa);
  if (channels == 1) return alpha;
  for (int pass = 0; pass < 2; ++pass) {
    const OsGrid g = os_grid(n_train, k, channels, alpha);
    alpha = solve_alpha(
        [&](double a) {
          double sum = 0.0;
          for (std::size_t i = 0; i < g.y.size(); ++i) sum += g.c[i] * gamma_survival(channels, a * channels * g.y[i]);
          return sum;
        },
        pfa);
  }
  return alpha;
}

double cfar_os_mean_factor(int n_train, int k, int channels) {
  if (channels == 1) {
    // E[X_(k)] for Exp(1) cells: sum_{i<k} 1 / (N - i) (Renyi representation).
    double h = 0.0;
    for (int i = 0; i < k; ++i) h += 1.0 / (n_train - i);
    return h;
  }
  const OsGrid g = os_grid(n_train, k, channels, 0.0);
  double sum = 0.0;
  for (std::size_t i = 0; i < g.y.size(); ++i) sum += g.c[i] * g.y[i];
  return sum;
}

// ---------------------------------------------------------------------------------------------
// Detector.

CfarDetector::CfarDetector(const CfarParams& params, std::size_t range_bins, std::size_t doppler_bins)
    : params_(params), range_bins_(range_bins), doppler_bins_(doppler_bins) {
  auto fail = [](const std::string& what) { throw ConfigError("CFAR: " + what); };
  if (range_bins == 0 || doppler_bins == 0) fail("the map is empty (" + std::to_string(range_bins) + " x " + std::to_string(doppler_bins) + " cells)");
  if (!(params.pfa > 0.0 && params.pfa < 1.0)) fail("pfa = " + std::to_string(params.pfa) + " must be in (0, 1)");
  if (params.guard_range < 0 || params.guard_doppler < 0 || params.train_range < 0 || params.train_doppler < 0)
    fail("guard and training cell counts must be >= 0 (got guard " + std::to_string(params.guard_range) + "," +
         std::to_string(params.guard_doppler) + " training " + std::to_string(params.train_range) + "," +
         std::to_string(params.train_doppler) + ")");
  if (params.integrated_channels < 1) fail("integrated_channels = " + std::to_string(params.integrated_channels) + " must be >= 1");
  if (!(params.os_rank_fraction > 0.0 && params.os_rank_fraction <= 1.0))
    fail("os_rank_fraction = " + std::to_string(params.os_rank_fraction) + " must be in (0, 1]");
  const int wd = params.guard_doppler + params.train_doppler;
  if (static_cast<std::size_t>(2 * wd + 1) > doppler_bins)
    fail("Doppler window 2*(guard+training)+1 = " + std::to_string(2 * wd + 1) + " exceeds the " +
         std::to_string(doppler_bins) + " Doppler bins");
  if (range_bins > (std::size_t{1} << 31) || range_bins * doppler_bins > (std::size_t{1} << 31)) fail("map too large");
  if (params.kind == CfarKind::kOrderStatistic && (range_bins > 32767 || doppler_bins > 32767))
    fail("OS-CFAR supports at most 32767 range and Doppler bins (got " + std::to_string(range_bins) + " x " +
         std::to_string(doppler_bins) + ")");

  const int R = static_cast<int>(range_bins);
  const int gr = params.guard_range, wr = params.guard_range + params.train_range;
  const int gd = params.guard_doppler, td = params.train_doppler;
  const int outer_w = 2 * wd + 1, guard_w = 2 * gd + 1;
  rows_.resize(range_bins);
  // Cache the threshold factor per distinct window (interior rows all share one).
  struct Key { int n, nn, nf; double alpha, scale; int k; };
  std::vector<Key> cache;
  for (int r = 0; r < R; ++r) {
    RowWindow& w = rows_[r];
    w.r_lo = std::max(0, r - wr);
    w.r_hi = std::min(R - 1, r + wr);
    w.g_lo = std::max(0, r - gr);
    w.g_hi = std::min(R - 1, r + gr);
    w.n_train = (w.r_hi - w.r_lo + 1) * outer_w - (w.g_hi - w.g_lo + 1) * guard_w;
    w.n_near = (r - w.r_lo) * outer_w - (r - w.g_lo) * guard_w + td;
    w.n_far = (w.r_hi - r) * outer_w - (w.g_hi - r) * guard_w + td;
    if (w.n_train < 1)
      fail("no training cells at range bin " + std::to_string(r) + " (guard " + std::to_string(gr) + "," +
           std::to_string(gd) + ", training " + std::to_string(params.train_range) + "," + std::to_string(td) +
           ", " + std::to_string(range_bins) + " range bins)");
    w.os_k = std::clamp(static_cast<int>(std::ceil(params.os_rank_fraction * w.n_train - 1e-9)), 1, w.n_train);
    const auto hit = std::find_if(cache.begin(), cache.end(), [&](const Key& c) {
      return c.n == w.n_train && c.nn == w.n_near && c.nf == w.n_far && c.k == w.os_k;
    });
    if (hit != cache.end()) {
      w.alpha = hit->alpha;
      w.os_noise_scale = hit->scale;
      continue;
    }
    const int K = params.integrated_channels;
    switch (params.kind) {
      case CfarKind::kCellAveraging: w.alpha = cfar_ca_alpha(params.pfa, w.n_train, K); break;
      case CfarKind::kGreatestOf: w.alpha = cfar_go_so_alpha(params.pfa, w.n_near, w.n_far, K, true); break;
      case CfarKind::kSmallestOf: w.alpha = cfar_go_so_alpha(params.pfa, w.n_near, w.n_far, K, false); break;
      case CfarKind::kOrderStatistic:
        w.alpha = cfar_os_alpha(params.pfa, w.n_train, w.os_k, K);
        w.os_noise_scale = 1.0 / cfar_os_mean_factor(w.n_train, w.os_k, K);
        break;
    }
    cache.push_back({w.n_train, w.n_near, w.n_far, w.alpha, w.os_noise_scale, w.os_k});
  }

  const std::size_t cells = range_bins * doppler_bins;
  if (params.kind == CfarKind::kOrderStatistic) {
    keys_.resize(cells);
    keys_tmp_.resize(cells);
    order_.resize(cells);
    order_tmp_.resize(cells);
    rank_.resize(cells);
    sorted_power_.resize(cells);
    // S ~ sqrt(cells / 2) balances the O(B) histogram slide against the O(S) membership scan
    // (B = cells / S); 32 <= S <= 2048 (16 S must fit a uint16 super-bin count).
    const double ideal = std::log2(std::sqrt(static_cast<double>(cells) / 2.0));
    os_shift_ = std::clamp(static_cast<int>(std::ceil(ideal - 1e-9)), 5, 11);
    const std::size_t S = std::size_t{1} << os_shift_;
    os_bins_ = ((cells + S - 1) / S + 31) / 32 * 32;
    os_supers_ = os_bins_ / 16;
    rank_row_.assign(os_bins_ * S, 0xFFFF);  // padding ranks: row 0xFFFF lies outside every window
    rank_col_.assign(os_bins_ * S, 0);
    if (os_shift_ <= 7) {
      col_outer8_.resize(doppler_bins * os_bins_);
      col_guard8_.resize(doppler_bins * os_bins_);
      kernel8_.resize(os_bins_);
      kernel0_8_.resize(os_bins_);
    } else {
      col_outer16_.resize(doppler_bins * os_bins_);
      col_guard16_.resize(doppler_bins * os_bins_);
      kernel16_.resize(os_bins_);
      kernel0_16_.resize(os_bins_);
    }
    col_outer_super_.resize(doppler_bins * os_supers_);
    col_guard_super_.resize(doppler_bins * os_supers_);
    kernel_super_.resize(os_supers_);
    kernel0_super_.resize(os_supers_);
    member_.resize(S + S / 8);
    member_bits_.resize((S + 63) / 64);
  } else {
    h_outer_.resize(cells);
    h_guard_.resize(cells);
    wing_left_.resize(doppler_bins);
    wing_right_.resize(doppler_bins);
    lo_outer_.resize(doppler_bins);
    lo_guard_.resize(doppler_bins);
    up_outer_.resize(doppler_bins);
    up_guard_.resize(doppler_bins);
    // circular prefix sums: every row's for GO/SO (their own Doppler wings), 4 rows' for CA
    const std::size_t prefix_rows = params.kind == CfarKind::kCellAveraging ? 4 : range_bins;
    row_scratch_.resize(prefix_rows * (doppler_bins + 2 * wd + 1));
  }
}

void CfarDetector::detect(const RangeDopplerPower& map, std::vector<CfarHit>& hits) {
  if (map.range_bins != range_bins_ || map.doppler_bins != doppler_bins_ || map.power.size() != range_bins_ * doppler_bins_) {
    std::ostringstream s;
    s << "CFAR: map of " << map.range_bins << " x " << map.doppler_bins << " cells given to a detector built for "
      << range_bins_ << " x " << doppler_bins_;
    throw InputError(s.str());
  }
  hits.clear();
  if (hits.capacity() < range_bins_ * doppler_bins_) hits.reserve(range_bins_ * doppler_bins_);
  if (params_.kind == CfarKind::kOrderStatistic) detect_os(map, hits); else detect_mean_kinds(map, hits);
}

namespace {
namespace portable {
#include "cfar_mean_kernels.inc"
}  // namespace portable
#if defined(__x86_64__) || defined(__i386__)
#define DRN_CFAR_X86_CLONES 1
#pragma GCC push_options
#pragma GCC target("avx512f")
namespace avx512 {
#include "cfar_mean_kernels.inc"
}  // namespace avx512
#pragma GCC pop_options
#endif

// The row kernels of detect_mean_kinds, for one instruction set.
struct CfarMeanKernels {
  const char* isa;
  void (*prefix4)(const float* const*, double* const*, int, int);
  void (*prefix1)(const float* const*, double* const*, int, int);
  void (*row_windows)(const double*, double*, double*, int, int, int);
  int (*ca_row)(const double*, const double*, const double*, const double*, const double*, const double*, double,
                double, const float*, double*, double*, int);
  int (*go_so_far_only)(const double*, const double*, const double*, const double*, const double*, int, int, double,
                        double, double, const float*, double*, double*, int);
  decltype(go_so_far_only) go_so_near_only, go_so_greatest, go_so_smallest;
  void (*update_spans)(double*, double*, double*, double*, const double*, const double*, const double*,
                       const double*, const double*, const double*, const double*, const double*, int);
  void (*add_row)(double*, const double*, int);
  void (*sub_row)(double*, const double*, int);
};
#define DRN_CFAR_KERNELS(ns, name)                                                                    \
  CfarMeanKernels{name,                        ns::circular_prefix<4>,      ns::circular_prefix<1>,     \
                  ns::row_windows,             ns::ca_row,                  ns::go_so_row<1, false>,    \
                  ns::go_so_row<2, false>,     ns::go_so_row<0, true>,      ns::go_so_row<0, false>,    \
                  ns::update_spans,            ns::add_row,                 ns::sub_row}
const CfarMeanKernels kPortableMeanKernels = DRN_CFAR_KERNELS(portable, "baseline");
#ifdef DRN_CFAR_X86_CLONES
const CfarMeanKernels kAvx512MeanKernels = DRN_CFAR_KERNELS(avx512, "avx512f");
#endif
#undef DRN_CFAR_KERNELS

const CfarMeanKernels& mean_kernels(CfarParams::Kernels choice) {
#ifdef DRN_CFAR_X86_CLONES
  if (choice == CfarParams::Kernels::kFastest && __builtin_cpu_supports("avx512f")) return kAvx512MeanKernels;
#else
  (void)choice;
#endif
  return kPortableMeanKernels;
}

}  // namespace

const char* CfarDetector::kernel_isa() const {
  return params_.kind == CfarKind::kOrderStatistic ? "baseline" : mean_kernels(params_.kernels).isa;
}


void CfarDetector::detect_mean_kinds(const RangeDopplerPower& map, std::vector<CfarHit>& hits) {
  const int R = static_cast<int>(range_bins_), D = static_cast<int>(doppler_bins_);
  const int gd = params_.guard_doppler, wd = params_.guard_doppler + params_.train_doppler;
  const CfarKind kind = params_.kind;
  const CfarMeanKernels& k = mean_kernels(params_.kernels);
  // Prefix sums of each row over the columns -wd .. D-1+wd taken circularly (2 wd + 1 <= D, so
  // three runs cover it; no division per element). GO/SO keep every row's prefix for the row's own
  // Doppler wings; CA needs them only for the horizontal pass (4 rows of scratch).
  const int E = D + 2 * wd + 1;
  const bool keep_prefix = kind != CfarKind::kCellAveraging;
  auto ext_of = [&](int r) { return row_scratch_.data() + static_cast<std::size_t>(keep_prefix ? r : (r & 3)) * E; };
  const float* power = map.power.data();
  auto row_ptr = [&](int r) { return power + static_cast<std::size_t>(r) * D; };
  // Horizontal pass: per row, circular window sums over [d-wd, d+wd] and [d-gd, d+gd].
  int r0 = 0;
  for (; r0 + 4 <= R; r0 += 4) {
    const float* rows[4] = {row_ptr(r0), row_ptr(r0 + 1), row_ptr(r0 + 2), row_ptr(r0 + 3)};
    double* ext[4] = {ext_of(r0), ext_of(r0 + 1), ext_of(r0 + 2), ext_of(r0 + 3)};
    k.prefix4(rows, ext, D, wd);
    for (int j = 0; j < 4; ++j)
      k.row_windows(ext[j], h_outer_.data() + static_cast<std::size_t>(r0 + j) * D,
                  h_guard_.data() + static_cast<std::size_t>(r0 + j) * D, D, wd, gd);
  }
  for (; r0 < R; ++r0) {
    const float* rows[1] = {row_ptr(r0)};
    double* ext[1] = {ext_of(r0)};
    k.prefix1(rows, ext, D, wd);
    k.row_windows(ext[0], h_outer_.data() + static_cast<std::size_t>(r0) * D,
                h_guard_.data() + static_cast<std::size_t>(r0) * D, D, wd, gd);
  }

  auto h_row = [&](const std::vector<double>& h, int row) { return h.data() + static_cast<std::size_t>(row) * D; };
  double* lo_o = lo_outer_.data();
  double* lo_g = lo_guard_.data();
  double* up_o = up_outer_.data();
  double* up_g = up_guard_.data();
  std::fill(lo_outer_.begin(), lo_outer_.end(), 0.0);
  std::fill(lo_guard_.begin(), lo_guard_.end(), 0.0);
  std::fill(up_outer_.begin(), up_outer_.end(), 0.0);
  std::fill(up_guard_.begin(), up_guard_.end(), 0.0);
  // Row 0: near spans empty; far spans [1, r_hi] and [1, g_hi].
  for (int i = 1; i <= rows_[0].r_hi; ++i) k.add_row(up_o, h_row(h_outer_, i), D);
  for (int i = 1; i <= rows_[0].g_hi; ++i) k.add_row(up_g, h_row(h_guard_, i), D);

  // Per row, the thresholds and training sums of all columns are computed first in loops without
  // branches (they vectorise), then one scan keeps the cells above threshold.
  double* thr = wing_left_.data();    // [D] alpha * Z of the row
  double* total = wing_right_.data(); // [D] sum of the row's training cells
  for (int r = 0; r < R; ++r) {
    const RowWindow& w = rows_[r];
    if (r > 0 && w.r_lo == rows_[r - 1].r_lo + 1 && w.g_lo == rows_[r - 1].g_lo + 1 &&
        w.r_hi == rows_[r - 1].r_hi + 1 && w.g_hi == rows_[r - 1].g_hi + 1) {
      // interior row: every span gains one row and loses one; the four updates of each
      // accumulator below in one pass, in the same order (same bits).
      const RowWindow& prev = rows_[r - 1];
      k.update_spans(lo_o, lo_g, up_o, up_g, h_row(h_outer_, r - 1), h_row(h_outer_, prev.r_lo), h_row(h_guard_, r - 1),
                   h_row(h_guard_, prev.g_lo), h_row(h_outer_, r), h_row(h_outer_, w.r_hi), h_row(h_guard_, r),
                   h_row(h_guard_, w.g_hi), D);
    } else if (r > 0) {
      const RowWindow& prev = rows_[r - 1];
      // near spans [r_lo, r-1] and [g_lo, r-1]: row r-1 enters, rows below the new lower edge leave.
      k.add_row(lo_o, h_row(h_outer_, r - 1), D);
      k.add_row(lo_g, h_row(h_guard_, r - 1), D);
      for (int i = prev.r_lo; i < w.r_lo; ++i) k.sub_row(lo_o, h_row(h_outer_, i), D);
      for (int i = prev.g_lo; i < w.g_lo; ++i) k.sub_row(lo_g, h_row(h_guard_, i), D);
      // far spans [r+1, r_hi] and [r+1, g_hi]: row r leaves, rows up to the new upper edge enter.
      k.sub_row(up_o, h_row(h_outer_, r), D);
      k.sub_row(up_g, h_row(h_guard_, r), D);
      for (int i = prev.r_hi + 1; i <= w.r_hi; ++i) k.add_row(up_o, h_row(h_outer_, i), D);
      for (int i = prev.g_hi + 1; i <= w.g_hi; ++i) k.add_row(up_g, h_row(h_guard_, i), D);
    }
    const float* p = row_ptr(r);
    const double inv_n = 1.0 / w.n_train;
    const double alpha = w.alpha;
    int above = 0;
    if (kind == CfarKind::kCellAveraging) {
      // The row's own Doppler wings are the outer minus the guard window of the horizontal pass
      // (the same cells as the near + far wings; the sum is associated differently, ~1e-16 relative).
      above = k.ca_row(lo_o, lo_g, up_o, up_g, h_row(h_outer_, r), h_row(h_guard_, r), alpha, inv_n, p, total, thr, D);
    } else {
      const double* ext = ext_of(r);
      const double inv_near = w.n_near > 0 ? 1.0 / w.n_near : 0.0;
      const double inv_far = w.n_far > 0 ? 1.0 / w.n_far : 0.0;
      const bool greatest = kind == CfarKind::kGreatestOf;
      if (w.n_near == 0)
        above = k.go_so_far_only(lo_o, lo_g, up_o, up_g, ext, wd, gd, alpha, inv_near, inv_far, p, total, thr, D);
      else if (w.n_far == 0)
        above = k.go_so_near_only(lo_o, lo_g, up_o, up_g, ext, wd, gd, alpha, inv_near, inv_far, p, total, thr, D);
      else if (greatest)
        above = k.go_so_greatest(lo_o, lo_g, up_o, up_g, ext, wd, gd, alpha, inv_near, inv_far, p, total, thr, D);
      else
        above = k.go_so_smallest(lo_o, lo_g, up_o, up_g, ext, wd, gd, alpha, inv_near, inv_far, p, total, thr, D);
    }
    for (int d = 0; above > 0 && d < D; ++d) {
      if (static_cast<double>(p[d]) > thr[d]) {
        hits.push_back({static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(d), p[d],
                        static_cast<float>(thr[d]), static_cast<float>(total[d] * inv_n)});
        --above;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// OS-CFAR: exact k-th smallest training cell, at a cost per cell independent of the window.
//
// 1. Rank the map once per frame (LSD radix sort of the float bit patterns, stable: equal powers
//    rank by raster position). Ranks are distinct, and the k-th smallest rank present in a window
//    is the rank of its k-th smallest power, so selecting in the rank domain is exact.
// 2. Ranks are grouped into B bins of S = 2^os_shift_ consecutive ranks (every bin holds exactly S
//    map cells, whatever the power distribution), and bins into super-bins of 16 bins.
// 3. Perreault & Hebert's sliding histograms, applied to the training ring: for each Doppler column
//    c, col_outer[c] is the bin histogram of column c over the outer rows of the current range row,
//    col_guard[c] over its guard rows. Moving to the next range row adds/removes one map row per
//    column (O(1) per column). The kernel histogram of CUT (r, d) is
//        sum_{|c-d| <= wd} col_outer[c] - sum_{|c-d| <= gd} col_guard[c]    (columns mod D)
//    and moving d -> d+1 adds and subtracts four column histograms: O(B) per cell whatever the
//    window. The kernel of column 0 of each row (kernel0) is kept up to date at the cell level
//    while the column histograms change, so no row starts with an O(window width x B) sum.
// 4. The k-th cell is in the first bin where the cumulative count reaches k (super-bins, then
//    bins: <= B/16 + 16 steps); within that bin, the S ranks are tested for window membership
//    (a test on the rank's row and column: SSE2, 8 ranks per step, into a bit mask, or a scalar
//    loop the compiler may vectorise) and the k'-th member is taken.
// Per cell: O(B + S) with B S = R D and S ~ sqrt(R D / 2): no term depends on the window size.
// Counts: a bin count (column or kernel) never exceeds S, a super-bin count never exceeds 16 S
// (<= 2^15), so uint8 bins (S <= 128) / uint16 bins and uint16 super-bins hold them; the kernel
// sums are done modulo 2^8 / 2^16 and are exact because the true result is in range.

namespace {

template <typename T>
inline void slide_histogram(T* __restrict h, const T* __restrict add_a, const T* __restrict sub_a,
                            const T* __restrict sub_b, const T* __restrict add_b, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) h[i] = static_cast<T>(h[i] + add_a[i] - sub_a[i] - sub_b[i] + add_b[i]);
}

// Index of the first of counts[0..n) at which the running sum reaches k (>= 1, and <= the total);
// k is reduced by the sum of the counts before it. No early exit, no data-dependent branch.
template <typename T>
inline std::size_t select_cumulative(const T* counts, std::size_t n, int& k) {
  int acc = 0, idx = 0, below = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int next = acc + static_cast<int>(counts[i]);
    const bool before = next < k;
    idx += before;
    below = before ? next : below;
    acc = next;
  }
  k -= below;
  return static_cast<std::size_t>(idx);
}

}  // namespace

void CfarDetector::rank_map(const RangeDopplerPower& map) {
  const std::size_t cells = range_bins_ * doppler_bins_;
  const float* power = map.power.data();
  // LSD radix sort (3 passes of 11 bits) of the float bit patterns, which order like the values for
  // non-negative floats; stable, so equal values rank by position.
  for (std::size_t i = 0; i < cells; ++i) {
    std::uint32_t bits = std::bit_cast<std::uint32_t>(power[i]);
    keys_[i] = (bits & 0x80000000u) ? 0u : bits;  // -0 and (invalid) negatives rank lowest
    order_[i] = static_cast<std::uint32_t>(i);
  }
  std::uint32_t count[2048];
  for (int pass = 0; pass < 3; ++pass) {
    const int shift = 11 * pass;
    std::memset(count, 0, sizeof(count));
    for (std::size_t i = 0; i < cells; ++i) ++count[(keys_[i] >> shift) & 2047u];
    if (count[(keys_[0] >> shift) & 2047u] == cells) continue;  // all in one bucket: pass is a no-op
    std::uint32_t sum = 0;
    for (auto& c : count) { const std::uint32_t t = c; c = sum; sum += t; }
    for (std::size_t i = 0; i < cells; ++i) {
      const std::uint32_t pos = count[(keys_[i] >> shift) & 2047u]++;
      keys_tmp_[pos] = keys_[i];
      order_tmp_[pos] = order_[i];
    }
    keys_.swap(keys_tmp_);
    order_.swap(order_tmp_);
  }
  for (std::size_t pos = 0; pos < cells; ++pos) {
    rank_[order_[pos]] = static_cast<std::uint32_t>(pos);
    sorted_power_[pos] = power[order_[pos]];
  }
  const std::size_t D = doppler_bins_;
  for (std::size_t r = 0; r < range_bins_; ++r) {
    const std::uint32_t* rk = rank_.data() + r * D;
    for (std::size_t c = 0; c < D; ++c) {
      rank_row_[rk[c]] = static_cast<std::uint16_t>(r);
      rank_col_[rk[c]] = static_cast<std::uint16_t>(c);
    }
  }
}

void CfarDetector::detect_os(const RangeDopplerPower& map, std::vector<CfarHit>& hits) {
  rank_map(map);
  if (os_shift_ <= 7) detect_os_binned<std::uint8_t>(map, hits); else detect_os_binned<std::uint16_t>(map, hits);
}

template <typename Count>
void CfarDetector::detect_os_binned(const RangeDopplerPower& map, std::vector<CfarHit>& hits) {
  const int D = static_cast<int>(doppler_bins_);
  const int shift = os_shift_;
  const int S = 1 << shift;
  const std::size_t B = os_bins_, BS = os_supers_;
  Count *col_o, *col_g, *ker, *ker0;
  if constexpr (sizeof(Count) == 1) {
    col_o = col_outer8_.data(); col_g = col_guard8_.data(); ker = kernel8_.data(); ker0 = kernel0_8_.data();
  } else {
    col_o = col_outer16_.data(); col_g = col_guard16_.data(); ker = kernel16_.data(); ker0 = kernel0_16_.data();
  }
  std::uint16_t* sup_o = col_outer_super_.data();
  std::uint16_t* sup_g = col_guard_super_.data();
  std::uint16_t* ksup = kernel_super_.data();
  std::uint16_t* ksup0 = kernel0_super_.data();
  std::memset(col_o, 0, D * B * sizeof(Count));
  std::memset(col_g, 0, D * B * sizeof(Count));
  std::memset(ker0, 0, B * sizeof(Count));
  std::memset(sup_o, 0, D * BS * sizeof(std::uint16_t));
  std::memset(sup_g, 0, D * BS * sizeof(std::uint16_t));
  std::memset(ksup0, 0, BS * sizeof(std::uint16_t));

  const int gd = params_.guard_doppler, wd = params_.guard_doppler + params_.train_doppler;
  // Add (delta = +1) or remove (-1) map row `row` to/from the outer (guard = false) or guard column
  // histograms; columns inside the window of CUT column 0 pass the change on to kernel0 (a guard
  // cell counts negatively in the kernel).
  auto update_row = [&](int row, int delta, bool guard) {
    Count* hist = guard ? col_g : col_o;
    std::uint16_t* sup = guard ? sup_g : sup_o;
    const int half = guard ? gd : wd;
    const int kdelta = guard ? -delta : delta;
    const std::uint32_t* rk = rank_.data() + static_cast<std::size_t>(row) * D;
    for (int c = 0; c < D; ++c) {
      const std::uint32_t b = rk[c] >> shift;
      hist[c * B + b] = static_cast<Count>(hist[c * B + b] + delta);
      sup[c * BS + (b >> 4)] = static_cast<std::uint16_t>(sup[c * BS + (b >> 4)] + delta);
      if (c <= half || c >= D - half) {
        ker0[b] = static_cast<Count>(ker0[b] + kdelta);
        ksup0[b >> 4] = static_cast<std::uint16_t>(ksup0[b >> 4] + kdelta);
      }
    }
  };

  int o_lo = 0, o_hi = -1, g_lo = 0, g_hi = -1;  // map rows now in the outer / guard histograms
  const float* power = map.power.data();
  std::uint8_t* member = member_.data();
  [[maybe_unused]] std::uint8_t* word_count = member + S;  // [S / 8] members per 8 ranks (scalar path)
  [[maybe_unused]] std::uint64_t* member_bits = member_bits_.data();  // [ceil(S / 64)] (SSE2 path)
  for (std::size_t r = 0; r < range_bins_; ++r) {
    const RowWindow& w = rows_[r];
    for (int i = o_hi + 1; i <= w.r_hi; ++i) update_row(i, +1, false);
    for (int i = o_lo; i < w.r_lo; ++i) update_row(i, -1, false);
    for (int i = g_hi + 1; i <= w.g_hi; ++i) update_row(i, +1, true);
    for (int i = g_lo; i < w.g_lo; ++i) update_row(i, -1, true);
    o_lo = w.r_lo; o_hi = w.r_hi; g_lo = w.g_lo; g_hi = w.g_hi;
    std::memcpy(ker, ker0, B * sizeof(Count));
    std::memcpy(ksup, ksup0, BS * sizeof(std::uint16_t));

    // Membership test constants (uint16 arithmetic: R, D <= 32767 so nothing overflows; rows of the
    // padding ranks are 0xFFFF, outside every window).
    const std::uint16_t row_lo = static_cast<std::uint16_t>(w.r_lo), row_span = static_cast<std::uint16_t>(w.r_hi - w.r_lo);
    const std::uint16_t grow_lo = static_cast<std::uint16_t>(w.g_lo), grow_span = static_cast<std::uint16_t>(w.g_hi - w.g_lo);
    const std::uint16_t dd = static_cast<std::uint16_t>(D), outer_span = static_cast<std::uint16_t>(2 * wd);
    const std::uint16_t guard_ofs = static_cast<std::uint16_t>(wd - gd), guard_span = static_cast<std::uint16_t>(2 * gd);
    const float* p = power + r * D;
    for (int d = 0; d < D; ++d) {
      if (d > 0) {  // slide the kernel from d-1 to d
        const int in_o = d + wd >= D ? d + wd - D : d + wd, out_o = d - 1 - wd < 0 ? d - 1 - wd + D : d - 1 - wd;
        const int in_g = d + gd >= D ? d + gd - D : d + gd, out_g = d - 1 - gd < 0 ? d - 1 - gd + D : d - 1 - gd;
        slide_histogram(ker, col_o + in_o * B, col_o + out_o * B, col_g + in_g * B, col_g + out_g * B, B);
        slide_histogram(ksup, sup_o + in_o * BS, sup_o + out_o * BS, sup_g + in_g * BS, sup_g + out_g * BS, BS);
      }
      // Bin of the k-th smallest rank: the super-bin, then the bin, where the cumulative count
      // first reaches k, then the k-th member within the bin. Counted without early exit (the exit
      // point is data-dependent: a mispredicted branch per level); k becomes the rank within the
      // chosen entry.
      int k = w.os_k;
      const std::size_t sb = select_cumulative(ksup, BS, k);
      const std::size_t b = (sb << 4) + select_cumulative(ker + (sb << 4), 16, k);
      // window membership of the S ranks of bin b (k <= ker[b] of them are members)
      const std::uint16_t* rr = rank_row_.data() + (b << shift);
      const std::uint16_t* cc = rank_col_.data() + (b << shift);
      const std::uint16_t t = static_cast<std::uint16_t>(wd - d < 0 ? wd - d + D : wd - d);  // (wd - d) mod D
#if defined(__SSE2__) && !defined(DRN_CFAR_SCALAR)
      // 8 ranks per step; x <= c for uint16 as subs_epu16(x, c) == 0. Membership bits into words.
      std::size_t j;
      {
        const __m128i zero = _mm_setzero_si128();
        auto le = [zero](__m128i x, __m128i c) { return _mm_cmpeq_epi16(_mm_subs_epu16(x, c), zero); };
        auto splat = [](std::uint16_t v) { return _mm_set1_epi16(static_cast<short>(v)); };
        const __m128i vt = splat(t), vd = splat(dd), vd1 = splat(static_cast<std::uint16_t>(dd - 1));
        const __m128i vos = splat(outer_span), vgo = splat(guard_ofs), vgs = splat(guard_span);
        const __m128i vrl = splat(row_lo), vrs = splat(row_span), vgl = splat(grow_lo), vgr = splat(grow_span);
        auto members8 = [&](int i) {
          const __m128i col = _mm_loadu_si128(reinterpret_cast<const __m128i*>(cc + i));
          const __m128i row = _mm_loadu_si128(reinterpret_cast<const __m128i*>(rr + i));
          __m128i x = _mm_add_epi16(col, vt);
          x = _mm_sub_epi16(x, _mm_andnot_si128(le(x, vd1), vd));  // x >= D: x - D
          const __m128i outer = _mm_and_si128(le(x, vos), le(_mm_sub_epi16(row, vrl), vrs));
          const __m128i guard = _mm_and_si128(le(_mm_sub_epi16(x, vgo), vgs), le(_mm_sub_epi16(row, vgl), vgr));
          return _mm_andnot_si128(guard, outer);
        };
        const int words = (S + 63) / 64;
        for (int i = 0; i < words; ++i) member_bits[i] = 0;
        for (int i = 0; i < S; i += 16) {
          const unsigned m = static_cast<unsigned>(_mm_movemask_epi8(_mm_packs_epi16(members8(i), members8(i + 8))));
          member_bits[i >> 6] |= static_cast<std::uint64_t>(m) << (i & 63);
        }
        int wi = 0;
        for (; wi + 1 < words; ++wi) {
          const int c = std::popcount(member_bits[wi]);
          if (c >= k) break;
          k -= c;
        }
        std::uint64_t word = member_bits[wi];
        while (--k > 0) word &= word - 1;  // drop the k-1 lowest members
        j = 64 * static_cast<std::size_t>(wi) + static_cast<std::size_t>(std::countr_zero(word));
      }
#else
      for (int j = 0; j < S; ++j) {
        std::uint16_t x = static_cast<std::uint16_t>(cc[j] + t);  // (col - d + wd) mod D
        x = x >= dd ? static_cast<std::uint16_t>(x - dd) : x;
        const bool outer_col = x <= outer_span;
        const bool guard_col = static_cast<std::uint16_t>(x - guard_ofs) <= guard_span;
        const bool outer_row = static_cast<std::uint16_t>(rr[j] - row_lo) <= row_span;
        const bool guard_row = static_cast<std::uint16_t>(rr[j] - grow_lo) <= grow_span;
        member[j] = static_cast<std::uint8_t>(outer_row & outer_col & !(guard_row & guard_col));
      }
      // member bytes are 0/1: the byte sum of 8 of them counts members (multiply: <= 8 per byte)
      for (int i = 0; i < S / 8; ++i) {
        std::uint64_t word;
        std::memcpy(&word, member + 8 * i, 8);
        word_count[i] = static_cast<std::uint8_t>((word * 0x0101010101010101ull) >> 56);
      }
      const std::size_t wi = select_cumulative(word_count, static_cast<std::size_t>(S / 8), k);
      const std::size_t j = 8 * wi + select_cumulative(member + 8 * wi, 8, k);
#endif
      const float xk = sorted_power_[(b << shift) + j];
      const double threshold = w.alpha * static_cast<double>(xk);
      if (static_cast<double>(p[d]) > threshold) {
        hits.push_back({static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(d), p[d],
                        static_cast<float>(threshold), static_cast<float>(xk * w.os_noise_scale)});
      }
    }
  }
}

}  // namespace drn
