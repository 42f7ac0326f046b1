#pragma once
// Angle of arrival from a TDM-compensated virtual-channel snapshot (tdm_mimo.hpp).
//
// Sign convention (SIGNAL-MODEL.md): the element at (h, v) half-wavelengths sees -pi (h u_h + v u_v)
// with u_h = sin(az) cos(el), u_v = sin(el). The matched beam towards u_h is
//   B(u_h) = sum_h x_h exp(+j pi h u_h),
// computed for u_h on the grid u_i = 2 (i - N/2) / N (i = 0..N-1, increasing u) by an N-point
// zero-padded FFT (FFTW backward transform, then fft-shift). So azimuth = asin(u_h / cos(el)).
// Elevation: with Bm, Be the main-row and elevated-row beams at the estimated u_h (the azimuth phase
// removed from every element), arg(Be conj(Bm)) = -pi dv u_v, so u_v = -arg(Be conj(Bm)) / (pi dv).
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "drn/data/frame_cube.hpp"
#include "drn/dsp/tdm_mimo.hpp"
#include "drn/dsp/windows.hpp"

namespace drn {

struct AngleEstimate {
  double u_h = 0.0;            ///< sin(az) cos(el)
  double u_v = 0.0;            ///< sin(el) (0 without an elevated row)
  double azimuth_rad = 0.0;    ///< asin(u_h / cos(el)), clamped to [-pi/2, pi/2]
  double elevation_rad = 0.0;  ///< asin(u_v)
  double beam_power = 0.0;     ///< |B(u_h)|^2 at the refined peak (main row, window applied)
  bool has_elevation = false;  ///< the array has an elevated row
};

struct AngleFftConfig {
  std::size_t fft_size = 64;  ///< zero-padded azimuth FFT size (power of 2 recommended, >= aperture)
  WindowSpec window{WindowKind::kRectangular};  ///< taper over the azimuth ULA
  int newton_iterations = 3;  ///< refinement of the FFT peak on the exact beam (0 = parabolic only)
};

/// Zero-padded FFT beamformer in azimuth + elevation from the elevated row. Plan and buffers made at
/// construction; estimate() does not allocate. One instance per thread.
class AngleFftEstimator {
 public:
  AngleFftEstimator(const VirtualArray& array, const AngleFftConfig& config = {});
  ~AngleFftEstimator();
  AngleFftEstimator(const AngleFftEstimator&) = delete;
  AngleFftEstimator& operator=(const AngleFftEstimator&) = delete;

  const AngleFftConfig& config() const { return config_; }
  /// u_h of spectrum index i: 2 (i - N/2) / N.
  double grid_u(double index) const;

  /// Azimuth beam power |B(u_i)|^2 of the main row, out.size() == fft_size, increasing u.
  void azimuth_spectrum(std::span<const cf32> snapshot, std::span<float> out);

  /// Single-source estimate: FFT peak, parabolic interpolation of the log spectrum, then Newton
  /// steps maximising |B(u)|^2 on the exact (unsampled) beam - the single-source maximum-likelihood
  /// estimate when the window is rectangular. Elevation as in the header comment.
  AngleEstimate estimate(std::span<const cf32> snapshot);

  /// As estimate(), but starting from a given u_h (e.g. a second peak of the spectrum).
  AngleEstimate estimate_near(std::span<const cf32> snapshot, double u_h_start);

 private:
  struct Fft;
  void beam_input(std::span<const cf32> snapshot);
  AngleEstimate finish(std::span<const cf32> snapshot, double u_h);

  VirtualArray array_;
  AngleFftConfig config_;
  std::vector<float> window_;  // per azimuth element
  std::unique_ptr<Fft> fft_;
  std::vector<float> spectrum_;
};

struct CaponConfig {
  std::size_t scan_points = 361;     ///< u_h grid over [-1, 1]
  double diagonal_loading = 1e-3;    ///< added to R's diagonal, relative to trace(R)/n
  bool forward_backward = true;      ///< R = (R + J conj(R) J) / 2 (decorrelates two coherent sources)
  std::size_t subarray_size = 0;     ///< spatial smoothing subarray length; 0 = whole ULA (none)
};

/// Capon / MVDR spectrum over the azimuth ULA (must be filled, i.e. no gaps):
///   P(u) = 1 / (a(u)^H R^-1 a(u)),  a_h(u) = exp(-j pi h u),
/// R = (1/K) sum_k x_k x_k^H (averaged over subarrays and forward-backward as configured), plus
/// diagonal loading. Snapshots: K virtual-channel vectors of one target cell and its neighbours in
/// range/Doppler, or of successive frames; with a single snapshot use forward-backward and spatial
/// smoothing. Works in double precision; no allocation after construction.
class CaponEstimator {
 public:
  CaponEstimator(const VirtualArray& array, const CaponConfig& config = {});

  const CaponConfig& config() const { return config_; }
  std::span<const double> scan_u() const { return scan_u_; }
  std::size_t snapshot_size() const { return array_size_; }

  /// snapshots: `count` rows of array.size() values (virtual order, TDM-compensated), row-major.
  /// out.size() == scan_points: P(u) for each scan_u().
  void spectrum(std::span<const cf32> snapshots, std::size_t count, std::span<float> out);

  /// Local maxima of a spectrum (on scan_u()), strongest first, refined by a parabola on the log
  /// spectrum; returns how many were written to u_out (at most u_out.size()). Peaks lower than
  /// `min_relative_db` below the strongest are ignored.
  std::size_t find_peaks(std::span<const float> spectrum, std::span<double> u_out,
                         double min_relative_db = 20.0) const;

 private:
  std::vector<std::size_t> channels_;  // azimuth ULA channels, ordered by h
  std::size_t array_size_ = 0;
  std::size_t n_ = 0;                  // covariance size (subarray or ULA length)
  CaponConfig config_;
  std::vector<double> scan_u_;
  std::vector<std::complex<double>> r_, l_, y_;  // covariance, Cholesky factor, solve buffer
};

struct MusicConfig {
  std::size_t scan_points = 361;     ///< u_h grid over [-1, 1]
  bool forward_backward = true;      ///< as CaponConfig
  std::size_t subarray_size = 0;     ///< spatial smoothing subarray length; 0 = whole ULA
};

/// MUSIC pseudo-spectrum over the azimuth ULA (filled, at most kMaxElements elements):
///   P(u) = 1 / || E_n^H a(u) ||^2 / n,  a_h(u) = exp(-j pi h u),
/// E_n the eigenvectors of R (built as in CaponEstimator) for its n - num_sources smallest
/// eigenvalues. The caller gives num_sources (e.g. from the number of Capon peaks). Eigen
/// decomposition with fixed-capacity Eigen matrices: no allocation after construction.
class MusicEstimator {
 public:
  static constexpr std::size_t kMaxElements = 32;
  MusicEstimator(const VirtualArray& array, const MusicConfig& config = {});
  ~MusicEstimator();
  MusicEstimator(const MusicEstimator&) = delete;
  MusicEstimator& operator=(const MusicEstimator&) = delete;

  std::span<const double> scan_u() const { return scan_u_; }
  /// snapshots as CaponEstimator::spectrum; 1 <= num_sources < covariance size.
  void spectrum(std::span<const cf32> snapshots, std::size_t count, std::size_t num_sources, std::span<float> out);

 private:
  struct Eig;
  std::vector<std::size_t> channels_;
  std::size_t array_size_ = 0;
  std::size_t n_ = 0;
  MusicConfig config_;
  std::vector<double> scan_u_;
  std::unique_ptr<Eig> eig_;
};

}  // namespace drn
