#pragma once
// Peak grouping of CFAR hits: one detection per local maximum of the range-Doppler map.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "drn/detection/cfar.hpp"
#include "drn/dsp/range_doppler_map.hpp"

namespace drn {

/// Keeps, among `hits` (raster order, as CfarDetector::detect gives them), the hits whose power is
/// a maximum over the hits in their 3 x 3 neighbourhood (range +-1 clipped at the map edges,
/// Doppler +-1 circular); of two equal neighbouring powers the one earlier in raster order wins.
/// Then keeps the `max_peaks` strongest (ties: raster order), strongest first, in `peaks`.
/// `mask` is scratch of range_bins * doppler_bins bytes (resized on first use, left all zero).
/// No allocation once `peaks` and `mask` have their capacity.
void group_peaks(const RangeDopplerPower& map, const std::vector<CfarHit>& hits, std::size_t max_peaks,
                 std::vector<std::uint8_t>& mask, std::vector<CfarHit>& peaks);

}  // namespace drn
