// Derived quantities of a validated RadarConfig (SIGNAL-MODEL.md, "FMCW chirp and beat signal").
#include "drn/data/radar_config.hpp"

#include <bit>

#include "drn/data/errors.hpp"

namespace drn {

const ProfileConfig& RadarConfig::profile() const {
  // Validation guarantees that the frame's chirps all use one profile that exists.
  const int wanted = chirps.empty() ? (profiles.empty() ? 0 : profiles.front().id) : chirps.front().profile_id;
  for (const auto& p : profiles) {
    if (p.id == wanted) return p;
  }
  throw ConfigError(source + ": no profileCfg with id " + std::to_string(wanted));
}

int RadarConfig::num_rx() const { return std::popcount(rx_mask); }

int RadarConfig::num_slots() const { return frame.chirp_end_idx - frame.chirp_start_idx + 1; }

CubeShape RadarConfig::cube_shape() const {
  return CubeShape{static_cast<std::size_t>(num_loops()), static_cast<std::size_t>(num_slots()),
                   static_cast<std::size_t>(num_rx()), static_cast<std::size_t>(num_samples())};
}

std::uint32_t RadarConfig::slot_tx_mask(int slot) const {
  const int chirp_index = frame.chirp_start_idx + slot;
  for (const auto& c : chirps) {
    if (chirp_index >= c.start_idx && chirp_index <= c.end_idx) return c.tx_mask;
  }
  throw ConfigError(source + ": no chirpCfg covers chirp index " + std::to_string(chirp_index));
}

double RadarConfig::chirp_period_s() const {
  const auto& p = profile();
  return p.idle_time_s + p.ramp_end_time_s;
}

double RadarConfig::carrier_at_first_sample_hz() const {
  const auto& p = profile();
  return p.start_freq_hz + p.slope_hz_per_s * p.adc_start_time_s;
}

double RadarConfig::wavelength_m() const {
  const auto& p = profile();
  const double centre_hz = p.start_freq_hz +
      p.slope_hz_per_s * (p.adc_start_time_s + p.num_adc_samples / (2.0 * p.sample_rate_hz));
  return kSpeedOfLight_mps / centre_hz;
}

double RadarConfig::sampled_bandwidth_hz() const {
  const auto& p = profile();
  return p.slope_hz_per_s * p.num_adc_samples / p.sample_rate_hz;
}

}  // namespace drn
