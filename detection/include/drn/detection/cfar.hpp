#pragma once
// 2-D CFAR on a RangeDopplerPower map (range-major, Doppler fastest, Doppler fft-shifted).
//
// Window. Around the cell under test (CUT) at (r, d): a (2Gr+1) x (2Gd+1) guard block (CUT
// included) inside a (2(Gr+Tr)+1) x (2(Gd+Td)+1) outer block; the training cells are the outer
// block minus the guard block (a rectangular ring).
//  - Doppler wraps (circular): columns are taken modulo doppler_bins, so every column has the same
//    window. Requires 2(Gd+Td)+1 <= doppler_bins (no cell counted twice).
//  - Range edges: the window is truncated to [0, range_bins-1] (rows outside the map are dropped).
//    The number of training cells N(r) then depends on the row, and the threshold factor is
//    recomputed per row for the actual N(r) (and, for GO/SO, the actual half sizes), so Pfa holds
//    on every row.
//
// Noise model for the threshold factors. Each map cell is the sum over K independent channels of
// |complex Gaussian|^2 (K = integrated_channels; K = 1 is the classic square-law exponential cell),
// i.e. Gamma(K, mu/K). Detection: power(CUT) > alpha * Z, with Z the kind's noise statistic:
//  - CA: Z = mean of the N training cells. Pfa = sum_{j<K} C(NK+j-1, j) t^j (1+t)^-(NK+j), t = alpha/N;
//        for K = 1 this is (1 + alpha/N)^-N, solved analytically: alpha = N (Pfa^(-1/N) - 1).
//  - GO / SO: the training ring is split point-symmetrically around the CUT into a "near" half
//        (range offset < 0, plus the row of the CUT left of it) and a "far" half (range offset > 0,
//        plus the row of the CUT right of it); Z = max (GO) or min (SO) of the two half means.
//        Pfa(alpha) = integral of Q_K(alpha w) f_W(w) dw (W = max or min of two independent scaled
//        Gamma means, Q_K the Gamma(K) survival function), evaluated by Simpson's rule on a grid
//        spanning +-15 standard deviations of the half means, and solved for alpha by bisection.
//        At a range edge one half may be empty; Z is then the other half's mean (CA on it).
//  - OS: Z = k-th smallest training cell, k = ceil(os_rank_fraction * N) (clamped to 1..N).
//        K = 1: Pfa = prod_{i=0}^{k-1} (N-i)/(N-i+alpha) (Rohling 1983), solved by bisection.
//        K > 1: Pfa = integral of Q_K(alpha y) f_(k)(y) dy (order-statistic density), numerically.
//
// Complexity (R range bins, D Doppler bins):
//  - CA/GO/SO: O(R D) independent of the window: circular running sums along Doppler per row, then
//    running sums over rows, all in double (so the sums equal a direct summation to ~1e-13 relative).
//  - OS: exact (the k-th smallest training power itself, not a quantised value), at a cost per
//    cell independent of the window. The map is ranked once per frame by an O(R D) LSD radix sort
//    of the float bit patterns (stable: equal powers rank by position; the k-th rank of a window
//    is the rank of its k-th power). Ranks are grouped into B bins of S consecutive ranks
//    (S = 2^ceil(log2 sqrt(R D / 2)) in [32, 2048]; every bin holds S map cells). Per-column bin
//    histograms of the outer and of the guard rows are updated by one map row per column when the
//    CUT moves to the next range row; along Doppler the window's histogram is updated by adding
//    and subtracting four column histograms (Perreault & Hebert's constant-time median filter,
//    applied to the training ring). The k-th cell's bin is found by cumulative counts over
//    super-bins of 16 bins and then bins, and the exact cell by a membership test of the S ranks
//    of that bin. Per cell O(B + S) = O(sqrt(R D)), no term in the window size; per frame
//    O(R D (B + S)). Limit: at most 32767 range and Doppler bins (ConfigError otherwise).
//
// No heap allocation in detect() after the first call (buffers sized at construction; `hits`
// reserved to range_bins*doppler_bins on first use).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "drn/dsp/range_doppler_map.hpp"

namespace drn {

enum class CfarKind { kCellAveraging, kGreatestOf, kSmallestOf, kOrderStatistic };

/// "ca", "go", "so", "os"; throws ConfigError naming the value otherwise.
CfarKind parse_cfar_kind(const std::string& text);
std::string to_string(CfarKind kind);

struct CfarParams {
  CfarKind kind = CfarKind::kCellAveraging;
  double pfa = 1e-5;            ///< requested false-alarm probability per cell, in (0, 1)
  int guard_range = 2;          ///< Gr, cells each side of the CUT along range
  int guard_doppler = 2;        ///< Gd
  int train_range = 8;          ///< Tr, training cells beyond the guard, each side along range
  int train_doppler = 4;        ///< Td
  double os_rank_fraction = 0.75;  ///< OS: k = ceil(fraction * N), in (0, 1]
  int integrated_channels = 1;  ///< K: map cells are sums of K independent square-law channels
  /// CA/GO/SO row kernels: kFastest takes an AVX-512 copy where the CPU has it (chosen at run time;
  /// the build stays portable), kPortable the baseline-ISA one. Same hits, bit for bit (tested).
  enum class Kernels { kFastest, kPortable };
  Kernels kernels = Kernels::kFastest;
};

/// One cell above its threshold.
struct CfarHit {
  std::uint32_t range_bin = 0;
  std::uint32_t doppler_col = 0;  ///< column of the shifted map (signed bin = col - doppler_bins/2)
  float power = 0.0f;             ///< map power of the cell
  float threshold = 0.0f;         ///< alpha * Z
  /// Estimated mean noise power of one cell: CA/GO/SO the mean of all training cells, OS the k-th
  /// order statistic divided by its expectation factor E[X_(k)]/mu (so it estimates mu too).
  float noise_mean = 0.0f;
};

class CfarDetector {
 public:
  /// Validates (throws ConfigError naming the parameter and value) and computes the per-row
  /// threshold factors.
  CfarDetector(const CfarParams& params, std::size_t range_bins, std::size_t doppler_bins);

  const CfarParams& params() const { return params_; }
  /// Instruction set of the CA/GO/SO row kernels in use: "avx512f" or "baseline" (OS: "baseline").
  const char* kernel_isa() const;
  std::size_t range_bins() const { return range_bins_; }
  std::size_t doppler_bins() const { return doppler_bins_; }

  /// All cells of `map` above threshold, in raster order (range-major). Precondition: map has
  /// range_bins() x doppler_bins() cells (checked, InputError). No allocation after the first call.
  void detect(const RangeDopplerPower& map, std::vector<CfarHit>& hits);

  // ---- per-row window facts (exposed for tests and reports) ----
  double threshold_factor(std::size_t range_bin) const { return rows_[range_bin].alpha; }
  int training_cells(std::size_t range_bin) const { return rows_[range_bin].n_train; }
  /// GO/SO half sizes (near: range offset < 0 side, far: > 0 side).
  int near_cells(std::size_t range_bin) const { return rows_[range_bin].n_near; }
  int far_cells(std::size_t range_bin) const { return rows_[range_bin].n_far; }
  /// OS rank k (1-based) used on this row.
  int os_rank(std::size_t range_bin) const { return rows_[range_bin].os_k; }

 private:
  struct RowWindow {
    int r_lo = 0, r_hi = 0;        // outer rows, clipped
    int g_lo = 0, g_hi = 0;        // guard rows, clipped
    int n_train = 0, n_near = 0, n_far = 0, os_k = 0;
    double alpha = 0.0;
    double os_noise_scale = 1.0;   // 1 / (E[X_(k)] / mu)
  };
  void detect_mean_kinds(const RangeDopplerPower& map, std::vector<CfarHit>& hits);
  void detect_os(const RangeDopplerPower& map, std::vector<CfarHit>& hits);

  CfarParams params_;
  std::size_t range_bins_ = 0, doppler_bins_ = 0;
  std::vector<RowWindow> rows_;

  // CA/GO/SO scratch, double precision: per-row horizontal sums and running vertical sums.
  std::vector<double> h_outer_, h_guard_;     // [R][D]
  std::vector<double> wing_left_, wing_right_; // [D] of the current row
  std::vector<double> lo_outer_, lo_guard_, up_outer_, up_guard_;  // [D] running over rows
  std::vector<double> row_scratch_;           // circular prefix sums: [R or 4][D + 2 wd + 1]
  // OS scratch (see detect_os in cfar.cpp). Ranks are grouped into bins of 2^os_shift_ ranks;
  // bins into super-bins of 16 bins.
  template <typename Count>
  void detect_os_binned(const RangeDopplerPower& map, std::vector<CfarHit>& hits);
  void rank_map(const RangeDopplerPower& map);
  std::vector<std::uint32_t> keys_, keys_tmp_, order_, order_tmp_, rank_;
  std::vector<float> sorted_power_;                  // [R D] power of each rank
  std::vector<std::uint16_t> rank_row_, rank_col_;   // [bins * S] cell of each rank (pad: row 0xFFFF)
  int os_shift_ = 0;                                 // S = 2^os_shift_ ranks per bin
  std::size_t os_bins_ = 0, os_supers_ = 0;          // bins (padded to 32), super-bins (padded to 16)
  // Bin counts: uint8 when S <= 128, else uint16 (a count never exceeds S; see detect_os).
  std::vector<std::uint8_t> col_outer8_, col_guard8_, kernel8_, kernel0_8_;     // [D][bins], [bins]
  std::vector<std::uint16_t> col_outer16_, col_guard16_, kernel16_, kernel0_16_;
  std::vector<std::uint16_t> col_outer_super_, col_guard_super_, kernel_super_, kernel0_super_;
  std::vector<std::uint8_t> member_;                 // [S] window membership of one bin's ranks
  std::vector<std::uint64_t> member_bits_;           // [ceil(S / 64)] the same as bits (SSE2)
};

// ---- threshold factors and false-alarm probabilities (exposed for tests) ----

/// Pfa of CA-CFAR with N training cells of Gamma(K) noise at factor alpha.
double cfar_ca_pfa(double alpha, int n_train, int channels);
/// alpha achieving `pfa` for CA (analytic when channels == 1).
double cfar_ca_alpha(double pfa, int n_train, int channels);
/// Pfa of GO (greatest_of = true) or SO with halves of n_near, n_far cells (numerical integral).
double cfar_go_so_pfa(double alpha, int n_near, int n_far, int channels, bool greatest_of);
double cfar_go_so_alpha(double pfa, int n_near, int n_far, int channels, bool greatest_of);
/// Pfa of OS with rank k of N: the product formula for channels == 1, else the integral.
double cfar_os_pfa(double alpha, int n_train, int k, int channels);
/// The OS integral evaluated numerically for any K (for K = 1 it must equal the product formula).
double cfar_os_pfa_numeric(double alpha, int n_train, int k, int channels);
double cfar_os_alpha(double pfa, int n_train, int k, int channels);
/// E[X_(k)] / mu for Gamma(K, mu/K) cells (the OS noise-to-mean factor).
double cfar_os_mean_factor(int n_train, int k, int channels);

}  // namespace drn
