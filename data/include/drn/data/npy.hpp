#pragma once
// NumPy .npy files (format versions 1.0, 2.0, 3.0) holding radar cubes (SIGNAL-MODEL.md, "NumPy cubes").
//
// Read (little-endian, C order only; anything else is an InputError naming what was found):
//   dtype <c8 (complex64), <c16 (complex128), <i2 (int16) with a trailing I/Q axis of 2;
//   shape (frames, loops, slots, rx, samples), (loops, slots, rx, samples) = one frame,
//         (loops, virtual, samples) with virtual = slots*rx = one frame (the Python peers' layout),
//         (frames, loops, virtual, samples); each with the trailing 2 for <i2.
// All of these hold the samples in the same order as a FrameCube, so a frame is one contiguous
// block and is read by one seek. Written: canonical (frames, loops, slots, rx, samples) <c8, version
// 1.0, with a header padded to a fixed length so the frame count is patched in at commit().
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "drn/data/frame_cube.hpp"

namespace drn {

enum class NpyDtype { kComplex64, kComplex128, kInt16 };

struct NpyHeader {
  int major_version = 1;
  int minor_version = 0;
  NpyDtype dtype = NpyDtype::kComplex64;
  std::string descr;                   ///< as written, e.g. "<c8"
  bool fortran_order = false;
  std::vector<std::uint64_t> shape;
  std::uint64_t data_offset = 0;       ///< bytes before the array data
  std::uint64_t item_bytes() const;    ///< bytes of one array element (2 for <i2, 8 for <c8, 16 for <c16)
  std::uint64_t element_count() const; ///< product of shape (throws InputError on overflow)
};

/// Parse the header of an .npy file from its first bytes (`prefix` must hold the whole header; at
/// most npy_max_header_bytes() are needed). Throws InputError, naming `source`, for a bad magic, an
/// unsupported version, a truncated or malformed header dict, fortran_order True, big-endian or
/// unsupported dtypes.
NpyHeader parse_npy_header(std::span<const unsigned char> prefix, const std::string& source);

/// Upper bound on the header size accepted (magic + lengths + dict), so a reader knows how much to read.
std::size_t npy_max_header_bytes();

/// Frames in an array of `header.shape` for a cube of `cube`: the number of frames for the shapes
/// listed above, or an InputError stating the expected shapes and the actual one.
std::uint64_t npy_frames_for_shape(const NpyHeader& header, const CubeShape& cube, const std::string& source);

}  // namespace drn
