#pragma once
// A small rasteriser for the plots (heat maps, scene pictures): 8-bit images of palette indices or
// R,G,B pixels, rectangles, anti-aliased lines, circles and convex polygons, text in a built-in 5x7
// bitmap font, nearest-neighbour resizing and 90-degree rotation. It replaces OpenCV imgproc in the
// plots so that `drn process` loads no OpenCV library (issue 4: those libraries took about 20 ms of
// a 85 ms run to load).
//
// Geometry: pixel (x, y) is the unit square centred on the point (x, y); x grows to the right, y
// downwards, (0, 0) is the top-left pixel. Everything drawn is clipped to the image.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace drn::image {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

/// Pixels [x, x + width) x [y, y + height).
struct Rect {
  int x = 0, y = 0, width = 0, height = 0;
};

struct PointF {
  double x = 0, y = 0;
};

/// A width x height image of Pixel (std::uint8_t: palette indices or grey; Rgb: colour), rows
/// contiguous (row y starts at data() + y * width()).
template <class Pixel>
class Image {
 public:
  Image() = default;
  /// Throws drn::InputError for a negative size.
  Image(int width, int height, Pixel fill = Pixel{});
  int width() const { return width_; }
  int height() const { return height_; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
  Pixel& at(int x, int y) { return pixels_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)]; }
  const Pixel& at(int x, int y) const { return pixels_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)]; }
  Pixel* row(int y) { return &at(0, y); }
  const Pixel* row(int y) const { return &at(0, y); }
  Pixel* data() { return pixels_.data(); }
  const Pixel* data() const { return pixels_.data(); }
  /// The pixels as bytes (1 per index pixel, 3 per Rgb pixel: R, G, B), for the PNG encoders.
  const std::uint8_t* bytes() const { return reinterpret_cast<const std::uint8_t*>(pixels_.data()); }
  std::size_t row_bytes() const { return static_cast<std::size_t>(width_) * sizeof(Pixel); }

 private:
  int width_ = 0, height_ = 0;
  std::vector<Pixel> pixels_;
};
static_assert(sizeof(Rgb) == 3, "Rgb images are passed to the PNG encoder as R,G,B bytes");

using IndexImage = Image<std::uint8_t>;
using RgbImage = Image<Rgb>;

// ---- exact (no anti-aliasing): both pixel types -------------------------------------------------

/// Sets every pixel of `r` (clipped) to `p`.
template <class Pixel> void fill_rect(Image<Pixel>& img, Rect r, Pixel p);
/// The outline of `r`: its border pixels, `thickness` rings of them inwards (cv::rectangle's
/// pixels for thickness 1).
template <class Pixel> void draw_rect(Image<Pixel>& img, Rect r, Pixel p, int thickness = 1);
/// Copies `src` with its top-left pixel at (x, y) (clipped).
template <class Pixel> void blit(Image<Pixel>& dst, const Image<Pixel>& src, int x, int y);
/// dst(x, y) = src(x * src.width / width, y * src.height / height) (integer division: each source
/// pixel becomes a block of floor or ceil of the ratio pixels). Throws InputError for an empty size.
template <class Pixel> Image<Pixel> resize_nearest(const Image<Pixel>& src, int width, int height);
/// Rotated a quarter turn counter-clockwise: dst(x, y) = src(src.width - 1 - y, x); dst is
/// src.height wide and src.width high.
template <class Pixel> Image<Pixel> rotate_90_ccw(const Image<Pixel>& src);

// ---- text: the built-in font ---------------------------------------------------------------------
// ASCII 32..126 in a 5 x 7 cell (capitals and digits 7 rows high, lower case 5, descenders 2 rows
// below the baseline), set proportionally: each glyph as wide as its ink (a space 3 columns), one
// blank column between glyphs. Every font pixel is drawn as a scale x scale block; `bold` adds a copy
// one pixel to the right. Other bytes: each UTF-8 code point
// is drawn as a hollow box. No anti-aliasing: at integer scales the glyphs are exact pixel blocks.

struct TextSize {
  int width = 0;    ///< from the first glyph's first ink column to the last glyph's last (pixels)
  int ascent = 0;   ///< baseline to the top of a capital (pixels): 7 * scale
  int descent = 0;  ///< baseline to the bottom of a descender (pixels): 2 * scale
};

/// Size of `text` drawn at `scale` (>= 1; InputError otherwise). An empty text is 0 wide.
TextSize measure_text(std::string_view text, int scale, bool bold = false);
/// Draws `text` with the first ink column at x and its baseline on row baseline_y - 1
/// (a capital's bottom row is baseline_y - 1, a descender's last row baseline_y + descent - 1): the
/// ink lies in x .. x + width - 1, baseline_y - ascent .. baseline_y + descent - 1.
template <class Pixel>
void draw_text(Image<Pixel>& img, std::string_view text, int x, int baseline_y, int scale, Pixel ink, bool bold = false);

// ---- anti-aliased: R,G,B images ------------------------------------------------------------------
// Coverage of a pixel: the fraction of it inside the shape, approximated from the distance d of its
// centre to the shape's edge as clamp(0.5 - d, 0, 1) (d < 0 inside): exact for an edge crossing the
// pixel parallel to a side, and for the axis-aligned, integer-placed lines of a plot's frame and
// ticks no pixel is blurred. The colour drawn is ink * a + old * (1 - a), a = round(255 * coverage) / 255.

/// Line of `thickness` pixels from a to b with round caps (the points within thickness / 2 of the
/// segment): coverage clamp(thickness / 2 + 0.5 - distance to the segment, 0, 1).
void draw_line(RgbImage& img, PointF a, PointF b, Rgb ink, double thickness = 1.0);
/// Ring of `thickness` pixels centred on the circle of `radius`: clamp(thickness / 2 + 0.5 - |d - radius|, 0, 1)
/// with d the distance to the centre.
void draw_circle(RgbImage& img, PointF centre, double radius, Rgb ink, double thickness = 1.0);
/// Disc of `radius`: clamp(radius + 0.5 - d, 0, 1).
void fill_circle(RgbImage& img, PointF centre, double radius, Rgb ink);
/// Convex polygon (vertices in either order; InputError for fewer than 3): coverage clamp(0.5 - s, 0, 1),
/// s the largest signed distance of the pixel centre to the edges' lines (outside positive).
void fill_convex_polygon(RgbImage& img, std::span<const PointF> vertices, Rgb ink);
/// Closed outline of a polygon: draw_line along each edge.
void draw_polygon(RgbImage& img, std::span<const PointF> vertices, Rgb ink, double thickness = 1.0);
/// ink * a + old * (1 - a) for an 8-bit a in 0..255 (rounded to nearest).
Rgb blend(Rgb old, Rgb ink, int alpha_255);

// ---- colour map ------------------------------------------------------------------------------------

/// Entry 0..255 of the viridis colour map (matplotlib's, CC0), from 33 control points by cubic
/// Hermite interpolation: within 1 of matplotlib's 8-bit table (as OpenCV ships it) in every channel.
/// InputError outside 0..255.
Rgb viridis(int entry);

}  // namespace drn::image
