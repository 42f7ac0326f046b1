// drn::image's rasteriser against independent references: exact pixel counts of rectangles, each
// anti-aliased pixel of lines and circles against its distance to the ideal shape (computed here
// another way), the area a disc or triangle covers, the font's ink against the measured text box,
// rotation against OpenCV's cv::rotate, nearest-neighbour resizing against its block structure,
// viridis against OpenCV's COLORMAP_VIRIDIS (matplotlib's table) and published viridis colours.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "drn/data/errors.hpp"
#include "drn/image/png.hpp"
#include "drn/image/raster.hpp"

namespace drn::image {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Alpha (0..255) of every pixel after drawing white ink on black: blend(0, 255, a) = a exactly
// ((255 a + 127) / 255 rounds down to a), so the image is the coverage map.
int alpha_at(const RgbImage& img, int x, int y) { return img.at(x, y).r; }

// round(255 * clamp(c, 0, 1)): what a coverage c must show.
int want_alpha(double c) { return static_cast<int>(std::lround(255.0 * std::clamp(c, 0.0, 1.0))); }

TEST(Raster, FilledRectangleCoversExactlyItsClippedPixels) {
  const Rgb ink{9, 8, 7};
  struct Case { Rect r; int want; };
  // 40 x 30 image; the counts are the rectangles' overlaps with it, worked out by hand.
  const Case cases[] = {{{5, 6, 10, 4}, 40}, {{-3, -2, 10, 5}, 7 * 3}, {{35, 25, 10, 10}, 5 * 5},
                        {{0, 0, 40, 30}, 1200}, {{50, 5, 3, 3}, 0}, {{5, 5, 0, 7}, 0}, {{5, 5, -4, 7}, 0}};
  for (const Case& c : cases) {
    RgbImage img(40, 30, {255, 255, 255});
    fill_rect(img, c.r, ink);
    int n = 0, outside = 0;
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x)
        if (img.at(x, y) == ink) {
          ++n;
          if (x < c.r.x || x >= c.r.x + c.r.width || y < c.r.y || y >= c.r.y + c.r.height) ++outside;
        }
    EXPECT_EQ(n, c.want) << c.r.x << "," << c.r.y << " " << c.r.width << "x" << c.r.height;
    EXPECT_EQ(outside, 0);
  }
}

TEST(Raster, RectangleOutlineIsTheBorderRing) {
  for (int thickness : {1, 2, 3}) {
    IndexImage img(30, 20, 0);
    const Rect r{4, 3, 17, 11};
    draw_rect(img, r, std::uint8_t{1}, thickness);
    int n = 0;
    for (int y = 0; y < 20; ++y)
      for (int x = 0; x < 30; ++x) {
        // inside r and within `thickness` of its border: the distance to the nearest side
        const bool in = x >= r.x && x < r.x + r.width && y >= r.y && y < r.y + r.height;
        const int edge = std::min({x - r.x, r.x + r.width - 1 - x, y - r.y, r.y + r.height - 1 - y});
        EXPECT_EQ(img.at(x, y), in && edge < thickness ? 1 : 0) << x << "," << y << " thickness " << thickness;
        n += img.at(x, y);
      }
    EXPECT_EQ(n, r.width * r.height - (r.width - 2 * thickness) * (r.height - 2 * thickness));
  }
}

// Distance from p to the segment ab, through complex numbers: rotate and scale so that a = 0 and
// b = |b - a| on the real axis; then the distance is to the interval [0, |b - a|].
double segment_distance(PointF p, PointF a, PointF b) {
  const std::complex<double> z(p.x - a.x, p.y - a.y), d(b.x - a.x, b.y - a.y);
  if (std::abs(d) == 0.0) return std::abs(z);
  const std::complex<double> w = z * std::conj(d) / std::abs(d);
  const double along = std::clamp(w.real(), 0.0, std::abs(d));
  return std::abs(w - along);
}

TEST(Raster, AntiAliasedLinePixelsFollowTheDistanceToTheIdealSegment) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> coord(-5.0, 65.0);
  int checked = 0;
  for (double thickness : {1.0, 2.0, 3.5, 9.0}) {
    for (int trial = 0; trial < 6; ++trial) {
      const PointF a{coord(rng), coord(rng)}, b{coord(rng), coord(rng)};
      RgbImage img(60, 60);
      draw_line(img, a, b, {255, 255, 255}, thickness);
      for (int y = 0; y < 60; ++y)
        for (int x = 0; x < 60; ++x) {
          const double d = segment_distance({double(x), double(y)}, a, b);
          // +-1: the rounding of 255 * coverage may fall either way where two formulas for the
          // distance differ in the last bits
          ASSERT_NEAR(alpha_at(img, x, y), want_alpha(thickness / 2 + 0.5 - d), 1)
              << "pixel " << x << "," << y << ", thickness " << thickness;
          checked += d < thickness / 2 + 0.5 ? 1 : 0;
        }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(Raster, AxisAlignedOnePixelLineIsCrispAndHasTheSegmentsLength) {
  RgbImage img(40, 20);
  draw_line(img, {3, 7}, {30, 7}, {255, 255, 255}, 1.0);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 40; ++x) EXPECT_EQ(alpha_at(img, x, y), y == 7 && x >= 3 && x <= 30 ? 255 : 0) << x << "," << y;
}

TEST(Raster, CircleRingAndDiscFollowTheDistanceToTheCentre) {
  const PointF c{31.3, 28.6};
  for (double thickness : {1.0, 3.0}) {
    RgbImage img(64, 64);
    draw_circle(img, c, 17.0, {255, 255, 255}, thickness);
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        const double d = std::abs(std::complex<double>(x - c.x, y - c.y));
        ASSERT_NEAR(alpha_at(img, x, y), want_alpha(thickness / 2 + 0.5 - std::abs(d - 17.0)), 1) << x << "," << y;
      }
  }
  // The disc's coverage adds up to its area: a coverage ramp of slope 1 across the edge integrates
  // a straight edge exactly, the curvature of a radius-20 circle leaves well under the 0.5 % (6 px)
  // allowed (measured 0.003 %).
  RgbImage disc(64, 64);
  fill_circle(disc, c, 20.0, {255, 255, 255});
  double area = 0.0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) area += alpha_at(disc, x, y) / 255.0;
  EXPECT_NEAR(area, kPi * 20.0 * 20.0, 0.005 * kPi * 400.0);
}

TEST(Raster, ConvexPolygonOnPixelEdgesIsTheFilledRectangleAndATriangleItsArea) {
  // A rectangle whose sides run along pixel edges: coverage exactly 1 inside, 0 outside.
  RgbImage poly(30, 30), rect(30, 30);
  const std::vector<PointF> square{{4.5, 5.5}, {20.5, 5.5}, {20.5, 12.5}, {4.5, 12.5}};
  fill_convex_polygon(poly, square, {255, 255, 255});
  fill_rect(rect, {5, 6, 16, 7}, {255, 255, 255});
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 30; ++x) ASSERT_EQ(poly.at(x, y), rect.at(x, y)) << x << "," << y;
  // Vertex order does not matter.
  RgbImage reversed(30, 30);
  const std::vector<PointF> backwards(square.rbegin(), square.rend());
  fill_convex_polygon(reversed, backwards, {255, 255, 255});
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 30; ++x) ASSERT_EQ(reversed.at(x, y), rect.at(x, y));
  // A triangle's coverage sums to its area (shoelace, 1751 px) within 2 px: the edges integrate exactly,
  // the corners (where the largest edge distance underestimates the distance to the polygon) add
  // under half a pixel each (measured: 0.3 px in all).
  RgbImage tri(80, 80);
  const std::vector<PointF> t{{10.2, 70.1}, {40.7, 8.3}, {71.4, 60.9}};
  fill_convex_polygon(tri, t, {255, 255, 255});
  double area = 0.0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x) area += alpha_at(tri, x, y) / 255.0;
  const double want = 0.5 * std::abs((t[1].x - t[0].x) * (t[2].y - t[0].y) - (t[2].x - t[0].x) * (t[1].y - t[0].y));
  EXPECT_NEAR(area, want, 2.0);
  EXPECT_THROW(fill_convex_polygon(tri, std::vector<PointF>{{0, 0}, {1, 1}}, {1, 1, 1}), InputError);
}

TEST(Raster, BlendIsTheRoundedMix) {
  for (int a = 0; a <= 255; ++a)
    for (int o : {0, 17, 128, 255})
      for (int i : {0, 90, 255}) {
        const double want = (i * a + o * (255.0 - a)) / 255.0;
        const Rgb got = blend({std::uint8_t(o), std::uint8_t(o), std::uint8_t(o)}, {std::uint8_t(i), std::uint8_t(i), std::uint8_t(i)}, a);
        ASSERT_LE(std::abs(got.g - want), 0.5 + 1e-9) << o << " " << i << " " << a;
      }
}

// Bounding box of the pixels != paper.
struct Box { int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1; };
Box ink_box(const IndexImage& img, std::uint8_t paper) {
  Box b;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      if (img.at(x, y) != paper) b = {std::min(b.x0, x), std::min(b.y0, y), std::max(b.x1, x), std::max(b.y1, y)};
  return b;
}

TEST(Font, InkFillsExactlyTheMeasuredBox) {
  // Texts whose ink reaches a capital's top and a descender's bottom (H: row 0; g, y: row 8); with
  // proportional spacing every glyph's ink starts and ends at its measured edges.
  for (const char* text : {"Hg", "Range (m) y", "-40.5 dB |g"}) {
    for (int scale : {1, 2, 3}) {
      for (bool bold : {false, true}) {
        const TextSize s = measure_text(text, scale, bold);
        IndexImage img(s.width + 20, s.ascent + s.descent + 20, 0);
        const int x = 10, baseline = 10 + s.ascent;
        draw_text(img, text, x, baseline, scale, std::uint8_t{1}, bold);
        const Box b = ink_box(img, 0);
        EXPECT_EQ(b.x0, x) << text << " scale " << scale;
        EXPECT_EQ(b.x1, x + s.width - 1) << text << " scale " << scale << " bold " << bold;
        EXPECT_EQ(b.y0, baseline - s.ascent) << text;
        EXPECT_EQ(b.y1, baseline + s.descent - 1) << text;
        EXPECT_EQ(s.ascent, 7 * scale);
        EXPECT_EQ(s.descent, 2 * scale);
      }
    }
  }
  EXPECT_EQ(measure_text("", 2).width, 0);
  EXPECT_THROW(measure_text("x", 0), InputError);
}

TEST(Font, EveryPrintableCharacterHasItsOwnGlyphInsideItsCell) {
  std::set<std::vector<std::uint8_t>> shapes;
  for (int c = 33; c <= 126; ++c) {
    const std::string s(1, static_cast<char>(c));
    const TextSize sz = measure_text(s, 1);
    ASSERT_LE(sz.width, 5);
    IndexImage img(9, 13, 0);
    draw_text(img, s, 2, 2 + sz.ascent, 1, std::uint8_t{1});
    const Box b = ink_box(img, 0);
    ASSERT_GE(b.x1, 0) << "no ink for '" << s << "'";
    EXPECT_EQ(b.x0, 2) << s;  // proportional: the ink starts at x and is as wide as measured
    EXPECT_EQ(b.x1, 2 + sz.width - 1) << s;
    EXPECT_GE(b.y0, 2) << s;
    EXPECT_LE(b.y1, 2 + 9 - 1) << s;
    std::vector<std::uint8_t> px(img.data(), img.data() + 9 * 13);
    EXPECT_TRUE(shapes.insert(px).second) << "'" << s << "' looks like an earlier character";
  }
  // A space draws nothing and is 3 columns wide; glyphs are 1 column apart; one UTF-8 code point
  // (2 bytes) is one glyph (a full-width box, as wide as H).
  IndexImage img(20, 20, 0);
  draw_text(img, " ", 2, 12, 1, std::uint8_t{1});
  EXPECT_EQ(ink_box(img, 0).x1, -1);
  EXPECT_EQ(measure_text(" ", 3).width, 9);
  EXPECT_EQ(measure_text("H H", 1).width, 5 + 1 + 3 + 1 + 5);
  EXPECT_EQ(measure_text("\xc2\xb0" "C", 1).width, measure_text("HC", 1).width);
}

IndexImage random_index_image(int w, int h, std::uint32_t seed) {
  IndexImage img(w, h);
  std::mt19937 rng(seed);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at(x, y) = static_cast<std::uint8_t>(rng());
  return img;
}

TEST(Raster, RotationIsOpenCVsQuarterTurnCounterClockwise) {
  const IndexImage src = random_index_image(37, 23, 5);
  const IndexImage rot = rotate_90_ccw(src);
  ASSERT_EQ(rot.width(), 23);
  ASSERT_EQ(rot.height(), 37);
  cv::Mat m(src.height(), src.width(), CV_8UC1, const_cast<std::uint8_t*>(src.data())), want;
  cv::rotate(m, want, cv::ROTATE_90_COUNTERCLOCKWISE);
  ASSERT_EQ(want.cols, rot.width());
  for (int y = 0; y < rot.height(); ++y)
    for (int x = 0; x < rot.width(); ++x) ASSERT_EQ(rot.at(x, y), want.at<std::uint8_t>(y, x)) << x << "," << y;
  // Four quarter turns: the image itself.
  const IndexImage back = rotate_90_ccw(rotate_90_ccw(rotate_90_ccw(rot)));
  for (int y = 0; y < src.height(); ++y)
    for (int x = 0; x < src.width(); ++x) ASSERT_EQ(back.at(x, y), src.at(x, y));
}

TEST(Raster, NearestResizeMakesBlocksOfTheSourcePixels) {
  const IndexImage src = random_index_image(38, 30, 9);
  // Integer factor: every source pixel becomes a k x k block.
  const IndexImage up = resize_nearest(src, 38 * 3, 30 * 2);
  for (int y = 0; y < up.height(); ++y)
    for (int x = 0; x < up.width(); ++x) ASSERT_EQ(up.at(x, y), src.at(x / 3, y / 2));
  // Any factor (the plots: 38 columns over 760 pixels, 240 bar levels over 600 rows): every
  // destination pixel is the source pixel whose span [i * W / w, (i + 1) * W / w) holds its left edge,
  // and the sources appear in order, each once, in runs of floor or ceil(W / w).
  for (auto [w, h] : {std::pair{760, 600}, std::pair{53, 17}, std::pair{38, 7}}) {
    const IndexImage r = resize_nearest(src, w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int sx = static_cast<int>(std::floor((x + 1e-9) * 38.0 / w)), sy = static_cast<int>(std::floor((y + 1e-9) * 30.0 / h));
        ASSERT_EQ(r.at(x, y), src.at(sx, sy)) << w << "x" << h << " at " << x << "," << y;
      }
  }
  EXPECT_THROW(resize_nearest(src, 0, 5), InputError);
}

// Relative luminance of an sRGB colour (IEC 61966-2-1 linearisation, Rec. 709 weights).
double luminance(Rgb c) {
  auto lin = [](int v) {
    const double s = v / 255.0;
    return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
  };
  return 0.2126 * lin(c.r) + 0.7152 * lin(c.g) + 0.0722 * lin(c.b);
}

TEST(Viridis, WithinOneOfMatplotlibsTableAndMonotoneInLuminance) {
  cv::Mat ramp(256, 1, CV_8UC1), ref;
  for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(i, 0) = static_cast<std::uint8_t>(i);
  cv::applyColorMap(ramp, ref, cv::COLORMAP_VIRIDIS);  // B,G,R
  int worst = 0;
  for (int e = 0; e < 256; ++e) {
    const Rgb c = viridis(e);
    const cv::Vec3b r = ref.at<cv::Vec3b>(e, 0);
    worst = std::max({worst, std::abs(c.r - r[2]), std::abs(c.g - r[1]), std::abs(c.b - r[0])});
  }
  EXPECT_LE(worst, 1) << "largest channel difference from OpenCV's COLORMAP_VIRIDIS";
  // Published: the ten colours of viridis(10) in R's viridisLite (matplotlib's map at t = k / 9),
  // compared with entry round(255 k / 9): t falls up to a third of an entry from it, worth up to
  // ~1.1 levels of the steepest channel, + 1 of our table's error: 2.
  const char* published[] = {"440154", "482878", "3E4A89", "31688E", "26828E",
                             "1F9E89", "35B779", "6DCD59", "B4DE2C", "FDE725"};
  for (int k = 0; k < 10; ++k) {
    const unsigned v = static_cast<unsigned>(std::stoul(published[k], nullptr, 16));
    const Rgb c = viridis(static_cast<int>(std::lround(255.0 * k / 9)));
    EXPECT_LE(std::abs(c.r - int(v >> 16)), 2) << published[k];
    EXPECT_LE(std::abs(c.g - int((v >> 8) & 0xff)), 2) << published[k];
    EXPECT_LE(std::abs(c.b - int(v & 0xff)), 2) << published[k];
  }
  // Viridis is built to brighten steadily. In 8 bits the rounding of the channels can undo one
  // entry's rise (matplotlib's own 8-bit table falls at entries 95 and 146, by 0.0002 and 0.0003):
  // luminance must rise over every two entries, and from one entry to the next fall by less than one
  // level of green changes it (0.7152 x the linearised step, >= 0.0009 at the dips' greens).
  for (int e = 2; e < 256; ++e) EXPECT_GT(luminance(viridis(e)), luminance(viridis(e - 2))) << "entry " << e;
  for (int e = 1; e < 256; ++e) {
    const Rgb c = viridis(e - 1);
    const Rgb g1{c.r, static_cast<std::uint8_t>(c.g + 1), c.b};
    EXPECT_GT(luminance(viridis(e)), luminance(viridis(e - 1)) - (luminance(g1) - luminance(c))) << "entry " << e;
  }
  EXPECT_THROW(viridis(256), InputError);
  EXPECT_THROW(viridis(-1), InputError);
}

TEST(Png, RgbImageComesBackExactly) {
  RgbImage img(41, 23);
  std::mt19937 rng(2);
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      img.at(x, y) = {static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng())};
  const std::vector<std::uint8_t> png = encode_png_rgb(img.bytes(), img.width(), img.height(), img.row_bytes());
  const cv::Mat dec = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_EQ(dec.cols, img.width());
  ASSERT_EQ(dec.rows, img.height());
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const Rgb c = img.at(x, y);
      ASSERT_EQ(dec.at<cv::Vec3b>(y, x), cv::Vec3b(c.b, c.g, c.r));
    }
  // palettize_rgb maps like palettize_bgr on the same colours in B,G,R order.
  std::vector<PaletteColor> pal;
  for (int i = 0; i < 40; ++i) pal.push_back({std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng())});
  std::vector<std::uint8_t> from_rgb, from_bgr;
  cv::Mat bgr = dec.clone();
  const std::size_t a = palettize_rgb(img.bytes(), img.width(), img.height(), img.row_bytes(), pal, from_rgb);
  const std::size_t b = palettize_bgr(bgr.data, bgr.cols, bgr.rows, bgr.step, pal, from_bgr);
  EXPECT_EQ(a, b);
  EXPECT_EQ(from_rgb, from_bgr);
}

}  // namespace
}  // namespace drn::image
