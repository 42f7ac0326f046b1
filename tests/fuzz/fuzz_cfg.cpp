// libFuzzer target for the radar configuration readers: the TI .cfg parser and the JSON radar
// parser get the same bytes. Whatever the bytes, a reader either returns a configuration that
// validates (then its derived figures, summary and .cfg text must work and read back) or throws
// drn::ConfigError; any other exception or a crash is a finding.
//   clang++ build: cmake -DDRN_BUILD_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ ...; ./fuzz_cfg configs/
#include <cstddef>
#include <cstdint>
#include <cmath>
#include <string>

#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"

namespace {

void check_accepted(const drn::RadarConfig& config) {
  const drn::DerivedFigures d = drn::derive_figures(config);
  if (!std::isfinite(d.max_range_m) || !std::isfinite(d.max_velocity_mps) || d.virtual_elements <= 0) __builtin_trap();
  (void)drn::format_info(config);
  // The writer's text must read back to the same cube (validated configurations always do).
  const drn::RadarConfig back = drn::parse_ti_cfg(drn::to_ti_cfg(config), "fuzz-roundtrip.cfg");
  const drn::CubeShape a = config.cube_shape(), b = back.cube_shape();
  if (a.loops != b.loops || a.slots != b.slots || a.rx != b.rx || a.samples != b.samples) __builtin_trap();
  if (back.profile().slope_hz_per_s != config.profile().slope_hz_per_s) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    check_accepted(drn::parse_ti_cfg(text, "fuzz.cfg"));
  } catch (const drn::ConfigError&) {
  }
  try {
    const drn::RadarConfig config = drn::parse_radar_json(text, "fuzz.json");
    // A JSON file may use masks wider than a single-chip .cfg allows; round trip only what fits.
    if (config.rx_mask <= 0xF && config.tx_mask <= 0x7 && config.geometry.board != "explicit") check_accepted(config);
  } catch (const drn::ConfigError&) {
  }
  return 0;
}
