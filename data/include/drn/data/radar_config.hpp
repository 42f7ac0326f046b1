#pragma once
// Radar configuration: the TI mmWave CLI commands that define a capture (SIGNAL-MODEL.md), the
// hardware figures a synthesizer needs, and the antenna geometry. Loaded from a TI `.cfg` or a JSON
// radar file and validated once, at load; everything downstream trusts it.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "drn/data/frame_cube.hpp"

namespace drn {

inline constexpr double kSpeedOfLight_mps = 299792458.0;
inline constexpr double kBoltzmann_J_per_K = 1.380649e-23;
inline constexpr double kT0_K = 290.0;

/// `profileCfg`: one chirp profile. Units are SI (the .cfg's GHz, us, MHz/us, ksps converted).
struct ProfileConfig {
  int id = 0;
  double start_freq_hz = 77e9;
  double idle_time_s = 7e-6;
  double adc_start_time_s = 6e-6;
  double ramp_end_time_s = 60e-6;
  double tx_power_backoff_db = 0.0;  ///< profileCfg txOutPower (backoff code, dB)
  int tx_phase_shifter = 0;
  double slope_hz_per_s = 60e12;
  double tx_start_time_s = 0.0;
  int num_adc_samples = 256;
  double sample_rate_hz = 5e6;
  int hpf1_corner = 0;
  int hpf2_corner = 0;
  double rx_gain_db = 30.0;
};

/// `chirpCfg`: chirp indices start..end use profile `profile_id`, with variations, on TX mask.
struct ChirpConfig {
  int start_idx = 0;
  int end_idx = 0;
  int profile_id = 0;
  double start_freq_var_hz = 0.0;
  double slope_var_hz_per_s = 0.0;
  double idle_var_s = 0.0;
  double adc_start_var_s = 0.0;
  std::uint32_t tx_mask = 1;
};

/// `frameCfg`.
struct FrameConfig {
  int chirp_start_idx = 0;
  int chirp_end_idx = 0;
  int num_loops = 128;
  int num_frames = 0;  ///< 0 = infinite in TI's CLI
  double frame_period_s = 0.1;
  int trigger_select = 1;
  double trigger_delay_s = 0.0;
};

/// How the DCA1000 stored the ADC words (SIGNAL-MODEL.md, "TI DCA1000 raw captures").
enum class BinLayout {
  kComplex2Lane,  ///< xWR16xx/18xx/68xx: I0 I1 Q0 Q1 (or Q0 Q1 I0 I1), RX channels non-interleaved
  kComplex4Lane,  ///< xWR12xx/14xx: I(rx0..3) Q(rx0..3) per sample instant
  kReal,          ///< real ADC: one word a sample
};

/// Hardware figures that the .cfg does not carry; needed to synthesize calibrated signals.
struct RadarHardware {
  double tx_power_dbm = 12.0;         ///< per TX antenna, before profileCfg backoff
  double tx_antenna_gain_dbi = 9.0;
  double rx_antenna_gain_dbi = 9.0;
  double noise_figure_db = 14.0;      ///< receiver noise figure F
  double system_loss_db = 3.0;        ///< L_sys in the radar equation
  int adc_bits = 16;                  ///< quantiser bits (words are int16 in the capture)
  double adc_full_scale_dbm = 0.0;    ///< complex sample power (at the ADC, after rx gain) mapping to full scale
  double phase_noise_dbc_per_hz = -95.0;  ///< at 1 MHz offset; used only when enabled in the scene
};

/// Antenna positions in the array frame (h, v), in half-wavelengths of the band-centre wavelength.
struct AntennaGeometry {
  std::string board;  ///< preset name, or "explicit"
  std::vector<double> tx_h, tx_v;  ///< per physical TX antenna
  std::vector<double> rx_h, rx_v;  ///< per physical RX antenna
};

/// Names of the known board presets (for error messages and --help).
std::vector<std::string> known_boards();

/// The antenna geometry of a board preset; `num_rx`/`num_tx` size the generic `ula` preset.
/// Throws ConfigError naming the known boards if `name` is unknown.
AntennaGeometry board_geometry(const std::string& name, int num_tx, int num_rx);

/// A validated radar configuration.
struct RadarConfig {
  std::string source;  ///< file it came from (for messages)
  std::uint32_t rx_mask = 0xF;
  std::uint32_t tx_mask = 0x7;
  int cascading = 0;
  int adc_bits_code = 2;        ///< adcCfg numADCBits: 0 = 12, 1 = 14, 2 = 16 bits
  int adc_output_fmt = 1;       ///< adcCfg: 0 real, 1 complex 1x, 2 complex 2x (image band)
  int adcbuf_output_fmt = 0;    ///< adcbufCfg: 0 complex, 1 real
  int sample_swap = 0;          ///< adcbufCfg: 0 I first, 1 Q first (SIGNAL-MODEL.md)
  int chan_interleave = 1;      ///< adcbufCfg: 1 non-interleaved (only value supported for .bin)
  int chirp_threshold = 1;
  bool clutter_removal = false; ///< clutterRemoval enabled
  std::vector<ProfileConfig> profiles;
  std::vector<ChirpConfig> chirps;
  FrameConfig frame;
  BinLayout bin_layout = BinLayout::kComplex2Lane;  ///< from the .cfg, overridable
  RadarHardware hardware;
  AntennaGeometry geometry;
  std::vector<std::string> unused_commands;  ///< .cfg commands accepted but not used, "line N: cmd"

  // ---- derived, all SI ----
  const ProfileConfig& profile() const;       ///< the profile used by the frame's chirps
  int num_rx() const;                         ///< enabled RX channels
  int num_slots() const;                      ///< TDM chirp slots per loop (frameCfg end-start+1)
  int num_loops() const { return frame.num_loops; }
  int num_samples() const { return profile().num_adc_samples; }
  bool complex_adc() const { return adc_output_fmt != 0; }
  CubeShape cube_shape() const;
  /// TX mask of slot m (0-based within the frame), from chirpCfg.
  std::uint32_t slot_tx_mask(int slot) const;
  double chirp_period_s() const;              ///< Tc = idle + ramp end
  double wavelength_m() const;                ///< centre of the sampled band (SIGNAL-MODEL.md)
  double carrier_at_first_sample_hz() const;  ///< f_a = f0 + S t_adc
  double sampled_bandwidth_hz() const;        ///< B = S Ns / fs
};

/// Parse a TI mmWave CLI .cfg. Throws ConfigError naming file, line, value and what was expected.
/// Reads channelCfg, adcCfg, adcbufCfg, profileCfg (several), chirpCfg (several), frameCfg and
/// clutterRemoval (SDK 3.x argument lists; the SDK 1.x forms of adcbufCfg and clutterRemoval
/// too), converting GHz, us, MHz/us, ksps, MHz and ms to SI. Other commands are listed in
/// unused_commands; a near-miss of a used command name, dfeDataOutputMode other than 1,
/// advFrameCfg/subFrameCfg and an enabled bpmCfg are errors. Sets bin_layout (real ADC: kReal;
/// complex: kComplex2Lane, or kComplex4Lane when ChanInterleave is 0), hardware.adc_bits, and the
/// default board's geometry (awr1843boost); validates everything (limits in radar_config.cpp).
RadarConfig load_ti_cfg(const std::filesystem::path& path);
RadarConfig parse_ti_cfg(const std::string& text, const std::string& source_name);

/// Parse a JSON radar file (same fields plus hardware and optional explicit antenna positions;
/// schema at the top of radar_json.cpp and configs/awr1843_drone.json). Errors name the key path
/// (e.g. "radar.json: key profile.slope_hz_per_s: expected a number, got \"abc\""); unknown and
/// repeated keys are errors; validation is the .cfg reader's.
RadarConfig load_radar_json(const std::filesystem::path& path);

/// Parse JSON radar text (as load_radar_json; `source_name` names it in messages).
RadarConfig parse_radar_json(const std::string& text, const std::string& source_name);

/// Write a JSON radar file that load_radar_json reads back to the same configuration (geometry as
/// the board name for a preset, else explicit positions in half-wavelengths).
std::string to_radar_json(const RadarConfig& config);

/// Load by extension (.cfg or .json) and apply `board` (preset name) when given; a JSON file's
/// explicit geometry wins unless a board is named. Default board when neither: awr1843boost when
/// the masks fit it, else ula.
RadarConfig load_radar(const std::filesystem::path& path, const std::optional<std::string>& board = {});

/// Write a .cfg that load_ti_cfg reads back to the same capture-relevant fields, bit for bit
/// (numbers in TI's units, plain notation, the shortest text that reads back exactly). Hardware
/// figures and antenna positions are not part of a .cfg (use to_radar_json for those).
std::string to_ti_cfg(const RadarConfig& config);

/// Figures derived from a configuration, as printed by `drn info`.
struct DerivedFigures {
  double range_resolution_m;
  double max_range_m;               ///< from the ADC bandwidth (complex: fs, real: fs/2)
  double velocity_resolution_mps;   ///< lambda / (2 L M Tc)
  double max_velocity_mps;          ///< +- lambda / (4 M Tc), TDM-aware
  double max_beat_frequency_hz;     ///< beat tone of max_range_m
  double if_bandwidth_hz;           ///< usable IF bandwidth of the ADC (complex fs, real fs/2)
  double frame_active_time_s;       ///< L M Tc
  double frame_duty_cycle;          ///< active / period
  int virtual_elements;
  int azimuth_ula_elements;         ///< longest run in one row at half-wavelength pitch (+-5 %)
  std::vector<double> virtual_h, virtual_v;  ///< in half-wavelengths, slot-major, then rx
  // ---- added with the config reader (additive) ----
  double sampled_bandwidth_hz = 0;  ///< B = S Ns / fs; range_resolution_m = c / (2 B)
  int range_fft_size = 0;           ///< N_fft: Ns rounded up to a power of two
  double range_bin_m = 0;           ///< c fs / (2 S N_fft), the spacing of range bins
  double chirp_period_s = 0;        ///< Tc = idle + ramp end
  double wavelength_m = 0;          ///< centre of the sampled band
  double sample_rate_hz = 0;        ///< ADC rate fs
  double azimuth_ula_row_v = 0;     ///< v (half-wavelengths) of the row holding the azimuth ULA
  int elevated_elements = 0;        ///< virtual elements off that row
  int overlapping_elements = 0;     ///< virtual elements at the same position as an earlier one
};
DerivedFigures derive_figures(const RadarConfig& config);
std::string format_info(const RadarConfig& config);

}  // namespace drn
