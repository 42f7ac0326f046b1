// libFuzzer target for the NumPy .npy capture reader. The input bytes are written to a scratch
// file and opened against a small radar configuration (2 loops, 2 slots, 2 rx, 4 samples, so
// that mutated headers can reach every accepted shape). Whatever the bytes, open_capture either
// returns a reader whose frames all read, or throws drn::InputError; any other exception, a crash,
// a sanitizer report, or a reinterpreted value that is not a signed 16-bit integer is a finding.
//   clang++ build: cmake -DDRN_BUILD_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ ...; ./fuzz_npy CORPUS_DIR
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "drn/data/capture.hpp"
#include "drn/data/errors.hpp"
#include "fuzz_scratch.hpp"

namespace {

std::string scratch_path(const char* tag) { return drn::fuzz::scratch_path("npy", tag); }
using drn::fuzz::write_file;

drn::RadarConfig small_config() {
  drn::RadarConfig c;
  c.source = "fuzz-config";
  c.rx_mask = 0x3;
  c.tx_mask = 0x3;
  drn::ProfileConfig p;
  p.num_adc_samples = 4;
  c.profiles = {p};
  for (int m = 0; m < 2; ++m) {
    drn::ChirpConfig ch;
    ch.start_idx = ch.end_idx = m;
    ch.tx_mask = 1u << m;
    c.chirps.push_back(ch);
  }
  c.frame.chirp_start_idx = 0;
  c.frame.chirp_end_idx = 1;
  c.frame.num_loops = 2;
  return c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const drn::RadarConfig config = small_config();
  static const std::string path = scratch_path(".npy");
  write_file(path, data, size);
  for (bool reinterpret : {false, true}) {
    drn::CaptureOptions options;
    options.reinterpret_unsigned = reinterpret;
    try {
      auto reader = drn::open_capture(path, config, options);
      drn::FrameCube frame;
      for (std::size_t f = 0; f < reader->frame_count() && f < 64; ++f) {
        reader->read_frame(f, frame);
        if (!reinterpret) continue;
        for (const auto& x : frame.samples()) {
          for (float v : {x.real(), x.imag()}) {
            if (v != std::floor(v) || v < -32768.0f || v > 32767.0f) __builtin_trap();
          }
        }
      }
    } catch (const drn::InputError&) {
    }
  }
  unlink(path.c_str());
  return 0;
}
