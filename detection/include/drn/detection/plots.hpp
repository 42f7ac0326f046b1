#pragma once
// PNG heat maps for people: a colour-mapped dB image with labelled axes in physical units, a
// title, a colour bar and detection markers. Drawn with drn::image's own rasteriser (raster.hpp) and
// PNG encoder: no OpenCV library is loaded to plot.
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace drn {

struct HeatmapAxes {
  std::string title;
  std::string x_label, y_label, colorbar_label;
  /// Physical extent of the image: column 0's left edge is x_min, the last column's right edge
  /// x_max; row 0 is drawn at the bottom (y_min), the last row at the top (y_max).
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  /// colours span [max(max - dynamic_range_db, 10th percentile), max]: noise floor dark
  double dynamic_range_db = 60.0;
};

struct PlotMarker {
  double x = 0, y = 0;  ///< in axis units
};

/// Writes `values_db` (rows x cols, row-major) as a PNG. Throws InputError if the file cannot be
/// written (naming the path) or the values are not rows x cols.
/// Thread-safe (two plots may be written at once).
void write_heatmap_png(const std::filesystem::path& path, std::span<const float> values_db, std::size_t rows,
                       std::size_t cols, const HeatmapAxes& axes, std::span<const PlotMarker> markers);


/// "Nice" tick positions (1, 2, 5 x 10^k steps) covering [lo, hi], about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target = 7);

}  // namespace drn
