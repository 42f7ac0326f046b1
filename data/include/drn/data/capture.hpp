#pragma once
// ADC capture files: DCA1000 `.bin` (every layout of SIGNAL-MODEL.md) and NumPy `.npy`.
// Readers stream frame by frame (a capture of gigabytes is never read whole); writers write to a
// temporary file beside the target ("<path>.partial") and rename it on commit(), so a failure
// leaves no damaged output. Word orders and the packet-recording container: dca1000.hpp; accepted
// .npy shapes and dtypes: npy.hpp.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>

#include "drn/data/frame_cube.hpp"
#include "drn/data/radar_config.hpp"

namespace drn {

/// How to read or write a capture; the defaults come from the radar configuration.
struct CaptureOptions {
  std::optional<BinLayout> layout;     ///< override of the .cfg's layout (flags --lanes, --real)
  std::optional<bool> q_first;         ///< override of adcbufCfg SampleSwap (2-lane complex only;
                                       ///< given with another layout it is an InputError)
  bool reinterpret_unsigned = false;   ///< .npy: values are unsigned 16-bit words; map v>32767 to v-65536
                                       ///< (a value not an integer in 0..65535 is an InputError); without
                                       ///< it, a float cube whose first frame looks like such words is refused
  bool zero_fill_lost_packets = false; ///< DCA1000 UDP packet captures: fill gaps instead of failing
};

enum class CaptureFormat { kDca1000Bin, kNpy };

/// Format from the file extension (.bin, .npy); throws InputError otherwise.
CaptureFormat capture_format_from_path(const std::filesystem::path& path);

/// Sequential/random access to the frames of a capture.
class CaptureReader {
 public:
  virtual ~CaptureReader() = default;
  virtual const CubeShape& shape() const = 0;
  virtual std::size_t frame_count() const = 0;  ///< may be 0 (an empty capture)
  /// Read frame `index` into `out` (reshaped if needed, no allocation when the shape fits), in ADC
  /// counts. Throws InputError on a short read, std::out_of_range for index >= frame_count().
  virtual void read_frame(std::size_t index, FrameCube& out) = 0;
};

/// Open a capture; validates size and header against `config` (or the shape it implies) and
/// throws InputError stating expected and actual sizes, dtypes or shapes.
std::unique_ptr<CaptureReader> open_capture(const std::filesystem::path& path,
                                            const RadarConfig& config,
                                            const CaptureOptions& options = {});

class CaptureWriter {
 public:
  virtual ~CaptureWriter() = default;  ///< without commit(), removes the temporary file
  /// Append a frame; its shape must be the configuration's cube shape (InputError otherwise).
  virtual void write_frame(const FrameCube& frame) = 0;
  /// Finish the file (for .npy: fix the frame count in the header) and move it into place.
  virtual void commit() = 0;
};

/// Create a capture; `.npy` is written canonical (frames, loops, slots, rx, samples) complex64,
/// `.bin` in the configuration's layout (values rounded and clipped to int16).
std::unique_ptr<CaptureWriter> create_capture(const std::filesystem::path& path,
                                              const RadarConfig& config,
                                              const CaptureOptions& options = {});

}  // namespace drn
