// libFuzzer target for the DCA1000 readers: the .bin capture reader and the UDP packet recording
// reassembler. The first input byte picks the layout, I/Q order and frame dimensions; the rest is
// the file. Whatever the bytes: open_capture returns a reader whose frames all read, and packing a
// frame back gives exactly the file's words (the word orders are bijections), or it throws
// drn::InputError; reassemble_dca1000_packets returns a consistent report or throws InputError.
// Any other exception, a crash or a sanitizer report is a finding.
//   clang++ build: cmake -DDRN_BUILD_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ ...; ./fuzz_bin CORPUS_DIR
#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "drn/data/capture.hpp"
#include "drn/data/dca1000.hpp"
#include "drn/data/errors.hpp"
#include "fuzz_scratch.hpp"

namespace {

std::string scratch_path(const char* tag) { return drn::fuzz::scratch_path("bin", tag); }
using drn::fuzz::write_file;

drn::RadarConfig config_from(std::uint8_t b) {
  drn::RadarConfig c;
  c.source = "fuzz-config";
  const int rx = 1 + (b & 0x3), slots = 1 + ((b >> 2) & 0x1), loops = 1 + ((b >> 3) & 0x1);
  const int samples = 1 + ((b >> 4) & 0x3) * 2 + ((b >> 6) & 0x1);  // odd and even counts
  c.rx_mask = (1u << rx) - 1u;
  c.tx_mask = (1u << slots) - 1u;
  drn::ProfileConfig p;
  p.num_adc_samples = samples;
  c.profiles = {p};
  for (int m = 0; m < slots; ++m) {
    drn::ChirpConfig ch;
    ch.start_idx = ch.end_idx = m;
    ch.tx_mask = 1u << m;
    c.chirps.push_back(ch);
  }
  c.frame.chirp_start_idx = 0;
  c.frame.chirp_end_idx = slots - 1;
  c.frame.num_loops = loops;
  return c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const std::string bin_path = scratch_path(".bin");
  static const std::string out_path = scratch_path("-out.bin");
  const drn::RadarConfig config = config_from(data[0]);
  const std::uint8_t* body = data + 1;
  const std::size_t body_size = size - 1;
  write_file(bin_path, body, body_size);

  const drn::BinLayout layouts[3] = {drn::BinLayout::kComplex2Lane, drn::BinLayout::kComplex4Lane,
                                     drn::BinLayout::kReal};
  for (const auto layout : layouts) {
    drn::CaptureOptions options;
    options.layout = layout;
    if (layout == drn::BinLayout::kComplex2Lane) options.q_first = (data[0] & 0x80) != 0;
    try {
      auto reader = drn::open_capture(bin_path, config, options);
      const drn::Dca1000Format format = drn::resolve_dca1000_format(config, options);
      const std::size_t words = drn::dca1000_words_per_frame(reader->shape(), layout);
      std::vector<std::int16_t> packed(words);
      drn::FrameCube frame;
      for (std::size_t f = 0; f < reader->frame_count() && f < 64; ++f) {
        reader->read_frame(f, frame);
        drn::pack_dca1000_frame(frame, format, packed);
        if (std::memcmp(packed.data(), body + f * words * 2, words * 2) != 0) __builtin_trap();
      }
    } catch (const drn::InputError&) {
    }
  }

  // The same bytes as a packet recording (zero fill off: a forged huge gap must not write terabytes).
  try {
    const drn::Dca1000PacketReport rep = drn::reassemble_dca1000_packets(bin_path, out_path);
    if (rep.lost_packets != 0 || rep.bytes_written + 10 * rep.packets_read != body_size) __builtin_trap();
    if (std::filesystem::file_size(out_path) != rep.bytes_written) __builtin_trap();
  } catch (const drn::InputError&) {
  }
  unlink(bin_path.c_str());
  unlink(out_path.c_str());
  return 0;
}
