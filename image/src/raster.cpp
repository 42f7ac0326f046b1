#include "drn/image/raster.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "drn/data/errors.hpp"
#include "font5x7.hpp"

namespace drn::image {

template <class Pixel>
Image<Pixel>::Image(int width, int height, Pixel fill) : width_(width), height_(height) {
  if (width < 0 || height < 0)
    throw InputError("image of " + std::to_string(width) + " x " + std::to_string(height) + " pixels: negative size");
  pixels_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), fill);
}

namespace {

// r clipped to the image; width or height <= 0 when nothing is left.
template <class Pixel>
Rect clip(const Image<Pixel>& img, Rect r) {
  const int x0 = std::max(r.x, 0), y0 = std::max(r.y, 0);
  const int x1 = std::min(r.x + r.width, img.width()), y1 = std::min(r.y + r.height, img.height());
  return {x0, y0, x1 - x0, y1 - y0};
}

// The glyphs of a text: one per ASCII byte, one box per other UTF-8 code point (its continuation
// bytes 0x80..0xBF are skipped).
template <class F>
void for_each_glyph(std::string_view text, F&& f) {
  for (const char ch : text) {
    const auto u = static_cast<unsigned char>(ch);
    if (u >= 0x80 && u < 0xC0) continue;
    f(detail::glyph(u));
  }
}

void check_scale(int scale) {
  if (scale < 1) throw InputError("text scale " + std::to_string(scale) + ": expected an integer >= 1");
}

// Pixels whose centres are within `reach` of the box [x0, x1] x [y0, y1], clipped to the image:
// f(x, y) for each.
template <class F>
void for_each_pixel_near(const RgbImage& img, double x0, double y0, double x1, double y1, double reach, F&& f) {
  const int px0 = std::max(0, static_cast<int>(std::floor(std::min(x0, x1) - reach)));
  const int py0 = std::max(0, static_cast<int>(std::floor(std::min(y0, y1) - reach)));
  const int px1 = std::min(img.width() - 1, static_cast<int>(std::ceil(std::max(x0, x1) + reach)));
  const int py1 = std::min(img.height() - 1, static_cast<int>(std::ceil(std::max(y0, y1) + reach)));
  for (int y = py0; y <= py1; ++y)
    for (int x = px0; x <= px1; ++x) f(x, y);
}

void cover(RgbImage& img, int x, int y, double coverage, Rgb ink) {
  if (coverage <= 0.0) return;
  const int a = static_cast<int>(std::lround(255.0 * std::min(coverage, 1.0)));
  Rgb& p = img.at(x, y);
  p = blend(p, ink, a);
}

}  // namespace

template <class Pixel>
void fill_rect(Image<Pixel>& img, Rect r, Pixel p) {
  const Rect c = clip(img, r);
  if (c.width <= 0 || c.height <= 0) return;
  for (int y = c.y; y < c.y + c.height; ++y) std::fill(img.row(y) + c.x, img.row(y) + c.x + c.width, p);
}

template <class Pixel>
void draw_rect(Image<Pixel>& img, Rect r, Pixel p, int thickness) {
  for (int t = 0; t < thickness && 2 * t < r.width && 2 * t < r.height; ++t) {
    const Rect q{r.x + t, r.y + t, r.width - 2 * t, r.height - 2 * t};
    fill_rect(img, {q.x, q.y, q.width, 1}, p);
    fill_rect(img, {q.x, q.y + q.height - 1, q.width, 1}, p);
    fill_rect(img, {q.x, q.y, 1, q.height}, p);
    fill_rect(img, {q.x + q.width - 1, q.y, 1, q.height}, p);
  }
}

template <class Pixel>
void blit(Image<Pixel>& dst, const Image<Pixel>& src, int x, int y) {
  const Rect c = clip(dst, {x, y, src.width(), src.height()});
  if (c.width <= 0 || c.height <= 0) return;
  for (int r = c.y; r < c.y + c.height; ++r) {
    const Pixel* s = src.row(r - y) + (c.x - x);
    std::copy(s, s + c.width, dst.row(r) + c.x);
  }
}

template <class Pixel>
Image<Pixel> resize_nearest(const Image<Pixel>& src, int width, int height) {
  if (width <= 0 || height <= 0 || src.width() <= 0 || src.height() <= 0)
    throw InputError("nearest-neighbour resize of " + std::to_string(src.width()) + " x " + std::to_string(src.height()) +
                     " to " + std::to_string(width) + " x " + std::to_string(height) + " pixels: empty image");
  Image<Pixel> dst(width, height);
  // Source column of every destination column, once (64-bit products: no overflow for any int sizes).
  std::vector<int> sx(static_cast<std::size_t>(width));
  for (int x = 0; x < width; ++x)
    sx[static_cast<std::size_t>(x)] = static_cast<int>(static_cast<std::int64_t>(x) * src.width() / width);
  for (int y = 0; y < height; ++y) {
    const Pixel* s = src.row(static_cast<int>(static_cast<std::int64_t>(y) * src.height() / height));
    Pixel* d = dst.row(y);
    for (int x = 0; x < width; ++x) d[x] = s[sx[static_cast<std::size_t>(x)]];
  }
  return dst;
}

template <class Pixel>
Image<Pixel> rotate_90_ccw(const Image<Pixel>& src) {
  Image<Pixel> dst(src.height(), src.width());
  for (int y = 0; y < dst.height(); ++y) {
    Pixel* d = dst.row(y);
    for (int x = 0; x < dst.width(); ++x) d[x] = src.at(src.width() - 1 - y, x);
  }
  return dst;
}

TextSize measure_text(std::string_view text, int scale, bool bold) {
  check_scale(scale);
  int glyphs = 0, columns = 0;
  for_each_glyph(text, [&](const detail::Glyph& g) {
    ++glyphs;
    columns += detail::glyph_span(g).columns;
  });
  TextSize s;
  s.ascent = detail::kCapRows * scale;
  s.descent = (detail::kGlyphRows - detail::kCapRows) * scale;
  if (glyphs > 0) s.width = (columns + (glyphs - 1) * detail::kGapColumns) * scale + (bold ? 1 : 0);
  return s;
}

template <class Pixel>
void draw_text(Image<Pixel>& img, std::string_view text, int x, int baseline_y, int scale, Pixel ink, bool bold) {
  check_scale(scale);
  const int top = baseline_y - detail::kCapRows * scale;
  int cell_x = x;  // left edge of the next glyph's first ink column
  for_each_glyph(text, [&](const detail::Glyph& g) {
    const detail::GlyphSpan span = detail::glyph_span(g);
    for (int r = 0; r < detail::kGlyphRows; ++r) {
      for (int c = 0; c < detail::kGlyphColumns; ++c) {
        if ((g[static_cast<std::size_t>(r)] >> (detail::kGlyphColumns - 1 - c) & 1u) == 0) continue;
        fill_rect(img, {cell_x + (c - span.first_column) * scale, top + r * scale, scale + (bold ? 1 : 0), scale}, ink);
      }
    }
    cell_x += (span.columns + detail::kGapColumns) * scale;
  });
}

Rgb blend(Rgb old, Rgb ink, int alpha_255) {
  const int a = std::clamp(alpha_255, 0, 255);
  auto mix = [a](int o, int i) { return static_cast<std::uint8_t>((i * a + o * (255 - a) + 127) / 255); };
  return {mix(old.r, ink.r), mix(old.g, ink.g), mix(old.b, ink.b)};
}

void draw_line(RgbImage& img, PointF a, PointF b, Rgb ink, double thickness) {
  const double half = 0.5 * std::max(thickness, 0.0);
  const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
  for_each_pixel_near(img, a.x, a.y, b.x, b.y, half + 1.0, [&](int x, int y) {
    // distance of the pixel centre to the segment
    const double t = len2 > 0.0 ? std::clamp(((x - a.x) * dx + (y - a.y) * dy) / len2, 0.0, 1.0) : 0.0;
    const double d = std::hypot(x - (a.x + t * dx), y - (a.y + t * dy));
    cover(img, x, y, half + 0.5 - d, ink);
  });
}

void draw_circle(RgbImage& img, PointF centre, double radius, Rgb ink, double thickness) {
  const double half = 0.5 * std::max(thickness, 0.0), reach = radius + half + 1.0;
  for_each_pixel_near(img, centre.x, centre.y, centre.x, centre.y, reach, [&](int x, int y) {
    const double d = std::hypot(x - centre.x, y - centre.y);
    cover(img, x, y, half + 0.5 - std::abs(d - radius), ink);
  });
}

void fill_circle(RgbImage& img, PointF centre, double radius, Rgb ink) {
  for_each_pixel_near(img, centre.x, centre.y, centre.x, centre.y, radius + 1.0, [&](int x, int y) {
    cover(img, x, y, radius + 0.5 - std::hypot(x - centre.x, y - centre.y), ink);
  });
}

void fill_convex_polygon(RgbImage& img, std::span<const PointF> v, Rgb ink) {
  if (v.size() < 3) throw InputError("convex polygon of " + std::to_string(v.size()) + " vertices: expected at least 3");
  double area2 = 0.0, x0 = v[0].x, y0 = v[0].y, x1 = v[0].x, y1 = v[0].y;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const PointF& p = v[i];
    const PointF& q = v[(i + 1) % v.size()];
    area2 += p.x * q.y - q.x * p.y;
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  if (area2 == 0.0) return;  // degenerate: no area
  const double orient = area2 > 0.0 ? 1.0 : -1.0;
  for_each_pixel_near(img, x0, y0, x1, y1, 1.0, [&](int x, int y) {
    double s = -1e300;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const PointF& p = v[i];
      const PointF& q = v[(i + 1) % v.size()];
      const double ex = q.x - p.x, ey = q.y - p.y, len = std::hypot(ex, ey);
      if (len == 0.0) continue;
      // outward normal of edge p->q for a positive (y-down: clockwise on screen) orientation
      s = std::max(s, orient * ((x - p.x) * ey - (y - p.y) * ex) / len);
    }
    cover(img, x, y, 0.5 - s, ink);
  });
}

void draw_polygon(RgbImage& img, std::span<const PointF> v, Rgb ink, double thickness) {
  for (std::size_t i = 0; i < v.size(); ++i) draw_line(img, v[i], v[(i + 1) % v.size()], ink, thickness);
}

namespace {

// Viridis control points: entries 0, 8, ..., 248 and 255 of matplotlib's map in 8 bits (as OpenCV's
// COLORMAP_VIRIDIS has them). Cubic Hermite interpolation with Catmull-Rom slopes (central
// differences, one-sided at the ends) reproduces the other 223 entries within 1 per channel.
struct ControlPoint {
  int entry;
  double r, g, b;
};
constexpr ControlPoint kViridis[] = {
    {0, 68, 1, 84},       {8, 71, 13, 96},      {16, 72, 24, 106},    {24, 72, 35, 116},    {32, 71, 45, 123},
    {40, 69, 55, 129},    {48, 66, 64, 134},    {56, 62, 73, 137},    {64, 59, 82, 139},    {72, 55, 91, 141},
    {80, 51, 99, 141},    {88, 47, 107, 142},   {96, 44, 114, 142},   {104, 41, 122, 142},  {112, 38, 130, 142},
    {120, 35, 137, 142},  {128, 33, 145, 140},  {136, 31, 152, 139},  {144, 31, 160, 136},  {152, 34, 167, 133},
    {160, 40, 174, 128},  {168, 50, 182, 122},  {176, 63, 188, 115},  {184, 78, 195, 107},  {192, 94, 201, 98},
    {200, 112, 207, 87},  {208, 132, 212, 75},  {216, 152, 216, 62},  {224, 173, 220, 48},  {232, 194, 223, 35},
    {240, 216, 226, 25},  {248, 236, 229, 27},  {255, 253, 231, 37}};
constexpr int kControlPoints = static_cast<int>(sizeof(kViridis) / sizeof(kViridis[0]));

std::array<Rgb, 256> build_viridis() {
  auto channel = [](const ControlPoint& p, int ch) { return ch == 0 ? p.r : ch == 1 ? p.g : p.b; };
  auto slope = [&](int j, int ch) {  // per entry
    const int lo = std::max(j - 1, 0), hi = std::min(j + 1, kControlPoints - 1);
    return (channel(kViridis[hi], ch) - channel(kViridis[lo], ch)) / (kViridis[hi].entry - kViridis[lo].entry);
  };
  std::array<Rgb, 256> table{};
  int k = 0;
  for (int e = 0; e < 256; ++e) {
    while (k + 2 < kControlPoints && kViridis[k + 1].entry <= e) ++k;
    const ControlPoint &p0 = kViridis[k], &p1 = kViridis[k + 1];
    const double h = p1.entry - p0.entry, t = (e - p0.entry) / h, t2 = t * t, t3 = t2 * t;
    std::array<std::uint8_t, 3> c{};
    for (int ch = 0; ch < 3; ++ch) {
      const double v = (2 * t3 - 3 * t2 + 1) * channel(p0, ch) + (t3 - 2 * t2 + t) * h * slope(k, ch) +
                       (-2 * t3 + 3 * t2) * channel(p1, ch) + (t3 - t2) * h * slope(k + 1, ch);
      c[static_cast<std::size_t>(ch)] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
    table[static_cast<std::size_t>(e)] = {c[0], c[1], c[2]};
  }
  return table;
}

}  // namespace

Rgb viridis(int entry) {
  static const std::array<Rgb, 256> table = build_viridis();
  if (entry < 0 || entry > 255) throw InputError("viridis entry " + std::to_string(entry) + ": expected 0..255");
  return table[static_cast<std::size_t>(entry)];
}

#define DRN_IMAGE_INSTANTIATE(P)                                                                              \
  template class Image<P>;                                                                                    \
  template void fill_rect(Image<P>&, Rect, P);                                                                \
  template void draw_rect(Image<P>&, Rect, P, int);                                                           \
  template void blit(Image<P>&, const Image<P>&, int, int);                                                   \
  template Image<P> resize_nearest(const Image<P>&, int, int);                                                \
  template Image<P> rotate_90_ccw(const Image<P>&);                                                           \
  template void draw_text(Image<P>&, std::string_view, int, int, int, P, bool);
DRN_IMAGE_INSTANTIATE(std::uint8_t)
DRN_IMAGE_INSTANTIATE(Rgb)
#undef DRN_IMAGE_INSTANTIATE

}  // namespace drn::image
