#pragma once
// The non-coherently integrated range-Doppler power map shared by dsp (producer) and detection
// (CFAR, peak grouping). Layout: range-major, Doppler fastest; Doppler columns are fft-shifted, so
// column d holds the signed Doppler bin d - doppler_bins/2 (column doppler_bins/2 = zero velocity).
#include <cstddef>

#include "drn/data/frame_cube.hpp"

namespace drn {

struct RangeDopplerPower {
  std::size_t range_bins = 0;
  std::size_t doppler_bins = 0;
  AlignedVector<float> power;  ///< linear power, sum over virtual channels, [range][doppler]

  void resize(std::size_t num_range, std::size_t num_doppler) {
    range_bins = num_range;
    doppler_bins = num_doppler;
    power.resize(num_range * num_doppler);
  }
  float& at(std::size_t range, std::size_t doppler_col) { return power[range * doppler_bins + doppler_col]; }
  float at(std::size_t range, std::size_t doppler_col) const { return power[range * doppler_bins + doppler_col]; }
  /// Signed Doppler bin of a column.
  long doppler_bin(std::size_t doppler_col) const {
    return static_cast<long>(doppler_col) - static_cast<long>(doppler_bins / 2);
  }
};

}  // namespace drn
