// Capture I/O front end: format dispatch by extension and the file helpers shared by the
// DCA1000 .bin and NumPy .npy back ends (capture_io.hpp).
#include "drn/data/capture.hpp"

#include <algorithm>
#include <cctype>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include "capture_io.hpp"
#include "drn/data/errors.hpp"

namespace drn {

namespace detail {

namespace {
std::string errno_text() { return std::strerror(errno); }
}  // namespace

InputFile::InputFile(const std::filesystem::path& path) : name_(path.string()) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError("capture '" + name_ + "' does not exist");
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError("capture '" + name_ + "' is not a regular file");
  }
  fd_ = ::open(name_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw InputError("cannot open capture '" + name_ + "': " + errno_text());
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const std::string reason = errno_text();
    ::close(fd_);
    throw InputError("cannot stat capture '" + name_ + "': " + reason);
  }
  size_bytes_ = static_cast<std::uint64_t>(st.st_size);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

void InputFile::read_at(std::uint64_t offset, void* dst, std::size_t bytes, const char* what, long long frame) {
  auto* p = static_cast<unsigned char*>(dst);
  std::size_t done = 0;
  if (offset <= size_bytes_ && bytes <= size_bytes_ - offset) {
    while (done < bytes) {
      const ssize_t n = ::pread(fd_, p + done, bytes - done, static_cast<off_t>(offset + done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;  // end of file (the file shrank) or an I/O error
      done += static_cast<std::size_t>(n);
    }
  }
  if (done != bytes) {
    throw InputError("capture '" + name_ + "' is truncated: reading " + what +
                     (frame >= 0 ? " " + std::to_string(frame) : std::string()) + " needs bytes " +
                     std::to_string(offset) + ".." + std::to_string(offset + bytes) + ", the file has " +
                     std::to_string(size_bytes_) + " bytes" +
                     (done != 0 || offset + bytes <= size_bytes_ ? " (it changed or could not be read)" : ""));
  }
}

TempOutputFile::TempOutputFile(const std::filesystem::path& path)
    : path_(path), temp_path_(path.string() + ".partial") {
  file_ = std::fopen(temp_path_.string().c_str(), "wb");
  if (file_ == nullptr) {
    throw InputError("cannot create output file '" + path_.string() + "' (temporary '" + temp_path_.string() +
                     "'): " + errno_text());
  }
}

TempOutputFile::~TempOutputFile() {
  if (!committed_) discard();
}

void TempOutputFile::discard() noexcept {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
  }
  std::error_code ec;
  std::filesystem::remove(temp_path_, ec);
}

void TempOutputFile::write(const void* src, std::size_t bytes) {
  if (file_ == nullptr) throw std::logic_error("write to a committed capture '" + path_.string() + "'");
  if (bytes != 0 && std::fwrite(src, 1, bytes, file_) != bytes) {
    throw std::runtime_error("cannot write '" + temp_path_.string() + "': " + errno_text());
  }
}

void TempOutputFile::write_at(std::uint64_t offset, const void* src, std::size_t bytes) {
  if (file_ == nullptr) throw std::logic_error("write to a committed capture '" + path_.string() + "'");
  if (fseeko(file_, static_cast<off_t>(offset), SEEK_SET) != 0) {
    throw std::runtime_error("cannot seek in '" + temp_path_.string() + "': " + errno_text());
  }
  write(src, bytes);
  if (fseeko(file_, 0, SEEK_END) != 0) {
    throw std::runtime_error("cannot seek in '" + temp_path_.string() + "': " + errno_text());
  }
}

void TempOutputFile::commit() {
  if (committed_) return;
  if (file_ == nullptr) throw std::logic_error("commit of a discarded capture '" + path_.string() + "'");
  const bool flushed = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!flushed || !closed) {
    const std::string reason = errno_text();
    discard();
    throw std::runtime_error("cannot finish '" + temp_path_.string() + "': " + reason);
  }
  std::error_code ec;
  std::filesystem::rename(temp_path_, path_, ec);
  if (ec) {
    discard();
    throw std::runtime_error("cannot move '" + temp_path_.string() + "' to '" + path_.string() + "': " +
                             ec.message());
  }
  committed_ = true;
}

std::uint64_t checked_mul(std::uint64_t a, std::uint64_t b, const std::string& what) {
  std::uint64_t r = 0;
  if (__builtin_mul_overflow(a, b, &r)) throw InputError(what + ": size overflows 64 bits");
  return r;
}

CubeShape checked_cube_shape(const RadarConfig& config) {
  const CubeShape s = config.cube_shape();
  if (s.loops == 0 || s.slots == 0 || s.rx == 0 || s.samples == 0) {
    throw InputError("radar configuration '" + config.source + "' gives an empty frame (loops " +
                     std::to_string(s.loops) + ", slots " + std::to_string(s.slots) + ", rx " +
                     std::to_string(s.rx) + ", samples " + std::to_string(s.samples) + ")");
  }
  return s;
}

}  // namespace detail

CaptureFormat capture_format_from_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".bin") return CaptureFormat::kDca1000Bin;
  if (ext == ".npy") return CaptureFormat::kNpy;
  throw InputError("capture '" + path.string() + "': unknown extension '" + ext +
                   "'; expected .bin (DCA1000 raw ADC) or .npy (NumPy cube)");
}

std::unique_ptr<CaptureReader> open_capture(const std::filesystem::path& path, const RadarConfig& config,
                                            const CaptureOptions& options) {
  switch (capture_format_from_path(path)) {
    case CaptureFormat::kDca1000Bin:
      return detail::open_dca1000_bin(path, config, options);
    case CaptureFormat::kNpy:
      return detail::open_npy(path, config, options);
  }
  throw std::logic_error("unreachable capture format");
}

std::unique_ptr<CaptureWriter> create_capture(const std::filesystem::path& path, const RadarConfig& config,
                                              const CaptureOptions& options) {
  switch (capture_format_from_path(path)) {
    case CaptureFormat::kDca1000Bin:
      return detail::create_dca1000_bin(path, config, options);
    case CaptureFormat::kNpy:
      return detail::create_npy(path, config);
  }
  throw std::logic_error("unreachable capture format");
}

}  // namespace drn
