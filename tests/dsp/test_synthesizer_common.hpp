#pragma once
// Shared fixtures of the synthesizer tests: a radar configuration built in code (independent of the
// .cfg reader), with the default radar's numbers (configs/awr1843_drone.cfg), and an independent
// implementation of the SIGNAL-MODEL.md formula in double precision with one exp per sample.
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include <Eigen/Core>

#include "drn/data/radar_config.hpp"
#include "drn/dsp/scene.hpp"

namespace drn::test {

/// AWR1843BOOST, TX0/TX2/TX1 in slots 0/1/2, 4 RX, 77 GHz, 10 MHz/us, 256 samples at 10 Msps.
inline RadarConfig default_radar(int loops = 128, int samples = 256) {
  RadarConfig c;
  c.source = "test radar";
  c.rx_mask = 0xF;
  c.tx_mask = 0x7;
  ProfileConfig p;
  p.id = 0;
  p.start_freq_hz = 77e9;
  p.idle_time_s = 10e-6;
  p.adc_start_time_s = 5e-6;
  p.ramp_end_time_s = 32e-6;
  p.slope_hz_per_s = 10e12;
  p.num_adc_samples = samples;
  p.sample_rate_hz = 10e6;
  p.rx_gain_db = 30.0;
  c.profiles = {p};
  c.chirps = {ChirpConfig{0, 0, 0, 0, 0, 0, 0, 1}, ChirpConfig{1, 1, 0, 0, 0, 0, 0, 4},
              ChirpConfig{2, 2, 0, 0, 0, 0, 0, 2}};
  c.frame.chirp_start_idx = 0;
  c.frame.chirp_end_idx = 2;
  c.frame.num_loops = loops;
  c.frame.frame_period_s = 0.1;
  c.geometry = board_geometry("awr1843boost", 3, 4);
  return c;
}

/// A scene of point targets in the array frame with all impairments switched off.
inline Scene clean_scene() {
  Scene s;
  s.options.noise = false;
  s.options.quantization = false;
  s.options.phase_noise = false;
  s.options.range_migration = true;
  return s;
}

inline void add_point(Scene& scene, const Eigen::Vector3d& position_m, const Eigen::Vector3d& velocity_mps,
                      double rcs_m2, SwerlingCase swerling = SwerlingCase::k0) {
  Trajectory t;
  t.position_m = position_m;
  t.velocity_mps = velocity_mps;
  Target target;
  target.name = "t" + std::to_string(scene.targets.size());
  target.swerling = swerling;
  target.source = std::make_shared<RigidTarget>(t, std::vector<ScattererOffset>{{Eigen::Vector3d::Zero(), rcs_m2, 0.0}});
  scene.targets.push_back(target);
}

inline Eigen::Vector3d direction(double az_rad, double el_rad) {
  return {std::sin(az_rad) * std::cos(el_rad), std::sin(el_rad), std::cos(az_rad) * std::cos(el_rad)};
}

/// The radar equation and the ADC mapping, written out from the hardware figures (not through the
/// synthesizer): magnitude in counts of one scatterer's echo via one TX.
inline double expected_amplitude_counts(const RadarConfig& c, double rcs_m2, double range_m) {
  const auto& hw = c.hardware;
  const auto& p = c.profiles.front();
  const double lambda = kSpeedOfLight_mps /
      (p.start_freq_hz + p.slope_hz_per_s * (p.adc_start_time_s + p.num_adc_samples / (2.0 * p.sample_rate_hz)));
  const double pt_w = 1e-3 * std::pow(10.0, (hw.tx_power_dbm - p.tx_power_backoff_db) / 10.0);
  const double g = std::pow(10.0, (hw.tx_antenna_gain_dbi + hw.rx_antenna_gain_dbi) / 10.0);
  const double loss = std::pow(10.0, hw.system_loss_db / 10.0);
  const double pr_w = pt_w * g * lambda * lambda * rcs_m2 /
                      (std::pow(4.0 * std::numbers::pi, 3) * std::pow(range_m, 4) * loss);
  const double full_scale = std::pow(2.0, hw.adc_bits - 1);
  const double p_fs_w = 1e-3 * std::pow(10.0, hw.adc_full_scale_dbm / 10.0);
  const double rx_gain = std::pow(10.0, p.rx_gain_db / 10.0);
  return std::sqrt(pr_w * rx_gain / p_fs_w) * full_scale;
}

/// The SIGNAL-MODEL.md sample of one point scatterer (constant velocity, array frame), one exp per
/// sample in double: x = a exp(j 2 pi (f_a tau + S tau n / fs)), tau = (2 R(t) - (p_tx + p_rx).u(t)) / c.
struct ReferenceModel {
  RadarConfig config;
  double f_a, slope, fs, tc, lambda;
  std::vector<Eigen::Vector3d> tx_m, rx_m;  ///< per physical antenna, metres
  explicit ReferenceModel(const RadarConfig& c) : config(c) {
    const auto& p = c.profiles.front();
    f_a = p.start_freq_hz + p.slope_hz_per_s * p.adc_start_time_s;
    slope = p.slope_hz_per_s;
    fs = p.sample_rate_hz;
    tc = p.idle_time_s + p.ramp_end_time_s;
    lambda = kSpeedOfLight_mps /
             (p.start_freq_hz + p.slope_hz_per_s * (p.adc_start_time_s + p.num_adc_samples / (2.0 * p.sample_rate_hz)));
    for (std::size_t i = 0; i < c.geometry.tx_h.size(); ++i)
      tx_m.emplace_back(c.geometry.tx_h[i] * lambda / 2, c.geometry.tx_v[i] * lambda / 2, 0.0);
    for (std::size_t i = 0; i < c.geometry.rx_h.size(); ++i)
      rx_m.emplace_back(c.geometry.rx_h[i] * lambda / 2, c.geometry.rx_v[i] * lambda / 2, 0.0);
  }
  double chirp_time(int loop, int slot, double t_frame = 0.0) const {
    return t_frame + (loop * (config.frame.chirp_end_idx - config.frame.chirp_start_idx + 1) + slot) * tc;
  }
  double tau(const Eigen::Vector3d& pos, int tx, int rx) const {
    const double r = pos.norm();
    const Eigen::Vector3d u = pos / r;
    return (2.0 * r - (tx_m[tx] + rx_m[rx]).dot(u)) / kSpeedOfLight_mps;
  }
  /// Sample n of (loop, slot) on physical RX `rx` via physical TX `tx` (amplitude 1).
  std::complex<double> unit_sample(const Eigen::Vector3d& p0, const Eigen::Vector3d& v, int loop, int slot, int tx,
                                   int rx, int n) const {
    const Eigen::Vector3d pos = p0 + v * chirp_time(loop, slot);
    const double t = tau(pos, tx, rx);
    // Separate the large f_a tau phase into whole and fractional cycles in double.
    const double cycles = f_a * t;
    const double frac = cycles - std::floor(cycles) + slope * t * n / fs;
    return std::polar(1.0, 2.0 * std::numbers::pi * frac);
  }
};

inline double wrap_pi(double x) { return std::remainder(x, 2.0 * std::numbers::pi); }

}  // namespace drn::test
