// CFAR: the fast detector against a plain per-cell reference, the threshold factors against
// independent Pfa formulas, and the measured false-alarm rate against the requested Pfa.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "drn/data/errors.hpp"
#include "drn/detection/cfar.hpp"

namespace drn {
namespace {

// Map of Gamma(K, mu/K) noise (sum of K unit exponentials scaled to mean mu), optionally with a
// range clutter edge and a few strong cells.
RangeDopplerPower noise_map(std::size_t R, std::size_t D, int K, std::mt19937_64& rng, bool features) {
  RangeDopplerPower m;
  m.resize(R, D);
  std::gamma_distribution<float> g(static_cast<float>(K), 1.0f / K);
  for (std::size_t r = 0; r < R; ++r) {
    const float level = (features && r > R / 2) ? 30.0f : 1.0f;  // clutter edge along range
    for (std::size_t d = 0; d < D; ++d) m.at(r, d) = level * g(rng);
  }
  if (features) {
    std::uniform_int_distribution<std::size_t> rr(0, R - 1), dd(0, D - 1);
    for (int i = 0; i < 12; ++i) m.at(rr(rng), dd(rng)) *= 200.0f;
    m.at(0, 0) *= 500.0f;          // range edge, Doppler wrap corner
    m.at(R - 1, D - 1) *= 500.0f;
  }
  return m;
}

// Plain reference: for every cell, gather the training ring by explicit loops (clipped in range,
// wrapped in Doppler), split it into the near/far halves, and evaluate the kind's statistic
// directly (OS: full sort of the window, allowed in the reference).
std::vector<CfarHit> reference_cfar(const RangeDopplerPower& m, const CfarParams& p, const CfarDetector& det) {
  std::vector<CfarHit> hits;
  const int R = static_cast<int>(m.range_bins), D = static_cast<int>(m.doppler_bins);
  const int gr = p.guard_range, gd = p.guard_doppler, wr = gr + p.train_range, wd = gd + p.train_doppler;
  std::vector<double> near, far, all;
  std::vector<std::tuple<int, int, double>> mean_factors;  // (N, k) -> E[X_(k)]/mu, computed once
  auto os_mean_factor = [&](int n, int k) {
    for (auto& [nn, kk, f] : mean_factors) if (nn == n && kk == k) return f;
    mean_factors.emplace_back(n, k, cfar_os_mean_factor(n, k, p.integrated_channels));
    return std::get<2>(mean_factors.back());
  };
  for (int r = 0; r < R; ++r) {
    for (int d = 0; d < D; ++d) {
      near.clear();
      far.clear();
      for (int dr = -wr; dr <= wr; ++dr) {
        const int row = r + dr;
        if (row < 0 || row >= R) continue;
        for (int dc = -wd; dc <= wd; ++dc) {
          if (std::abs(dr) <= gr && std::abs(dc) <= gd) continue;
          const int c = ((d + dc) % D + D) % D;
          const double v = m.at(row, c);
          if (dr < 0 || (dr == 0 && dc < 0)) near.push_back(v); else far.push_back(v);
        }
      }
      all = near;
      all.insert(all.end(), far.begin(), far.end());
      EXPECT_EQ(static_cast<int>(all.size()), det.training_cells(r));
      EXPECT_EQ(static_cast<int>(near.size()), det.near_cells(r));
      EXPECT_EQ(static_cast<int>(far.size()), det.far_cells(r));
      double sum = 0, sn = 0, sf = 0;
      for (double v : all) sum += v;
      for (double v : near) sn += v;
      for (double v : far) sf += v;
      double z = 0, noise = sum / all.size();
      switch (p.kind) {
        case CfarKind::kCellAveraging: z = sum / all.size(); break;
        case CfarKind::kGreatestOf:
        case CfarKind::kSmallestOf:
          if (near.empty()) z = sf / far.size();
          else if (far.empty()) z = sn / near.size();
          else z = p.kind == CfarKind::kGreatestOf ? std::max(sn / near.size(), sf / far.size())
                                                   : std::min(sn / near.size(), sf / far.size());
          break;
        case CfarKind::kOrderStatistic: {
          std::sort(all.begin(), all.end());
          z = all[det.os_rank(r) - 1];
          noise = z / os_mean_factor(static_cast<int>(all.size()), det.os_rank(r));
          break;
        }
      }
      const double thr = det.threshold_factor(r) * z;
      if (m.at(r, d) > thr)
        hits.push_back({static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(d), m.at(r, d),
                        static_cast<float>(thr), static_cast<float>(noise)});
    }
  }
  return hits;
}

struct WindowCase {
  std::size_t R, D;
  int gr, gd, tr, td;
};

class CfarMatchesReference : public ::testing::TestWithParam<std::tuple<CfarKind, int>> {};

TEST_P(CfarMatchesReference, SameDecisionsAndThresholds) {
  const auto [kind, wcase] = GetParam();
  const WindowCase cases[] = {
      {48, 32, 2, 2, 8, 4},   // default-like window, edges truncated on 10 rows each side
      {40, 16, 1, 0, 3, 5},   // no Doppler guard
      {30, 24, 0, 2, 4, 0},   // no Doppler training: guard rows of the CUT have no wings
      {12, 13, 3, 1, 6, 5},   // every row truncated; Doppler window = all 13 columns
  };
  const WindowCase& wc = cases[wcase];
  std::mt19937_64 rng(1234 + wcase);
  for (int K : {1, 4}) {
    CfarParams p;
    p.kind = kind;
    p.pfa = 1e-3;
    p.guard_range = wc.gr;
    p.guard_doppler = wc.gd;
    p.train_range = wc.tr;
    p.train_doppler = wc.td;
    p.integrated_channels = K;
    CfarDetector det(p, wc.R, wc.D);
    for (int trial = 0; trial < 2; ++trial) {
      const RangeDopplerPower m = noise_map(wc.R, wc.D, K, rng, true);
      std::vector<CfarHit> fast;
      det.detect(m, fast);
      const std::vector<CfarHit> ref = reference_cfar(m, p, det);
      ASSERT_EQ(fast.size(), ref.size()) << "kind " << to_string(kind) << " case " << wcase << " K " << K;
      ASSERT_FALSE(ref.empty());  // the planted targets must be found, else the comparison is empty
      for (std::size_t i = 0; i < ref.size(); ++i) {
        EXPECT_EQ(fast[i].range_bin, ref[i].range_bin);
        EXPECT_EQ(fast[i].doppler_col, ref[i].doppler_col);
        // thresholds: double sums in a different order, stored as float -> float rounding
        EXPECT_NEAR(fast[i].threshold, ref[i].threshold, 1e-6 * ref[i].threshold);
        EXPECT_NEAR(fast[i].noise_mean, ref[i].noise_mean, 1e-6 * ref[i].noise_mean);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllKinds, CfarMatchesReference,
                         ::testing::Combine(::testing::Values(CfarKind::kCellAveraging, CfarKind::kGreatestOf,
                                                              CfarKind::kSmallestOf, CfarKind::kOrderStatistic),
                                            ::testing::Values(0, 1, 2, 3)));

// The AVX-512 copy of the CA/GO/SO row kernels against the baseline-ISA copy: the same double
// operations per element in the same order, so every hit (position, power, threshold, noise mean)
// must be the same bits. Maps of the AWR1843 size (256 x 128) and the small truncated cases above,
// Pfa 0.05 so that thousands of thresholds are compared. Skipped on a CPU without AVX-512.
TEST(CfarKernels, Avx512CopyGivesTheSameHitsBitForBit) {
  const WindowCase cases[] = {{256, 128, 2, 2, 8, 4}, {48, 32, 2, 2, 8, 4}, {30, 24, 0, 2, 4, 0}, {12, 13, 3, 1, 6, 5}};
  std::mt19937_64 rng(77);
  for (CfarKind kind : {CfarKind::kCellAveraging, CfarKind::kGreatestOf, CfarKind::kSmallestOf}) {
    for (const WindowCase& wc : cases) {
      CfarParams p;
      p.kind = kind;
      p.pfa = 0.05;
      p.guard_range = wc.gr;
      p.guard_doppler = wc.gd;
      p.train_range = wc.tr;
      p.train_doppler = wc.td;
      p.integrated_channels = 12;
      CfarDetector fast(p, wc.R, wc.D);
      if (std::string(fast.kernel_isa()) == "baseline") GTEST_SKIP() << "no AVX-512 on this CPU: one kernel copy only";
      p.kernels = CfarParams::Kernels::kPortable;
      CfarDetector portable(p, wc.R, wc.D);
      ASSERT_STREQ(portable.kernel_isa(), "baseline");
      const RangeDopplerPower m = noise_map(wc.R, wc.D, 12, rng, true);
      std::vector<CfarHit> a, b;
      fast.detect(m, a);
      portable.detect(m, b);
      ASSERT_EQ(a.size(), b.size()) << to_string(kind) << " " << wc.R << "x" << wc.D;
      ASSERT_GT(a.size(), wc.R * wc.D / 200);  // thresholds of many cells compared, not only the targets'
      for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].range_bin, b[i].range_bin);
        EXPECT_EQ(a[i].doppler_col, b[i].doppler_col);
        EXPECT_EQ(std::bit_cast<std::uint32_t>(a[i].threshold), std::bit_cast<std::uint32_t>(b[i].threshold));
        EXPECT_EQ(std::bit_cast<std::uint32_t>(a[i].noise_mean), std::bit_cast<std::uint32_t>(b[i].noise_mean));
      }
    }
  }
}

// ---- OS-CFAR: exact selection at any window and map size ----
// The detector selects the k-th training cell through rank histograms (bins of S ranks, S chosen
// from the map size: uint8 bins for S <= 128, uint16 above). Its k-th value must be exactly the
// k-th smallest training power, so the threshold alpha * X_(k) must equal, bit for bit, the one
// of a plain reference that gathers the window explicitly and takes X_(k) by std::nth_element.
// Pfa = 0.2 makes a large share of the cells hits, so most cells' thresholds are compared, not
// only the few targets'. Maps: iid Gamma noise with a clutter edge and planted targets, or the
// same quantised to steps of 0.25 (many equal powers: ties between cells in and out of the
// window). Map sizes cover both bin widths, a last bin only partly filled and a Doppler size
// that is not a power of two.
struct OsCase {
  std::size_t R, D;
  int gr, gd, tr, td;
  bool ties;
};

std::vector<CfarHit> reference_os(const RangeDopplerPower& m, const CfarParams& p, const CfarDetector& det) {
  std::vector<CfarHit> hits;
  const int R = static_cast<int>(m.range_bins), D = static_cast<int>(m.doppler_bins);
  const int gr = p.guard_range, gd = p.guard_doppler, wr = gr + p.train_range, wd = gd + p.train_doppler;
  std::vector<float> window;
  for (int r = 0; r < R; ++r) {
    const int k = det.os_rank(r);
    const double noise_factor = cfar_os_mean_factor(det.training_cells(r), k, p.integrated_channels);
    for (int d = 0; d < D; ++d) {
      window.clear();
      for (int row = std::max(0, r - wr); row <= std::min(R - 1, r + wr); ++row)
        for (int dc = -wd; dc <= wd; ++dc)
          if (std::abs(row - r) > gr || std::abs(dc) > gd) window.push_back(m.at(row, ((d + dc) % D + D) % D));
      std::nth_element(window.begin(), window.begin() + (k - 1), window.end());
      const float z = window[k - 1];
      const double thr = det.threshold_factor(r) * static_cast<double>(z);
      if (m.at(r, d) > thr)
        hits.push_back({static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(d), m.at(r, d),
                        static_cast<float>(thr), static_cast<float>(z / noise_factor)});
    }
  }
  return hits;
}

TEST(OsCfar, ExactKthTrainingCellAtAnyWindowAndMapSize) {
  const OsCase cases[] = {
      {64, 32, 2, 2, 1, 1, false},     // 2048 cells: S = 32, small window (7 x 7 minus 5 x 5)
      {64, 32, 2, 2, 12, 12, false},   // Doppler window 29 of 32 columns
      {90, 100, 1, 3, 6, 20, true},    // D not a power of two, last bin partly filled, ties
      {264, 128, 2, 2, 8, 4, false},   // 33792 cells: S = 256, uint16 bins
      {264, 128, 3, 1, 16, 12, true},  // uint16 bins, large window (39 x 29), ties
      {256, 128, 0, 0, 2, 3, false},   // 32768 cells: S = 128 (the AWR1843 map size), no guard
  };
  std::mt19937_64 rng(77);
  for (const OsCase& oc : cases) {
    CfarParams p;
    p.kind = CfarKind::kOrderStatistic;
    p.pfa = 0.2;
    p.guard_range = oc.gr;
    p.guard_doppler = oc.gd;
    p.train_range = oc.tr;
    p.train_doppler = oc.td;
    p.integrated_channels = 1;  // product-formula factors: quick to set up for every edge row
    CfarDetector det(p, oc.R, oc.D);
    for (int trial = 0; trial < 2; ++trial) {  // the second frame reuses the detector's buffers
      RangeDopplerPower m = noise_map(oc.R, oc.D, 1, rng, true);
      if (oc.ties)
        for (float& v : m.power) v = std::min(std::round(v * 4.0f) / 4.0f, 100.0f);
      std::vector<CfarHit> fast;
      det.detect(m, fast);
      const std::vector<CfarHit> ref = reference_os(m, p, det);
      const std::string where = "case " + std::to_string(oc.R) + "x" + std::to_string(oc.D) + " train " +
                                std::to_string(oc.tr) + "," + std::to_string(oc.td) + " trial " + std::to_string(trial);
      ASSERT_EQ(fast.size(), ref.size()) << where;
      ASSERT_GT(ref.size(), oc.R * oc.D / 20) << where;  // thresholds of many cells are compared
      for (std::size_t i = 0; i < ref.size(); ++i) {
        ASSERT_EQ(fast[i].range_bin, ref[i].range_bin) << where << " hit " << i;
        ASSERT_EQ(fast[i].doppler_col, ref[i].doppler_col) << where << " hit " << i;
        // the same float X_(k) times the same double alpha, rounded to float: bit-identical
        ASSERT_EQ(fast[i].threshold, ref[i].threshold) << where << " hit " << i;
        // X_(k) * (1 / factor) vs X_(k) / factor: float rounding
        ASSERT_NEAR(fast[i].noise_mean, ref[i].noise_mean, 1e-6 * ref[i].noise_mean) << where << " hit " << i;
      }
    }
  }
}

TEST(OsCfar, MapTooWideForTheRankCellsIsAConfigError) {
  CfarParams p;
  p.kind = CfarKind::kOrderStatistic;
  EXPECT_THROW(CfarDetector(p, 4, 40000), ConfigError);
  p.kind = CfarKind::kCellAveraging;  // the mean kinds have no such limit
  EXPECT_NO_THROW(CfarDetector(p, 4, 40000));
}

// ---- threshold factors against independent formulas ----

double binom_log(double n, double k) { return std::lgamma(n + 1) - std::lgamma(k + 1) - std::lgamma(n - k + 1); }

// Closed forms for exponential cells (K = 1), halves n1, n2, statistic alpha * max/min of half means:
//   SO = sum_{k<n2} C(n1+k-1,k) p^n1 q^k + sum_{k<n1} C(n2+k-1,k) q^n2 p^k, p = n1/(a+n1+n2), q = n2/(a+n1+n2)
//   GO = (n1/(n1+a))^n1 + (n2/(n2+a))^n2 - SO       (since e^-a max + e^-a min = e^-aU + e^-aV)
double so_closed_form(double a, int n1, int n2) {
  const double p = n1 / (a + n1 + n2), q = n2 / (a + n1 + n2);
  double s = 0;
  for (int k = 0; k < n2; ++k) s += std::exp(binom_log(n1 + k - 1, k) + n1 * std::log(p) + k * std::log(q));
  for (int k = 0; k < n1; ++k) s += std::exp(binom_log(n2 + k - 1, k) + n2 * std::log(q) + k * std::log(p));
  return s;
}
double go_closed_form(double a, int n1, int n2) {
  return std::pow(n1 / (n1 + a), n1) + std::pow(n2 / (n2 + a), n2) - so_closed_form(a, n1, n2);
}

TEST(CfarThreshold, CaAnalyticMatchesPfaFormula) {
  for (int n : {4, 16, 248}) {
    for (double pfa : {1e-2, 1e-4, 1e-6}) {
      const double a = cfar_ca_alpha(pfa, n, 1);
      EXPECT_NEAR(std::pow(1 + a / n, -n), pfa, 1e-12 * pfa / 1e-6);
      EXPECT_NEAR(cfar_ca_pfa(a, n, 1), pfa, 1e-9 * pfa);
      // K > 1 is solved numerically from the same negative-binomial sum
      const double a4 = cfar_ca_alpha(pfa, n, 4);
      EXPECT_NEAR(cfar_ca_pfa(a4, n, 4), pfa, 1e-6 * pfa);
    }
  }
}

TEST(CfarThreshold, GoSoIntegralMatchesClosedForms) {
  for (auto [n1, n2] : {std::pair{124, 124}, std::pair{4, 60}, std::pair{1, 1}, std::pair{30, 7}}) {
    for (double pfa : {1e-3, 1e-4, 1e-6}) {
      const double a_go = cfar_go_so_alpha(pfa, n1, n2, 1, true);
      const double a_so = cfar_go_so_alpha(pfa, n1, n2, 1, false);
      // Simpson on 4000 intervals: relative error well below 1e-4 of the closed form
      EXPECT_NEAR(go_closed_form(a_go, n1, n2), pfa, 1e-4 * pfa) << n1 << "," << n2;
      EXPECT_NEAR(so_closed_form(a_so, n1, n2), pfa, 1e-4 * pfa) << n1 << "," << n2;
      EXPECT_GT(a_so, a_go);  // SO needs the larger factor
    }
  }
}

TEST(CfarThreshold, OsNumericMatchesProductFormula) {
  for (auto [n, k] : {std::pair{248, 186}, std::pair{16, 12}, std::pair{16, 16}, std::pair{9, 1}}) {
    const double a = cfar_os_alpha(1e-4, n, k, 1);
    double prod = 1;
    for (int i = 0; i < k; ++i) prod *= (n - i) / (n - i + a);
    EXPECT_NEAR(prod, 1e-4, 1e-10);
    EXPECT_NEAR(cfar_os_pfa_numeric(a, n, k, 1), 1e-4, 1e-3 * 1e-4) << n << "," << k;
    // E[X_(k)] of exponentials by the same grid: sum 1/(N-i)
    double h = 0;
    for (int i = 0; i < k; ++i) h += 1.0 / (n - i);
    EXPECT_NEAR(cfar_os_mean_factor(n, k, 1), h, 1e-12);
  }
}

TEST(CfarThreshold, BadParametersAreConfigErrors) {
  CfarParams p;
  p.pfa = 0;
  EXPECT_THROW(CfarDetector(p, 64, 32), ConfigError);
  p = {};
  p.train_doppler = 20;  // 2*(2+20)+1 = 45 > 32 Doppler bins
  EXPECT_THROW(CfarDetector(p, 64, 32), ConfigError);
  p = {};
  p.guard_range = -1;
  EXPECT_THROW(CfarDetector(p, 64, 32), ConfigError);
  p = {};
  p.train_range = 0;
  p.train_doppler = 0;  // no training cells at all
  EXPECT_THROW(CfarDetector(p, 64, 32), ConfigError);
  CfarDetector det(CfarParams{}, 64, 32);
  RangeDopplerPower wrong;
  wrong.resize(64, 16);
  std::vector<CfarHit> hits;
  EXPECT_THROW(det.detect(wrong, hits), InputError);
  EXPECT_THROW(parse_cfar_kind("ca2"), ConfigError);
}

// ---- measured false-alarm rate ----
// 32 maps of 256 x 128 = 1.05e6 cells of iid Gamma(K) noise; at Pfa = 1e-4 about 105 false alarms
// are expected (Poisson, sd ~10), so a factor-2 band [Pfa/2, 2 Pfa] is > 5 sd wide on each side:
// it fails only if the threshold factor is wrong, not by chance.
class CfarFalseAlarmRate : public ::testing::TestWithParam<std::tuple<CfarKind, int>> {};

TEST_P(CfarFalseAlarmRate, MatchesRequestedPfaWithinFactorTwo) {
  const auto [kind, K] = GetParam();
  CfarParams p;
  p.kind = kind;
  p.pfa = 1e-4;
  p.integrated_channels = K;
  const std::size_t R = 256, D = 128;
  CfarDetector det(p, R, D);
  std::mt19937_64 rng(99 + K * 7 + static_cast<int>(kind));
  std::vector<CfarHit> hits;
  std::size_t alarms = 0, cells = 0;
  for (int map = 0; map < 32; ++map) {
    const RangeDopplerPower m = noise_map(R, D, K, rng, false);
    det.detect(m, hits);
    alarms += hits.size();
    cells += R * D;
  }
  const double rate = static_cast<double>(alarms) / cells;
  RecordProperty("measured_pfa", std::to_string(rate));
  std::printf("CFAR %s K=%d: %zu false alarms in %zu cells, rate %.3g (requested 1e-4)\n", to_string(kind).c_str(), K,
              alarms, cells, rate);
  EXPECT_GE(rate, 0.5e-4);
  EXPECT_LE(rate, 2e-4);
}

INSTANTIATE_TEST_SUITE_P(AllKinds, CfarFalseAlarmRate,
                         ::testing::Combine(::testing::Values(CfarKind::kCellAveraging, CfarKind::kGreatestOf,
                                                              CfarKind::kSmallestOf, CfarKind::kOrderStatistic),
                                            ::testing::Values(1, 8)));

}  // namespace
}  // namespace drn
