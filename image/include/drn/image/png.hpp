#pragma once
// PNG encoding of 8-bit images as OpenCV holds them (gray, BGR, BGRA), without OpenCV's imgcodecs,
// and of palette images (colour type 3: one byte per pixel, a PLTE of up to 256 colours), the cheap
// form for colour-mapped plots: a third of the bytes to filter and deflate.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace drn::image {

/// Encodes `height` rows of `width` pixels of `channels` 8-bit samples (1: gray, 3: B,G,R, 4: B,G,R,A,
/// the order of a cv::Mat of type CV_8UC1/3/4), row r starting at pixels + r * row_stride_bytes
/// (row_stride_bytes >= width * channels, so a cv::Mat ROI can be passed as mat.data, mat.step).
/// Returns the PNG file's bytes. Throws drn::InputError naming what was wrong for an empty image, a
/// channel count other than 1, 3, 4, a stride shorter than a row, or a libpng failure.
std::vector<std::uint8_t> encode_png(const std::uint8_t* pixels, int width, int height, int channels,
                                     std::size_t row_stride_bytes);

/// Encodes `height` rows of `width` R,G,B pixels (3 bytes each, the layout of a drn::image::RgbImage)
/// as a colour PNG; errors as encode_png.
std::vector<std::uint8_t> encode_png_rgb(const std::uint8_t* rgb, int width, int height, std::size_t row_stride_bytes);

struct PaletteColor {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const PaletteColor&, const PaletteColor&) = default;
};

/// Encodes `height` rows of `width` palette indices (8-bit, row r at indices + r * row_stride_bytes)
/// as an indexed-colour PNG whose PLTE is `palette` (1..256 entries); decoders show pixel (r, c) as
/// palette[index]. Throws drn::InputError for an empty image, a stride shorter than a row, a palette
/// of 0 or more than 256 colours, an index >= palette.size() (naming the pixel), or a libpng failure.
std::vector<std::uint8_t> encode_png_indexed(const std::uint8_t* indices, int width, int height,
                                             std::size_t row_stride_bytes, std::span<const PaletteColor> palette);

/// Maps a B,G,R image (as encode_png takes it) to palette indices: a pixel whose colour is in the
/// palette gets that entry (the first, if listed twice), any other colour the nearest entry in
/// squared RGB distance (the lowest index on ties). `indices` is resized to width * height (rows
/// contiguous). Returns how many pixels had no exact entry (0: the indexed PNG shows exactly the
/// BGR image). Throws drn::InputError for an empty image or palette, > 256 colours, a short stride.
std::size_t palettize_bgr(const std::uint8_t* bgr, int width, int height, std::size_t row_stride_bytes,
                          std::span<const PaletteColor> palette, std::vector<std::uint8_t>& indices);

/// palettize_bgr for R,G,B pixels (drn::image::RgbImage).
std::size_t palettize_rgb(const std::uint8_t* rgb, int width, int height, std::size_t row_stride_bytes,
                          std::span<const PaletteColor> palette, std::vector<std::uint8_t>& indices);

}  // namespace drn::image
