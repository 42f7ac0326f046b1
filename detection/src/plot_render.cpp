// The drawing half of the heat-map PNGs (plots.hpp), with drn::image's rasteriser (no OpenCV), encoded
// by drn::image as a palette PNG.
//
// Palette: the map and the colour bar use kMapLevels = 240 evenly spaced entries of the 256-entry
// viridis map (0.25 dB per level over a 60 dB range instead of 0.24 dB: no visible difference), the
// annotations 16 greys from black (index kMapLevels) to white (255). The canvas is drawn in palette
// indices (one byte per pixel: a third of the memory to touch, fill and deflate of an R,G,B canvas):
// the map and the bar are their levels, the frame, ticks and text black on white (the bitmap font
// and the axis-aligned lines need no anti-aliasing). The detection rings, anti-aliased over the map,
// are drawn in R,G,B on a small patch around each ring and mapped back to the nearest palette colour.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "drn/data/errors.hpp"
#include "drn/detection/plots.hpp"
#include "drn/image/png.hpp"
#include "drn/image/raster.hpp"
#include "plot_render.hpp"

namespace drn {

namespace {

using image::IndexImage;
using image::Rgb;

std::string tick_text(double v, double step) {
  char buf[32];
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// Font scale of all text: 14-pixel capitals on a 1005 x 735 plot; the title is bold.
constexpr int kTextScale = 2;

// Palette of every plot (see the top of this file): entries 0..kMapLevels-1 the map levels (viridis),
// then kGreys greys from black to white.
constexpr int kMapLevels = detail::kHeatmapLevels, kGreys = 256 - kMapLevels;
constexpr std::uint8_t kBlack = kMapLevels, kWhite = 255;
static_assert(kGreys >= 2, "black and white need two palette entries");

const std::vector<image::PaletteColor>& palette() {
  static const std::vector<image::PaletteColor> p = [] {
    std::vector<image::PaletteColor> q;
    for (int l = 0; l < kMapLevels; ++l) {
      const Rgb c = image::viridis(detail::heatmap_level_viridis_entry(l));
      q.push_back({c.r, c.g, c.b});
    }
    for (int gi = 0; gi < kGreys; ++gi) {
      const auto g = static_cast<std::uint8_t>(std::lround(255.0 * gi / (kGreys - 1)));
      q.push_back({g, g, g});
    }
    return q;
  }();
  return p;
}

// Baseline of a text whose capitals are centred on row cy.
int baseline_centred(int cy, const image::TextSize& s) { return cy + s.ascent / 2; }

void text_centred(IndexImage& img, const std::string& s, int cx, int cy, bool bold = false) {
  const image::TextSize sz = image::measure_text(s, kTextScale, bold);
  image::draw_text(img, s, cx - sz.width / 2, baseline_centred(cy, sz), kTextScale, kBlack, bold);
}

// Text reading bottom to top, centred on (cx, cy): drawn on a strip, turned a quarter counter-clockwise.
void text_vertical(IndexImage& img, const std::string& s, int cx, int cy) {
  const image::TextSize sz = image::measure_text(s, kTextScale);
  IndexImage strip(sz.width + 6, sz.ascent + sz.descent + 6, kWhite);
  image::draw_text(strip, s, 3, 3 + sz.ascent, kTextScale, kBlack);
  const IndexImage turned = image::rotate_90_ccw(strip);
  image::blit(img, turned, cx - turned.width() / 2, cy - turned.height() / 2);
}

// A detection ring (radius 9 px, black 5 px wide with a white 1.5 px core: as bold as OpenCV's
// 3-px anti-aliased ring with a 1-px core looked) centred on pixel (x, y):
// drawn on the patch's colours, anti-aliased, mapped back to the nearest palette colours.
void draw_marker(IndexImage& canvas, int x, int y) {
  constexpr int kHalf = 14;  // radius 9 + 2.5 + 1 px of anti-aliasing < 14
  const std::vector<image::PaletteColor>& pal = palette();
  const int x0 = std::max(0, x - kHalf), y0 = std::max(0, y - kHalf);
  const int x1 = std::min(canvas.width() - 1, x + kHalf), y1 = std::min(canvas.height() - 1, y + kHalf);
  image::RgbImage patch(x1 - x0 + 1, y1 - y0 + 1);
  for (int r = 0; r < patch.height(); ++r)
    for (int c = 0; c < patch.width(); ++c) {
      const image::PaletteColor& p = pal[canvas.at(x0 + c, y0 + r)];
      patch.at(c, r) = {p.r, p.g, p.b};
    }
  const image::PointF centre{static_cast<double>(x - x0), static_cast<double>(y - y0)};
  image::draw_circle(patch, centre, 9.0, {0, 0, 0}, 5.0);
  image::draw_circle(patch, centre, 9.0, {255, 255, 255}, 1.5);
  std::vector<std::uint8_t> idx;
  (void)image::palettize_rgb(patch.bytes(), patch.width(), patch.height(), patch.row_bytes(), pal, idx);
  for (int r = 0; r < patch.height(); ++r)
    std::copy_n(idx.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(patch.width()), patch.width(),
                canvas.row(y0 + r) + x0);
}

}  // namespace

void render_heatmap_png(const std::filesystem::path& path, std::span<const float> values_db, std::size_t rows,
                        std::size_t cols, const HeatmapAxes& axes, std::span<const PlotMarker> markers) {
  const int left = 95, right = 150, top = 60, bottom = 75;
  const int plot_w = 760, plot_h = 600;
  IndexImage canvas(left + plot_w + right, top + plot_h + bottom, kWhite);  // palette indices

  // Colour scale: [max - DR, max] dB -> 0..kMapLevels-1 -> viridis.
  float vmax = -1e30f;
  for (float v : values_db) if (std::isfinite(v)) vmax = std::max(vmax, v);
  if (vmax < -1e29f) vmax = 0.0f;
  // The colour range starts at the noise floor (10th percentile) when that is within the dynamic
  // range, so that noise is dark and every cell above it gets its own colour.
  std::vector<float> sorted(values_db.begin(), values_db.end());
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 10), sorted.end());
  const double floor_db = sorted[sorted.size() / 10];
  double vmin = vmax - axes.dynamic_range_db;
  if (std::isfinite(floor_db) && floor_db > vmin && floor_db < vmax - 10.0) vmin = floor_db;
  IndexImage levels(static_cast<int>(cols), static_cast<int>(rows));
  for (std::size_t r = 0; r < rows; ++r) {
    // image row 0 is the top: data row rows-1
    std::uint8_t* dst = levels.row(static_cast<int>(rows - 1 - r));
    for (std::size_t c = 0; c < cols; ++c) {
      const double v = values_db[r * cols + c];
      const double t = std::isfinite(v) ? std::clamp((v - vmin) / (vmax - vmin), 0.0, 1.0) : 0.0;
      dst[c] = static_cast<std::uint8_t>(std::lround((kMapLevels - 1) * t));
    }
  }
  image::blit(canvas, image::resize_nearest(levels, plot_w, plot_h), left, top);

  auto px = [&](double x) { return left + static_cast<int>(std::lround((x - axes.x_min) / (axes.x_max - axes.x_min) * plot_w)); };
  auto py = [&](double y) { return top + plot_h - static_cast<int>(std::lround((y - axes.y_min) / (axes.y_max - axes.y_min) * plot_h)); };

  for (const PlotMarker& m : markers) {
    const int x = px(m.x), y = py(m.y);
    if (x < left || x > left + plot_w || y < top || y > top + plot_h) continue;
    draw_marker(canvas, x, y);
  }
  image::draw_rect(canvas, {left, top, plot_w, plot_h}, kBlack);

  // Axes: ticks (7 px) and labels.
  const int tick_h = image::measure_text("0", kTextScale).ascent;
  const auto xt = detail::nice_ticks_impl(axes.x_min, axes.x_max, 8);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
  for (double t : xt) {
    const int x = px(t);
    image::fill_rect(canvas, {x, top + plot_h, 1, 7}, kBlack);
    text_centred(canvas, tick_text(t, xstep), x, top + plot_h + 12 + tick_h / 2);
  }
  const auto yt = detail::nice_ticks_impl(axes.y_min, axes.y_max, 8);
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double t : yt) {
    const int y = py(t);
    image::fill_rect(canvas, {left - 6, y, 7, 1}, kBlack);
    const std::string s = tick_text(t, ystep);
    const image::TextSize sz = image::measure_text(s, kTextScale);
    image::draw_text(canvas, s, left - 10 - sz.width, baseline_centred(y, sz), kTextScale, kBlack);
  }
  text_centred(canvas, axes.x_label, left + plot_w / 2, top + plot_h + 52);
  text_vertical(canvas, axes.y_label, 24, top + plot_h / 2);
  text_centred(canvas, axes.title, left + plot_w / 2, 30, true);

  // Colour bar: top to bottom the levels from the highest to the lowest, nearest-neighbour stretched
  // (240 levels over 600 rows, every row a palette colour).
  const int cb_x = left + plot_w + 30, cb_w = 22;
  IndexImage ramp(1, kMapLevels);
  for (int i = 0; i < kMapLevels; ++i) ramp.at(0, i) = static_cast<std::uint8_t>(kMapLevels - 1 - i);
  image::blit(canvas, image::resize_nearest(ramp, cb_w, plot_h), cb_x, top);
  image::draw_rect(canvas, {cb_x, top, cb_w, plot_h}, kBlack);
  const auto ct = detail::nice_ticks_impl(vmin, vmax, 6);
  const double cstep = ct.size() > 1 ? ct[1] - ct[0] : 1.0;
  int widest = 0;
  for (double t : ct) {
    const int y = top + plot_h - static_cast<int>(std::lround((t - vmin) / (vmax - vmin) * plot_h));
    image::fill_rect(canvas, {cb_x + cb_w, y, 6, 1}, kBlack);
    const std::string s = tick_text(t, cstep);
    const image::TextSize sz = image::measure_text(s, kTextScale);
    widest = std::max(widest, sz.width);
    image::draw_text(canvas, s, cb_x + cb_w + 9, baseline_centred(y, sz), kTextScale, kBlack);
  }
  // The bar's label right of its widest tick label (and inside the canvas).
  const int label_h = image::measure_text("0", kTextScale).ascent + image::measure_text("0", kTextScale).descent + 6;
  text_vertical(canvas, axes.colorbar_label,
                std::min(cb_x + cb_w + 9 + widest + 8 + label_h / 2, canvas.width() - label_h / 2 - 1), top + plot_h / 2);

  const std::vector<std::uint8_t> png =
      image::encode_png_indexed(canvas.bytes(), canvas.width(), canvas.height(), canvas.row_bytes(), palette());
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw InputError("cannot write " + path.string());
  const bool ok = std::fwrite(png.data(), 1, png.size(), f) == png.size();
  if (std::fclose(f) != 0 || !ok) throw InputError("cannot write " + path.string());
}

}  // namespace drn
