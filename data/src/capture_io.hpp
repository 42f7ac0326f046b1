#pragma once
// Private file helpers of the capture readers and writers: an owning FILE* with 64-bit seeks and
// exact reads that throw InputError naming the file, and a temporary output file that is renamed
// into place on commit() and removed otherwise (so a failure never leaves a damaged output).
#include <bit>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "drn/data/capture.hpp"

namespace drn::detail {

// The capture formats are little-endian; words are copied with memcpy, which needs a
// little-endian host. (All targets of this project are; a big-endian port would byte-swap here.)
static_assert(std::endian::native == std::endian::little, "capture I/O assumes a little-endian host");

/// A read-only file opened for random access with pread (no stdio buffer: frames are read whole,
/// and a read never returns stale buffered bytes). Every failure is an InputError naming the file.
class InputFile {
 public:
  explicit InputFile(const std::filesystem::path& path);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  std::uint64_t size_bytes() const { return size_bytes_; }
  const std::string& name() const { return name_; }
  /// Read exactly `bytes` at `offset`; throws InputError on a short read, naming `what` (and
  /// `frame` when >= 0). Allocates nothing unless it throws.
  void read_at(std::uint64_t offset, void* dst, std::size_t bytes, const char* what, long long frame = -1);

 private:
  int fd_ = -1;
  std::uint64_t size_bytes_ = 0;
  std::string name_;
};

/// An output written to "<path>.partial" beside the target, renamed onto `path` by commit().
/// The destructor removes the temporary file unless commit() succeeded.
class TempOutputFile {
 public:
  explicit TempOutputFile(const std::filesystem::path& path);
  ~TempOutputFile();
  TempOutputFile(const TempOutputFile&) = delete;
  TempOutputFile& operator=(const TempOutputFile&) = delete;

  void write(const void* src, std::size_t bytes);
  /// Overwrite bytes at `offset` (e.g. a header patched at the end), then continue at the end.
  void write_at(std::uint64_t offset, const void* src, std::size_t bytes);
  void commit();
  bool committed() const { return committed_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  void discard() noexcept;
  std::FILE* file_ = nullptr;
  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

/// a*b, throwing InputError(`what`) if it overflows 64 bits (shapes come from untrusted headers).
std::uint64_t checked_mul(std::uint64_t a, std::uint64_t b, const std::string& what);

// Format back ends behind open_capture()/create_capture() (dca1000_bin.cpp, npy.cpp).
std::unique_ptr<CaptureReader> open_dca1000_bin(const std::filesystem::path& path, const RadarConfig& config,
                                                const CaptureOptions& options);
std::unique_ptr<CaptureWriter> create_dca1000_bin(const std::filesystem::path& path, const RadarConfig& config,
                                                  const CaptureOptions& options);
std::unique_ptr<CaptureReader> open_npy(const std::filesystem::path& path, const RadarConfig& config,
                                        const CaptureOptions& options);
std::unique_ptr<CaptureWriter> create_npy(const std::filesystem::path& path, const RadarConfig& config);

/// The configuration's cube shape, checked non-empty (InputError naming config.source otherwise).
CubeShape checked_cube_shape(const RadarConfig& config);

}  // namespace drn::detail
