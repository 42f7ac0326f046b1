// Peak grouping (see peaks.hpp).
#include "drn/detection/peaks.hpp"

#include <algorithm>

namespace drn {

void group_peaks(const RangeDopplerPower& map, const std::vector<CfarHit>& hits, std::size_t max_peaks,
                 std::vector<std::uint8_t>& mask, std::vector<CfarHit>& peaks) {
  const std::size_t R = map.range_bins, D = map.doppler_bins;
  if (mask.size() != R * D) mask.assign(R * D, 0);
  if (peaks.capacity() < hits.size()) peaks.reserve(std::max(hits.size(), R * D / 4));
  peaks.clear();
  for (const CfarHit& h : hits) mask[h.range_bin * D + h.doppler_col] = 1;
  for (const CfarHit& h : hits) {
    const std::size_t r = h.range_bin, d = h.doppler_col, self = r * D + d;
    const float p = map.power[self];
    bool is_max = true;
    for (int dr = -1; dr <= 1 && is_max; ++dr) {
      if ((dr < 0 && r == 0) || (dr > 0 && r + 1 >= R)) continue;
      const std::size_t rr = r + dr;
      for (int dc = -1; dc <= 1; ++dc) {
        if (dr == 0 && dc == 0) continue;
        const std::size_t cc = (d + D + dc) % D;
        const std::size_t other = rr * D + cc;
        if (!mask[other]) continue;
        const float q = map.power[other];
        if (q > p || (q == p && other < self)) {
          is_max = false;
          break;
        }
      }
    }
    if (is_max) peaks.push_back(h);
  }
  for (const CfarHit& h : hits) mask[h.range_bin * D + h.doppler_col] = 0;
  auto stronger = [D](const CfarHit& a, const CfarHit& b) {
    if (a.power != b.power) return a.power > b.power;
    return a.range_bin * D + a.doppler_col < b.range_bin * D + b.doppler_col;
  };
  if (peaks.size() > max_peaks) {
    std::partial_sort(peaks.begin(), peaks.begin() + static_cast<std::ptrdiff_t>(max_peaks), peaks.end(), stronger);
    peaks.resize(max_peaks);
  } else {
    std::sort(peaks.begin(), peaks.end(), stronger);
  }
}

}  // namespace drn
