#include "drn/image/png.hpp"

#include <array>
#include <csetjmp>
#include <limits>
#include <string>

#include <png.h>
#include <zlib.h>

#include "drn/data/errors.hpp"

namespace drn::image {

namespace {

struct Sink {
  std::vector<std::uint8_t>* out;
  std::string error;
};

void write_bytes(png_structp png, png_bytep data, png_size_t length) {
  auto* sink = static_cast<Sink*>(png_get_io_ptr(png));
  sink->out->insert(sink->out->end(), data, data + length);
}

void flush_nothing(png_structp) {}

void on_error(png_structp png, png_const_charp message) {
  auto* sink = static_cast<Sink*>(png_get_error_ptr(png));
  sink->error = message != nullptr ? message : "unknown libpng error";
  png_longjmp(png, 1);
}

void on_warning(png_structp, png_const_charp) {}

void check_image(const std::uint8_t* pixels, int width, int height, std::size_t row_bytes, std::size_t row_stride_bytes,
                 const char* what) {
  if (pixels == nullptr || width <= 0 || height <= 0)
    throw InputError(std::string(what) + ": empty image (" + std::to_string(width) + " x " + std::to_string(height) +
                     " pixels); expected at least 1 x 1");
  if (row_stride_bytes < row_bytes)
    throw InputError(std::string(what) + ": row stride " + std::to_string(row_stride_bytes) +
                     " bytes is shorter than a row (" + std::to_string(row_bytes) + " bytes)");
}

void check_palette(std::span<const PaletteColor> palette, const char* what) {
  if (palette.empty() || palette.size() > 256)
    throw InputError(std::string(what) + ": palette of " + std::to_string(palette.size()) +
                     " colours; expected 1 to 256");
}

// The libpng write sequence both encoders share: state, error jump, sink, fastest deflate level;
// `configure(png, info)` sets the filter, IHDR (and PLTE), `write_rows(png)` writes the rows.
// libpng reports errors by longjmp back into this frame; nothing with a destructor is created between
// the setjmp and the end, and the callbacks must not create any either.
template <class Configure, class WriteRows>
std::vector<std::uint8_t> write_png(std::size_t reserve_bytes, Configure&& configure, WriteRows&& write_rows) {
  std::vector<std::uint8_t> out;
  out.reserve(reserve_bytes);
  Sink sink{&out, {}};
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, on_error, on_warning);
  if (png == nullptr) throw InputError("PNG encoding failed: libpng could not allocate its state");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    throw InputError("PNG encoding failed: libpng could not allocate its state");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw InputError("PNG encoding failed: " + sink.error);
  }
  png_set_write_fn(png, &sink, write_bytes, flush_nothing);
  png_set_compression_level(png, Z_BEST_SPEED);
  configure(png, info);
  png_write_info(png, info);
  write_rows(png);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

}  // namespace

std::vector<std::uint8_t> encode_png_indexed(const std::uint8_t* indices, int width, int height,
                                             std::size_t row_stride_bytes, std::span<const PaletteColor> palette) {
  const std::size_t row_bytes = static_cast<std::size_t>(width > 0 ? width : 0);
  check_image(indices, width, height, row_bytes, row_stride_bytes, "indexed PNG encoding");
  check_palette(palette, "indexed PNG encoding");
  // A full palette makes every byte a valid index: the plots' case, whose 740 000 pixels are not scanned.
  for (int r = 0; r < height && palette.size() < 256; ++r) {
    const std::uint8_t* row = indices + static_cast<std::size_t>(r) * row_stride_bytes;
    for (std::size_t c = 0; c < row_bytes; ++c)
      if (row[c] >= palette.size())
        throw InputError("indexed PNG encoding: pixel (row " + std::to_string(r) + ", column " + std::to_string(c) +
                         ") has index " + std::to_string(row[c]) + "; the palette has " +
                         std::to_string(palette.size()) + " colours");
  }
  std::array<png_color, 256> plte{};
  for (std::size_t i = 0; i < palette.size(); ++i) plte[i] = png_color{palette[i].r, palette[i].g, palette[i].b};

  return write_png(
      row_bytes * static_cast<std::size_t>(height) / 8 + 2048,
      [&](png_structp png, png_infop info) {
        // Up filter + run-length deflate: a heat map's rows repeat (a 128-row map stretched over 600
        // pixel rows) and the Up filter turns a repeated row into zeros, which Z_RLE codes as runs
        // without searching for matches. Measured on the range-Doppler and range-azimuth plots against
        // no filter (the PNG specification's advice for palettes) at level 1: 15-20 % faster, 25 %
        // smaller (50 kB instead of 67 kB).
        png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
        png_set_compression_strategy(png, Z_RLE);
        png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
                     PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
        png_set_PLTE(png, info, plte.data(), static_cast<int>(palette.size()));
      },
      [&](png_structp png) {
        for (int r = 0; r < height; ++r) png_write_row(png, indices + static_cast<std::size_t>(r) * row_stride_bytes);
      });
}

namespace {

// palettize_bgr and palettize_rgb: red at byte red_at of a pixel, blue at 2 - red_at.
std::size_t palettize(const std::uint8_t* pixels, int width, int height, std::size_t row_stride_bytes,
                      std::span<const PaletteColor> palette, std::vector<std::uint8_t>& indices, int red_at) {
  const std::size_t w = static_cast<std::size_t>(width > 0 ? width : 0);
  check_image(pixels, width, height, 3 * w, row_stride_bytes, "palette mapping");
  check_palette(palette, "palette mapping");
  auto key_of = [](std::uint32_t r, std::uint32_t g, std::uint32_t b) { return (r << 16) | (g << 8) | b; };
  auto nearest = [&](std::uint32_t key) {
    const int r = static_cast<int>(key >> 16), g = static_cast<int>((key >> 8) & 0xff), b = static_cast<int>(key & 0xff);
    int best = std::numeric_limits<int>::max();
    std::uint8_t best_i = 0;
    for (std::size_t i = 0; i < palette.size(); ++i) {
      const int dr = r - palette[i].r, dg = g - palette[i].g, db = b - palette[i].b;
      const int d = dr * dr + dg * dg + db * db;
      if (d < best) {
        best = d;
        best_i = static_cast<std::uint8_t>(i);
      }
    }
    return std::pair<std::uint8_t, bool>(best_i, best == 0);
  };
  // Colour -> (index, exact) cache: open addressing over 4096 slots (a plot has a few hundred to a
  // few thousand distinct colours); when it is full, colours are looked up by the linear scan.
  constexpr std::size_t kSlots = 4096;
  struct Slot { std::uint32_t key_plus_1 = 0; std::uint8_t index = 0; bool exact = false; };
  std::vector<Slot> table(kSlots);
  std::size_t used = 0;
  auto lookup = [&](std::uint32_t key) -> const Slot& {
    std::size_t h = (key * 2654435761u) >> 20;  // 12 bits
    for (;;) {
      Slot& s = table[h];
      if (s.key_plus_1 == key + 1) return s;
      if (s.key_plus_1 == 0) {
        if (4 * used >= 3 * kSlots) break;  // keep probes short: do not fill beyond 3/4
        const auto [i, exact] = nearest(key);
        s = Slot{key + 1, i, exact};
        ++used;
        return s;
      }
      h = (h + 1) & (kSlots - 1);
    }
    static thread_local Slot scratch;
    const auto [i, exact] = nearest(key);
    scratch = Slot{key + 1, i, exact};
    return scratch;
  };
  indices.resize(w * static_cast<std::size_t>(height));
  std::size_t inexact = 0;
  std::uint32_t last_key = 0xffffffffu;  // no colour has this key
  std::uint8_t last_index = 0;
  bool last_exact = true;
  for (int r = 0; r < height; ++r) {
    const std::uint8_t* src = pixels + static_cast<std::size_t>(r) * row_stride_bytes;
    std::uint8_t* dst = indices.data() + static_cast<std::size_t>(r) * w;
    for (std::size_t c = 0; c < w; ++c, src += 3) {
      const std::uint32_t key = key_of(src[red_at], src[1], src[2 - red_at]);
      if (key != last_key) {  // plots are runs of one colour: most pixels stop here
        const Slot& s = lookup(key);
        last_key = key;
        last_index = s.index;
        last_exact = s.exact;
      }
      dst[c] = last_index;
      inexact += last_exact ? 0 : 1;
    }
  }
  return inexact;
}

}  // namespace

std::size_t palettize_bgr(const std::uint8_t* bgr, int width, int height, std::size_t row_stride_bytes,
                          std::span<const PaletteColor> palette, std::vector<std::uint8_t>& indices) {
  return palettize(bgr, width, height, row_stride_bytes, palette, indices, 2);
}

std::size_t palettize_rgb(const std::uint8_t* rgb, int width, int height, std::size_t row_stride_bytes,
                          std::span<const PaletteColor> palette, std::vector<std::uint8_t>& indices) {
  return palettize(rgb, width, height, row_stride_bytes, palette, indices, 0);
}

namespace {

std::vector<std::uint8_t> encode_direct(const std::uint8_t* pixels, int width, int height, int channels,
                                        std::size_t row_stride_bytes, bool bgr_order) {
  check_image(pixels, width, height, 0, row_stride_bytes, "PNG encoding");  // empty first; the stride once the row size is known
  int color_type = 0;
  switch (channels) {
    case 1: color_type = PNG_COLOR_TYPE_GRAY; break;
    case 3: color_type = PNG_COLOR_TYPE_RGB; break;
    case 4: color_type = PNG_COLOR_TYPE_RGB_ALPHA; break;
    default:
      throw InputError("PNG encoding: " + std::to_string(channels) +
                       " channels per pixel; expected 1 (gray), 3 (BGR) or 4 (BGRA)");
  }
  const std::size_t row_bytes = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
  check_image(pixels, width, height, row_bytes, row_stride_bytes, "PNG encoding");

  return write_png(
      row_bytes * static_cast<std::size_t>(height) / 4 + 1024,
      [&](png_structp png, png_infop info) {
        // Plots are large flat-coloured images: the fastest deflate level with the Sub filter costs a
        // few percent of size and is several times faster than zlib's default level.
        png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
        png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, color_type,
                     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
      },
      [&](png_structp png) {
        if (channels >= 3 && bgr_order) png_set_bgr(png);  // OpenCV's order
        for (int r = 0; r < height; ++r) png_write_row(png, pixels + static_cast<std::size_t>(r) * row_stride_bytes);
      });
}

}  // namespace

std::vector<std::uint8_t> encode_png(const std::uint8_t* pixels, int width, int height, int channels,
                                     std::size_t row_stride_bytes) {
  return encode_direct(pixels, width, height, channels, row_stride_bytes, true);
}

std::vector<std::uint8_t> encode_png_rgb(const std::uint8_t* rgb, int width, int height, std::size_t row_stride_bytes) {
  return encode_direct(rgb, width, height, 3, row_stride_bytes, false);
}

}  // namespace drn::image
