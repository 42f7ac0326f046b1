// Heat-map PNGs (see plots.hpp): argument checks; the drawing is plot_render.cpp.
#include "drn/detection/plots.hpp"

#include <string>
#include <vector>

#include "drn/data/errors.hpp"
#include "plot_render.hpp"

namespace drn {

std::vector<double> nice_ticks(double lo, double hi, int target) { return detail::nice_ticks_impl(lo, hi, target); }

void write_heatmap_png(const std::filesystem::path& path, std::span<const float> values_db, std::size_t rows,
                       std::size_t cols, const HeatmapAxes& axes, std::span<const PlotMarker> markers) {
  if (rows == 0 || cols == 0 || values_db.size() != rows * cols)
    throw InputError("plot " + path.string() + ": image of " + std::to_string(rows) + " x " + std::to_string(cols) +
                     " cells needs that many values, got " + std::to_string(values_db.size()));
  render_heatmap_png(path, values_db, rows, cols, axes, markers);
}

}  // namespace drn
