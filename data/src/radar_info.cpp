// Figures derived from a radar configuration (SIGNAL-MODEL.md formulas) and their human-readable
// summary printed by `drn info`.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "drn/data/radar_config.hpp"

namespace drn {

namespace {

constexpr double kSameSpot = 1e-9;  // half-wavelengths: positions closer than this coincide
// A board's pitch is half a wavelength at one design frequency only; positions given in metres
// are half-wavelengths of the configured band centre, e.g. 1.002 for a 77 GHz layout at 77.2 GHz.
// Pitches within 5 % of one half-wavelength count as the azimuth ULA (grating lobes stay outside
// +-60 deg for d <= 1.07 lambda/2 at 60 deg; 5 % keeps inside that).
constexpr double kUlaPitchTolerance = 0.05;

/// Phase centre (half-wavelengths) of the TX antennas of `mask`: their mean (one antenna: itself).
std::pair<double, double> tx_centre(const AntennaGeometry& g, std::uint32_t mask) {
  double h = 0, v = 0;
  int n = 0;
  for (std::size_t t = 0; t < g.tx_h.size(); ++t) {
    if (mask & (1u << t)) {
      h += g.tx_h[t];
      v += g.tx_v[t];
      ++n;
    }
  }
  return n == 0 ? std::pair{0.0, 0.0} : std::pair{h / n, v / n};
}

std::vector<int> enabled(std::uint32_t mask) {
  std::vector<int> out;
  for (int b = 0; b < 32; ++b) {
    if (mask & (1u << b)) out.push_back(b);
  }
  return out;
}

std::string g4(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}
std::string g6(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// By append, not as "literal" + std::string: GCC 12 warns -Wrestrict of that operator+ in Release
// builds (a false positive, GCC bug 105651; see radar_config.cpp).
std::string antennas(std::uint32_t mask, const char* prefix) {
  std::string out;
  for (int b : enabled(mask)) {
    if (!out.empty()) out += '+';
    out.append(prefix).append(std::to_string(b));
  }
  return out;
}

}  // namespace

DerivedFigures derive_figures(const RadarConfig& c) {
  DerivedFigures d{};
  const ProfileConfig& p = c.profile();
  const double fs = p.sample_rate_hz;
  const double slope = p.slope_hz_per_s;
  const int ns = p.num_adc_samples;
  const int m = c.num_slots();
  const int l = c.num_loops();

  d.sample_rate_hz = fs;
  d.sampled_bandwidth_hz = c.sampled_bandwidth_hz();
  d.range_resolution_m = kSpeedOfLight_mps / (2.0 * d.sampled_bandwidth_hz);
  d.range_fft_size = static_cast<int>(std::bit_ceil(static_cast<unsigned>(ns)));
  d.range_bin_m = kSpeedOfLight_mps * fs / (2.0 * slope * d.range_fft_size);
  // A complex ADC sees beat tones in 0..fs (positive frequencies, SIGNAL-MODEL.md); a real one 0..fs/2.
  d.if_bandwidth_hz = c.complex_adc() ? fs : fs / 2.0;
  d.max_range_m = d.if_bandwidth_hz * kSpeedOfLight_mps / (2.0 * slope);
  d.max_beat_frequency_hz = 2.0 * slope * d.max_range_m / kSpeedOfLight_mps;

  d.chirp_period_s = c.chirp_period_s();
  d.wavelength_m = c.wavelength_m();
  d.velocity_resolution_mps = d.wavelength_m / (2.0 * l * m * d.chirp_period_s);
  d.max_velocity_mps = d.wavelength_m / (4.0 * m * d.chirp_period_s);
  d.frame_active_time_s = l * m * d.chirp_period_s;
  d.frame_duty_cycle = d.frame_active_time_s / c.frame.frame_period_s;

  const auto rx = enabled(c.rx_mask);
  for (int s = 0; s < m; ++s) {
    const auto [th, tv] = tx_centre(c.geometry, c.slot_tx_mask(s));
    for (int r : rx) {
      const double rh = static_cast<std::size_t>(r) < c.geometry.rx_h.size() ? c.geometry.rx_h[r] : 0.0;
      const double rv = static_cast<std::size_t>(r) < c.geometry.rx_v.size() ? c.geometry.rx_v[r] : 0.0;
      d.virtual_h.push_back(th + rh);
      d.virtual_v.push_back(tv + rv);
    }
  }
  d.virtual_elements = static_cast<int>(d.virtual_h.size());

  // Rows of equal v; in each, the longest run of distinct h at spacing one half-wavelength.
  std::map<long long, std::vector<double>> rows;  // v in units of kSameSpot
  for (std::size_t i = 0; i < d.virtual_h.size(); ++i) {
    rows[std::llround(d.virtual_v[i] / kSameSpot)].push_back(d.virtual_h[i]);
  }
  d.azimuth_ula_elements = 0;
  for (auto& [vkey, hs] : rows) {
    std::sort(hs.begin(), hs.end());
    hs.erase(std::unique(hs.begin(), hs.end(), [](double a, double b) { return std::fabs(a - b) < kSameSpot; }),
             hs.end());
    int run = hs.empty() ? 0 : 1, best = run;
    for (std::size_t i = 1; i < hs.size(); ++i) {
      run = std::fabs(hs[i] - hs[i - 1] - 1.0) < kUlaPitchTolerance ? run + 1 : 1;
      best = std::max(best, run);
    }
    // Prefer the longer run; on a tie, the row nearer v = 0.
    const double v = static_cast<double>(vkey) * kSameSpot;
    if (best > d.azimuth_ula_elements ||
        (best == d.azimuth_ula_elements && std::fabs(v) < std::fabs(d.azimuth_ula_row_v))) {
      d.azimuth_ula_elements = best;
      d.azimuth_ula_row_v = v;
    }
  }
  for (std::size_t i = 0; i < d.virtual_h.size(); ++i) {
    if (std::fabs(d.virtual_v[i] - d.azimuth_ula_row_v) > kSameSpot) ++d.elevated_elements;
    for (std::size_t j = 0; j < i; ++j) {
      if (std::fabs(d.virtual_h[i] - d.virtual_h[j]) < kSameSpot && std::fabs(d.virtual_v[i] - d.virtual_v[j]) < kSameSpot) {
        ++d.overlapping_elements;
        break;
      }
    }
  }
  return d;
}

std::string format_info(const RadarConfig& c) {
  const DerivedFigures d = derive_figures(c);
  const ProfileConfig& p = c.profile();
  std::ostringstream o;
  const auto row = [&o](const char* label, const std::string& text) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "  %-22s ", label);
    o << buf << text << "\n";
  };
  const char* adc_kind = c.adc_output_fmt == 0 ? "real" : c.adc_output_fmt == 1 ? "complex 1x" : "complex 2x";
  const char* layout = c.bin_layout == BinLayout::kReal          ? "real, one word a sample"
                       : c.bin_layout == BinLayout::kComplex4Lane ? "complex 4-lane (xWR12xx/14xx)"
                                                                  : "complex 2-lane (xWR16xx/18xx/68xx)";
  o << "radar " << c.source << " (board " << c.geometry.board << ")\n";

  o << "chirp\n";
  row("start frequency", g6(p.start_freq_hz / 1e9) + " GHz, slope " + g6(p.slope_hz_per_s / 1e12) + " MHz/us");
  row("timing", "idle " + g6(p.idle_time_s * 1e6) + " us, ADC start " + g6(p.adc_start_time_s * 1e6) +
                    " us, ramp end " + g6(p.ramp_end_time_s * 1e6) + " us, TX start " + g6(p.tx_start_time_s * 1e6) + " us");
  row("sweep", g6(p.slope_hz_per_s * p.ramp_end_time_s / 1e6) + " MHz over the ramp, " +
                   g6(d.sampled_bandwidth_hz / 1e6) + " MHz sampled (B = S Ns / fs)");
  row("ADC", std::to_string(p.num_adc_samples) + " samples at " + g6(p.sample_rate_hz / 1e6) + " Msps, " + adc_kind +
                 ", " + std::to_string(c.hardware.adc_bits) + " bit, window " + g6(p.adc_start_time_s * 1e6) + " .. " +
                 g6((p.adc_start_time_s + p.num_adc_samples / p.sample_rate_hz) * 1e6) + " us");
  row("capture layout", std::string(layout) + (c.bin_layout == BinLayout::kComplex2Lane
                                                   ? (c.sample_swap ? ", Q first" : ", I first")
                                                   : ""));
  row("carrier", g6(c.carrier_at_first_sample_hz() / 1e9) + " GHz at the first sample; wavelength " +
                     g6(d.wavelength_m * 1e3) + " mm at the sampled band centre");

  o << "range\n";
  row("resolution", g6(d.range_resolution_m) + " m (c / 2B, B = " + g6(d.sampled_bandwidth_hz / 1e6) + " MHz)");
  row("bin spacing", g6(d.range_bin_m) + " m (c fs / (2 S N_fft), N_fft = " + std::to_string(d.range_fft_size) + ")");
  row("maximum", g6(d.max_range_m) + " m (beat frequency " + g6(d.max_beat_frequency_hz / 1e6) + " MHz)");
  row("IF bandwidth", g6(d.if_bandwidth_hz / 1e6) + " MHz usable of a " + g6(d.sample_rate_hz / 1e6) + " Msps " +
                          (c.complex_adc() ? "complex ADC (fs)" : "real ADC (fs / 2)"));
  static constexpr double kHpf1_hz[] = {175e3, 235e3, 350e3, 700e3};
  static constexpr double kHpf2_hz[] = {350e3, 700e3, 1.4e6, 2.8e6};
  const double hpf1 = kHpf1_hz[std::clamp(p.hpf1_corner, 0, 3)];
  const double hpf2 = kHpf2_hz[std::clamp(p.hpf2_corner, 0, 3)];
  row("IF high-pass", "HPF1 " + g4(hpf1 / 1e3) + " kHz (" + g4(hpf1 * kSpeedOfLight_mps / (2 * p.slope_hz_per_s)) +
                          " m), HPF2 " + g4(hpf2 / 1e3) + " kHz (" +
                          g4(hpf2 * kSpeedOfLight_mps / (2 * p.slope_hz_per_s)) + " m): weaker below");

  o << "velocity (TDM-MIMO, " << c.num_slots() << " slots x " << c.num_loops() << " loops)\n";
  row("chirp period", g6(d.chirp_period_s * 1e6) + " us (Tc = idle + ramp end); TDM cycle " +
                          g6(c.num_slots() * d.chirp_period_s * 1e6) + " us (M Tc)");
  row("resolution", g6(d.velocity_resolution_mps) + " m/s (lambda / (2 L M Tc))");
  row("maximum", "+-" + g6(d.max_velocity_mps) + " m/s (lambda / (4 M Tc))");

  o << "frame\n";
  row("active time", g6(d.frame_active_time_s * 1e3) + " ms (L M Tc)");
  row("period", g6(c.frame.frame_period_s * 1e3) + " ms, duty cycle " + g4(100 * d.frame_duty_cycle) + " %");
  row("frames", c.frame.num_frames == 0 ? std::string("infinite (0)") : std::to_string(c.frame.num_frames));
  row("cube", std::to_string(c.num_loops()) + " loops x " + std::to_string(c.num_slots()) + " slots x " +
                  std::to_string(c.num_rx()) + " rx x " + std::to_string(c.num_samples()) + " samples = " +
                  g6(8.0 * c.num_loops() * c.num_slots() * c.num_rx() * c.num_samples() / 1e6) + " MB complex64");
  row("clutter removal", c.clutter_removal ? "on" : "off");

  o << "virtual array (positions in half-wavelengths (h, v))\n";
  const auto rx = enabled(c.rx_mask);
  for (int s = 0; s < c.num_slots(); ++s) {
    const std::uint32_t mask = c.slot_tx_mask(s);
    std::string line = antennas(mask, "TX");
    if (std::popcount(mask) > 1) line += " together (phase centre, exact at boresight)";
    line += ":";
    for (std::size_t r = 0; r < rx.size(); ++r) {
      const std::size_t i = static_cast<std::size_t>(s) * rx.size() + r;
      line += " (" + g4(d.virtual_h[i]) + ", " + g4(d.virtual_v[i]) + ")";
    }
    row(("slot " + std::to_string(s)).c_str(), line);
  }
  row("elements", std::to_string(d.virtual_elements) + " virtual (" + std::to_string(c.num_slots()) + " slots x " +
                      std::to_string(rx.size()) + " rx: " + antennas(c.rx_mask, "RX") + ")");
  row("azimuth ULA", std::to_string(d.azimuth_ula_elements) + " elements at half-wavelength spacing (+-5 %, row v = " +
                         g4(d.azimuth_ula_row_v) + ")");
  row("elevated", std::to_string(d.elevated_elements) + " elements off that row" +
                      (d.overlapping_elements ? ", " + std::to_string(d.overlapping_elements) + " overlapping" : ""));

  o << "hardware (radar equation)\n";
  const RadarHardware& h = c.hardware;
  row("TX power", g4(h.tx_power_dbm) + " dBm per antenna, backoff " + g4(p.tx_power_backoff_db) + " dB");
  row("antenna gains", "TX " + g4(h.tx_antenna_gain_dbi) + " dBi, RX " + g4(h.rx_antenna_gain_dbi) + " dBi");
  row("receiver", "noise figure " + g4(h.noise_figure_db) + " dB, system loss " + g4(h.system_loss_db) +
                      " dB, RX gain " + g4(p.rx_gain_db) + " dB");
  const double noise_dbm = 10 * std::log10(kBoltzmann_J_per_K * kT0_K * d.if_bandwidth_hz * 1e3) + h.noise_figure_db;
  row("thermal noise", g4(noise_dbm) + " dBm in " + g4(d.if_bandwidth_hz / 1e6) + " MHz (k T0 F B)");
  row("ADC full scale", g4(h.adc_full_scale_dbm) + " dBm, " + std::to_string(h.adc_bits) + " bit");
  row("phase noise", g4(h.phase_noise_dbc_per_hz) + " dBc/Hz at 1 MHz");

  o << "unused commands (" << c.unused_commands.size() << ")\n";
  for (const auto& u : c.unused_commands) o << "  " << u << "\n";
  return o.str();
}

}  // namespace drn
