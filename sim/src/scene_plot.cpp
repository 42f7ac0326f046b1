#include "drn/sim/scene_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "drn/data/errors.hpp"
#include "drn/detection/plots.hpp"
#include "drn/image/png.hpp"
#include "drn/image/raster.hpp"
#include "drn/sim/monte_carlo.hpp"

// Drawn with drn::image's rasteriser (no OpenCV): R,G,B panels, anti-aliased lines and markers, the
// built-in bitmap font at scale 2 (14-pixel capitals).
namespace drn::sim {

namespace {

using image::PointF;
using image::Rgb;
using image::RgbImage;

const Rgb kWhite{255, 255, 255}, kBlack{0, 0, 0}, kGrey{120, 120, 120}, kBlue{20, 90, 200}, kRed{220, 30, 30},
    kOrange{255, 150, 0}, kGreen{40, 150, 40}, kPurple{150, 0, 150};
constexpr int kTextScale = 2;
// Width of the track lines: OpenCV's "2-pixel" anti-aliased lines, which these pictures had, look
// about 2.5 pixels wide.
constexpr double kTrackPx = 2.5;

struct Point {
  int x = 0, y = 0;
  Point operator+(Point o) const { return {x + o.x, y + o.y}; }
  Point operator-(Point o) const { return {x - o.x, y - o.y}; }
  operator PointF() const { return {static_cast<double>(x), static_cast<double>(y)}; }
};

struct MapTransform {
  double x0, y0, scale;  // world (m) -> pixel: px = (x - x0) * scale + margin, py = height - ...
  int margin, size;
  Point operator()(const Eigen::Vector3d& p) const {
    return {static_cast<int>(std::lround(margin + (p.x() - x0) * scale)),
            static_cast<int>(std::lround(margin + size - (p.y() - y0) * scale))};
  }
};

void line(RgbImage& img, Point a, Point b, Rgb c, double thickness = 1.0) { image::draw_line(img, a, b, c, thickness); }

void dashed_line(RgbImage& img, Point a, Point b, Rgb c, double thickness, double dash_px, double& phase) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  if (len <= 0.0) return;
  double s = 0.0;
  while (s < len) {
    const double e = std::min(len, s + dash_px - std::fmod(phase, dash_px));
    const bool on = static_cast<int>(std::floor(phase / dash_px)) % 2 == 0;
    if (on) {
      const PointF p{a.x + (b.x - a.x) * s / len, a.y + (b.y - a.y) * s / len};
      const PointF q{a.x + (b.x - a.x) * e / len, a.y + (b.y - a.y) * e / len};
      image::draw_line(img, p, q, c, thickness);
    }
    phase += e - s;
    s = e;
  }
}

void marker_triangle(RgbImage& img, Point c, int r, Rgb col, bool filled) {
  const std::vector<PointF> pts{Point{c.x, c.y - r}, Point{c.x - r, c.y + r * 3 / 4}, Point{c.x + r, c.y + r * 3 / 4}};
  if (filled) image::fill_convex_polygon(img, pts, col);
  else image::draw_polygon(img, pts, col, 2.0);
}

void marker_diamond(RgbImage& img, Point c, int r, Rgb col) {
  const std::vector<PointF> pts{Point{c.x, c.y - r}, Point{c.x - r, c.y}, Point{c.x, c.y + r}, Point{c.x + r, c.y}};
  image::fill_convex_polygon(img, pts, col);
}

// Text with its baseline's left end at p (as cv::putText placed it).
void text(RgbImage& img, const std::string& s, Point p, Rgb c = kBlack, bool bold = false) {
  image::draw_text(img, s, p.x, p.y, kTextScale, c, bold);
}

// An axis-aligned rectangle between two corners (inclusive), filled or outlined.
void box(RgbImage& img, Point a, Point b, Rgb c, bool filled) {
  const image::Rect r{std::min(a.x, b.x), std::min(a.y, b.y), std::abs(b.x - a.x) + 1, std::abs(b.y - a.y) + 1};
  if (filled) image::fill_rect(img, r, c);
  else image::draw_rect(img, r, c);
}

// Encodes in memory, then writes through a renamed temporary file: no damaged PNG on failure.
void write_png(const std::string& path, const RgbImage& img) {
  const std::vector<std::uint8_t> bytes = image::encode_png_rgb(img.bytes(), img.width(), img.height(), img.row_bytes());
  write_text_file(path, std::string(bytes.begin(), bytes.end()));
}

RgbImage draw_panel(const Scenario& sc, const RunResult& run, int size) {
  constexpr int kMargin = 50, kLegend = 150;
  RgbImage img(size + 2 * kMargin, size + 2 * kMargin + kLegend, kWhite);
  // Extent: the target area, the buildings and every radar position of the run, square.
  double xmin = sc.target.bounds_min_m[0], xmax = sc.target.bounds_max_m[0];
  double ymin = sc.target.bounds_min_m[1], ymax = sc.target.bounds_max_m[1];
  auto grow = [&](const Eigen::Vector3d& p) {
    if (!p.allFinite()) return;
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  };
  for (const Building& b : sc.buildings) {
    grow(b.min_m);
    grow(b.max_m);
  }
  for (const SlotTrace& s : run.trace)
    for (const Eigen::Vector3d& p : s.node_position_m) grow(p);
  const double span = std::max(xmax - xmin, ymax - ymin) * 1.06;
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  const MapTransform T{cx - span / 2, cy - span / 2, size / span, kMargin, size};

  // Grid every 50 m with labels.
  for (double g = std::ceil((cx - span / 2) / 50) * 50; g <= cx + span / 2; g += 50) {
    line(img, T({g, cy - span / 2, 0}), T({g, cy + span / 2, 0}), {235, 235, 235});
    line(img, T({cx - span / 2, g, 0}), T({cx + span / 2, g, 0}), {235, 235, 235});
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f", g);
    const int w = image::measure_text(buf, kTextScale).width;
    text(img, buf, T({g, cy - span / 2, 0}) + Point{-w / 2, 22}, kGrey);
    text(img, buf, T({cx - span / 2, g, 0}) + Point{-8 - w, 7}, kGrey);
  }
  text(img, "east (m)", Point{kMargin + size / 2 - image::measure_text("east (m)", kTextScale).width / 2, kMargin + size + 42}, kGrey);
  text(img, "north (m)", Point{kMargin - 48, kMargin - 8}, kGrey);
  // Buildings: darker is taller, height written in the middle.
  double hmax = 1.0;
  for (const Building& b : sc.buildings) hmax = std::max(hmax, b.max_m.z());
  for (const Building& b : sc.buildings) {
    const int shade = static_cast<int>(215 - 110 * b.max_m.z() / hmax);
    const auto sh = static_cast<std::uint8_t>(shade);
    box(img, T({b.min_m.x(), b.max_m.y(), 0}), T({b.max_m.x(), b.min_m.y(), 0}), {sh, sh, sh}, true);
    box(img, T({b.min_m.x(), b.max_m.y(), 0}), T({b.max_m.x(), b.min_m.y(), 0}), kGrey, false);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f m", b.max_m.z());
    text(img, buf, T(0.5 * (b.min_m + b.max_m)) + Point{-image::measure_text(buf, kTextScale).width / 2, 7}, kWhite);
  }
  if (run.trace.empty()) return img;
  const std::size_t n_nodes = run.trace.front().node_position_m.size();
  const bool moving = run.config.network == NetworkKind::kDynamic;
  const std::size_t marker_every = std::max<std::size_t>(1, run.trace.size() / 4);

  // NLOS stretches: no node of the network saw the target; drawn under the true track, thick orange.
  for (std::size_t k = 1; k < run.trace.size(); ++k) {
    bool seen = false;
    for (bool b : run.trace[k].line_of_sight) seen = seen || b;
    if (!seen) line(img, T(run.trace[k - 1].truth.position_m), T(run.trace[k].truth.position_m), kOrange, 9);
  }
  // UAV trajectories: dotted grey with squares at the marker times.
  if (moving) {
    for (std::size_t i = 0; i < n_nodes; ++i) {
      double phase = 0.0;
      for (std::size_t k = 1; k < run.trace.size(); ++k)
        dashed_line(img, T(run.trace[k - 1].node_position_m[i]), T(run.trace[k].node_position_m[i]), kGrey, 1, 3.0, phase);
      for (std::size_t k = 0; k < run.trace.size(); k += marker_every) {
        const Point p = T(run.trace[k].node_position_m[i]);
        box(img, p - Point{4, 4}, p + Point{4, 4}, kBlack, k == 0);
      }
      const Point last = T(run.trace.back().node_position_m[i]);
      char label[24];  // (snprintf, not "U" + std::to_string: GCC 12 -Wrestrict false positive, bug 105651)
      std::snprintf(label, sizeof label, "U%zu", i + 1);
      text(img, label, last + Point{6, -6}, kBlack);
    }
  } else {
    for (std::size_t i = 0; i < n_nodes; ++i) {
      const Point p = T(run.trace.front().node_position_m[i]);
      if (run.config.network == NetworkKind::kSingle) marker_diamond(img, p, 10, kGreen);
      else marker_triangle(img, p, 9, kGreen, true);
      char buf[32];
      std::snprintf(buf, sizeof buf, "F%zu %.0fm", i + 1, run.trace.front().node_position_m[i].z());
      text(img, buf, p + Point{10, 18}, kGreen);
    }
  }
  // True track: blue; estimate of node 1: red dashed with circles at the marker times.
  for (std::size_t k = 1; k < run.trace.size(); ++k)
    line(img, T(run.trace[k - 1].truth.position_m), T(run.trace[k].truth.position_m), kBlue, kTrackPx);
  marker_triangle(img, T(run.trace.front().truth.position_m), 9, kBlack, true);
  double phase = 0.0;
  for (std::size_t k = 1; k < run.trace.size(); ++k) {
    const Eigen::Vector3d& a = run.trace[k - 1].estimate_position_m[0];
    const Eigen::Vector3d& b = run.trace[k].estimate_position_m[0];
    if (a.allFinite() && b.allFinite()) dashed_line(img, T(a), T(b), kRed, kTrackPx, 6.0, phase);
  }
  for (std::size_t k = 0; k < run.trace.size(); k += marker_every) {
    const Eigen::Vector3d& e = run.trace[k].estimate_position_m[0];
    if (e.allFinite()) image::draw_circle(img, T(e), 6, kRed, 2);
    image::fill_circle(img, T(run.trace[k].truth.position_m), 4, kBlue);
  }

  // Title and legend.
  char title[200];
  std::snprintf(title, sizeof title, "%s network, %s sensing: RMSE %.2f m / %.2f m/s (this run)",
                to_string(run.config.network), to_string(run.config.network == NetworkKind::kSingle ? sc.single_radar.sensing : run.config.sensing),
                run.rmse_position_m, run.rmse_velocity_mps);
  // Centred over the panel; bold when it fits (a 70-character title does not at scale 2).
  const bool bold_fits = image::measure_text(title, kTextScale, true).width <= img.width() - 20;
  const int title_w = image::measure_text(title, kTextScale, bold_fits).width;
  text(img, title, Point{std::max(10, (img.width() - title_w) / 2), 24}, kBlack, bold_fits);
  int y = kMargin + size + 62;
  const int x = kMargin;
  line(img, {x, y}, {x + 30, y}, kBlue, kTrackPx);
  text(img, "true target track (triangle: start, dots every " + std::to_string(marker_every) + " slots)", {x + 40, y + 7});
  y += 22;
  double ph = 0.0;
  dashed_line(img, {x, y}, {x + 30, y}, kRed, kTrackPx, 6.0, ph);
  text(img, std::string("estimate of ") + (moving ? "UAV U1" : run.config.network == NetworkKind::kSingle ? "the radar" : "radar F1") +
                "'s tracker (circles at the same slots)", {x + 40, y + 7});
  y += 22;
  line(img, {x, y}, {x + 30, y}, kOrange, 9);
  text(img, "NLOS: no radar of this network sees the target", {x + 40, y + 7});
  y += 22;
  if (moving) {
    ph = 0.0;
    dashed_line(img, {x, y}, {x + 30, y}, kGrey, 1, 3.0, ph);
    box(img, {x + 11, y - 4}, {x + 19, y + 4}, kBlack, false);
    text(img, "UAV paths (filled square: start, squares at the same slots)", {x + 40, y + 7});
  } else {
    marker_triangle(img, {x + 15, y}, 8, kGreen, true);
    text(img, "fixed radar (F#: height above ground)", {x + 40, y + 7});
  }
  y += 22;
  text(img, "buildings: darker is taller (height written)", {x + 40, y + 7});
  return img;
}

}  // namespace

void write_scene_png(const std::string& path, const Scenario& scenario, std::span<const RunResult* const> runs) {
  if (runs.empty()) throw InputError(path + ": no run to draw");
  std::vector<RgbImage> panels;
  int width = 0;
  for (const RunResult* r : runs) {
    panels.push_back(draw_panel(scenario, *r, 640));
    width += panels.back().width();
  }
  RgbImage out(width, panels.front().height(), kWhite);  // side by side (all panels are one size)
  int x = 0;
  for (const RgbImage& p : panels) {
    image::blit(out, p, x, 0);
    x += p.width();
  }
  write_png(path, out);
}

void write_line_plot_png(const std::string& path, const std::string& title, const std::string& x_label,
                         const std::string& y_label, const std::vector<double>& x, const std::vector<PlotSeries>& series,
                         bool log_x) {
  constexpr int W = 720, H = 490, L = 80, R = 30, Tm = 64, B = 60;
  RgbImage img(W, H, kWhite);
  auto fx = [&](double v) { return log_x ? std::log10(v) : v; };
  double x0 = fx(x.front()), x1 = fx(x.back());
  double y1 = 0.0;
  for (const PlotSeries& s : series)
    for (double v : s.y)
      if (std::isfinite(v)) y1 = std::max(y1, v);
  y1 = y1 > 0 ? y1 * 1.05 : 1.0;
  // Round tick values (1, 2, 5 x 10^k), the axis ending on the first tick above the data.
  std::vector<double> y_ticks = nice_ticks(0.0, y1, 5);
  if (y_ticks.size() >= 2) {
    const double step = y_ticks[1] - y_ticks[0];
    if (y_ticks.back() < y1 - 1e-9 * step) y_ticks.push_back(y_ticks.back() + step);
    y1 = y_ticks.back();
  }
  if (x1 <= x0) x1 = x0 + 1;
  auto P = [&](double xv, double yv) {
    return Point{static_cast<int>(L + (fx(xv) - x0) / (x1 - x0) * (W - L - R)),
                 static_cast<int>(H - B - yv / y1 * (H - Tm - B))};
  };
  for (double yv : y_ticks) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", yv);
    line(img, P(x.front(), yv), P(x.back(), yv), {230, 230, 230});
    text(img, buf, P(x.front(), yv) + Point{-8 - image::measure_text(buf, kTextScale).width, 7});
  }
  box(img, {L, Tm}, {W - R, H - B}, kBlack, false);  // over the grid lines' ends
  for (double xv : x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", xv);
    text(img, buf, Point{P(xv, 0).x - image::measure_text(buf, kTextScale).width / 2, H - B + 24});
  }
  text(img, title, {L, 22}, kBlack, true);
  text(img, x_label, {W / 2 - image::measure_text(x_label, kTextScale).width / 2, H - 15});
  text(img, y_label, {10, Tm - 18});  // above the top tick label
  const Rgb colours[] = {kBlue, kRed, kGreen, kOrange, kPurple, kGrey};
  for (std::size_t s = 0; s < series.size(); ++s) {
    const Rgb c = colours[s % 6];
    for (std::size_t i = 0; i < x.size() && i < series[s].y.size(); ++i) {
      if (!std::isfinite(series[s].y[i])) continue;
      image::fill_circle(img, P(x[i], series[s].y[i]), 4, c);
      if (i > 0 && std::isfinite(series[s].y[i - 1])) line(img, P(x[i - 1], series[s].y[i - 1]), P(x[i], series[s].y[i]), c, 2);
    }
    line(img, {W - R - 220, Tm + 20 + 20 * static_cast<int>(s)}, {W - R - 190, Tm + 20 + 20 * static_cast<int>(s)}, c, 2);
    text(img, series[s].name, {W - R - 182, Tm + 27 + 20 * static_cast<int>(s)});
  }
  write_png(path, img);
}

}  // namespace drn::sim
