#pragma once
// Internal: the glyphs of raster.hpp's font (font5x7.cpp).
#include <array>
#include <cstdint>

namespace drn::image::detail {

inline constexpr int kGlyphColumns = 5, kGlyphRows = 9, kCapRows = 7;
inline constexpr int kFirstGlyph = 32, kGlyphCount = 95;
/// Row r (0 = top) of a glyph: bit (kGlyphColumns - 1 - c) set = ink in column c.
using Glyph = std::array<std::uint8_t, kGlyphRows>;

/// The glyph of an ASCII code 32..126; any other byte: a hollow box.
const Glyph& glyph(unsigned char code);

/// Proportional spacing: a glyph occupies its ink columns first_column .. first_column + columns - 1
/// (a space, with no ink, 3 blank columns); glyphs are set one blank column apart.
struct GlyphSpan {
  int first_column = 0, columns = 0;
};
inline constexpr int kSpaceColumns = 3, kGapColumns = 1;
inline GlyphSpan glyph_span(const Glyph& g) {
  unsigned ink = 0;
  for (std::uint8_t row : g) ink |= row;
  if (ink == 0) return {0, kSpaceColumns};
  int first = 0, last = kGlyphColumns - 1;
  while ((ink >> (kGlyphColumns - 1 - first) & 1u) == 0) ++first;
  while ((ink >> (kGlyphColumns - 1 - last) & 1u) == 0) --last;
  return {first, last - first + 1};
}

}  // namespace drn::image::detail
