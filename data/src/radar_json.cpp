// JSON radar file: the fields of a TI .cfg under SI-named keys (the RadarConfig member names),
// plus the hardware figures a synthesizer needs and optional explicit antenna positions.
//
// {
//   "comment": "optional free text",
//   "board": "awr1843boost",                       // or "antennas" (not both); neither: default board
//   "antennas": {"units": "half_wavelength" | "m", "tx": [[h, v], ...], "rx": [[h, v], ...]},
//   "channels": {"rx_mask": 15, "tx_mask": 7, "cascading": 0},
//   "adc": {"bits": 16, "format": "complex" | "complex_2x" | "real", "q_first": false,
//           "layout": "complex_2lane" | "complex_4lane" | "real", "chirp_threshold": 1},   // all optional
//   "profile": {...} or "profiles": [{...}, ...]:  id, start_freq_hz, idle_time_s, adc_start_time_s,
//           ramp_end_time_s, slope_hz_per_s, num_adc_samples, sample_rate_hz (required);
//           tx_power_backoff_db, tx_phase_shifter, tx_start_time_s, hpf1_corner, hpf2_corner, rx_gain_db
//   "chirps": [{"start_idx", "end_idx", "tx_mask" (required), "profile_id", "start_freq_var_hz",
//               "slope_var_hz_per_s", "idle_var_s", "adc_start_var_s"}],
//   "frame": {"chirp_start_idx", "chirp_end_idx", "num_loops", "frame_period_s" (required),
//             "num_frames", "trigger_select", "trigger_delay_s"},
//   "clutter_removal": false,
//   "hardware": {"tx_power_dbm", "tx_antenna_gain_dbi", "rx_antenna_gain_dbi", "noise_figure_db",
//                "system_loss_db", "adc_full_scale_dbm", "phase_noise_dbc_per_hz"}   // all optional
// }
// Unknown or repeated keys are errors (a typo must not silently fall back to a default).
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"
#include "radar_config_internal.hpp"

namespace drn {

namespace {

using detail::ConfigPart;
using nlohmann::json;

constexpr std::size_t kMaxJsonBytes = 4 << 20;

std::string shown(const json& value) {
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

/// Maps a validated part and member back to the key it was read from.
class JsonOrigin final : public detail::ConfigOrigin {
 public:
  explicit JsonOrigin(std::string source) : source_(std::move(source)) {}
  std::string source_;
  bool single_profile = false;  ///< "profile": {...} rather than "profiles": [...]

  std::string key(const std::string& path) const { return source_ + ": key " + path; }

  std::string where(ConfigPart part, std::size_t index, std::string_view field) const override {
    const std::string f(field);
    const auto join = [&](const std::string& prefix) { return key(f.empty() ? prefix : prefix + "." + f); };
    switch (part) {
      case ConfigPart::kChannel: return join("channels");
      case ConfigPart::kAdc:
      case ConfigPart::kAdcbuf: {
        static const std::map<std::string, std::string> kAdcKeys{
            {"adc_bits_code", "bits"},      {"adc_output_fmt", "format"}, {"adcbuf_output_fmt", "format"},
            {"sample_swap", "q_first"},     {"chan_interleave", "layout"}, {"bin_layout", "layout"},
            {"chirp_threshold", "chirp_threshold"}};
        const auto it = kAdcKeys.find(f);
        return key(it == kAdcKeys.end() ? std::string("adc") : "adc." + it->second);
      }
      case ConfigPart::kProfile:
        return join(single_profile ? std::string("profile") : "profiles[" + std::to_string(index) + "]");
      case ConfigPart::kChirp: return join("chirps[" + std::to_string(index) + "]");
      case ConfigPart::kFrame: return join("frame");
      case ConfigPart::kHardware: return join("hardware");
      case ConfigPart::kAntennas: return join("antennas");
      case ConfigPart::kBoard: return key("board");
    }
    return source_;
  }
};

/// Reads the members of one JSON object, remembering which keys were used, so that the rest
/// (typos) are reported.
class ObjectReader {
 public:
  ObjectReader(const json& object, std::string path, const JsonOrigin& origin)
      : object_(object), path_(std::move(path)), origin_(origin) {
    if (!object_.is_object()) fail_at(path_, "expected an object, got " + shown(object_));
  }

  [[noreturn]] void fail_at(const std::string& path, const std::string& what) const {
    throw ConfigError(origin_.key(path) + ": " + what);
  }
  std::string path_of(const std::string& name) const { return path_.empty() ? name : path_ + "." + name; }

  const json* find(const std::string& name) {
    used_.insert(name);
    const auto it = object_.find(name);
    return it == object_.end() ? nullptr : &*it;
  }
  const json& require(const std::string& name) {
    const json* v = find(name);
    if (v == nullptr) fail_at(path_of(name), "missing (required)");
    return *v;
  }

  double number(const std::string& name, std::optional<double> fallback = std::nullopt) {
    const json* v = fallback ? find(name) : &require(name);
    if (v == nullptr) return *fallback;
    if (!v->is_number()) fail_at(path_of(name), "expected a number, got " + shown(*v));
    return v->get<double>();
  }
  long long integer(const std::string& name, std::optional<long long> fallback = std::nullopt,
                    long long lo = std::numeric_limits<int>::min(), long long hi = std::numeric_limits<int>::max()) {
    const json* v = fallback ? find(name) : &require(name);
    if (v == nullptr) return *fallback;
    long long out = 0;
    if (v->is_number_integer()) {
      out = v->is_number_unsigned() ? static_cast<long long>(std::min<std::uint64_t>(v->get<std::uint64_t>(), 1ull << 62))
                                    : v->get<long long>();
    } else if (v->is_number_float() && std::nearbyint(v->get<double>()) == v->get<double>() &&
               std::fabs(v->get<double>()) < 1e15) {
      out = static_cast<long long>(v->get<double>());
    } else {
      fail_at(path_of(name), "expected an integer, got " + shown(*v));
    }
    if (out < lo || out > hi) {
      fail_at(path_of(name), "value " + std::to_string(out) + ": expected " + std::to_string(lo) + ".." + std::to_string(hi));
    }
    return out;
  }
  bool boolean(const std::string& name, bool fallback) {
    const json* v = find(name);
    if (v == nullptr) return fallback;
    if (!v->is_boolean()) fail_at(path_of(name), "expected true or false, got " + shown(*v));
    return v->get<bool>();
  }
  std::string choice(const std::string& name, const std::vector<std::string>& allowed, const std::string& fallback) {
    const json* v = find(name);
    if (v == nullptr) return fallback;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
    if (v->is_string()) {
      for (const auto& a : allowed) {
        if (v->get<std::string>() == a) return a;
      }
    }
    fail_at(path_of(name), "expected one of " + list + ", got " + shown(*v));
  }

  /// Reports the first key that was never asked for.
  void finish() const {
    for (const auto& [name, value] : object_.items()) {
      if (used_.count(name) == 0) {
        std::string known;
        for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
        fail_at(path_of(name), "unknown key (known keys here: " + known + ")");
      }
    }
  }

 private:
  const json& object_;
  std::string path_;
  const JsonOrigin& origin_;
  std::set<std::string> used_;
};

ProfileConfig read_profile(ObjectReader r, bool single) {
  ProfileConfig p;
  p.id = static_cast<int>(r.integer("id", single ? std::optional<long long>(0) : std::nullopt));
  p.start_freq_hz = r.number("start_freq_hz");
  p.idle_time_s = r.number("idle_time_s");
  p.adc_start_time_s = r.number("adc_start_time_s");
  p.ramp_end_time_s = r.number("ramp_end_time_s");
  p.slope_hz_per_s = r.number("slope_hz_per_s");
  p.num_adc_samples = static_cast<int>(r.integer("num_adc_samples"));
  p.sample_rate_hz = r.number("sample_rate_hz");
  p.tx_power_backoff_db = r.number("tx_power_backoff_db", 0.0);
  p.tx_phase_shifter = static_cast<int>(r.integer("tx_phase_shifter", 0));
  p.tx_start_time_s = r.number("tx_start_time_s", 0.0);
  p.hpf1_corner = static_cast<int>(r.integer("hpf1_corner", 0));
  p.hpf2_corner = static_cast<int>(r.integer("hpf2_corner", 0));
  p.rx_gain_db = r.number("rx_gain_db", 30.0);
  r.finish();
  return p;
}

ChirpConfig read_chirp(ObjectReader r) {
  ChirpConfig c;
  c.start_idx = static_cast<int>(r.integer("start_idx"));
  c.end_idx = static_cast<int>(r.integer("end_idx"));
  c.tx_mask = static_cast<std::uint32_t>(r.integer("tx_mask", std::nullopt, 0, 0xFFFFFFFFll));
  c.profile_id = static_cast<int>(r.integer("profile_id", 0));
  c.start_freq_var_hz = r.number("start_freq_var_hz", 0.0);
  c.slope_var_hz_per_s = r.number("slope_var_hz_per_s", 0.0);
  c.idle_var_s = r.number("idle_var_s", 0.0);
  c.adc_start_var_s = r.number("adc_start_var_s", 0.0);
  r.finish();
  return c;
}

void read_positions(const json& list, const std::string& path, const ObjectReader& r, double to_half_wavelengths,
                    std::vector<double>& h, std::vector<double>& v) {
  if (!list.is_array()) r.fail_at(path, "expected an array of [h, v] pairs, got " + shown(list));
  for (std::size_t i = 0; i < list.size(); ++i) {
    const json& e = list[i];
    const std::string at = path + "[" + std::to_string(i) + "]";
    if (!e.is_array() || e.size() != 2 || !e[0].is_number() || !e[1].is_number()) {
      r.fail_at(at, "expected a pair of numbers [h, v], got " + shown(e));
    }
    h.push_back(e[0].get<double>() * to_half_wavelengths);
    v.push_back(e[1].get<double>() * to_half_wavelengths);
  }
}

/// The parser's callback sees every key as it is read: a key repeated within one object is an
/// error (nlohmann would silently keep the last).
json parse_strict(const std::string& text, const JsonOrigin& origin) {
  std::vector<std::set<std::string>> keys;
  std::vector<std::string> stack_names;
  std::string duplicate;
  const json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start: keys.emplace_back(); break;
      case json::parse_event_t::object_end:
        if (!keys.empty()) keys.pop_back();
        break;
      case json::parse_event_t::key:
        if (!keys.empty() && !keys.back().insert(parsed.get<std::string>()).second && duplicate.empty()) {
          duplicate = parsed.get<std::string>();
        }
        break;
      default: break;
    }
    return true;
  };
  json doc;
  try {
    doc = json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const json::exception& e) {
    throw ConfigError(origin.source_ + ": not valid JSON (" + e.what() + ")");
  }
  if (!duplicate.empty()) {
    throw ConfigError(origin.source_ + ": key \"" + duplicate + "\" appears twice in one object (expected once)");
  }
  return doc;
}

}  // namespace

namespace detail {

RadarConfig parse_radar_json_with_board(const std::string& text, const std::string& source_name,
                                        const std::optional<std::string>& board) {
  JsonOrigin origin(source_name);
  const json doc = parse_strict(text, origin);
  RadarConfig c;
  c.source = source_name;
  ObjectReader top(doc, "", origin);
  if (const json* comment = top.find("comment"); comment != nullptr && !comment->is_string()) {
    top.fail_at("comment", "expected a string, got " + shown(*comment));
  }

  {
    ObjectReader r(top.require("channels"), "channels", origin);
    c.rx_mask = static_cast<std::uint32_t>(r.integer("rx_mask", std::nullopt, 0, 0xFFFFFFFFll));
    c.tx_mask = static_cast<std::uint32_t>(r.integer("tx_mask", std::nullopt, 0, 0xFFFFFFFFll));
    c.cascading = static_cast<int>(r.integer("cascading", 0));
    r.finish();
  }

  std::optional<BinLayout> layout;
  if (const json* adc = top.find("adc"); adc != nullptr) {
    ObjectReader r(*adc, "adc", origin);
    const long long bits = r.integer("bits", 16);
    if (bits != 12 && bits != 14 && bits != 16) {
      r.fail_at("adc.bits", "value " + std::to_string(bits) + ": expected 12, 14 or 16");
    }
    c.adc_bits_code = static_cast<int>((bits - 12) / 2);
    const std::string format = r.choice("format", {"real", "complex", "complex_2x"}, "complex");
    c.adc_output_fmt = format == "real" ? 0 : format == "complex" ? 1 : 2;
    c.adcbuf_output_fmt = format == "real" ? 1 : 0;
    c.sample_swap = r.boolean("q_first", false) ? 1 : 0;
    c.chirp_threshold = static_cast<int>(r.integer("chirp_threshold", 1));
    const std::string lay = r.choice("layout", {"complex_2lane", "complex_4lane", "real"}, "");
    if (lay == "complex_2lane") layout = BinLayout::kComplex2Lane;
    if (lay == "complex_4lane") layout = BinLayout::kComplex4Lane;
    if (lay == "real") layout = BinLayout::kReal;
    r.finish();
  }
  if (!layout) layout = c.complex_adc() ? BinLayout::kComplex2Lane : BinLayout::kReal;
  c.bin_layout = *layout;
  c.chan_interleave = c.bin_layout == BinLayout::kComplex4Lane ? 0 : 1;
  c.hardware.adc_bits = 12 + 2 * c.adc_bits_code;

  const json* profile = top.find("profile");
  const json* profiles = top.find("profiles");
  if ((profile == nullptr) == (profiles == nullptr)) {
    throw ConfigError(source_name + ": expected exactly one of the keys \"profile\" (an object) or \"profiles\" (an array)");
  }
  if (profile != nullptr) {
    origin.single_profile = true;
    c.profiles.push_back(read_profile(ObjectReader(*profile, "profile", origin), true));
  } else {
    if (!profiles->is_array() || profiles->empty()) {
      top.fail_at("profiles", "expected a non-empty array of profile objects, got " + shown(*profiles));
    }
    for (std::size_t i = 0; i < profiles->size(); ++i) {
      c.profiles.push_back(read_profile(ObjectReader((*profiles)[i], "profiles[" + std::to_string(i) + "]", origin), false));
    }
  }

  const json& chirps = top.require("chirps");
  if (!chirps.is_array() || chirps.empty()) {
    top.fail_at("chirps", "expected a non-empty array of chirp objects, got " + shown(chirps));
  }
  for (std::size_t i = 0; i < chirps.size(); ++i) {
    c.chirps.push_back(read_chirp(ObjectReader(chirps[i], "chirps[" + std::to_string(i) + "]", origin)));
  }

  {
    ObjectReader r(top.require("frame"), "frame", origin);
    FrameConfig& f = c.frame;
    f.chirp_start_idx = static_cast<int>(r.integer("chirp_start_idx"));
    f.chirp_end_idx = static_cast<int>(r.integer("chirp_end_idx"));
    f.num_loops = static_cast<int>(r.integer("num_loops"));
    f.frame_period_s = r.number("frame_period_s");
    f.num_frames = static_cast<int>(r.integer("num_frames", 0));
    f.trigger_select = static_cast<int>(r.integer("trigger_select", 1));
    f.trigger_delay_s = r.number("trigger_delay_s", 0.0);
    r.finish();
  }

  c.clutter_removal = top.boolean("clutter_removal", false);

  if (const json* hw = top.find("hardware"); hw != nullptr) {
    ObjectReader r(*hw, "hardware", origin);
    RadarHardware& h = c.hardware;
    if (hw->is_object() && hw->contains("adc_bits")) {
      r.fail_at("hardware.adc_bits", "not a hardware key: the ADC resolution is adc.bits");
    }
    h.tx_power_dbm = r.number("tx_power_dbm", h.tx_power_dbm);
    h.tx_antenna_gain_dbi = r.number("tx_antenna_gain_dbi", h.tx_antenna_gain_dbi);
    h.rx_antenna_gain_dbi = r.number("rx_antenna_gain_dbi", h.rx_antenna_gain_dbi);
    h.noise_figure_db = r.number("noise_figure_db", h.noise_figure_db);
    h.system_loss_db = r.number("system_loss_db", h.system_loss_db);
    h.adc_full_scale_dbm = r.number("adc_full_scale_dbm", h.adc_full_scale_dbm);
    h.phase_noise_dbc_per_hz = r.number("phase_noise_dbc_per_hz", h.phase_noise_dbc_per_hz);
    r.finish();
  }

  const json* board_key = top.find("board");
  const json* antennas = top.find("antennas");
  top.finish();
  if (board_key != nullptr && antennas != nullptr) {
    throw ConfigError(source_name + ": keys \"board\" and \"antennas\" both given: expected one of them");
  }
  if (board_key != nullptr && !board_key->is_string()) top.fail_at("board", "expected a board name string, got " + shown(*board_key));

  if (board) {
    apply_board(c, board, origin);  // a board named by the caller wins over the file's geometry
  } else if (antennas != nullptr) {
    ObjectReader r(*antennas, "antennas", origin);
    const std::string units = r.choice("units", {"half_wavelength", "m"}, "half_wavelength");
    // Positions in metres are expressed in half-wavelengths of the band-centre wavelength, which
    // needs a valid profile: validate the profile part first (checks run again below).
    double scale = 1.0;
    if (units == "m") {
      RadarConfig probe = c;
      probe.geometry = board_geometry("ula", std::bit_width(c.tx_mask), std::bit_width(c.rx_mask));
      validate_radar_config(probe, origin);
      scale = 2.0 / c.wavelength_m();
    }
    c.geometry = AntennaGeometry{};
    c.geometry.board = "explicit";
    read_positions(r.require("tx"), "antennas.tx", r, scale, c.geometry.tx_h, c.geometry.tx_v);
    read_positions(r.require("rx"), "antennas.rx", r, scale, c.geometry.rx_h, c.geometry.rx_v);
    r.finish();
  } else {
    std::optional<std::string> name;
    if (board_key != nullptr) name = board_key->get<std::string>();
    apply_board(c, name, origin);
  }
  validate_radar_config(c, origin);
  return c;
}

RadarConfig load_radar_json_with_board(const std::filesystem::path& path, const std::optional<std::string>& board) {
  return parse_radar_json_with_board(read_text_file(path, kMaxJsonBytes), path.string(), board);
}

}  // namespace detail

RadarConfig load_radar_json(const std::filesystem::path& path) {
  return detail::load_radar_json_with_board(path, std::nullopt);
}

RadarConfig parse_radar_json(const std::string& text, const std::string& source_name) {
  return detail::parse_radar_json_with_board(text, source_name, std::nullopt);
}

std::string to_radar_json(const RadarConfig& c) {
  json doc;
  doc["comment"] = "written by drn from " + (c.source.empty() ? std::string("a radar configuration") : c.source);
  doc["channels"] = {{"rx_mask", c.rx_mask}, {"tx_mask", c.tx_mask}, {"cascading", c.cascading}};
  doc["adc"] = {{"bits", 12 + 2 * c.adc_bits_code},
                {"format", c.adc_output_fmt == 0 ? "real" : c.adc_output_fmt == 1 ? "complex" : "complex_2x"},
                {"q_first", c.sample_swap == 1},
                {"layout", c.bin_layout == BinLayout::kReal            ? "real"
                           : c.bin_layout == BinLayout::kComplex4Lane ? "complex_4lane"
                                                                      : "complex_2lane"},
                {"chirp_threshold", c.chirp_threshold}};
  json profiles = json::array();
  for (const auto& p : c.profiles) {
    profiles.push_back({{"id", p.id},
                        {"start_freq_hz", p.start_freq_hz},
                        {"idle_time_s", p.idle_time_s},
                        {"adc_start_time_s", p.adc_start_time_s},
                        {"ramp_end_time_s", p.ramp_end_time_s},
                        {"tx_power_backoff_db", p.tx_power_backoff_db},
                        {"tx_phase_shifter", p.tx_phase_shifter},
                        {"slope_hz_per_s", p.slope_hz_per_s},
                        {"tx_start_time_s", p.tx_start_time_s},
                        {"num_adc_samples", p.num_adc_samples},
                        {"sample_rate_hz", p.sample_rate_hz},
                        {"hpf1_corner", p.hpf1_corner},
                        {"hpf2_corner", p.hpf2_corner},
                        {"rx_gain_db", p.rx_gain_db}});
  }
  doc["profiles"] = profiles;
  json chirps = json::array();
  for (const auto& ch : c.chirps) {
    chirps.push_back({{"start_idx", ch.start_idx},
                      {"end_idx", ch.end_idx},
                      {"profile_id", ch.profile_id},
                      {"start_freq_var_hz", ch.start_freq_var_hz},
                      {"slope_var_hz_per_s", ch.slope_var_hz_per_s},
                      {"idle_var_s", ch.idle_var_s},
                      {"adc_start_var_s", ch.adc_start_var_s},
                      {"tx_mask", ch.tx_mask}});
  }
  doc["chirps"] = chirps;
  const FrameConfig& f = c.frame;
  doc["frame"] = {{"chirp_start_idx", f.chirp_start_idx}, {"chirp_end_idx", f.chirp_end_idx},
                  {"num_loops", f.num_loops},             {"num_frames", f.num_frames},
                  {"frame_period_s", f.frame_period_s},   {"trigger_select", f.trigger_select},
                  {"trigger_delay_s", f.trigger_delay_s}};
  doc["clutter_removal"] = c.clutter_removal;
  const RadarHardware& h = c.hardware;
  doc["hardware"] = {{"tx_power_dbm", h.tx_power_dbm},
                     {"tx_antenna_gain_dbi", h.tx_antenna_gain_dbi},
                     {"rx_antenna_gain_dbi", h.rx_antenna_gain_dbi},
                     {"noise_figure_db", h.noise_figure_db},
                     {"system_loss_db", h.system_loss_db},
                     {"adc_full_scale_dbm", h.adc_full_scale_dbm},
                     {"phase_noise_dbc_per_hz", h.phase_noise_dbc_per_hz}};
  const AntennaGeometry& g = c.geometry;
  const bool preset = !g.board.empty() && g.board != "explicit";
  if (preset) {
    doc["board"] = g.board;
  } else {
    json tx = json::array(), rx = json::array();
    for (std::size_t i = 0; i < g.tx_h.size(); ++i) tx.push_back({g.tx_h[i], g.tx_v[i]});
    for (std::size_t i = 0; i < g.rx_h.size(); ++i) rx.push_back({g.rx_h[i], g.rx_v[i]});
    doc["antennas"] = {{"units", "half_wavelength"}, {"tx", tx}, {"rx", rx}};
  }
  return doc.dump(2) + "\n";
}

}  // namespace drn
