#pragma once
// Internal: the glyphs of raster.hpp's font (font5x7.cpp).
#include <array>
#include <cstdint>

namespace drn::image::detail {

inline constexpr int kGlyphColumns = 5, kGlyphRows = 9, kCapRows = 7, kAdvanceColumns = 6;
inline constexpr int kFirstGlyph = 32, kGlyphCount = 95;
/// Row r (0 = top) of a glyph: bit (kGlyphColumns - 1 - c) set = ink in column c.
using Glyph = std::array<std::uint8_t, kGlyphRows>;

/// The glyph of an ASCII code 32..126; any other byte: a hollow box.
const Glyph& glyph(unsigned char code);

}  // namespace drn::image::detail
