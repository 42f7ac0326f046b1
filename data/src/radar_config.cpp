// Derived quantities of a validated RadarConfig (SIGNAL-MODEL.md, "FMCW chirp and beat signal"),
// the validation shared by the .cfg and JSON readers, and load_radar().
//
// Limits enforced by validate_radar_config (TI xWR single-chip devices, SDK 3.x):
//  - start frequency and the whole ramp f0 .. f0 + S*ramp_end inside one band: 76-81 GHz (xWR18xx)
//    or 57-64 GHz (xWR68xx); sweep S*ramp_end <= 4 GHz (the chirp synthesizer's maximum);
//  - slope 0 < S <= 100 MHz/us (mmwavelink's range for these devices; negative slopes would flip
//    the beat-frequency sign that SIGNAL-MODEL.md fixes as positive);
//  - 2 <= samples <= 2048, 0 < fs <= 25 Msps (xWR18xx real/complex-2x maximum);
//  - ADC window adc_start + Ns/fs within the ramp end (else the last samples are off the ramp);
//  - idle >= 0, adc_start >= 0, ramp end > 0, hpf corners 0..3;
//  - chirp indices 0..511, end >= start, each frame chirp defined by exactly one chirpCfg whose
//    profile exists, one profile for all chirps of the frame; chirp variations must be 0 (the
//    signal model has no per-chirp variation, so accepting them would be a silent wrong answer);
//  - TX masks non-zero, inside channelCfg's txMask, naming antennas the board has; rxMask non-zero,
//    naming antennas the board has; cascading 0;
//  - loops 1..255, frames 0..65535, period > 0 and not shorter than the active time L*M*Tc,
//    trigger 1 (software) or 2 (hardware), delay >= 0.
#include "drn/data/radar_config.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>

#include "drn/data/errors.hpp"
#include "radar_config_internal.hpp"

namespace drn {

const ProfileConfig& RadarConfig::profile() const {
  // Validation guarantees that the frame's chirps all use one profile that exists: take the profile
  // of the chirp definition covering the frame's first chirp.
  int wanted = chirps.empty() ? (profiles.empty() ? 0 : profiles.front().id) : chirps.front().profile_id;
  for (const auto& c : chirps) {
    if (frame.chirp_start_idx >= c.start_idx && frame.chirp_start_idx <= c.end_idx) wanted = c.profile_id;
  }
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

namespace detail {

namespace {

struct Band {
  double low_hz, high_hz;
  const char* name;
};
constexpr Band kBands[] = {{76e9, 81e9, "76-81 GHz (xWR18xx)"}, {57e9, 64e9, "57-64 GHz (xWR68xx)"}};
constexpr double kMaxSweep_hz = 4e9;
constexpr double kMaxSlope_hz_per_s = 100e12;
constexpr double kMaxSampleRate_hz = 25e6;
constexpr int kMinSamples = 2;
constexpr int kMaxSamples = 2048;
// Relative slack for comparisons of sums of decimal inputs (e.g. 5 us + 25.6 us vs 30.6 us).
constexpr double kRelSlack = 1e-9;

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Strings here are built by append, not as "literal" + std::string: GCC 12 inlines that operator+
// (an insert at the front of the temporary) into a memcpy it cannot bound and warns -Wrestrict of
// 2^63-byte overlaps in Release builds (a false positive, GCC bug 105651).
std::string mask_antennas(std::uint32_t mask, const char* prefix) {
  std::string out;
  for (int b = 0; b < 32; ++b) {
    if ((mask & (1u << b)) == 0) continue;
    if (!out.empty()) out += '+';
    out.append(prefix).append(std::to_string(b));
  }
  return out.empty() ? "none" : out;
}

/// The pieces one after the other (see mask_antennas for why not operator+).
std::string concat(std::initializer_list<std::string_view> pieces) {
  std::size_t size = 0;
  for (std::string_view p : pieces) size += p.size();
  std::string out;
  out.reserve(size);
  for (std::string_view p : pieces) out.append(p);
  return out;
}

class Checker {
 public:
  Checker(const RadarConfig& c, const ConfigOrigin& o) : c_(c), o_(o) {}

  [[noreturn]] void fail(ConfigPart part, std::size_t index, std::string_view field, const std::string& what) const {
    throw ConfigError(o_.where(part, index, field) + ": " + what);
  }
  void finite(double v, ConfigPart part, std::size_t index, std::string_view field) const {
    if (!std::isfinite(v)) fail(part, index, field, "value " + num(v) + ": expected a finite number");
  }

  void run() {
    channels();
    adc();
    if (c_.profiles.empty()) fail(ConfigPart::kProfile, 0, "", "no profile defined (expected at least one profileCfg)");
    for (std::size_t i = 0; i < c_.profiles.size(); ++i) profile(i);
    chirps();
    frame();
    geometry();
    hardware();
  }

 private:
  void channels() const {
    if (c_.rx_mask == 0) fail(ConfigPart::kChannel, 0, "rx_mask", "rxMask 0 enables no receiver (expected a non-zero mask)");
    if (c_.tx_mask == 0) fail(ConfigPart::kChannel, 0, "tx_mask", "txMask 0 enables no transmitter (expected a non-zero mask)");
    if (c_.cascading != 0) {
      fail(ConfigPart::kChannel, 0, "cascading",
           "cascading " + std::to_string(c_.cascading) + ": expected 0 (single-chip; cascaded devices are not supported)");
    }
  }

  void adc() const {
    if (c_.adc_bits_code < 0 || c_.adc_bits_code > 2) {
      fail(ConfigPart::kAdc, 0, "adc_bits_code",
           "numADCBits " + std::to_string(c_.adc_bits_code) + ": expected 0 (12 bit), 1 (14 bit) or 2 (16 bit)");
    }
    if (c_.adc_output_fmt < 0 || c_.adc_output_fmt > 2) {
      fail(ConfigPart::kAdc, 0, "adc_output_fmt",
           "adcOutputFmt " + std::to_string(c_.adc_output_fmt) + ": expected 0 (real), 1 (complex 1x) or 2 (complex 2x)");
    }
    if (c_.adcbuf_output_fmt < 0 || c_.adcbuf_output_fmt > 1) {
      fail(ConfigPart::kAdcbuf, 0, "adcbuf_output_fmt",
           "adcOutputFmt " + std::to_string(c_.adcbuf_output_fmt) + ": expected 0 (complex) or 1 (real)");
    }
    const bool real_adc = c_.adc_output_fmt == 0;
    if (real_adc != (c_.adcbuf_output_fmt == 1)) {
      fail(ConfigPart::kAdcbuf, 0, "adcbuf_output_fmt",
           "adcOutputFmt " + std::to_string(c_.adcbuf_output_fmt) + " disagrees with adcCfg adcOutputFmt " +
               std::to_string(c_.adc_output_fmt) + ": expected " + (real_adc ? "1 (real)" : "0 (complex)"));
    }
    if (c_.sample_swap < 0 || c_.sample_swap > 1) {
      fail(ConfigPart::kAdcbuf, 0, "sample_swap",
           "SampleSwap " + std::to_string(c_.sample_swap) + ": expected 0 (I first) or 1 (Q first)");
    }
    if (c_.chan_interleave < 0 || c_.chan_interleave > 1) {
      fail(ConfigPart::kAdcbuf, 0, "chan_interleave",
           "ChanInterleave " + std::to_string(c_.chan_interleave) + ": expected 0 (interleaved) or 1 (non-interleaved)");
    }
    if (c_.chirp_threshold < 1 || c_.chirp_threshold > 8) {
      fail(ConfigPart::kAdcbuf, 0, "chirp_threshold",
           "ChirpThreshold " + std::to_string(c_.chirp_threshold) + ": expected 1..8");
    }
    if (real_adc != (c_.bin_layout == BinLayout::kReal)) {
      fail(ConfigPart::kAdc, 0, "bin_layout",
           std::string("capture layout ") + (c_.bin_layout == BinLayout::kReal ? "real" : "complex") +
               " disagrees with the ADC output format " + (real_adc ? "real" : "complex"));
    }
  }

  void profile(std::size_t i) const {
    const ProfileConfig& p = c_.profiles[i];
    const auto P = ConfigPart::kProfile;
    for (std::size_t j = 0; j < i; ++j) {
      if (c_.profiles[j].id == p.id) fail(P, i, "id", "profile id " + std::to_string(p.id) + " is defined twice");
    }
    if (p.id < 0 || p.id > kMaxProfileId) {
      fail(P, i, "id", "profile id " + std::to_string(p.id) + ": expected 0.." + std::to_string(kMaxProfileId));
    }
    finite(p.start_freq_hz, P, i, "start_freq_hz");
    finite(p.idle_time_s, P, i, "idle_time_s");
    finite(p.adc_start_time_s, P, i, "adc_start_time_s");
    finite(p.ramp_end_time_s, P, i, "ramp_end_time_s");
    finite(p.tx_power_backoff_db, P, i, "tx_power_backoff_db");
    finite(p.slope_hz_per_s, P, i, "slope_hz_per_s");
    finite(p.tx_start_time_s, P, i, "tx_start_time_s");
    finite(p.sample_rate_hz, P, i, "sample_rate_hz");
    finite(p.rx_gain_db, P, i, "rx_gain_db");

    if (p.idle_time_s < 0) fail(P, i, "idle_time_s", "idle time " + format_quantity(p.idle_time_s, "s") + ": expected >= 0");
    if (p.adc_start_time_s < 0) {
      fail(P, i, "adc_start_time_s", "ADC start time " + format_quantity(p.adc_start_time_s, "s") + ": expected >= 0");
    }
    if (p.ramp_end_time_s <= 0) {
      fail(P, i, "ramp_end_time_s", "ramp end time " + format_quantity(p.ramp_end_time_s, "s") + ": expected > 0");
    }
    if (p.tx_power_backoff_db < 0) {
      fail(P, i, "tx_power_backoff_db", "TX power backoff " + num(p.tx_power_backoff_db) + " dB: expected >= 0");
    }
    if (p.tx_phase_shifter < 0) {
      fail(P, i, "tx_phase_shifter", "TX phase shifter " + std::to_string(p.tx_phase_shifter) + ": expected >= 0");
    }
    if (!(p.slope_hz_per_s > 0 && p.slope_hz_per_s <= kMaxSlope_hz_per_s)) {
      fail(P, i, "slope_hz_per_s",
           "slope " + format_quantity(p.slope_hz_per_s, "Hz/s") + ": expected 0 < slope <= 100 MHz/us");
    }
    if (p.num_adc_samples < kMinSamples || p.num_adc_samples > kMaxSamples) {
      fail(P, i, "num_adc_samples",
           "numAdcSamples " + std::to_string(p.num_adc_samples) + ": expected " + std::to_string(kMinSamples) + ".." +
               std::to_string(kMaxSamples));
    }
    if (!(p.sample_rate_hz > 0 && p.sample_rate_hz <= kMaxSampleRate_hz)) {
      fail(P, i, "sample_rate_hz",
           "sample rate " + format_quantity(p.sample_rate_hz, "sps") + ": expected 0 < rate <= 25 Msps");
    }
    if (p.hpf1_corner < 0 || p.hpf1_corner > 3) {
      fail(P, i, "hpf1_corner", "hpfCornerFreq1 " + std::to_string(p.hpf1_corner) + ": expected 0..3");
    }
    if (p.hpf2_corner < 0 || p.hpf2_corner > 3) {
      fail(P, i, "hpf2_corner", "hpfCornerFreq2 " + std::to_string(p.hpf2_corner) + ": expected 0..3");
    }

    // The chirp must lie inside one band.
    const Band* band = nullptr;
    for (const auto& b : kBands) {
      if (p.start_freq_hz >= b.low_hz && p.start_freq_hz <= b.high_hz) band = &b;
    }
    if (band == nullptr) {
      fail(P, i, "start_freq_hz",
           "start frequency " + format_quantity(p.start_freq_hz, "Hz") + ": expected 76..81 GHz (xWR18xx) or 57..64 GHz (xWR68xx)");
    }
    const double sweep_hz = p.slope_hz_per_s * p.ramp_end_time_s;
    const std::string sweep_text = "slope " + format_quantity(p.slope_hz_per_s, "Hz/s") + " x ramp end " +
                                   format_quantity(p.ramp_end_time_s, "s") + " = " + format_quantity(sweep_hz, "Hz");
    if (sweep_hz > kMaxSweep_hz * (1 + kRelSlack)) {
      fail(P, i, "slope_hz_per_s", sweep_text + " sweep: expected at most 4 GHz per chirp");
    }
    const double end_hz = p.start_freq_hz + sweep_hz;
    if (end_hz > band->high_hz * (1 + kRelSlack)) {
      fail(P, i, "slope_hz_per_s",
           sweep_text + " sweep from " + format_quantity(p.start_freq_hz, "Hz") + " ends at " +
               format_quantity(end_hz, "Hz") + ": expected the chirp inside the band " + band->name);
    }
    // The ADC must finish sampling before the ramp ends.
    const double window_end_s = p.adc_start_time_s + p.num_adc_samples / p.sample_rate_hz;
    if (window_end_s > p.ramp_end_time_s * (1 + kRelSlack)) {
      fail(P, i, "ramp_end_time_s",
           "ADC window ends at ADC start " + format_quantity(p.adc_start_time_s, "s") + " + " +
               std::to_string(p.num_adc_samples) + " samples / " + format_quantity(p.sample_rate_hz, "sps") + " = " +
               format_quantity(window_end_s, "s") + ", after the ramp end " + format_quantity(p.ramp_end_time_s, "s") +
               ": expected adcStartTime + numAdcSamples/digOutSampleRate <= rampEndTime");
    }
  }

  void chirps() const {
    const auto C = ConfigPart::kChirp;
    if (c_.chirps.empty()) fail(C, 0, "", "no chirp defined (expected at least one chirpCfg)");
    for (std::size_t i = 0; i < c_.chirps.size(); ++i) {
      const ChirpConfig& ch = c_.chirps[i];
      if (ch.start_idx < 0 || ch.start_idx > kMaxChirpIndex) {
        fail(C, i, "start_idx", "chirp start index " + std::to_string(ch.start_idx) + ": expected 0..511");
      }
      if (ch.end_idx < ch.start_idx || ch.end_idx > kMaxChirpIndex) {
        fail(C, i, "end_idx",
             "chirp end index " + std::to_string(ch.end_idx) + ": expected " + std::to_string(ch.start_idx) +
                 "..511 (not below the start index)");
      }
      for (std::size_t j = 0; j < i; ++j) {
        const ChirpConfig& o = c_.chirps[j];
        if (ch.start_idx <= o.end_idx && o.start_idx <= ch.end_idx) {
          fail(C, i, "start_idx",
               "chirps " + std::to_string(ch.start_idx) + ".." + std::to_string(ch.end_idx) + " overlap chirps " +
                   std::to_string(o.start_idx) + ".." + std::to_string(o.end_idx) + " defined at " +
                   o_.where(C, j, "") + ": expected each chirp index defined once");
        }
      }
      bool found = false;
      for (const auto& p : c_.profiles) found = found || p.id == ch.profile_id;
      if (!found) {
        std::string ids;
        for (const auto& p : c_.profiles) ids += (ids.empty() ? "" : ", ") + std::to_string(p.id);
        fail(C, i, "profile_id",
             "profile " + std::to_string(ch.profile_id) + " does not exist (defined profiles: " + ids + ")");
      }
      struct Variation {
        double value;
        const char* field;
        const char* unit;
      };
      const Variation variations[] = {{ch.start_freq_var_hz, "start_freq_var_hz", "Hz"},
                                      {ch.slope_var_hz_per_s, "slope_var_hz_per_s", "Hz/s"},
                                      {ch.idle_var_s, "idle_var_s", "s"},
                                      {ch.adc_start_var_s, "adc_start_var_s", "s"}};
      for (const auto& v : variations) {
        if (v.value != 0) {
          fail(C, i, v.field,
               "chirp variation " + format_quantity(v.value, v.unit) +
                   ": expected 0 (per-chirp variations are not part of drn's signal model)");
        }
      }
      if (ch.tx_mask == 0) fail(C, i, "tx_mask", "txMask 0 transmits on no antenna (expected a non-zero mask)");
      if ((ch.tx_mask & ~c_.tx_mask) != 0) {
        fail(C, i, "tx_mask",
             "txMask " + std::to_string(ch.tx_mask) + " (" + mask_antennas(ch.tx_mask, "TX") +
                 ") names antennas that channelCfg txMask " + std::to_string(c_.tx_mask) + " (" +
                 mask_antennas(c_.tx_mask, "TX") + ") does not enable");
      }
    }
  }

  void frame() const {
    const auto F = ConfigPart::kFrame;
    const FrameConfig& f = c_.frame;
    if (f.chirp_start_idx < 0 || f.chirp_start_idx > kMaxChirpIndex) {
      fail(F, 0, "chirp_start_idx", "chirp start index " + std::to_string(f.chirp_start_idx) + ": expected 0..511");
    }
    if (f.chirp_end_idx < f.chirp_start_idx || f.chirp_end_idx > kMaxChirpIndex) {
      fail(F, 0, "chirp_end_idx",
           "chirp end index " + std::to_string(f.chirp_end_idx) + ": expected " + std::to_string(f.chirp_start_idx) +
               "..511 (not below the start index)");
    }
    int frame_profile = -1;
    for (int idx = f.chirp_start_idx; idx <= f.chirp_end_idx; ++idx) {
      const ChirpConfig* def = nullptr;
      for (const auto& ch : c_.chirps) {
        if (idx >= ch.start_idx && idx <= ch.end_idx) def = &ch;
      }
      if (def == nullptr) {
        fail(F, 0, "chirp_end_idx",
             "frame chirps " + std::to_string(f.chirp_start_idx) + ".." + std::to_string(f.chirp_end_idx) +
                 " include chirp " + std::to_string(idx) + ", which no chirpCfg defines");
      }
      if (frame_profile < 0) frame_profile = def->profile_id;
      if (def->profile_id != frame_profile) {
        fail(F, 0, "chirp_end_idx",
             "frame chirps use profiles " + std::to_string(frame_profile) + " and " + std::to_string(def->profile_id) +
                 ": expected one profile for all chirps of a frame");
      }
    }
    if (f.num_loops < 1 || f.num_loops > kMaxLoops) {
      fail(F, 0, "num_loops", "numLoops " + std::to_string(f.num_loops) + ": expected 1..255");
    }
    if (f.num_frames < 0 || f.num_frames > kMaxFrames) {
      fail(F, 0, "num_frames", "numFrames " + std::to_string(f.num_frames) + ": expected 0 (infinite)..65535");
    }
    if (!(std::isfinite(f.frame_period_s) && f.frame_period_s > 0)) {
      fail(F, 0, "frame_period_s", "frame period " + format_quantity(f.frame_period_s, "s") + ": expected > 0");
    }
    const double active_s = f.num_loops * c_.num_slots() * c_.chirp_period_s();
    if (active_s > f.frame_period_s * (1 + kRelSlack)) {
      fail(F, 0, "frame_period_s",
           "frame period " + format_quantity(f.frame_period_s, "s") + " is shorter than the active time " +
               std::to_string(f.num_loops) + " loops x " + std::to_string(c_.num_slots()) + " chirps x " +
               format_quantity(c_.chirp_period_s(), "s") + " = " + format_quantity(active_s, "s") +
               ": expected period >= active time");
    }
    if (f.trigger_select < 1 || f.trigger_select > 2) {
      fail(F, 0, "trigger_select",
           "triggerSelect " + std::to_string(f.trigger_select) + ": expected 1 (software) or 2 (hardware)");
    }
    if (!(std::isfinite(f.trigger_delay_s) && f.trigger_delay_s >= 0)) {
      fail(F, 0, "trigger_delay_s", "trigger delay " + format_quantity(f.trigger_delay_s, "s") + ": expected >= 0");
    }
  }

  void geometry() const {
    const AntennaGeometry& g = c_.geometry;
    const auto A = ConfigPart::kAntennas;
    if (g.tx_h.size() != g.tx_v.size() || g.rx_h.size() != g.rx_v.size()) {
      fail(A, 0, "", "antenna position lists of unequal length (expected one (h, v) per antenna)");
    }
    for (double v : g.tx_h) finite(v, A, 0, "tx");
    for (double v : g.tx_v) finite(v, A, 0, "tx");
    for (double v : g.rx_h) finite(v, A, 0, "rx");
    for (double v : g.rx_v) finite(v, A, 0, "rx");
    const std::string board = g.board == "explicit" ? "the explicit antenna list" : "board '" + g.board + "'";
    const auto have = [](std::size_t n, const char* p) {
      return n == 0 ? std::string("no ") + p + " antennas"
                    : std::string(p) + "0.." + p + std::to_string(n - 1);
    };
    const int rx_needed = std::bit_width(c_.rx_mask);
    if (static_cast<std::size_t>(rx_needed) > g.rx_h.size()) {
      fail(ConfigPart::kChannel, 0, "rx_mask",
           "rxMask " + std::to_string(c_.rx_mask) + " names " + mask_antennas(c_.rx_mask, "RX") + ", but " + board +
               " has " + have(g.rx_h.size(), "RX"));
    }
    for (std::size_t i = 0; i < c_.chirps.size(); ++i) {
      const std::uint32_t m = c_.chirps[i].tx_mask;
      if (static_cast<std::size_t>(std::bit_width(m)) > g.tx_h.size()) {
        fail(ConfigPart::kChirp, i, "tx_mask",
             "txMask " + std::to_string(m) + " names " + mask_antennas(m, "TX") + ", but " + board + " has " +
                 have(g.tx_h.size(), "TX"));
      }
    }
    if (static_cast<std::size_t>(std::bit_width(c_.tx_mask)) > g.tx_h.size()) {
      fail(ConfigPart::kChannel, 0, "tx_mask",
           "txMask " + std::to_string(c_.tx_mask) + " names " + mask_antennas(c_.tx_mask, "TX") + ", but " + board +
               " has " + have(g.tx_h.size(), "TX"));
    }
  }

  void hardware() const {
    const RadarHardware& h = c_.hardware;
    const auto H = ConfigPart::kHardware;
    finite(h.tx_power_dbm, H, 0, "tx_power_dbm");
    finite(h.tx_antenna_gain_dbi, H, 0, "tx_antenna_gain_dbi");
    finite(h.rx_antenna_gain_dbi, H, 0, "rx_antenna_gain_dbi");
    finite(h.noise_figure_db, H, 0, "noise_figure_db");
    finite(h.system_loss_db, H, 0, "system_loss_db");
    finite(h.adc_full_scale_dbm, H, 0, "adc_full_scale_dbm");
    finite(h.phase_noise_dbc_per_hz, H, 0, "phase_noise_dbc_per_hz");
    // Physical ranges, the same as a scene's "hardware" overrides (dsp/src/scene.cpp): the radar
    // equation turns these dB figures into linear factors, and a finite but absurd value (1e300 dBm)
    // overflows them to infinity, which reached the synthesizer's truth as SNR null and its cube as
    // NaN quantised to zero words, a capture without echoes and without an error.
    auto in_range = [&](double v, std::string_view field, const char* what, double lo, double hi, const char* unit) {
      if (v < lo || v > hi) {
        fail(H, 0, field, std::string(what) + " " + num(v) + " " + unit + ": expected " + num(lo) + " .. " + num(hi) + " " + unit);
      }
    };
    in_range(h.tx_power_dbm, "tx_power_dbm", "TX power", -60.0, 60.0, "dBm");
    in_range(h.tx_antenna_gain_dbi, "tx_antenna_gain_dbi", "TX antenna gain", -30.0, 60.0, "dBi");
    in_range(h.rx_antenna_gain_dbi, "rx_antenna_gain_dbi", "RX antenna gain", -30.0, 60.0, "dBi");
    in_range(h.noise_figure_db, "noise_figure_db", "noise figure", 0.0, 60.0, "dB");
    in_range(h.system_loss_db, "system_loss_db", "system loss", 0.0, 100.0, "dB");
    in_range(h.adc_full_scale_dbm, "adc_full_scale_dbm", "ADC full scale", -100.0, 60.0, "dBm");
    in_range(h.phase_noise_dbc_per_hz, "phase_noise_dbc_per_hz", "phase noise", -200.0, -20.0, "dBc/Hz");
    const int bits_from_code = 12 + 2 * c_.adc_bits_code;
    if (h.adc_bits != bits_from_code) {
      fail(ConfigPart::kAdc, 0, "adc_bits_code",
           "ADC bits " + std::to_string(h.adc_bits) + " disagree with numADCBits " + std::to_string(c_.adc_bits_code) +
               ": expected " + std::to_string(bits_from_code) + " bits");
    }
  }

  const RadarConfig& c_;
  const ConfigOrigin& o_;
};

}  // namespace

void validate_radar_config(const RadarConfig& config, const ConfigOrigin& origin) { Checker(config, origin).run(); }

void apply_board(RadarConfig& config, const std::optional<std::string>& board, const ConfigOrigin& origin) {
  const int num_tx = std::bit_width(config.tx_mask);
  const int num_rx = std::bit_width(config.rx_mask);
  const std::string name = board ? *board : (config.rx_mask <= 0xF && config.tx_mask <= 0x7 ? "awr1843boost" : "ula");
  try {
    config.geometry = board_geometry(name, num_tx, num_rx);
  } catch (const ConfigError& e) {
    throw ConfigError(origin.where(ConfigPart::kBoard, 0, "board") + ": " + e.what());
  }
}

std::string format_quantity(double value_si, std::string_view unit) {
  if (!std::isfinite(value_si)) return concat({num(value_si), " ", unit});
  if (unit == "Hz/s") return num(value_si / 1e12) + " MHz/us";
  if (unit.empty()) return num(value_si);
  if (unit.starts_with("dB")) return concat({num(value_si), " ", unit});
  static constexpr std::pair<double, const char*> kPrefixes[] = {
      {1e9, "G"}, {1e6, "M"}, {1e3, "k"}, {1.0, ""}, {1e-3, "m"}, {1e-6, "u"}, {1e-9, "n"}};
  const double mag = std::fabs(value_si);
  if (mag == 0) return concat({"0 ", unit});
  for (const auto& [scale, prefix] : kPrefixes) {
    if (mag >= scale * (1 - 1e-12)) return concat({num(value_si / scale), " ", prefix, unit});
  }
  return concat({num(value_si / 1e-9), " n", unit});
}

std::string exact_decimal(double value) {
  char buf[64];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) return buf;
  }
  return buf;
}

}  // namespace detail

RadarConfig load_radar(const std::filesystem::path& path, const std::optional<std::string>& board) {
  const std::string ext = path.extension().string();
  if (ext == ".cfg") return detail::load_ti_cfg_with_board(path, board);
  if (ext == ".json") return detail::load_radar_json_with_board(path, board);
  throw ConfigError(path.string() + ": unknown radar file extension '" + ext +
                    "' (expected .cfg for a TI mmWave CLI file or .json for a drn radar file)");
}

}  // namespace drn
