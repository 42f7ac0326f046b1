// TI mmWave CLI .cfg reader and writer (SIGNAL-MODEL.md, "TI mmWave CLI .cfg files"; argument
// lists of the mmWave SDK 3.x user guide's CLI table). Lines are `command arg arg ...`, `%` starts
// a comment. The capture-relevant commands are converted to SI (GHz, us, MHz/us, ksps, MHz, ms);
// every other command is accepted and listed in RadarConfig::unused_commands.
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"
#include "radar_config_internal.hpp"

namespace drn {

namespace {

using detail::ConfigPart;

// A .cfg unit is a power of ten: SI value = cfg value x 10^exponent. The conversion is done on
// the decimal text (mantissa, exponent + unit exponent), so the SI value is the double nearest
// to the decimal number written (5 us is exactly the double 5e-6), and every double has a text
// that reads back to it (to_ti_cfg round-trips exactly).
struct CfgUnit {
  int exponent = 0;
};
constexpr CfgUnit kGHz{9};
constexpr CfgUnit kMHz{6};
constexpr CfgUnit kUs{-6};
constexpr CfgUnit kMs{-3};
constexpr CfgUnit kMHzPerUs{12};
constexpr CfgUnit kKsps{3};
constexpr CfgUnit kPlain{0};

/// SI value of a decimal token already checked to be a finite number; nullopt when the scaled
/// value is not finite.
std::optional<double> decimal_to_si(std::string_view token, CfgUnit unit) {
  std::string text(token);
  long long exponent = unit.exponent;
  if (const auto e = text.find_first_of("eE"); e != std::string::npos) {
    long long written = 0;
    const char* first = text.data() + e + 1;
    if (*first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, text.data() + text.size(), written);
    if (ec != std::errc() || ptr != text.data() + text.size()) return std::nullopt;
    exponent += written;
    text.resize(e);
  }
  if (exponent < -100000 || exponent > 100000) return std::nullopt;
  text += "e" + std::to_string(exponent);
  const double v = std::strtod(text.c_str(), nullptr);
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

/// Shortest decimal text t, in `unit`, with decimal_to_si(t) == value; plain notation (no
/// exponent: TI's CLI parses with atof/atoi).
std::string si_to_decimal(double value, CfgUnit unit) {
  if (value == 0) return "0";
  char buf[64];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*e", digits - 1, value);
    std::string sci = buf;
    std::string sign;
    if (sci[0] == '-') {
      sign = "-";
      sci.erase(0, 1);
    }
    const auto e = sci.find('e');
    std::string mantissa = sci.substr(0, e);
    mantissa.erase(std::remove(mantissa.begin(), mantissa.end(), '.'), mantissa.end());  // D, `digits` long
    // value = D x 10^shift in the unit.
    const int shift = std::stoi(sci.substr(e + 1)) - (digits - 1) - unit.exponent;
    std::string out;
    if (shift >= 0) {
      out = mantissa + std::string(static_cast<std::size_t>(shift), '0');
    } else if (-shift < digits) {
      out = mantissa.substr(0, digits + shift) + "." + mantissa.substr(digits + shift);
    } else {
      out = "0." + std::string(static_cast<std::size_t>(-shift - digits), '0') + mantissa;
    }
    if (out.find('.') != std::string::npos) {
      while (out.back() == '0') out.pop_back();
      if (out.back() == '.') out.pop_back();
    }
    if (out.empty()) out = "0";
    out = (out == "0" ? "" : sign) + out;
    if (decimal_to_si(out, unit) == value) return out;
  }
  return detail::exact_decimal(value);  // not reached for finite values
}

// A .cfg larger than this is not a radar configuration (TI's largest demo files are a few kB).
constexpr std::size_t kMaxCfgBytes = 1 << 20;

struct ArgSpec {
  const char* field;  ///< RadarConfig member it fills ("" when none)
  const char* ti_name;
};

// SDK 3.x argument lists, in order.
constexpr std::array<ArgSpec, 3> kChannelArgs{{{"rx_mask", "rxChannelEn"}, {"tx_mask", "txChannelEn"}, {"cascading", "cascading"}}};
constexpr std::array<ArgSpec, 2> kAdcArgs{{{"adc_bits_code", "numADCBits"}, {"adc_output_fmt", "adcOutputFmt"}}};
constexpr std::array<ArgSpec, 5> kAdcbufArgs{{{"subframe", "subFrameIdx"},
                                              {"adcbuf_output_fmt", "adcOutputFmt"},
                                              {"sample_swap", "SampleSwap"},
                                              {"chan_interleave", "ChanInterleave"},
                                              {"chirp_threshold", "ChirpThreshold"}}};
constexpr std::array<ArgSpec, 14> kProfileArgs{{{"id", "profileId"},
                                                {"start_freq_hz", "startFreq"},
                                                {"idle_time_s", "idleTime"},
                                                {"adc_start_time_s", "adcStartTime"},
                                                {"ramp_end_time_s", "rampEndTime"},
                                                {"tx_power_backoff_db", "txOutPower"},
                                                {"tx_phase_shifter", "txPhaseShifter"},
                                                {"slope_hz_per_s", "freqSlopeConst"},
                                                {"tx_start_time_s", "txStartTime"},
                                                {"num_adc_samples", "numAdcSamples"},
                                                {"sample_rate_hz", "digOutSampleRate"},
                                                {"hpf1_corner", "hpfCornerFreq1"},
                                                {"hpf2_corner", "hpfCornerFreq2"},
                                                {"rx_gain_db", "rxGain"}}};
constexpr std::array<ArgSpec, 8> kChirpArgs{{{"start_idx", "chirpStartIndex"},
                                             {"end_idx", "chirpEndIndex"},
                                             {"profile_id", "profileIdentifier"},
                                             {"start_freq_var_hz", "startFrequencyVariation"},
                                             {"slope_var_hz_per_s", "frequencySlopeVariation"},
                                             {"idle_var_s", "idleTimeVariation"},
                                             {"adc_start_var_s", "adcStartTimeVariation"},
                                             {"tx_mask", "txAntennaEnableMask"}}};
constexpr std::array<ArgSpec, 7> kFrameArgs{{{"chirp_start_idx", "chirpStartIndex"},
                                             {"chirp_end_idx", "chirpEndIndex"},
                                             {"num_loops", "numberOfLoops"},
                                             {"num_frames", "numberOfFrames"},
                                             {"frame_period_s", "framePeriodicity"},
                                             {"trigger_select", "triggerSelect"},
                                             {"trigger_delay_s", "frameTriggerDelay"}}};
constexpr std::array<ArgSpec, 2> kClutterArgs{{{"subframe", "subFrameIdx"}, {"clutter_removal", "enabled"}}};

// The commands drn reads; a name that differs from one of these only slightly is a typo.
constexpr std::array<const char*, 7> kUsedCommands{"channelCfg", "adcCfg", "adcbufCfg", "profileCfg",
                                                   "chirpCfg", "frameCfg", "clutterRemoval"};

/// Printable, bounded rendering of a token from an arbitrary file.
std::string shown(std::string_view token) {
  std::string out;
  for (std::size_t i = 0; i < token.size() && i < 40; ++i) {
    const auto ch = static_cast<unsigned char>(token[i]);
    if (std::isprint(ch)) {
      out += static_cast<char>(ch);
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[ch >> 4];
      out += kHex[ch & 15];
    }
  }
  if (token.size() > 40) out += "...";
  return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (same ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// Where each part of the configuration was written in the .cfg (1-based lines).
class CfgOrigin final : public detail::ConfigOrigin {
 public:
  explicit CfgOrigin(std::string source) : source_(std::move(source)) {}

  std::string source_;
  int channel_line = 0, adc_line = 0, adcbuf_line = 0, frame_line = 0;
  bool adcbuf_has_subframe = true;  ///< SDK 3.x form (5 args) or SDK 1.x form (4 args)
  std::vector<int> profile_lines, chirp_lines;

  std::string line_text(int line) const { return source_ + " line " + std::to_string(line); }

  std::string where(ConfigPart part, std::size_t index, std::string_view field) const override {
    switch (part) {
      case ConfigPart::kChannel: return at(channel_line, "channelCfg", kChannelArgs, field, 0);
      case ConfigPart::kAdc: return at(adc_line, "adcCfg", kAdcArgs, field, 0);
      case ConfigPart::kAdcbuf: return at(adcbuf_line, "adcbufCfg", kAdcbufArgs, field, adcbuf_has_subframe ? 0 : 1);
      case ConfigPart::kProfile:
        return at(index < profile_lines.size() ? profile_lines[index] : 0, "profileCfg", kProfileArgs, field, 0);
      case ConfigPart::kChirp:
        return at(index < chirp_lines.size() ? chirp_lines[index] : 0, "chirpCfg", kChirpArgs, field, 0);
      case ConfigPart::kFrame: return at(frame_line, "frameCfg", kFrameArgs, field, 0);
      case ConfigPart::kHardware:
        return source_ + ": hardware." + std::string(field) + " (a drn default; a .cfg cannot set it)";
      case ConfigPart::kAntennas: return source_ + ": antenna geometry";
      case ConfigPart::kBoard: return source_ + ": board";
    }
    return source_;
  }

 private:
  template <std::size_t N>
  std::string at(int line, const char* command, const std::array<ArgSpec, N>& args, std::string_view field,
                 std::size_t skipped) const {
    std::string out = line > 0 ? line_text(line) + ": " + command : source_ + ": " + command;
    for (std::size_t i = 0; i < N; ++i) {
      if (field == args[i].field) {
        out += " argument " + std::to_string(i + 1 - skipped) + " (" + args[i].ti_name + ")";
        break;
      }
    }
    return out;
  }
};

/// One non-comment line split into tokens.
struct CfgLine {
  int number = 0;
  std::string command;
  std::vector<std::string> args;
};

class CfgParser {
 public:
  CfgParser(const std::string& text, const std::string& source) : text_(text), origin_(source) {
    config_.source = source;
  }

  RadarConfig run(const std::optional<std::string>& board) {
    std::map<std::string, int> first_line;  // single-instance commands
    for (const CfgLine& line : split()) {
      const std::string& cmd = line.command;
      const auto once = [&] {
        const auto [it, inserted] = first_line.emplace(cmd, line.number);
        if (!inserted) {
          fail(line, cmd + " appears again (first at line " + std::to_string(it->second) +
                         "): expected it once");
        }
      };
      if (cmd == "channelCfg") {
        once();
        channel(line);
      } else if (cmd == "adcCfg") {
        once();
        adc(line);
      } else if (cmd == "adcbufCfg") {
        once();
        adcbuf(line);
      } else if (cmd == "profileCfg") {
        profile(line);
      } else if (cmd == "chirpCfg") {
        chirp(line);
      } else if (cmd == "frameCfg") {
        once();
        frame(line);
      } else if (cmd == "clutterRemoval") {
        once();
        clutter(line);
      } else {
        other(line);
      }
    }
    const auto require = [&](int line, const char* cmd, const char* usage) {
      if (line == 0) {
        throw ConfigError(origin_.source_ + ": missing required command " + cmd + " (expected a line '" + usage + "')");
      }
    };
    require(origin_.channel_line, "channelCfg", "channelCfg rxMask txMask cascading");
    require(origin_.adc_line, "adcCfg", "adcCfg numADCBits adcOutputFmt");
    require(origin_.adcbuf_line, "adcbufCfg", "adcbufCfg -1 adcOutputFmt SampleSwap ChanInterleave ChirpThreshold");
    require(origin_.profile_lines.empty() ? 0 : 1, "profileCfg",
            "profileCfg id startFreq idleTime adcStartTime rampEndTime txOutPower txPhaseShifter freqSlopeConst "
            "txStartTime numAdcSamples digOutSampleRate hpfCornerFreq1 hpfCornerFreq2 rxGain");
    require(origin_.chirp_lines.empty() ? 0 : 1, "chirpCfg",
            "chirpCfg startIdx endIdx profileId startFreqVar slopeVar idleVar adcStartVar txMask");
    require(origin_.frame_line, "frameCfg",
            "frameCfg chirpStartIdx chirpEndIdx numLoops numFrames framePeriodMs triggerSelect triggerDelayMs");

    // Capture layout: a real ADC stores one word a sample; a complex one 2-lane (xWR16/18/68xx,
    // non-interleaved) unless the ADC buffer interleaves the channels (xWR12/14xx 4-lane order).
    if (!config_.complex_adc()) {
      config_.bin_layout = BinLayout::kReal;
    } else {
      config_.bin_layout = config_.chan_interleave == 0 ? BinLayout::kComplex4Lane : BinLayout::kComplex2Lane;
    }
    config_.hardware.adc_bits = 12 + 2 * std::clamp(config_.adc_bits_code, 0, 2);
    detail::apply_board(config_, board, origin_);
    detail::validate_radar_config(config_, origin_);
    return std::move(config_);
  }

 private:
  [[noreturn]] void fail(const CfgLine& line, const std::string& what) const {
    throw ConfigError(origin_.line_text(line.number) + ": " + what);
  }

  std::vector<CfgLine> split() const {
    std::vector<CfgLine> lines;
    std::size_t pos = 0;
    int number = 0;
    while (pos < text_.size()) {
      std::size_t end = text_.find('\n', pos);
      if (end == std::string::npos) end = text_.size();
      std::string_view raw(text_.data() + pos, end - pos);
      pos = end + 1;
      ++number;
      if (const auto pct = raw.find('%'); pct != std::string_view::npos) raw = raw.substr(0, pct);
      CfgLine line;
      line.number = number;
      std::size_t i = 0;
      while (i < raw.size()) {
        while (i < raw.size() && std::isspace(static_cast<unsigned char>(raw[i]))) ++i;
        std::size_t j = i;
        while (j < raw.size() && !std::isspace(static_cast<unsigned char>(raw[j]))) ++j;
        if (j > i) {
          if (line.command.empty()) {
            line.command = std::string(raw.substr(i, j - i));
          } else {
            line.args.emplace_back(raw.substr(i, j - i));
          }
        }
        i = j;
      }
      if (!line.command.empty()) lines.push_back(std::move(line));
    }
    return lines;
  }

  template <std::size_t N>
  void count(const CfgLine& line, const std::array<ArgSpec, N>& specs, std::size_t skipped = 0) const {
    if (line.args.size() + skipped == N) return;
    std::string names;
    for (std::size_t i = skipped; i < N; ++i) names += std::string(" ") + specs[i].ti_name;
    fail(line, line.command + " has " + std::to_string(line.args.size()) + " argument" +
                   (line.args.size() == 1 ? "" : "s") + ", expected " + std::to_string(N - skipped) + ":" + names);
  }

  std::string arg_place(const CfgLine& line, std::size_t i, const char* ti_name) const {
    return line.command + " argument " + std::to_string(i + 1) + " (" + ti_name + ")";
  }

  double real(const CfgLine& line, std::size_t i, const char* ti_name, CfgUnit unit, const char* unit_name) const {
    std::string_view t = line.args[i];
    if (t.size() > 1 && t[0] == '+') t.remove_prefix(1);
    double v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    std::optional<double> si;
    if (ec == std::errc() && ptr == t.data() + t.size() && std::isfinite(v)) si = decimal_to_si(t, unit);
    if (!si) {
      fail(line, arg_place(line, i, ti_name) + " = \"" + shown(line.args[i]) + "\": expected a finite number" +
                     (unit_name[0] ? std::string(" in ") + unit_name : std::string()));
    }
    return *si;
  }

  long long integer(const CfgLine& line, std::size_t i, const char* ti_name, long long lo, long long hi,
                    const char* why = "") const {
    std::string_view t = line.args[i];
    if (t.size() > 1 && t[0] == '+') t.remove_prefix(1);
    long long v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size()) {
      fail(line, arg_place(line, i, ti_name) + " = \"" + shown(line.args[i]) + "\": expected an integer");
    }
    if (v < lo || v > hi) {
      fail(line, arg_place(line, i, ti_name) + " = " + std::to_string(v) + ": expected " + std::to_string(lo) +
                     ".." + std::to_string(hi) + why);
    }
    return v;
  }
  int int_arg(const CfgLine& line, std::size_t i, const char* ti_name) const {
    return static_cast<int>(integer(line, i, ti_name, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
  }

  void channel(const CfgLine& line) {
    count(line, kChannelArgs);
    origin_.channel_line = line.number;
    // Single-chip xWR devices: 4 receivers, 3 transmitters.
    config_.rx_mask = static_cast<std::uint32_t>(integer(line, 0, "rxChannelEn", 0, 15, " (single-chip xWR: RX0..RX3)"));
    config_.tx_mask = static_cast<std::uint32_t>(integer(line, 1, "txChannelEn", 0, 7, " (single-chip xWR: TX0..TX2)"));
    config_.cascading = int_arg(line, 2, "cascading");
  }

  void adc(const CfgLine& line) {
    count(line, kAdcArgs);
    origin_.adc_line = line.number;
    config_.adc_bits_code = int_arg(line, 0, "numADCBits");
    config_.adc_output_fmt = int_arg(line, 1, "adcOutputFmt");
  }

  void adcbuf(const CfgLine& line) {
    // SDK 3.x: subFrameIdx first; SDK 1.x (xWR14xx): without it.
    const bool with_subframe = line.args.size() != 4;
    if (with_subframe) count(line, kAdcbufArgs);
    origin_.adcbuf_line = line.number;
    origin_.adcbuf_has_subframe = with_subframe;
    std::size_t a = 0;
    if (with_subframe) {
      if (int_arg(line, 0, "subFrameIdx") != -1) {
        fail(line, arg_place(line, 0, "subFrameIdx") + " = " + line.args[0] +
                       ": expected -1 (legacy frame; advanced sub-frames are not supported)");
      }
      a = 1;
    }
    config_.adcbuf_output_fmt = int_arg(line, a, "adcOutputFmt");
    config_.sample_swap = int_arg(line, a + 1, "SampleSwap");
    config_.chan_interleave = int_arg(line, a + 2, "ChanInterleave");
    config_.chirp_threshold = int_arg(line, a + 3, "ChirpThreshold");
  }

  void profile(const CfgLine& line) {
    count(line, kProfileArgs);
    ProfileConfig p;
    p.id = int_arg(line, 0, "profileId");
    p.start_freq_hz = real(line, 1, "startFreq", kGHz, "GHz");
    p.idle_time_s = real(line, 2, "idleTime", kUs, "us");
    p.adc_start_time_s = real(line, 3, "adcStartTime", kUs, "us");
    p.ramp_end_time_s = real(line, 4, "rampEndTime", kUs, "us");
    p.tx_power_backoff_db = real(line, 5, "txOutPower", kPlain, "dB");
    p.tx_phase_shifter = int_arg(line, 6, "txPhaseShifter");
    p.slope_hz_per_s = real(line, 7, "freqSlopeConst", kMHzPerUs, "MHz/us");
    p.tx_start_time_s = real(line, 8, "txStartTime", kUs, "us");
    p.num_adc_samples = int_arg(line, 9, "numAdcSamples");
    p.sample_rate_hz = real(line, 10, "digOutSampleRate", kKsps, "ksps");
    p.hpf1_corner = int_arg(line, 11, "hpfCornerFreq1");
    p.hpf2_corner = int_arg(line, 12, "hpfCornerFreq2");
    p.rx_gain_db = real(line, 13, "rxGain", kPlain, "dB");
    config_.profiles.push_back(p);
    origin_.profile_lines.push_back(line.number);
  }

  void chirp(const CfgLine& line) {
    count(line, kChirpArgs);
    ChirpConfig c;
    c.start_idx = int_arg(line, 0, "chirpStartIndex");
    c.end_idx = int_arg(line, 1, "chirpEndIndex");
    c.profile_id = int_arg(line, 2, "profileIdentifier");
    c.start_freq_var_hz = real(line, 3, "startFrequencyVariation", kMHz, "MHz");
    c.slope_var_hz_per_s = real(line, 4, "frequencySlopeVariation", kMHzPerUs, "MHz/us");
    c.idle_var_s = real(line, 5, "idleTimeVariation", kUs, "us");
    c.adc_start_var_s = real(line, 6, "adcStartTimeVariation", kUs, "us");
    c.tx_mask = static_cast<std::uint32_t>(integer(line, 7, "txAntennaEnableMask", 0, 7, " (single-chip xWR: TX0..TX2)"));
    config_.chirps.push_back(c);
    origin_.chirp_lines.push_back(line.number);
  }

  void frame(const CfgLine& line) {
    count(line, kFrameArgs);
    origin_.frame_line = line.number;
    FrameConfig& f = config_.frame;
    f.chirp_start_idx = int_arg(line, 0, "chirpStartIndex");
    f.chirp_end_idx = int_arg(line, 1, "chirpEndIndex");
    f.num_loops = int_arg(line, 2, "numberOfLoops");
    f.num_frames = int_arg(line, 3, "numberOfFrames");
    f.frame_period_s = real(line, 4, "framePeriodicity", kMs, "ms");
    f.trigger_select = int_arg(line, 5, "triggerSelect");
    f.trigger_delay_s = real(line, 6, "frameTriggerDelay", kMs, "ms");
  }

  void clutter(const CfgLine& line) {
    // SDK 3.x: subFrameIdx enabled; SDK 1.x: enabled only.
    const bool with_subframe = line.args.size() != 1;
    if (with_subframe) {
      count(line, kClutterArgs);
      if (int_arg(line, 0, "subFrameIdx") != -1) {
        fail(line, arg_place(line, 0, "subFrameIdx") + " = " + line.args[0] +
                       ": expected -1 (legacy frame; advanced sub-frames are not supported)");
      }
    }
    config_.clutter_removal = integer(line, with_subframe ? 1 : 0, "enabled", 0, 1) == 1;
  }

  void other(const CfgLine& line) {
    const std::string& cmd = line.command;
    const bool identifier = std::isalpha(static_cast<unsigned char>(cmd[0])) &&
        std::all_of(cmd.begin(), cmd.end(), [](char ch) {
          return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
        });
    if (!identifier) {
      fail(line, "\"" + shown(cmd) + "\" is not a command name (expected a TI CLI command such as profileCfg)");
    }
    for (const char* used : kUsedCommands) {
      if (edit_distance(cmd, used) <= 2) {
        fail(line, "unknown command \"" + cmd + "\": did you mean " + used + "?");
      }
    }
    // Commands that change what is transmitted or how frames are built, which drn does not model.
    if (cmd == "dfeDataOutputMode" && !(line.args.size() == 1 && line.args[0] == "1")) {
      fail(line, "dfeDataOutputMode " + (line.args.empty() ? std::string("(none)") : shown(line.args[0])) +
                     ": expected 1 (frame-based chirps; continuous and advanced frame modes are not supported)");
    }
    if (cmd == "advFrameCfg" || cmd == "subFrameCfg") {
      fail(line, cmd + ": advanced frame configurations are not supported (expected frameCfg)");
    }
    if (cmd == "bpmCfg" && line.args.size() >= 2 && line.args[1] != "0") {
      fail(line, "bpmCfg enabled = " + shown(line.args[1]) + ": expected 0 (BPM-MIMO is not modelled; drn uses TDM-MIMO)");
    }
    config_.unused_commands.push_back("line " + std::to_string(line.number) + ": " + cmd);
  }

  const std::string& text_;
  CfgOrigin origin_;
  RadarConfig config_;
};

std::string scaled(double value, CfgUnit unit) { return si_to_decimal(value, unit); }

}  // namespace

namespace detail {

std::string read_text_file(const std::filesystem::path& path, std::size_t max_bytes) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st)) {
    throw ConfigError(path.string() + ": cannot read the radar configuration (no such file)");
  }
  if (std::filesystem::is_directory(st)) {
    throw ConfigError(path.string() + ": cannot read the radar configuration (a directory; expected a file)");
  }
  if (!std::filesystem::is_regular_file(st)) {
    throw ConfigError(path.string() + ": cannot read the radar configuration (not a regular file)");
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw ConfigError(path.string() + ": cannot read the radar configuration (" + ec.message() + ")");
  if (size > max_bytes) {
    throw ConfigError(path.string() + ": " + std::to_string(size) + " bytes is too large for a radar configuration (at most " +
                      std::to_string(max_bytes) + " bytes expected)");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in) throw ConfigError(path.string() + ": cannot read the radar configuration");
  return ss.str();
}

RadarConfig parse_ti_cfg_with_board(const std::string& text, const std::string& source_name,
                                    const std::optional<std::string>& board) {
  return CfgParser(text, source_name).run(board);
}

RadarConfig load_ti_cfg_with_board(const std::filesystem::path& path, const std::optional<std::string>& board) {
  return parse_ti_cfg_with_board(read_text_file(path, kMaxCfgBytes), path.string(), board);
}

}  // namespace detail

RadarConfig parse_ti_cfg(const std::string& text, const std::string& source_name) {
  return detail::parse_ti_cfg_with_board(text, source_name, std::nullopt);
}

RadarConfig load_ti_cfg(const std::filesystem::path& path) { return detail::load_ti_cfg_with_board(path, std::nullopt); }

std::string to_ti_cfg(const RadarConfig& c) {
  std::ostringstream out;
  out << "% written by drn from " << (c.source.empty() ? std::string("a radar configuration") : c.source) << "\n";
  out << "% board " << c.geometry.board << "; hardware figures and antenna positions are not part of a .cfg\n";
  out << "sensorStop\nflushCfg\ndfeDataOutputMode 1\n";
  out << "channelCfg " << c.rx_mask << ' ' << c.tx_mask << ' ' << c.cascading << "\n";
  out << "adcCfg " << c.adc_bits_code << ' ' << c.adc_output_fmt << "\n";
  out << "adcbufCfg -1 " << c.adcbuf_output_fmt << ' ' << c.sample_swap << ' ' << c.chan_interleave << ' '
      << c.chirp_threshold << "\n";
  for (const auto& p : c.profiles) {
    out << "profileCfg " << p.id << ' ' << scaled(p.start_freq_hz, kGHz) << ' ' << scaled(p.idle_time_s, kUs) << ' '
        << scaled(p.adc_start_time_s, kUs) << ' ' << scaled(p.ramp_end_time_s, kUs) << ' '
        << scaled(p.tx_power_backoff_db, kPlain) << ' ' << p.tx_phase_shifter << ' '
        << scaled(p.slope_hz_per_s, kMHzPerUs) << ' ' << scaled(p.tx_start_time_s, kUs) << ' ' << p.num_adc_samples
        << ' ' << scaled(p.sample_rate_hz, kKsps) << ' ' << p.hpf1_corner << ' ' << p.hpf2_corner << ' '
        << scaled(p.rx_gain_db, kPlain) << "\n";
  }
  for (const auto& ch : c.chirps) {
    out << "chirpCfg " << ch.start_idx << ' ' << ch.end_idx << ' ' << ch.profile_id << ' '
        << scaled(ch.start_freq_var_hz, kMHz) << ' ' << scaled(ch.slope_var_hz_per_s, kMHzPerUs) << ' '
        << scaled(ch.idle_var_s, kUs) << ' ' << scaled(ch.adc_start_var_s, kUs) << ' ' << ch.tx_mask << "\n";
  }
  const FrameConfig& f = c.frame;
  out << "frameCfg " << f.chirp_start_idx << ' ' << f.chirp_end_idx << ' ' << f.num_loops << ' ' << f.num_frames << ' '
      << scaled(f.frame_period_s, kMs) << ' ' << f.trigger_select << ' ' << scaled(f.trigger_delay_s, kMs) << "\n";
  out << "lowPower 0 0\n";
  out << "clutterRemoval -1 " << (c.clutter_removal ? 1 : 0) << "\n";
  out << "sensorStart\n";
  return out.str();
}

}  // namespace drn
