#pragma once
// Helpers of the capture tests: small radar configurations built directly (no .cfg parser), a
// scratch directory, and whole-file byte writes (reads: read_file of tests/support) written plainly
// so they do not share code with the readers under test.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "drn/data/radar_config.hpp"
#include "test_files.hpp"  // read_file

namespace drn::test {

/// A configuration of `loops` x `slots` x `rx` x `samples`, slot m on TX m, in `layout`.
inline RadarConfig small_config(int loops, int slots, int rx, int samples,
                                BinLayout layout = BinLayout::kComplex2Lane, bool q_first = false) {
  RadarConfig c;
  c.source = "test-config";
  c.rx_mask = (1u << rx) - 1u;
  c.tx_mask = (1u << slots) - 1u;
  ProfileConfig p;
  p.num_adc_samples = samples;
  c.profiles = {p};
  for (int m = 0; m < slots; ++m) {
    ChirpConfig ch;
    ch.start_idx = m;
    ch.end_idx = m;
    ch.tx_mask = 1u << m;
    c.chirps.push_back(ch);
  }
  c.frame.chirp_start_idx = 0;
  c.frame.chirp_end_idx = slots - 1;
  c.frame.num_loops = loops;
  c.bin_layout = layout;
  c.adc_output_fmt = layout == BinLayout::kReal ? 0 : 1;
  c.adcbuf_output_fmt = layout == BinLayout::kReal ? 1 : 0;
  c.sample_swap = q_first ? 1 : 0;
  return c;
}

/// A fresh scratch directory, removed with its contents at scope exit. On tmpfs (/dev/shm) when
/// there is one: the fuzz loops rewrite a file thousands of times, and ext4 flushes a file that is
/// truncated and rewritten (auto_da_alloc), which costs milliseconds each time.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag) {
    std::error_code ec;
    const std::filesystem::path base =
        std::filesystem::is_directory("/dev/shm", ec) ? std::filesystem::path("/dev/shm")
                                                      : std::filesystem::temp_directory_path();
    path_ = base /
            ("drn-capture-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter()++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  const std::filesystem::path& path() const { return path_; }
  /// Every file name in the directory (to show that no temporary file was left behind).
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(path_)) names.push_back(e.path().filename().string());
    return names;
  }

 private:
  static int& counter() {
    static int n = 0;
    return n;
  }
  std::filesystem::path path_;
};

inline void write_bytes(const std::filesystem::path& path, const void* data, std::size_t n) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
}
inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  write_bytes(path, bytes.data(), bytes.size());
}
template <class T>
inline void write_vector(const std::filesystem::path& path, const std::vector<T>& v) {
  write_bytes(path, v.data(), v.size() * sizeof(T));
}

}  // namespace drn::test
