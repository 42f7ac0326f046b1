#pragma once
// Helpers shared by the dsp tests: plain (double precision, obviously correct) references.
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include "drn/data/frame_cube.hpp"
#include "drn/data/radar_config.hpp"

namespace drn::test {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

/// DFT-even Hann and Hamming written from their formulas (independent of drn::make_window).
inline std::vector<double> hann(std::size_t n) {
  std::vector<double> w(n);
  for (std::size_t i = 0; i < n; ++i) w[i] = 0.5 - 0.5 * std::cos(2.0 * kPi * i / n);
  return w;
}
inline std::vector<double> hamming(std::size_t n) {
  std::vector<double> w(n);
  for (std::size_t i = 0; i < n; ++i) w[i] = 0.54 - 0.46 * std::cos(2.0 * kPi * i / n);
  return w;
}
inline std::vector<double> rect(std::size_t n) { return std::vector<double>(n, 1.0); }

/// Complex Gaussian noise frame, unit variance per complex sample.
inline void fill_noise(FrameCube& f, unsigned seed, double sigma = 1.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, static_cast<float>(sigma / std::sqrt(2.0)));
  for (auto& x : f.samples()) x = cf32(g(rng), g(rng));
}

/// Reference range-Doppler cube [v][r][col] with the Doppler fft-shift (col = d + nd/2), computed
/// by naive DFTs in double: X = sum_l wd[l] sum_n wr[n] (x - mean_l x) e^{-j2pi(rn/nr + dl/nd)}.
/// Clutter removal is applied per ADC sample in the time domain, which equals the mean over loops
/// of the range spectrum because the range DFT is linear.
inline std::vector<cd> reference_cube(const FrameCube& f, std::size_t nr, std::size_t range_bins, std::size_t nd,
                                      const std::vector<double>& wr, const std::vector<double>& wd, bool clutter,
                                      bool real_adc = false) {
  const auto& s = f.shape();
  const std::size_t nv = s.slots * s.rx;
  std::vector<cd> x(s.loops * nv * s.samples);
  for (std::size_t l = 0; l < s.loops; ++l)
    for (std::size_t v = 0; v < nv; ++v)
      for (std::size_t n = 0; n < s.samples; ++n) {
        const cf32 a = f.data()[(l * nv + v) * s.samples + n];
        x[(l * nv + v) * s.samples + n] = real_adc ? cd(a.real(), 0.0) : cd(a);
      }
  if (clutter) {
    for (std::size_t v = 0; v < nv; ++v)
      for (std::size_t n = 0; n < s.samples; ++n) {
        cd m{};
        for (std::size_t l = 0; l < s.loops; ++l) m += x[(l * nv + v) * s.samples + n];
        m /= static_cast<double>(s.loops);
        for (std::size_t l = 0; l < s.loops; ++l) x[(l * nv + v) * s.samples + n] -= m;
      }
  }
  // Range DFT.
  std::vector<cd> rs(s.loops * nv * range_bins);
  for (std::size_t l = 0; l < s.loops; ++l)
    for (std::size_t v = 0; v < nv; ++v)
      for (std::size_t r = 0; r < range_bins; ++r) {
        cd acc{};
        for (std::size_t n = 0; n < s.samples; ++n)
          acc += wr[n] * x[(l * nv + v) * s.samples + n] * std::polar(1.0, -2.0 * kPi * double(r * n % nr) / nr);
        rs[(l * nv + v) * range_bins + r] = acc;
      }
  // Doppler DFT over signed bins d = col - nd/2.
  std::vector<cd> out(nv * range_bins * nd);
  for (std::size_t v = 0; v < nv; ++v)
    for (std::size_t r = 0; r < range_bins; ++r)
      for (std::size_t col = 0; col < nd; ++col) {
        const double d = static_cast<double>(col) - static_cast<double>(nd / 2);
        cd acc{};
        for (std::size_t l = 0; l < s.loops; ++l)
          acc += wd[l] * rs[(l * nv + v) * range_bins + r] * std::polar(1.0, -2.0 * kPi * d * l / nd);
        out[(v * range_bins + r) * nd + col] = acc;
      }
  return out;
}

/// A small AWR1843-like radar configuration built in code (no file parsing): complex ADC,
/// `slots` chirps with the given TX masks, awr1843boost or ula geometry.
inline RadarConfig small_radar(std::vector<std::uint32_t> slot_masks, int loops, int samples,
                               const std::string& board = "awr1843boost", int num_tx = 3) {
  RadarConfig c;
  c.source = "test";
  c.rx_mask = 0xF;
  c.tx_mask = 0;
  for (auto m : slot_masks) c.tx_mask |= m;
  ProfileConfig p;
  p.id = 0;
  p.start_freq_hz = 77e9;
  p.idle_time_s = 10e-6;
  p.adc_start_time_s = 5e-6;
  p.ramp_end_time_s = 32e-6;
  p.slope_hz_per_s = 10e12;
  p.num_adc_samples = samples;
  p.sample_rate_hz = 10e6;
  c.profiles = {p};
  c.chirps.clear();
  for (std::size_t m = 0; m < slot_masks.size(); ++m) {
    ChirpConfig ch;
    ch.start_idx = ch.end_idx = static_cast<int>(m);
    ch.profile_id = 0;
    ch.tx_mask = slot_masks[m];
    c.chirps.push_back(ch);
  }
  c.frame.chirp_start_idx = 0;
  c.frame.chirp_end_idx = static_cast<int>(slot_masks.size()) - 1;
  c.frame.num_loops = loops;
  c.geometry = board_geometry(board, num_tx, 4);
  return c;
}

/// One point scatterer per SIGNAL-MODEL.md, added to `f`: range R0 + v t, direction (az, el), with
/// t = (l M + m) Tc; phase 2 pi (f_a tau + S tau n / fs), tau = (2 R(t) - (p_tx + p_rx).u) / c.
inline void add_scatterer(FrameCube& f, const RadarConfig& radar, double amplitude, double range_m,
                          double velocity_mps, double az_rad, double el_rad, double phase0 = 0.0) {
  const auto& p = radar.profile();
  const double c = kSpeedOfLight_mps;
  const double lam_half = radar.wavelength_m() / 2.0;
  const double uh = std::sin(az_rad) * std::cos(el_rad), uv = std::sin(el_rad);
  const double fa = radar.carrier_at_first_sample_hz();
  const double tc = radar.chirp_period_s();
  const auto& s = f.shape();
  std::vector<int> rx_ant;
  for (int b = 0; b < 32; ++b)
    if (radar.rx_mask & (1u << b)) rx_ant.push_back(b);
  for (std::size_t l = 0; l < s.loops; ++l)
    for (std::size_t m = 0; m < s.slots; ++m) {
      const std::uint32_t mask = radar.slot_tx_mask(static_cast<int>(m));
      int tx = 0;
      while (!(mask & (1u << tx))) ++tx;
      const double t = static_cast<double>(l * s.slots + m) * tc;
      const double rt = range_m + velocity_mps * t;
      for (std::size_t r = 0; r < s.rx; ++r) {
        const auto ra = static_cast<std::size_t>(rx_ant[r]);
        const double ph_h = (radar.geometry.tx_h[tx] + radar.geometry.rx_h[ra]) * lam_half;
        const double ph_v = (radar.geometry.tx_v[tx] + radar.geometry.rx_v[ra]) * lam_half;
        const double tau = (2.0 * rt - (ph_h * uh + ph_v * uv)) / c;
        for (std::size_t n = 0; n < s.samples; ++n) {
          const double phase = 2.0 * kPi * (fa * tau + p.slope_hz_per_s * tau * n / p.sample_rate_hz) + phase0;
          f.at(l, m, r, n) += cf32(std::polar(amplitude, phase));
        }
      }
    }
}

}  // namespace drn::test
