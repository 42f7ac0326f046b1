#pragma once
// Helpers of the capture tests: small radar configurations built directly (no .cfg parser) and
// whole-file byte writes, written plainly so they do not share code with the readers under test
// (the scratch directory and whole-file reads: tests/support/test_files.hpp).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "drn/data/radar_config.hpp"
#include "test_files.hpp"  // read_file, ScratchDir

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
