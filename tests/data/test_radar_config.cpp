// Radar configuration: TI .cfg and JSON readers, validation, writers, derived figures, drn info.
// Expected values are computed here by hand from SIGNAL-MODEL.md's formulas and the .cfg's numbers,
// never taken from the code under test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"
#include "run_drn.hpp"
#include "test_files.hpp"

namespace {

using drn::ConfigError;
using drn::RadarConfig;

constexpr double c0 = 299792458.0;
const std::string kDefaultCfg = "configs/awr1843_drone.cfg";

// The derived figures are a few floating-point operations on the same inputs, each rounded to
// 0.5 ulp (1.1e-16 relative): ten such operations stay below 2e-15; 1e-13 leaves headroom for a
// different but equivalent order of operations.
constexpr double kRel = 1e-13;
#define EXPECT_REL(actual, expected) EXPECT_NEAR((actual), (expected), kRel * std::fabs(expected))

using drn::test::read_file;

// A minimal valid configuration that each invalid-input test breaks in one place. Line numbers
// matter for the messages: line 1 channelCfg ... line 8 frameCfg.
const char* const kBase =
    "channelCfg 15 7 0\n"                                     // 1
    "adcCfg 2 1\n"                                            // 2
    "adcbufCfg -1 0 1 1 1\n"                                  // 3
    "profileCfg 0 77 7 6 60 0 0 20 1 256 5000 0 0 30\n"      // 4
    "chirpCfg 0 0 0 0 0 0 0 1\n"                              // 5
    "chirpCfg 1 1 0 0 0 0 0 4\n"                              // 6
    "chirpCfg 2 2 0 0 0 0 0 2\n"                              // 7
    "frameCfg 0 2 64 0 50 1 0\n";                             // 8

std::string replace_line(std::string text, int line, const std::string& replacement) {
  std::istringstream in(text);
  std::string out, l;
  int n = 0;
  while (std::getline(in, l)) {
    ++n;
    out += (n == line ? replacement : l) + "\n";
  }
  return out;
}

/// The ConfigError message of parsing `text`, or a test failure when it parses.
std::string error_of(const std::string& text) {
  try {
    drn::parse_ti_cfg(text, "bad.cfg");
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError for:\n" << text;
  return {};
}

std::string json_error_of(const std::string& text) {
  try {
    drn::parse_radar_json(text, "radar.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError for:\n" << text;
  return {};
}

#define EXPECT_HAS(haystack, needle) EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack)

/// Every capture-relevant field, plus hardware and geometry when asked.
void expect_same(const RadarConfig& a, const RadarConfig& b, bool with_hardware_and_geometry) {
  EXPECT_EQ(a.rx_mask, b.rx_mask);
  EXPECT_EQ(a.tx_mask, b.tx_mask);
  EXPECT_EQ(a.cascading, b.cascading);
  EXPECT_EQ(a.adc_bits_code, b.adc_bits_code);
  EXPECT_EQ(a.adc_output_fmt, b.adc_output_fmt);
  EXPECT_EQ(a.adcbuf_output_fmt, b.adcbuf_output_fmt);
  EXPECT_EQ(a.sample_swap, b.sample_swap);
  EXPECT_EQ(a.chan_interleave, b.chan_interleave);
  EXPECT_EQ(a.chirp_threshold, b.chirp_threshold);
  EXPECT_EQ(a.clutter_removal, b.clutter_removal);
  EXPECT_EQ(a.bin_layout, b.bin_layout);
  ASSERT_EQ(a.profiles.size(), b.profiles.size());
  for (std::size_t i = 0; i < a.profiles.size(); ++i) {
    const auto &p = a.profiles[i], &q = b.profiles[i];
    EXPECT_EQ(p.id, q.id);
    EXPECT_EQ(p.start_freq_hz, q.start_freq_hz);
    EXPECT_EQ(p.idle_time_s, q.idle_time_s);
    EXPECT_EQ(p.adc_start_time_s, q.adc_start_time_s);
    EXPECT_EQ(p.ramp_end_time_s, q.ramp_end_time_s);
    EXPECT_EQ(p.tx_power_backoff_db, q.tx_power_backoff_db);
    EXPECT_EQ(p.tx_phase_shifter, q.tx_phase_shifter);
    EXPECT_EQ(p.slope_hz_per_s, q.slope_hz_per_s);
    EXPECT_EQ(p.tx_start_time_s, q.tx_start_time_s);
    EXPECT_EQ(p.num_adc_samples, q.num_adc_samples);
    EXPECT_EQ(p.sample_rate_hz, q.sample_rate_hz);
    EXPECT_EQ(p.hpf1_corner, q.hpf1_corner);
    EXPECT_EQ(p.hpf2_corner, q.hpf2_corner);
    EXPECT_EQ(p.rx_gain_db, q.rx_gain_db);
  }
  ASSERT_EQ(a.chirps.size(), b.chirps.size());
  for (std::size_t i = 0; i < a.chirps.size(); ++i) {
    const auto &p = a.chirps[i], &q = b.chirps[i];
    EXPECT_EQ(p.start_idx, q.start_idx);
    EXPECT_EQ(p.end_idx, q.end_idx);
    EXPECT_EQ(p.profile_id, q.profile_id);
    EXPECT_EQ(p.tx_mask, q.tx_mask);
    EXPECT_EQ(p.start_freq_var_hz, q.start_freq_var_hz);
    EXPECT_EQ(p.slope_var_hz_per_s, q.slope_var_hz_per_s);
    EXPECT_EQ(p.idle_var_s, q.idle_var_s);
    EXPECT_EQ(p.adc_start_var_s, q.adc_start_var_s);
  }
  EXPECT_EQ(a.frame.chirp_start_idx, b.frame.chirp_start_idx);
  EXPECT_EQ(a.frame.chirp_end_idx, b.frame.chirp_end_idx);
  EXPECT_EQ(a.frame.num_loops, b.frame.num_loops);
  EXPECT_EQ(a.frame.num_frames, b.frame.num_frames);
  EXPECT_EQ(a.frame.frame_period_s, b.frame.frame_period_s);
  EXPECT_EQ(a.frame.trigger_select, b.frame.trigger_select);
  EXPECT_EQ(a.frame.trigger_delay_s, b.frame.trigger_delay_s);
  EXPECT_EQ(a.hardware.adc_bits, b.hardware.adc_bits);
  if (with_hardware_and_geometry) {
    EXPECT_EQ(a.hardware.tx_power_dbm, b.hardware.tx_power_dbm);
    EXPECT_EQ(a.hardware.tx_antenna_gain_dbi, b.hardware.tx_antenna_gain_dbi);
    EXPECT_EQ(a.hardware.rx_antenna_gain_dbi, b.hardware.rx_antenna_gain_dbi);
    EXPECT_EQ(a.hardware.noise_figure_db, b.hardware.noise_figure_db);
    EXPECT_EQ(a.hardware.system_loss_db, b.hardware.system_loss_db);
    EXPECT_EQ(a.hardware.adc_full_scale_dbm, b.hardware.adc_full_scale_dbm);
    EXPECT_EQ(a.hardware.phase_noise_dbc_per_hz, b.hardware.phase_noise_dbc_per_hz);
    EXPECT_EQ(a.geometry.board, b.geometry.board);
    EXPECT_EQ(a.geometry.tx_h, b.geometry.tx_h);
    EXPECT_EQ(a.geometry.tx_v, b.geometry.tx_v);
    EXPECT_EQ(a.geometry.rx_h, b.geometry.rx_h);
    EXPECT_EQ(a.geometry.rx_v, b.geometry.rx_v);
  }
}

// ---------------------------------------------------------------------------------------------
// The default configuration and its derived figures

TEST(TiCfg, DefaultConfigFieldsInSiUnits) {
  const RadarConfig c = drn::load_ti_cfg(kDefaultCfg);
  // profileCfg 0 77 10 5 32 0 0 10 1 256 10000 0 0 30
  ASSERT_EQ(c.profiles.size(), 1u);
  const auto& p = c.profile();
  EXPECT_DOUBLE_EQ(p.start_freq_hz, 77e9);
  EXPECT_DOUBLE_EQ(p.idle_time_s, 10e-6);
  EXPECT_DOUBLE_EQ(p.adc_start_time_s, 5e-6);
  EXPECT_DOUBLE_EQ(p.ramp_end_time_s, 32e-6);
  EXPECT_DOUBLE_EQ(p.slope_hz_per_s, 10e12);
  EXPECT_DOUBLE_EQ(p.tx_start_time_s, 1e-6);
  EXPECT_EQ(p.num_adc_samples, 256);
  EXPECT_DOUBLE_EQ(p.sample_rate_hz, 10e6);
  EXPECT_DOUBLE_EQ(p.rx_gain_db, 30);
  EXPECT_EQ(c.rx_mask, 15u);
  EXPECT_EQ(c.tx_mask, 7u);
  EXPECT_EQ(c.num_rx(), 4);
  EXPECT_EQ(c.num_slots(), 3);
  EXPECT_EQ(c.slot_tx_mask(0), 1u);
  EXPECT_EQ(c.slot_tx_mask(1), 4u);
  EXPECT_EQ(c.slot_tx_mask(2), 2u);
  EXPECT_EQ(c.num_loops(), 128);
  EXPECT_DOUBLE_EQ(c.frame.frame_period_s, 0.1);
  EXPECT_TRUE(c.complex_adc());
  EXPECT_EQ(c.bin_layout, drn::BinLayout::kComplex2Lane);
  EXPECT_EQ(c.sample_swap, 1);  // adcbufCfg -1 0 1 1 1: Q first
  EXPECT_FALSE(c.clutter_removal);
  EXPECT_EQ(c.hardware.adc_bits, 16);
  EXPECT_EQ(c.geometry.board, "awr1843boost");
  const drn::CubeShape s = c.cube_shape();
  EXPECT_EQ(s.loops, 128u);
  EXPECT_EQ(s.slots, 3u);
  EXPECT_EQ(s.rx, 4u);
  EXPECT_EQ(s.samples, 256u);
  const std::vector<std::string> unused{"line 4: sensorStop", "line 5: flushCfg", "line 6: dfeDataOutputMode",
                                        "line 15: lowPower",  "line 16: guiMonitor", "line 17: cfarCfg",
                                        "line 18: cfarCfg",   "line 20: sensorStart"};
  EXPECT_EQ(c.unused_commands, unused);
}

TEST(TiCfg, DefaultConfigDerivedFiguresMatchHandFormulas) {
  const RadarConfig c = drn::load_ti_cfg(kDefaultCfg);
  const drn::DerivedFigures d = drn::derive_figures(c);
  // By hand from the .cfg: S = 10 MHz/us, Ns = 256, fs = 10 Msps, t_adc = 5 us, f0 = 77 GHz,
  // Tc = 10 + 32 us, M = 3 slots, L = 128 loops, period 100 ms, complex ADC.
  const double S = 10e12, fs = 10e6, Ns = 256, tadc = 5e-6, f0 = 77e9, Tc = 42e-6, M = 3, L = 128;
  const double B = S * Ns / fs;                                  // 256 MHz
  const double lambda = c0 / (f0 + S * (tadc + Ns / (2 * fs)));  // centre of the sampled band
  EXPECT_REL(d.sampled_bandwidth_hz, 256e6);
  EXPECT_REL(d.range_resolution_m, c0 / (2 * B));
  EXPECT_EQ(d.range_fft_size, 256);
  EXPECT_REL(d.range_bin_m, c0 * fs / (2 * S * 256));
  EXPECT_REL(d.if_bandwidth_hz, fs);                // complex: the whole 0..fs
  EXPECT_REL(d.max_range_m, fs * c0 / (2 * S));     // f_b = 2 S R / c = fs
  EXPECT_REL(d.max_beat_frequency_hz, fs);
  EXPECT_REL(d.chirp_period_s, Tc);
  EXPECT_REL(d.wavelength_m, lambda);
  EXPECT_REL(c.wavelength_m(), lambda);
  EXPECT_REL(c.carrier_at_first_sample_hz(), f0 + S * tadc);
  EXPECT_REL(d.velocity_resolution_mps, lambda / (2 * L * M * Tc));
  EXPECT_REL(d.max_velocity_mps, lambda / (4 * M * Tc));
  EXPECT_REL(d.frame_active_time_s, L * M * Tc);
  EXPECT_REL(d.frame_duty_cycle, L * M * Tc / 0.1);
  // The .cfg's own comment quotes these rounded to the digits shown: 0.586 m, 150 m, +-7.7 m/s,
  // 0.12 m/s: each within half a unit of its last digit.
  EXPECT_NEAR(d.range_resolution_m, 0.586, 0.0005);
  EXPECT_NEAR(d.max_range_m, 150, 0.5);
  EXPECT_NEAR(d.max_velocity_mps, 7.7, 0.05);
  EXPECT_NEAR(d.velocity_resolution_mps, 0.12, 0.005);

  // Virtual array (SIGNAL-MODEL.md, awr1843boost): slots TX0, TX2, TX1 over RX0..3.
  const std::vector<double> h{0, 1, 2, 3, 4, 5, 6, 7, 2, 3, 4, 5};
  const std::vector<double> v{0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1};
  EXPECT_EQ(d.virtual_h, h);
  EXPECT_EQ(d.virtual_v, v);
  EXPECT_EQ(d.virtual_elements, 12);
  EXPECT_EQ(d.azimuth_ula_elements, 8);
  EXPECT_EQ(d.azimuth_ula_row_v, 0.0);
  EXPECT_EQ(d.elevated_elements, 4);
  EXPECT_EQ(d.overlapping_elements, 0);
}

TEST(TiCfg, RealAdcHalvesTheIfBandwidth) {
  std::string text = replace_line(kBase, 2, "adcCfg 2 0");
  text = replace_line(text, 3, "adcbufCfg -1 1 0 1 1");
  const RadarConfig c = drn::parse_ti_cfg(text, "real.cfg");
  EXPECT_FALSE(c.complex_adc());
  EXPECT_EQ(c.bin_layout, drn::BinLayout::kReal);
  const auto d = drn::derive_figures(c);
  // profileCfg: S = 20 MHz/us, fs = 5 Msps; a real ADC sees 0..fs/2.
  EXPECT_REL(d.if_bandwidth_hz, 2.5e6);
  EXPECT_REL(d.max_range_m, 2.5e6 * c0 / (2 * 20e12));
}

TEST(TiCfg, UlaBoardGivesFilledVirtualArray) {
  const RadarConfig c = drn::load_radar(kDefaultCfg, std::string("ula"));
  EXPECT_EQ(c.geometry.board, "ula");
  const auto d = drn::derive_figures(c);
  // ula: RX r at (r, 0), TX k at (4k, 0); slots TX0, TX2, TX1.
  const std::vector<double> h{0, 1, 2, 3, 8, 9, 10, 11, 4, 5, 6, 7};
  EXPECT_EQ(d.virtual_h, h);
  EXPECT_EQ(d.azimuth_ula_elements, 12);
  EXPECT_EQ(d.elevated_elements, 0);
}

TEST(Boards, PresetsFollowSignalModel) {
  const auto a = drn::board_geometry("awr1843boost", 3, 4);
  EXPECT_EQ(a.rx_h, (std::vector<double>{0, 1, 2, 3}));
  EXPECT_EQ(a.rx_v, (std::vector<double>{0, 0, 0, 0}));
  EXPECT_EQ(a.tx_h, (std::vector<double>{0, 2, 4}));
  EXPECT_EQ(a.tx_v, (std::vector<double>{0, 1, 0}));
  const auto u = drn::board_geometry("ula", 2, 3);
  EXPECT_EQ(u.rx_h, (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(u.tx_h, (std::vector<double>{0, 3}));
  try {
    drn::board_geometry("awr9999", 3, 4);
    FAIL() << "unknown board accepted";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_HAS(m, "awr9999");
    for (const auto& b : drn::known_boards()) EXPECT_HAS(m, b);
  }
}

// ---------------------------------------------------------------------------------------------
// Unit conversions, several profiles and chirps, SDK variants

TEST(TiCfg, UnitConversionsToSi) {
  const std::string text =
      "% fractional values in every converted unit\n"
      "channelCfg 15 5 0\n"
      "adcCfg 1 2\n"
      "adcbufCfg -1 0 0 1 2\n"
      "profileCfg 1 77.25 7.25 6.5 58.75 3 0 29.982 2.5 200 4000 1 2 36\n"
      "chirpCfg 0 1 1 0 0 0 0 1\n"
      "chirpCfg 2 3 1 0 0 0 0 4\n"
      "frameCfg 0 3 32 10 33.25 1 1.5\n"
      "clutterRemoval -1 1\n";
  const RadarConfig c = drn::parse_ti_cfg(text, "units.cfg");
  const auto& p = c.profile();
  EXPECT_EQ(p.id, 1);
  EXPECT_DOUBLE_EQ(p.start_freq_hz, 77.25e9);     // GHz
  EXPECT_DOUBLE_EQ(p.idle_time_s, 7.25e-6);       // us
  EXPECT_DOUBLE_EQ(p.adc_start_time_s, 6.5e-6);
  EXPECT_DOUBLE_EQ(p.ramp_end_time_s, 58.75e-6);
  EXPECT_DOUBLE_EQ(p.tx_power_backoff_db, 3);
  EXPECT_DOUBLE_EQ(p.slope_hz_per_s, 29.982e12);  // MHz/us = 1e12 Hz/s
  EXPECT_DOUBLE_EQ(p.tx_start_time_s, 2.5e-6);
  EXPECT_EQ(p.num_adc_samples, 200);
  EXPECT_DOUBLE_EQ(p.sample_rate_hz, 4e6);        // ksps
  EXPECT_EQ(p.hpf1_corner, 1);
  EXPECT_EQ(p.hpf2_corner, 2);
  EXPECT_DOUBLE_EQ(p.rx_gain_db, 36);
  EXPECT_DOUBLE_EQ(c.frame.frame_period_s, 33.25e-3);  // ms
  EXPECT_DOUBLE_EQ(c.frame.trigger_delay_s, 1.5e-3);
  EXPECT_EQ(c.frame.num_frames, 10);
  EXPECT_EQ(c.num_slots(), 4);
  EXPECT_EQ(c.slot_tx_mask(1), 1u);
  EXPECT_EQ(c.slot_tx_mask(2), 4u);
  EXPECT_EQ(c.adc_output_fmt, 2);  // complex 2x
  EXPECT_EQ(c.hardware.adc_bits, 14);
  EXPECT_EQ(c.sample_swap, 0);
  EXPECT_EQ(c.chirp_threshold, 2);
  EXPECT_TRUE(c.clutter_removal);
  EXPECT_TRUE(c.unused_commands.empty());
  // Ns = 200 is padded to a 256-point range FFT: bin spacing c fs / (2 S 256).
  const auto d = drn::derive_figures(c);
  EXPECT_EQ(d.range_fft_size, 256);
  EXPECT_REL(d.range_bin_m, c0 * 4e6 / (2 * 29.982e12 * 256));
  EXPECT_REL(d.range_resolution_m, c0 / (2 * 29.982e12 * 200 / 4e6));
}

TEST(TiCfg, SeveralProfilesAndOffsetFrameChirps) {
  const std::string text =
      "channelCfg 15 7 0\nadcCfg 2 1\nadcbufCfg -1 0 1 1 1\n"
      "profileCfg 0 77 7 6 60 0 0 20 1 256 5000 0 0 30\n"
      "profileCfg 2 60 8 6 60 0 0 40 1 128 5000 0 0 30\n"  // 60 GHz band, 2.4 GHz sweep
      "chirpCfg 0 1 0 0 0 0 0 1\n"
      "chirpCfg 4 4 2 0 0 0 0 1\n"
      "chirpCfg 5 5 2 0 0 0 0 2\n"
      "frameCfg 4 5 16 0 40 1 0\n";
  const RadarConfig c = drn::parse_ti_cfg(text, "multi.cfg");
  ASSERT_EQ(c.profiles.size(), 2u);
  EXPECT_EQ(c.profile().id, 2);  // the frame's chirps 4..5 use profile 2
  EXPECT_EQ(c.num_samples(), 128);
  EXPECT_EQ(c.num_slots(), 2);
  EXPECT_EQ(c.slot_tx_mask(0), 1u);
  EXPECT_EQ(c.slot_tx_mask(1), 2u);
  EXPECT_REL(c.chirp_period_s(), 68e-6);
}

TEST(TiCfg, SdkOneForms) {
  // SDK 1.x (xWR14xx) writes adcbufCfg without subFrameIdx and clutterRemoval with one argument;
  // ChanInterleave 0 is the xWR14xx interleaved (4-lane) layout.
  std::string text = replace_line(kBase, 3, "adcbufCfg 0 0 0 1");
  text += "clutterRemoval 1\n";
  const RadarConfig c = drn::parse_ti_cfg(text, "sdk1.cfg");
  EXPECT_EQ(c.chan_interleave, 0);
  EXPECT_EQ(c.bin_layout, drn::BinLayout::kComplex4Lane);
  EXPECT_TRUE(c.clutter_removal);
}

TEST(TiCfg, CommentsWhitespaceAndCrLf) {
  std::string text = "% header\r\n\r\n   \t\r\n";
  std::istringstream in(kBase);
  for (std::string l; std::getline(in, l);) text += "  " + l + "   % trailing comment\r\n";
  const RadarConfig c = drn::parse_ti_cfg(text, "crlf.cfg");
  EXPECT_EQ(c.num_slots(), 3);
  EXPECT_DOUBLE_EQ(c.profile().slope_hz_per_s, 20e12);
}

// ---------------------------------------------------------------------------------------------
// Invalid input: every class gives one ConfigError naming the file, the line, the value and
// what was expected.

TEST(TiCfgErrors, NonNumericArgument) {
  const auto m = error_of(replace_line(kBase, 4, "profileCfg 0 77 7 6 60 0 0 abc 1 256 5000 0 0 30"));
  EXPECT_HAS(m, "bad.cfg line 4");
  EXPECT_HAS(m, "freqSlopeConst");
  EXPECT_HAS(m, "\"abc\"");
  EXPECT_HAS(m, "expected a finite number in MHz/us");
}

TEST(TiCfgErrors, NonIntegerAndNonFinite) {
  EXPECT_HAS(error_of(replace_line(kBase, 4, "profileCfg 0 77 7 6 60 0 0 20 1 256.5 5000 0 0 30")),
             "line 4: profileCfg argument 10 (numAdcSamples) = \"256.5\": expected an integer");
  EXPECT_HAS(error_of(replace_line(kBase, 4, "profileCfg 0 nan 7 6 60 0 0 20 1 256 5000 0 0 30")), "\"nan\"");
  EXPECT_HAS(error_of(replace_line(kBase, 4, "profileCfg 0 inf 7 6 60 0 0 20 1 256 5000 0 0 30")), "\"inf\"");
}

TEST(TiCfgErrors, WrongArgumentCount) {
  const auto m = error_of(replace_line(kBase, 4, "profileCfg 0 77 7 6 60 0 0 20 1 256 5000 0 0"));
  EXPECT_HAS(m, "bad.cfg line 4: profileCfg has 13 arguments, expected 14");
  EXPECT_HAS(error_of(replace_line(kBase, 5, "chirpCfg 0 0 0 0 0 0 1")), "line 5: chirpCfg has 7 arguments, expected 8");
  EXPECT_HAS(error_of(replace_line(kBase, 8, "frameCfg 0 2 64 0 50 1")), "line 8: frameCfg has 6 arguments, expected 7");
  EXPECT_HAS(error_of(replace_line(kBase, 1, "channelCfg 15 7")), "line 1: channelCfg has 2 arguments, expected 3");
  EXPECT_HAS(error_of(replace_line(kBase, 2, "adcCfg 2")), "line 2: adcCfg has 1 argument, expected 2");
  EXPECT_HAS(error_of(replace_line(kBase, 3, "adcbufCfg -1 0 1 1 1 1")), "line 3: adcbufCfg has 6 arguments, expected 5");
  EXPECT_HAS(error_of(std::string(kBase) + "clutterRemoval -1 0 0\n"), "line 9: clutterRemoval has 3 arguments, expected 2");
}

TEST(TiCfgErrors, SweepBeyondFourGigahertz) {
  // 100 MHz/us x 60 us = 6 GHz.
  const auto m = error_of(replace_line(kBase, 4, "profileCfg 0 77 7 6 60 0 0 100 1 256 5000 0 0 30"));
  EXPECT_HAS(m, "bad.cfg line 4: profileCfg argument 8 (freqSlopeConst)");
  EXPECT_HAS(m, "100 MHz/us x ramp end 60 us = 6 GHz");
  EXPECT_HAS(m, "at most 4 GHz");
}

TEST(TiCfgErrors, ChirpLeavesTheBand) {
  // From 80 GHz, 50 MHz/us x 40 us = 2 GHz ends at 82 GHz, outside 76-81 GHz.
  const auto m = error_of(replace_line(kBase, 4, "profileCfg 0 80 7 6 40 0 0 50 1 128 5000 0 0 30"));
  EXPECT_HAS(m, "line 4");
  EXPECT_HAS(m, "ends at 82 GHz");
  EXPECT_HAS(m, "76-81 GHz");
  const auto s = error_of(replace_line(kBase, 4, "profileCfg 0 70 7 6 60 0 0 20 1 256 5000 0 0 30"));
  EXPECT_HAS(s, "line 4: profileCfg argument 2 (startFreq)");
  EXPECT_HAS(s, "70 GHz");
  EXPECT_HAS(s, "76..81 GHz");
}

TEST(TiCfgErrors, SlopeSampleCountAndRateLimits) {
  EXPECT_HAS(error_of(replace_line(kBase, 4, "profileCfg 0 77 7 6 60 0 0 -20 1 256 5000 0 0 30")),
             "slope -20 MHz/us: expected 0 < slope <= 100 MHz/us");
  EXPECT_HAS(error_of(replace_line(kBase, 4, "profileCfg 0 77 7 6 60 0 0 20 1 1 5000 0 0 30")),
             "argument 10 (numAdcSamples): numAdcSamples 1: expected 2..2048");
  EXPECT_HAS(error_of(replace_line(kBase, 4, "profileCfg 0 77 7 6 60 0 0 20 1 256 30000 0 0 30")),
             "sample rate 30 Msps: expected 0 < rate <= 25 Msps");
}

TEST(TiCfgErrors, AdcWindowLongerThanRamp) {
  // 10 us + 256 / 5 Msps = 61.2 us > 60 us.
  const auto m = error_of(replace_line(kBase, 4, "profileCfg 0 77 7 10 60 0 0 20 1 256 5000 0 0 30"));
  EXPECT_HAS(m, "bad.cfg line 4: profileCfg argument 5 (rampEndTime)");
  EXPECT_HAS(m, "61.2 us");
  EXPECT_HAS(m, "ramp end 60 us");
}

TEST(TiCfgErrors, ChirpIndicesOutOfRange) {
  EXPECT_HAS(error_of(replace_line(kBase, 8, "frameCfg 0 3 64 0 50 1 0")),
             "line 8: frameCfg argument 2 (chirpEndIndex): frame chirps 0..3 include chirp 3, which no chirpCfg defines");
  EXPECT_HAS(error_of(replace_line(kBase, 8, "frameCfg 2 1 64 0 50 1 0")),
             "line 8: frameCfg argument 2 (chirpEndIndex): chirp end index 1: expected 2..511");
  EXPECT_HAS(error_of(replace_line(kBase, 6, "chirpCfg 1 0 0 0 0 0 0 4")),
             "line 6: chirpCfg argument 2 (chirpEndIndex): chirp end index 0: expected 1..511");
  EXPECT_HAS(error_of(replace_line(kBase, 6, "chirpCfg 1 1 5 0 0 0 0 4")),
             "line 6: chirpCfg argument 3 (profileIdentifier): profile 5 does not exist");
  EXPECT_HAS(error_of(replace_line(kBase, 6, "chirpCfg 0 1 0 0 0 0 0 4")), "overlap chirps 0..0 defined at bad.cfg line 5");
  EXPECT_HAS(error_of(replace_line(kBase, 8, "frameCfg 0 512 64 0 50 1 0")), "chirp end index 512: expected 0..511");
}

TEST(TiCfgErrors, TxMasksNamingAbsentAntennas) {
  // channelCfg enables TX0 and TX2 only; chirp slot 2 asks for TX1.
  const auto m = error_of(replace_line(kBase, 1, "channelCfg 15 5 0"));
  EXPECT_HAS(m, "bad.cfg line 7: chirpCfg argument 8 (txAntennaEnableMask)");
  EXPECT_HAS(m, "txMask 2 (TX1)");
  EXPECT_HAS(m, "channelCfg txMask 5 (TX0+TX2)");
  // A single-chip xWR has TX0..TX2 and RX0..RX3.
  EXPECT_HAS(error_of(replace_line(kBase, 7, "chirpCfg 2 2 0 0 0 0 0 8")),
             "line 7: chirpCfg argument 8 (txAntennaEnableMask) = 8: expected 0..7 (single-chip xWR: TX0..TX2)");
  EXPECT_HAS(error_of(replace_line(kBase, 1, "channelCfg 31 7 0")), "line 1: channelCfg argument 1 (rxChannelEn) = 31: expected 0..15");
  EXPECT_HAS(error_of(replace_line(kBase, 7, "chirpCfg 2 2 0 0 0 0 0 0")), "line 7: chirpCfg argument 8 (txAntennaEnableMask): txMask 0");
}

TEST(TiCfgErrors, RxMaskZeroAndCascading) {
  EXPECT_HAS(error_of(replace_line(kBase, 1, "channelCfg 0 7 0")),
             "bad.cfg line 1: channelCfg argument 1 (rxChannelEn): rxMask 0 enables no receiver");
  EXPECT_HAS(error_of(replace_line(kBase, 1, "channelCfg 15 7 1")), "argument 3 (cascading): cascading 1: expected 0");
}

TEST(TiCfgErrors, LoopsFramesAndPeriod) {
  EXPECT_HAS(error_of(replace_line(kBase, 8, "frameCfg 0 2 0 0 50 1 0")),
             "line 8: frameCfg argument 3 (numberOfLoops): numLoops 0: expected 1..255");
  EXPECT_HAS(error_of(replace_line(kBase, 8, "frameCfg 0 2 256 0 50 1 0")), "numLoops 256: expected 1..255");
  EXPECT_HAS(error_of(replace_line(kBase, 8, "frameCfg 0 2 64 70000 50 1 0")), "numFrames 70000");
  // 255 loops x 3 chirps x 67 us = 51.255 ms > 50 ms.
  const auto m = error_of(replace_line(kBase, 8, "frameCfg 0 2 255 0 50 1 0"));
  EXPECT_HAS(m, "line 8: frameCfg argument 5 (framePeriodicity)");
  EXPECT_HAS(m, "51.255 ms");
  EXPECT_HAS(error_of(replace_line(kBase, 8, "frameCfg 0 2 64 0 50 3 0")), "triggerSelect 3");
}

TEST(TiCfgErrors, AdcFormatsMustAgree) {
  EXPECT_HAS(error_of(replace_line(kBase, 2, "adcCfg 2 0")),
             "line 3: adcbufCfg argument 2 (adcOutputFmt): adcOutputFmt 0 disagrees with adcCfg adcOutputFmt 0");
  EXPECT_HAS(error_of(replace_line(kBase, 2, "adcCfg 3 1")), "line 2: adcCfg argument 1 (numADCBits): numADCBits 3");
  EXPECT_HAS(error_of(replace_line(kBase, 3, "adcbufCfg 0 0 1 1 1")), "line 3: adcbufCfg argument 1 (subFrameIdx) = 0: expected -1");
}

TEST(TiCfgErrors, ChirpVariationsAreRejected) {
  EXPECT_HAS(error_of(replace_line(kBase, 5, "chirpCfg 0 0 0 0 0.5 0 0 1")),
             "line 5: chirpCfg argument 5 (frequencySlopeVariation): chirp variation 0.5 MHz/us: expected 0");
}

TEST(TiCfgErrors, MissingAndRepeatedCommands) {
  EXPECT_HAS(error_of(replace_line(kBase, 8, "% no frame")), "bad.cfg: missing required command frameCfg");
  EXPECT_HAS(error_of(replace_line(kBase, 4, "")), "missing required command profileCfg");
  EXPECT_HAS(error_of(replace_line(kBase, 1, "sensorStop")), "missing required command channelCfg");
  EXPECT_HAS(error_of(std::string(kBase) + "channelCfg 15 7 0\n"), "line 9: channelCfg appears again (first at line 1)");
  EXPECT_HAS(error_of(std::string(kBase) + "profileCfg 0 77 7 6 60 0 0 20 1 256 5000 0 0 30\n"),
             "line 9: profileCfg argument 1 (profileId): profile id 0 is defined twice");
  EXPECT_HAS(error_of(""), "missing required command channelCfg");
}

TEST(TiCfgErrors, TyposAndUnsupportedModes) {
  EXPECT_HAS(error_of(std::string(kBase) + "clutterRemovl -1 1\n"), "line 9: unknown command \"clutterRemovl\": did you mean clutterRemoval?");
  EXPECT_HAS(error_of(std::string(kBase) + "bpmCfg -1 1 0 1\n"), "line 9: bpmCfg enabled = 1");
  EXPECT_HAS(error_of("dfeDataOutputMode 3\n" + std::string(kBase)), "line 1: dfeDataOutputMode 3: expected 1");
  EXPECT_HAS(error_of(std::string(kBase) + "\x01\x02 garbage\n"), "line 9: \"\\x01\\x02\" is not a command name");
  // Other identifiers (demo, tracker and GUI commands) are accepted and listed.
  const auto c = drn::parse_ti_cfg(std::string(kBase) + "trackingCfg 1 2 250\nSceneryParam -6 6 0.5 6\n", "ok.cfg");
  EXPECT_EQ(c.unused_commands, (std::vector<std::string>{"line 9: trackingCfg", "line 10: SceneryParam"}));
}

TEST(TiCfgErrors, UnknownBoardListsKnownOnes) {
  try {
    drn::load_radar(kDefaultCfg, std::string("xwr9999"));
    FAIL() << "unknown board accepted";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_HAS(m, "awr1843_drone.cfg: board: unknown board 'xwr9999'");
    EXPECT_HAS(m, "known boards: awr1843boost, iwr1843boost, ula");
  }
}

TEST(TiCfgErrors, FilesAndExtensions) {
  EXPECT_THROW(drn::load_ti_cfg("configs/does_not_exist.cfg"), ConfigError);
  try {
    drn::load_radar("configs/awr1843_drone.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_HAS(std::string(e.what()), "expected .cfg for a TI mmWave CLI file or .json");
  }
}

// ---------------------------------------------------------------------------------------------
// Writers and round trips

TEST(TiCfgWriter, RoundTripOfDefaultAndFractionalConfigs) {
  const RadarConfig a = drn::load_ti_cfg(kDefaultCfg);
  const std::string written = drn::to_ti_cfg(a);
  const RadarConfig b = drn::parse_ti_cfg(written, "written.cfg");
  expect_same(a, b, false);
  // The writer gives TI's plain notation, in TI's units.
  EXPECT_HAS(written, "profileCfg 0 77 10 5 32 0 0 10 1 256 10000 0 0 30\n");
  EXPECT_HAS(written, "chirpCfg 1 1 0 0 0 0 0 4\n");
  EXPECT_HAS(written, "frameCfg 0 2 128 0 100 1 0\n");

  std::string text = replace_line(kBase, 4, "profileCfg 2 77.123456789 7.1 6.3 68.77 1 0 29.9821 2.33 230 4123 2 3 42");
  text = replace_line(text, 5, "chirpCfg 0 0 2 0 0 0 0 1");
  text = replace_line(text, 6, "chirpCfg 1 1 2 0 0 0 0 4");
  text = replace_line(text, 7, "chirpCfg 2 2 2 0 0 0 0 2");
  text = replace_line(text, 8, "frameCfg 0 2 77 12 33.3333 2 0.125");
  const RadarConfig c = drn::parse_ti_cfg(text, "frac.cfg");
  const std::string frac = drn::to_ti_cfg(c);
  EXPECT_HAS(frac, "profileCfg 2 77.123456789 7.1 6.3 68.77 1 0 29.9821 2.33 230 4123 2 3 42\n");
  EXPECT_HAS(frac, "frameCfg 0 2 77 12 33.3333 2 0.125\n");
  expect_same(c, drn::parse_ti_cfg(frac, "frac2.cfg"), false);
}

TEST(TiCfgWriter, RandomValidConfigsRoundTripExactly) {
  // Random doubles that are not short decimals exercise the exact-decimal writer.
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    RadarConfig c = drn::parse_ti_cfg(kBase, "base.cfg");
    auto& p = c.profiles[0];
    p.start_freq_hz = 76e9 + u(rng) * 1e9;
    p.slope_hz_per_s = (5 + u(rng) * 60) * 1e12;
    p.idle_time_s = (2 + u(rng) * 10) * 1e-6;
    p.adc_start_time_s = (2 + u(rng) * 5) * 1e-6;
    // Window <= 7 us + 216 / 5 Msps = 50 us, ramp <= 55 us: 65 MHz/us sweeps at most 3.6 GHz.
    p.sample_rate_hz = (5 + u(rng) * 7) * 1e6;
    p.num_adc_samples = 16 + static_cast<int>(u(rng) * 200);
    p.ramp_end_time_s = p.adc_start_time_s + p.num_adc_samples / p.sample_rate_hz + u(rng) * 5e-6;
    p.tx_start_time_s = u(rng) * 2e-6;
    c.frame.frame_period_s = 0.05 + u(rng) * 0.05;
    const RadarConfig back = drn::parse_ti_cfg(drn::to_ti_cfg(c), "random.cfg");
    expect_same(c, back, false);
    if (::testing::Test::HasFailure()) break;
  }
}

TEST(RadarJson, DefaultJsonEqualsDefaultCfg) {
  const RadarConfig cfg = drn::load_radar(kDefaultCfg);
  const RadarConfig json = drn::load_radar("configs/awr1843_drone.json");
  expect_same(cfg, json, true);
}

TEST(RadarJson, WriterRoundTrip) {
  RadarConfig a = drn::load_radar(kDefaultCfg);
  a.hardware.tx_power_dbm = 10.123456789;
  a.hardware.noise_figure_db = 12.5;
  a.clutter_removal = true;
  const RadarConfig b = drn::parse_radar_json(drn::to_radar_json(a), "a.json");
  expect_same(a, b, true);
  // Explicit geometry round-trips as positions.
  a.geometry.board = "explicit";
  a.geometry.tx_h = {0, 2.5, 4};
  const RadarConfig e = drn::parse_radar_json(drn::to_radar_json(a), "e.json");
  expect_same(a, e, true);
  // JSON -> .cfg -> JSON keeps the capture fields.
  expect_same(a, drn::parse_ti_cfg(drn::to_ti_cfg(b), "b.cfg"), false);
}

std::string default_json() { return read_file("configs/awr1843_drone.json"); }

std::string json_with(const std::string& from, const std::string& to) {
  std::string text = default_json();
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return pos == std::string::npos ? text : text.replace(pos, from.size(), to);
}

TEST(RadarJsonErrors, WrongTypeNamesTheKeyAndValue) {
  const auto m = json_error_of(json_with("\"slope_hz_per_s\": 10e12", "\"slope_hz_per_s\": \"abc\""));
  EXPECT_HAS(m, "radar.json: key profile.slope_hz_per_s: expected a number, got \"abc\"");
  EXPECT_HAS(json_error_of(json_with("\"num_adc_samples\": 256", "\"num_adc_samples\": 256.5")),
             "key profile.num_adc_samples: expected an integer, got 256.5");
  EXPECT_HAS(json_error_of(json_with("\"q_first\": true", "\"q_first\": 1")), "key adc.q_first: expected true or false, got 1");
  EXPECT_HAS(json_error_of(json_with("\"format\": \"complex\"", "\"format\": \"cmplx\"")),
             "key adc.format: expected one of \"real\", \"complex\", \"complex_2x\", got \"cmplx\"");
}

TEST(RadarJsonErrors, UnknownRepeatedAndMissingKeys) {
  EXPECT_HAS(json_error_of(json_with("\"slope_hz_per_s\"", "\"slope_hz_per_sec\"")), "key profile.slope_hz_per_s: missing");
  EXPECT_HAS(json_error_of(json_with("\"rx_gain_db\": 30", "\"rx_gain_db\": 30, \"rx_gain\": 30")),
             "key profile.rx_gain: unknown key");
  EXPECT_HAS(json_error_of(json_with("\"clutter_removal\": false", "\"clutter_removal\": false, \"clutter\": true")),
             "key clutter: unknown key");
  EXPECT_HAS(json_error_of(json_with("\"rx_gain_db\": 30", "\"rx_gain_db\": 30, \"rx_gain_db\": 31")),
             "key \"rx_gain_db\" appears twice");
  EXPECT_HAS(json_error_of(json_with("\"noise_figure_db\": 14", "\"noise_figure_db\": 14, \"adc_bits\": 12")),
             "key hardware.adc_bits: not a hardware key");
  EXPECT_HAS(json_error_of("{\"channels\": {\"rx_mask\": 15, \"tx_mask\": 7}"), "radar.json: not valid JSON");
  EXPECT_HAS(json_error_of("[1, 2]"), "expected an object");
}

// dB figures far outside any radar overflowed the radar equation's linear factors: tx_power_dbm
// 1e300 gave the synthesizer's truth SNR null and a capture of zero words, without an error. Each
// figure has the range of a scene's hardware override (dsp/src/scene.cpp); its ends are accepted.
TEST(RadarJsonErrors, HardwareFiguresOutsideTheirPhysicalRangeAreRefused) {
  struct Case {
    const char* key;
    double lo, hi;
  };
  for (const Case& c : {Case{"tx_power_dbm", -60, 60}, Case{"tx_antenna_gain_dbi", -30, 60},
                        Case{"rx_antenna_gain_dbi", -30, 60}, Case{"noise_figure_db", 0, 60},
                        Case{"system_loss_db", 0, 100}, Case{"adc_full_scale_dbm", -100, 60},
                        Case{"phase_noise_dbc_per_hz", -200, -20}}) {
    const std::string text = default_json();
    const auto at = text.find(std::string("\"") + c.key + "\": ");
    ASSERT_NE(at, std::string::npos) << c.key;
    const auto end = text.find_first_of(",}", at);
    auto with = [&](const std::string& v) {
      std::string t = text;
      return t.replace(at, end - at, std::string("\"") + c.key + "\": " + v);
    };
    for (double ok : {c.lo, c.hi}) EXPECT_NO_THROW(drn::parse_radar_json(with(std::to_string(ok)), "radar.json")) << c.key << " " << ok;
    for (const char* bad : {"1e300", "-1e300"}) {
      EXPECT_HAS(json_error_of(with(bad)), std::string("key hardware.") + c.key);
    }
    EXPECT_HAS(json_error_of(with(std::to_string(c.hi + 1))), "expected");
    EXPECT_HAS(json_error_of(with(std::to_string(c.lo - 1))), "expected");
  }
}

// A directory given as the radar file was reported as "no such file".
TEST(RadarFileErrors, DirectoryIsNamedAsSuch) {
  const auto dir = std::filesystem::temp_directory_path() / "drn_test_radar_dir.cfg";
  std::filesystem::create_directories(dir);
  try {
    drn::load_radar(dir);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_HAS(std::string(e.what()), "a directory; expected a file");
  }
  std::filesystem::remove(dir);
}

TEST(RadarJsonErrors, SharedValidationNamesTheKey) {
  EXPECT_HAS(json_error_of(json_with("\"slope_hz_per_s\": 10e12", "\"slope_hz_per_s\": 200e12")),
             "radar.json: key profile.slope_hz_per_s: slope 200 MHz/us: expected 0 < slope <= 100 MHz/us");
  EXPECT_HAS(json_error_of(json_with("\"ramp_end_time_s\": 32e-6", "\"ramp_end_time_s\": 30e-6")),
             "key profile.ramp_end_time_s: ADC window ends at ADC start 5 us + 256 samples / 10 Msps = 30.6 us");
  EXPECT_HAS(json_error_of(json_with("\"rx_mask\": 15", "\"rx_mask\": 0")), "key channels.rx_mask: rxMask 0");
  EXPECT_HAS(json_error_of(json_with("\"num_loops\": 128", "\"num_loops\": 300")), "key frame.num_loops: numLoops 300");
  EXPECT_HAS(json_error_of(json_with("\"board\": \"awr1843boost\"", "\"board\": \"nope\"")),
             "radar.json: key board: unknown board 'nope'; known boards: awr1843boost, iwr1843boost, ula");
}

const char* const kExplicitJson = R"({
  "channels": {"rx_mask": 3, "tx_mask": 3},
  "antennas": {"units": "UNITS", "tx": TX, "rx": RX},
  "profile": {"start_freq_hz": 77e9, "idle_time_s": 7e-6, "adc_start_time_s": 6e-6, "ramp_end_time_s": 60e-6,
              "slope_hz_per_s": 20e12, "num_adc_samples": 256, "sample_rate_hz": 5e6},
  "chirps": [{"start_idx": 0, "end_idx": 0, "tx_mask": 1}, {"start_idx": 1, "end_idx": 1, "tx_mask": 2}],
  "frame": {"chirp_start_idx": 0, "chirp_end_idx": 1, "num_loops": 32, "frame_period_s": 0.05}
})";

std::string explicit_json(const std::string& units, const std::string& tx, const std::string& rx) {
  std::string t = kExplicitJson;
  t.replace(t.find("UNITS"), 5, units);
  t.replace(t.find("TX"), 2, tx);
  t.replace(t.find("RX"), 2, rx);
  return t;
}

TEST(RadarJson, ExplicitAntennasInHalfWavelengthsAndMetres) {
  const RadarConfig a = drn::parse_radar_json(explicit_json("half_wavelength", "[[0,0],[2,0]]", "[[0,0],[1,0]]"), "x.json");
  EXPECT_EQ(a.geometry.board, "explicit");
  const auto d = drn::derive_figures(a);
  EXPECT_EQ(d.virtual_h, (std::vector<double>{0, 1, 2, 3}));
  EXPECT_EQ(d.azimuth_ula_elements, 4);
  // In metres: h = x / (lambda / 2) with the band-centre lambda = c / (77 GHz + 20 MHz/us (6 us + 25.6 us)).
  const double lambda = c0 / (77e9 + 20e12 * (6e-6 + 256 / (2 * 5e6)));
  const RadarConfig m = drn::parse_radar_json(explicit_json("m", "[[0,0],[0.004,0.001]]", "[[0,0],[0.002,0]]"), "m.json");
  EXPECT_REL(m.geometry.tx_h[1], 0.004 / (lambda / 2));
  EXPECT_REL(m.geometry.tx_v[1], 0.001 / (lambda / 2));
  EXPECT_REL(m.geometry.rx_h[1], 0.002 / (lambda / 2));
}

TEST(RadarJson, AzimuthUlaAcceptsPitchWithinFivePercent) {
  // RX pitch 1.04 half-wavelengths is inside the 5 % tolerance, 1.06 is not (then no two
  // neighbours form a ULA pair and the longest run is a single element).
  const auto ula = [](const std::string& pitch) {
    const std::string rx = "[[0,0],[" + pitch + ",0]]";
    return drn::derive_figures(drn::parse_radar_json(explicit_json("half_wavelength", "[[0,0],[9,0]]", rx), "p.json"))
        .azimuth_ula_elements;
  };
  EXPECT_EQ(ula("1.04"), 2);
  EXPECT_EQ(ula("1.06"), 1);
  // The example with positions in metres: 1.95 mm pitch at a 77.004 GHz band centre is
  // 1.95e-3 / (c / 77.004e9 / 2) = 1.0017 half-wavelengths: an 8-element ULA.
  const auto d = drn::derive_figures(drn::load_radar("configs/ula_2tx4rx_explicit.json"));
  EXPECT_EQ(d.azimuth_ula_elements, 8);
  EXPECT_NEAR(d.virtual_h[1], 1.95e-3 / (c0 / (76.5e9 + 30e12 * (4e-6 + 512 / (2 * 20e6))) / 2), 1e-12);
}

TEST(RadarConfigs, EveryExampleInConfigsLoads) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator("configs")) {
    const auto ext = entry.path().extension();
    if (ext != ".cfg" && ext != ".json") continue;
    EXPECT_NO_THROW(drn::derive_figures(drn::load_radar(entry.path()))) << entry.path();
    ++n;
  }
  EXPECT_GE(n, 4);
}

TEST(RadarJsonErrors, MasksNamingAntennasTheGeometryLacks) {
  // Two TX masks but one TX antenna listed.
  const auto m = json_error_of(explicit_json("half_wavelength", "[[0,0]]", "[[0,0],[1,0]]"));
  EXPECT_HAS(m, "radar.json: key chirps[1].tx_mask: txMask 2 names TX1, but the explicit antenna list has TX0..TX0");
  EXPECT_HAS(json_error_of(explicit_json("half_wavelength", "[[0,0],[2,0]]", "[[0,0]]")),
             "key channels.rx_mask: rxMask 3 names RX0+RX1, but the explicit antenna list has RX0..RX0");
  EXPECT_HAS(json_error_of(explicit_json("half_wavelength", "[[0,0],[2]]", "[[0,0],[1,0]]")),
             "key antennas.tx[1]: expected a pair of numbers [h, v], got [2]");
  EXPECT_HAS(json_error_of(explicit_json("feet", "[[0,0],[2,0]]", "[[0,0],[1,0]]")), "key antennas.units");
  EXPECT_HAS(json_error_of(json_with("\"board\": \"awr1843boost\",", "\"board\": \"awr1843boost\", \"antennas\": {},")),
             "keys \"board\" and \"antennas\" both given");
}

// ---------------------------------------------------------------------------------------------
// Short fuzz loops: whatever the bytes, the readers either accept or throw ConfigError.

template <class Parse>
void fuzz_text(const std::string& seed_text, Parse parse, std::uint64_t seed, int iterations) {
  std::mt19937_64 rng(seed);
  const std::string alphabet = "0123456789 -.e%\n\t\r{}[]\":,abcfgxyz+";
  int accepted = 0, rejected = 0;
  for (int it = 0; it < iterations; ++it) {
    std::string text = seed_text;
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const std::size_t pos = rng() % text.size();
      switch (rng() % 5) {
        case 0: text[pos] = static_cast<char>(rng() % 256); break;            // random byte
        case 1: text[pos] = alphabet[rng() % alphabet.size()]; break;          // plausible byte
        case 2: text.erase(pos, 1 + rng() % 12); break;                        // deletion
        case 3: text.insert(pos, text.substr(rng() % text.size(), rng() % 40)); break;  // duplication
        case 4: text.insert(pos, std::to_string(static_cast<long long>(rng()) >> (rng() % 64))); break;
      }
    }
    if (it % 10 == 0) {  // pure random bytes
      text.resize(rng() % 300);
      for (auto& ch : text) ch = static_cast<char>(rng() % 256);
    }
    try {
      const RadarConfig c = parse(text);
      const auto d = drn::derive_figures(c);  // an accepted config must give finite figures
      ASSERT_TRUE(std::isfinite(d.max_range_m) && std::isfinite(d.max_velocity_mps) && d.virtual_elements > 0)
          << text;
      ++accepted;
    } catch (const ConfigError&) {
      ++rejected;
    } catch (const std::exception& e) {
      FAIL() << "not a ConfigError: " << e.what() << "\ninput:\n" << text;
    }
  }
  // The mutations must exercise both outcomes, or the loop tests nothing.
  EXPECT_GT(accepted, 0);
  EXPECT_GT(rejected, 0);
}

TEST(Fuzz, CfgMutationsAndRandomBytes) {
  fuzz_text(read_file(kDefaultCfg), [](const std::string& t) { return drn::parse_ti_cfg(t, "fuzz.cfg"); }, 7, 3000);
}

TEST(Fuzz, JsonMutationsAndRandomBytes) {
  fuzz_text(default_json(), [](const std::string& t) { return drn::parse_radar_json(t, "fuzz.json"); }, 11, 3000);
}

// ---------------------------------------------------------------------------------------------
// The command line: drn info

using drn::test::DrnRun;
using drn::test::run_drn;

std::string g6(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

TEST(DrnInfo, PrintsTheDerivedFiguresOfTheDefaultConfig) {
  const DrnRun r = run_drn({"info", "--radar", kDefaultCfg});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // Hand formulas, printed with 6 significant digits as drn info does.
  const double lambda = c0 / (77e9 + 10e12 * (5e-6 + 256 / (2 * 10e6)));
  EXPECT_HAS(r.out, g6(c0 / (2 * 256e6)) + " m");                         // range resolution
  EXPECT_HAS(r.out, g6(10e6 * c0 / (2 * 10e12)) + " m");                  // maximum range
  EXPECT_HAS(r.out, "+-" + g6(lambda / (4 * 3 * 42e-6)) + " m/s");        // maximum velocity
  EXPECT_HAS(r.out, g6(lambda / (2 * 128 * 3 * 42e-6)) + " m/s");         // velocity resolution
  EXPECT_HAS(r.out, "10 MHz usable of a 10 Msps complex ADC");
  EXPECT_HAS(r.out, "16.128 ms");                                         // L M Tc
  EXPECT_HAS(r.out, "duty cycle 16.13 %");
  EXPECT_HAS(r.out, "8 elements at half-wavelength spacing");
  EXPECT_HAS(r.out, "4 elements off that row");
  EXPECT_HAS(r.out, "line 17: cfarCfg");
}

TEST(DrnInfo, BadConfigExitsWithCodeTwoAndTheMessage) {
  const drn::test::ScratchDir dir("info", drn::test::ScratchDir::Medium::kTempDir);
  const auto bad = dir / "bad.cfg";
  std::ofstream(bad) << replace_line(kBase, 4, "profileCfg 0 77 7 6 60 0 0 100 1 256 5000 0 0 30");
  const DrnRun r = run_drn({"info", "--radar", bad.string()});
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_HAS(r.out, "bad.cfg line 4: profileCfg argument 8 (freqSlopeConst)");
  EXPECT_HAS(r.out, "= 6 GHz sweep: expected at most 4 GHz");
  // Reported once.
  EXPECT_EQ(r.out.find("freqSlopeConst"), r.out.rfind("freqSlopeConst"));

  const DrnRun b = run_drn({"info", "--radar", kDefaultCfg, "--board", "nosuch"});
  EXPECT_EQ(b.exit_code, 2);
  EXPECT_HAS(b.out, "known boards: awr1843boost, iwr1843boost, ula");
  const DrnRun j = run_drn({"info", "--radar", "configs/awr1843_drone.json", "--board", "ula"});
  EXPECT_EQ(j.exit_code, 0) << j.out;
  EXPECT_HAS(j.out, "12 elements at half-wavelength spacing");
}

}  // namespace
