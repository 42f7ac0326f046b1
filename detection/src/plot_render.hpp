#pragma once
// Internal: the renderer behind write_heatmap_png (plot_render.cpp) and the helpers its tests share.
#include <cstddef>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <span>
#include <vector>

#include "drn/detection/plots.hpp"

namespace drn {
namespace detail {
/// nice_ticks (plots.hpp).
inline std::vector<double> nice_ticks_impl(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo)) return ticks;
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step)
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  return ticks;
}
/// Colour levels of the map (palette entries 0..kHeatmapLevels-1; the rest of the 256 are greys for
/// the annotations): a value's level is round((kHeatmapLevels - 1) * t), t in [0, 1] its place in the
/// colour range, shown as entry heatmap_level_viridis_entry(level) of OpenCV's 256-entry viridis map.
inline constexpr int kHeatmapLevels = 240;
inline int heatmap_level_viridis_entry(int level) {
  return static_cast<int>(std::lround(255.0 * level / (kHeatmapLevels - 1)));
}
}  // namespace detail

/// Draws and writes the PNG; arguments already validated by write_heatmap_png.
void render_heatmap_png(const std::filesystem::path& path, std::span<const float> values_db, std::size_t rows,
                        std::size_t cols, const HeatmapAxes& axes, std::span<const PlotMarker> markers);

}  // namespace drn
