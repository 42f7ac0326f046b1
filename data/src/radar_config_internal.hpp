#pragma once
// Private to drn::data: the validation shared by the TI .cfg and the JSON readers, so that both
// report the same problems, each naming its own place (a .cfg line and argument, or a JSON key).
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "drn/data/radar_config.hpp"

namespace drn::detail {

/// The parts of a RadarConfig that come from one place in a source file.
enum class ConfigPart { kChannel, kAdc, kAdcbuf, kProfile, kChirp, kFrame, kHardware, kAntennas, kBoard };

/// Tells where a configuration item came from, for error messages.
class ConfigOrigin {
 public:
  virtual ~ConfigOrigin() = default;
  /// `index`: element of profiles/chirps (0 otherwise); `field`: the RadarConfig member name
  /// (e.g. "slope_hz_per_s"). Returns e.g. "radar.cfg line 9: profileCfg argument 8 (freqSlopeConst)"
  /// or "radar.json: key profiles[0].slope_hz_per_s".
  virtual std::string where(ConfigPart part, std::size_t index, std::string_view field) const = 0;
};

/// Apply the board preset (or, with no name, the default: awr1843boost when the masks fit it,
/// else ula) sized by the channel masks. Throws ConfigError at `origin` for an unknown board.
void apply_board(RadarConfig& config, const std::optional<std::string>& board, const ConfigOrigin& origin);

/// Every check on a complete configuration (limits documented in radar_config.cpp). Throws the first
/// problem found as ConfigError: place, value (with units) and what was expected.
void validate_radar_config(const RadarConfig& config, const ConfigOrigin& origin);

/// "77 GHz", "60 us", "10 MHz/us": a value in SI with an engineering prefix, for messages.
std::string format_quantity(double value_si, std::string_view unit);

/// Shortest decimal text of `value` that reads back to exactly `value` (for writers).
std::string exact_decimal(double value);

/// Parsers honour these limits (they are also what validate_radar_config enforces).
inline constexpr int kMaxChirpIndex = 511;   ///< TI chirp RAM: 512 chirp definitions
inline constexpr int kMaxProfileId = 3;      ///< TI: up to 4 profiles
inline constexpr int kMaxLoops = 255;        ///< TI frameCfg numLoops 1..255
inline constexpr int kMaxFrames = 65535;     ///< TI frameCfg numFrames 0..65535 (0 = infinite)

}  // namespace drn::detail

namespace drn::detail {

/// The readers with a board preset applied before validation (so that a TX mask naming an antenna
/// the board lacks is reported at its .cfg line or JSON key). No board: the file's own (JSON
/// "board" or "antennas") or the default of apply_board().
RadarConfig parse_ti_cfg_with_board(const std::string& text, const std::string& source_name,
                                    const std::optional<std::string>& board);
RadarConfig load_ti_cfg_with_board(const std::filesystem::path& path, const std::optional<std::string>& board);
RadarConfig load_radar_json_with_board(const std::filesystem::path& path, const std::optional<std::string>& board);
RadarConfig parse_radar_json_with_board(const std::string& text, const std::string& source_name,
                                        const std::optional<std::string>& board);

/// Read a whole (small) text file; ConfigError when it cannot be read or exceeds `max_bytes`.
std::string read_text_file(const std::filesystem::path& path, std::size_t max_bytes);

}  // namespace drn::detail
