// Azimuth FFT beamformer with elevation, and Capon/MVDR; see angle_estimation.hpp.
#include "drn/dsp/angle_estimation.hpp"

#include <fftw3.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include "drn/data/errors.hpp"
#include "drn/dsp/fftw_support.hpp"
#include "drn/dsp/peak_interpolation.hpp"

namespace drn {
namespace {

constexpr double kPi = std::numbers::pi;
using cd = std::complex<double>;

double wrap_u(double u) {
  // u = sin(az) cos(el) is only known modulo 2 for half-wavelength spacing; keep it in [-1, 1).
  while (u >= 1.0) u -= 2.0;
  while (u < -1.0) u += 2.0;
  return u;
}

}  // namespace

struct AngleFftEstimator::Fft {
  AlignedVector<cf32> in, out;
  fftwf_plan plan = nullptr;
  explicit Fft(std::size_t n) : in(n), out(n) {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    const int ni = static_cast<int>(n);
    plan = fftwf_plan_dft_1d(ni, reinterpret_cast<fftwf_complex*>(in.data()), reinterpret_cast<fftwf_complex*>(out.data()),
                             FFTW_BACKWARD, FFTW_ESTIMATE);
    if (!plan) throw ConfigError("FFTW could not plan the azimuth FFT of size " + std::to_string(n));
  }
  ~Fft() {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    fftwf_destroy_plan(plan);
  }
};

AngleFftEstimator::AngleFftEstimator(const VirtualArray& array, const AngleFftConfig& config)
    : array_(array), config_(config) {
  if (array_.azimuth_channels.empty()) throw ConfigError("angle estimator: the virtual array has no azimuth row");
  const std::size_t aperture = array_.azimuth_aperture();
  if (config_.fft_size < aperture || config_.fft_size < 2) {
    throw ConfigError("azimuth fft_size = " + std::to_string(config_.fft_size) + ", expected >= the " +
                      std::to_string(aperture) + "-element azimuth aperture");
  }
  const auto w = make_window(config_.window, aperture);
  window_.resize(array_.azimuth_channels.size());
  for (std::size_t e = 0; e < window_.size(); ++e) {
    window_[e] = w[static_cast<std::size_t>(array_.azimuth_h[e] - array_.azimuth_h.front())];
  }
  fft_ = std::make_unique<Fft>(config_.fft_size);
  spectrum_.resize(config_.fft_size);
}

AngleFftEstimator::~AngleFftEstimator() = default;

double AngleFftEstimator::grid_u(double index) const {
  const double n = static_cast<double>(config_.fft_size);
  return 2.0 * (index - n / 2.0) / n;
}

void AngleFftEstimator::beam_input(std::span<const cf32> snapshot) {
  std::fill(fft_->in.begin(), fft_->in.end(), cf32{});
  const int h0 = array_.azimuth_h.front();
  for (std::size_t e = 0; e < array_.azimuth_channels.size(); ++e) {
    fft_->in[static_cast<std::size_t>(array_.azimuth_h[e] - h0)] = snapshot[array_.azimuth_channels[e]] * window_[e];
  }
}

void AngleFftEstimator::azimuth_spectrum(std::span<const cf32> snapshot, std::span<float> out) {
  beam_input(snapshot);
  fftwf_execute(fft_->plan);
  const std::size_t n = config_.fft_size;
  // Backward FFT: Y[k] = sum_h x_h exp(+j 2 pi k h / N) = B(u = 2k/N); index i <-> k = i - N/2.
  for (std::size_t i = 0; i < n; ++i) out[i] = std::norm(fft_->out[(i + n - n / 2) % n]);
}

AngleEstimate AngleFftEstimator::estimate(std::span<const cf32> snapshot) {
  azimuth_spectrum(snapshot, spectrum_);
  const std::size_t n = config_.fft_size;
  const std::size_t i = static_cast<std::size_t>(std::max_element(spectrum_.begin(), spectrum_.end()) - spectrum_.begin());
  const double d = log_parabolic_peak_offset(spectrum_[(i + n - 1) % n], spectrum_[i], spectrum_[(i + 1) % n]);
  return finish(snapshot, wrap_u(grid_u(static_cast<double>(i) + d)));
}

AngleEstimate AngleFftEstimator::estimate_near(std::span<const cf32> snapshot, double u_h_start) {
  return finish(snapshot, wrap_u(u_h_start));
}

AngleEstimate AngleFftEstimator::finish(std::span<const cf32> snapshot, double u) {
  const std::size_t ne = array_.azimuth_channels.size();
  const double hc = 0.5 * (array_.azimuth_h.front() + array_.azimuth_h.back());  // phase centre
  auto beam = [&](double uu, cd& s0, cd& s1, cd& s2) {
    s0 = s1 = s2 = cd{};
    for (std::size_t e = 0; e < ne; ++e) {
      const double h = array_.azimuth_h[e] - hc;
      const cd x = cd(snapshot[array_.azimuth_channels[e]]) * static_cast<double>(window_[e]);
      const cd t = x * cd(std::cos(kPi * h * uu), std::sin(kPi * h * uu));
      s0 += t;
      s1 += cd(0.0, kPi * h) * t;
      s2 += -(kPi * h) * (kPi * h) * t;
    }
  };
  // Newton on f(u) = |B(u)|^2: f' = 2 Re(S1 S0*), f'' = 2 (|S1|^2 + Re(S2 S0*)); steps limited to a
  // quarter of the FFT grid spacing so that the refinement cannot leave the peak found by the FFT.
  const double max_step = 0.5 / static_cast<double>(config_.fft_size);
  cd s0, s1, s2;
  for (int it = 0; it < config_.newton_iterations; ++it) {
    beam(u, s0, s1, s2);
    const double f1 = 2.0 * std::real(s1 * std::conj(s0));
    const double f2 = 2.0 * (std::norm(s1) + std::real(s2 * std::conj(s0)));
    if (!(f2 < 0.0)) break;
    const double step = std::clamp(-f1 / f2, -max_step, max_step);
    u += step;
    if (std::abs(step) < 1e-12) break;
  }
  u = wrap_u(u);
  beam(u, s0, s1, s2);
  AngleEstimate est;
  est.u_h = u;
  est.beam_power = std::norm(s0);
  if (!array_.elevation_channels.empty() && array_.elevation_dv != 0.0) {
    cd bm{}, be{};
    for (std::size_t e = 0; e < ne; ++e) {
      const double ph = kPi * array_.azimuth_h[e] * u;
      bm += cd(snapshot[array_.azimuth_channels[e]]) * cd(std::cos(ph), std::sin(ph));
    }
    for (std::size_t e = 0; e < array_.elevation_channels.size(); ++e) {
      const double ph = kPi * array_.elevation_h[e] * u;
      be += cd(snapshot[array_.elevation_channels[e]]) * cd(std::cos(ph), std::sin(ph));
    }
    est.u_v = std::clamp(-std::arg(be * std::conj(bm)) / (kPi * array_.elevation_dv), -1.0, 1.0);
    est.has_elevation = true;
  }
  est.elevation_rad = std::asin(est.u_v);
  const double cos_el = std::cos(est.elevation_rad);
  est.azimuth_rad = std::asin(std::clamp(cos_el > 0.0 ? est.u_h / cos_el : 0.0, -1.0, 1.0));
  return est;
}

CaponEstimator::CaponEstimator(const VirtualArray& array, const CaponConfig& config)
    : channels_(array.azimuth_channels), array_size_(array.size()), config_(config) {
  if (channels_.empty() || array.azimuth_aperture() != channels_.size()) {
    throw ConfigError("Capon estimator: the azimuth row has " + std::to_string(channels_.size()) +
                      " elements over an aperture of " + std::to_string(array.azimuth_aperture()) +
                      " half-wavelengths; expected a filled ULA");
  }
  n_ = config_.subarray_size == 0 ? channels_.size() : config_.subarray_size;
  if (n_ < 2 || n_ > channels_.size()) {
    throw ConfigError("Capon subarray_size = " + std::to_string(config_.subarray_size) + ", expected 0 or 2.." +
                      std::to_string(channels_.size()));
  }
  if (config_.scan_points < 3) {
    throw ConfigError("Capon scan_points = " + std::to_string(config_.scan_points) + ", expected >= 3");
  }
  if (!(config_.diagonal_loading >= 0.0)) {
    throw ConfigError("Capon diagonal_loading = " + std::to_string(config_.diagonal_loading) + ", expected >= 0");
  }
  scan_u_.resize(config_.scan_points);
  for (std::size_t i = 0; i < scan_u_.size(); ++i) {
    scan_u_[i] = -1.0 + 2.0 * static_cast<double>(i) / static_cast<double>(scan_u_.size() - 1);
  }
  r_.resize(n_ * n_);
  l_.resize(n_ * n_);
  y_.resize(n_);
}

namespace {

// R = (1/(K S)) sum_k sum_s y_ks y_ks^H over K snapshots and S subarrays of length n, then the
// forward-backward average (R + J conj(R) J) / 2 if asked. r: n*n row-major, overwritten.
void build_covariance(std::span<const cf32> snapshots, std::size_t count, std::size_t array_size,
                      const std::vector<std::size_t>& channels, std::size_t n, bool forward_backward,
                      std::complex<double>* r) {
  const std::size_t subarrays = channels.size() - n + 1;
  std::fill(r, r + n * n, cd{});
  for (std::size_t k = 0; k < count; ++k) {
    const cf32* x = snapshots.data() + k * array_size;
    for (std::size_t s = 0; s < subarrays; ++s) {
      for (std::size_t i = 0; i < n; ++i) {
        const cd xi(x[channels[s + i]]);
        for (std::size_t j = 0; j <= i; ++j) r[i * n + j] += xi * std::conj(cd(x[channels[s + j]]));
      }
    }
  }
  const double norm = 1.0 / static_cast<double>(std::max<std::size_t>(count, 1) * subarrays);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < i; ++j) r[j * n + i] = std::conj(r[i * n + j]);
  }
  if (forward_backward) {
    // (J conj(R) J)_{ij} = conj(R_{n-1-i, n-1-j}); average each pair once.
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) {
        const std::size_t a = i * n + j, b = (n - 1 - i) * n + (n - 1 - j);
        if (a < b) {
          const cd ra = r[a], rb = r[b];
          r[a] = 0.5 * (ra + std::conj(rb));
          r[b] = 0.5 * (rb + std::conj(ra));
        } else if (a == b) {
          r[a] = cd(std::real(r[a]), 0.0);
        }
      }
    }
  }
  for (std::size_t i = 0; i < n * n; ++i) r[i] *= norm;
}

}  // namespace

void CaponEstimator::spectrum(std::span<const cf32> snapshots, std::size_t count, std::span<float> out) {
  const std::size_t n = n_;
  build_covariance(snapshots, count, array_size_, channels_, n, config_.forward_backward, r_.data());
  double trace = 0.0;
  for (std::size_t i = 0; i < n; ++i) trace += std::real(r_[i * n + i]);
  // Loading relative to the mean element power keeps R invertible with few snapshots; the tiny
  // absolute term only guards an all-zero input.
  const double load = config_.diagonal_loading * trace / static_cast<double>(n) + 1e-30;
  for (std::size_t i = 0; i < n; ++i) r_[i * n + i] += load;
  // Cholesky R = L L^H (lower), in l_.
  std::fill(l_.begin(), l_.end(), cd{});
  for (std::size_t j = 0; j < n; ++j) {
    double d = std::real(r_[j * n + j]);
    for (std::size_t k = 0; k < j; ++k) d -= std::norm(l_[j * n + k]);
    d = std::sqrt(std::max(d, 1e-300));
    l_[j * n + j] = d;
    for (std::size_t i = j + 1; i < n; ++i) {
      cd s = r_[i * n + j];
      for (std::size_t k = 0; k < j; ++k) s -= l_[i * n + k] * std::conj(l_[j * n + k]);
      l_[i * n + j] = s / d;
    }
  }
  for (std::size_t p = 0; p < scan_u_.size(); ++p) {
    // a_i = exp(-j pi i u); solve L y = a, then a^H R^-1 a = |y|^2.
    const double u = scan_u_[p];
    double q = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      cd s(std::cos(kPi * i * u), -std::sin(kPi * i * u));
      for (std::size_t k = 0; k < i; ++k) s -= l_[i * n + k] * y_[k];
      y_[i] = s / std::real(l_[i * n + i]);
      q += std::norm(y_[i]);
    }
    out[p] = static_cast<float>(1.0 / q);
  }
}

std::size_t CaponEstimator::find_peaks(std::span<const float> s, std::span<double> u_out, double min_relative_db) const {
  constexpr std::size_t kMaxPeaks = 32;
  std::array<double, kMaxPeaks> pw{};
  std::array<double, kMaxPeaks> pu{};
  const std::size_t cap = std::min(u_out.size(), kMaxPeaks);
  std::size_t found = 0;
  const double peak_max = *std::max_element(s.begin(), s.end());
  const double floor = peak_max * std::pow(10.0, -min_relative_db / 10.0);
  const double du = scan_u_[1] - scan_u_[0];
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    if (!(s[i] > s[i - 1] && s[i] >= s[i + 1]) || s[i] < floor) continue;
    const double u = scan_u_[i] + du * log_parabolic_peak_offset(s[i - 1], s[i], s[i + 1]);
    // Insert into the strongest-first list.
    std::size_t pos = found;
    while (pos > 0 && pw[pos - 1] < s[i]) --pos;
    if (pos >= cap) continue;
    for (std::size_t k = std::min(found, cap - 1); k > pos; --k) {
      pw[k] = pw[k - 1];
      pu[k] = pu[k - 1];
    }
    pw[pos] = s[i];
    pu[pos] = u;
    found = std::min(found + 1, cap);
  }
  for (std::size_t k = 0; k < found; ++k) u_out[k] = pu[k];
  return found;
}

using MusicMatrix = Eigen::Matrix<cd, Eigen::Dynamic, Eigen::Dynamic, 0, MusicEstimator::kMaxElements,
                                  MusicEstimator::kMaxElements>;

struct MusicEstimator::Eig {
  MusicMatrix r;
  Eigen::SelfAdjointEigenSolver<MusicMatrix> solver;
  explicit Eig(std::size_t n) : r(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n)), solver(static_cast<Eigen::Index>(n)) {}
};

MusicEstimator::MusicEstimator(const VirtualArray& array, const MusicConfig& config)
    : channels_(array.azimuth_channels), array_size_(array.size()), config_(config) {
  if (channels_.empty() || array.azimuth_aperture() != channels_.size()) {
    throw ConfigError("MUSIC estimator: the azimuth row has " + std::to_string(channels_.size()) +
                      " elements over an aperture of " + std::to_string(array.azimuth_aperture()) +
                      " half-wavelengths; expected a filled ULA");
  }
  n_ = config_.subarray_size == 0 ? channels_.size() : config_.subarray_size;
  if (n_ < 2 || n_ > channels_.size() || n_ > kMaxElements) {
    throw ConfigError("MUSIC covariance size " + std::to_string(n_) + " (subarray_size " +
                      std::to_string(config_.subarray_size) + "), expected 2.." +
                      std::to_string(std::min(channels_.size(), kMaxElements)));
  }
  if (config_.scan_points < 3) {
    throw ConfigError("MUSIC scan_points = " + std::to_string(config_.scan_points) + ", expected >= 3");
  }
  scan_u_.resize(config_.scan_points);
  for (std::size_t i = 0; i < scan_u_.size(); ++i) {
    scan_u_[i] = -1.0 + 2.0 * static_cast<double>(i) / static_cast<double>(scan_u_.size() - 1);
  }
  eig_ = std::make_unique<Eig>(n_);
}

MusicEstimator::~MusicEstimator() = default;

void MusicEstimator::spectrum(std::span<const cf32> snapshots, std::size_t count, std::size_t num_sources,
                              std::span<float> out) {
  const std::size_t n = n_;
  std::array<cd, kMaxElements * kMaxElements> r{};
  build_covariance(snapshots, count, array_size_, channels_, n, config_.forward_backward, r.data());
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) eig_->r(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = r[i * n + j];
  eig_->solver.compute(eig_->r, Eigen::ComputeEigenvectors);
  const auto& v = eig_->solver.eigenvectors();  // columns, eigenvalues increasing
  const std::size_t noise_dim = n - std::clamp<std::size_t>(num_sources, 1, n - 1);
  for (std::size_t p = 0; p < scan_u_.size(); ++p) {
    const double u = scan_u_[p];
    double q = 0.0;
    for (std::size_t c = 0; c < noise_dim; ++c) {
      cd s{};
      for (std::size_t i = 0; i < n; ++i) {
        s += std::conj(v(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(c))) * std::polar(1.0, -kPi * i * u);
      }
      q += std::norm(s);
    }
    out[p] = static_cast<float>(1.0 / std::max(q / static_cast<double>(n), 1e-30));
  }
}

}  // namespace drn
