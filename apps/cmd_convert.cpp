// drn convert INPUT OUTPUT --radar CFG: convert an ADC capture between DCA1000 .bin and NumPy .npy
// (format by extension), frame by frame. The layout flags describe a .bin INPUT and override the
// configuration; a .bin OUTPUT is written in the configuration's own layout, a .npy output as the
// canonical (frames, loops, slots, rx, samples) complex64. With --packets the input is a DCA1000
// UDP packet recording (dca1000.hpp), reassembled first. Bad input: exit code 2, no output file.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "drn/data/capture.hpp"
#include "drn/data/dca1000.hpp"
#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"
#include "interrupt.hpp"

namespace drn::cli {

namespace {

struct ConvertOptions {
  std::string input;
  std::string output;
  std::string radar;
  std::string board;
  int lanes = 0;
  bool real = false;
  bool q_first = false;
  bool i_first = false;
  bool unsigned_words = false;
  bool packets = false;
  std::size_t packet_bytes = 0;
  bool zero_fill_lost = false;
};

const char* format_name(CaptureFormat f) { return f == CaptureFormat::kNpy ? ".npy" : ".bin"; }

/// Removes a file at scope exit (the reassembled stream of a packet recording).
struct RemoveOnExit {
  std::filesystem::path path;
  ~RemoveOnExit() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove(path, ec);
  }
};

void run_convert(const ConvertOptions& o) {
  const std::optional<std::string> board = o.board.empty() ? std::nullopt : std::optional<std::string>(o.board);
  const RadarConfig config = load_radar(o.radar, board);

  const std::filesystem::path out_path = o.output;
  const CaptureFormat out_format = capture_format_from_path(out_path);  // checked before any work
  std::error_code ec;
  if (std::filesystem::equivalent(o.input, out_path, ec)) {
    throw InputError("output '" + o.output + "' is the input file; write to another path");
  }
  check_output_file(out_path, "OUTPUT", {o.radar});

  CaptureOptions capture;
  if (o.lanes != 0) capture.layout = o.lanes == 4 ? BinLayout::kComplex4Lane : BinLayout::kComplex2Lane;
  if (o.real) capture.layout = BinLayout::kReal;
  if (o.q_first) capture.q_first = true;
  if (o.i_first) capture.q_first = false;
  capture.reinterpret_unsigned = o.unsigned_words;
  capture.zero_fill_lost_packets = o.zero_fill_lost;

  std::filesystem::path in_path = o.input;
  // Ctrl-C removes the temporary files: the output's "<path>.partial" (capture.hpp) and the
  // reassembled stream with its own ".partial".
  const CleanupPath output_partial(out_path.string() + ".partial");
  CleanupPath reassembled_files[2];
  RemoveOnExit reassembled;
  if (o.packets) {
    // The reassembled ADC stream goes beside the output (same file system, removed at the end).
    reassembled.path = out_path.string() + ".reassembled.bin";
    // ".partial" first (removal runs in registration order): a rename to the final name that lands
    // after it was removed fails (ENOENT) instead of leaving a finished stream behind.
    reassembled_files[0].set(reassembled.path.string() + ".partial");
    reassembled_files[1].set(reassembled.path);
    Dca1000PacketOptions popt;
    popt.payload_bytes = o.packet_bytes;
    popt.zero_fill_lost_packets = o.zero_fill_lost;
    const Dca1000PacketReport rep = reassemble_dca1000_packets(in_path, reassembled.path, popt);
    std::cout << "reassembled " << rep.packets_read << " packets of " << rep.payload_bytes << " payload bytes, "
              << rep.bytes_written << " bytes";
    if (rep.lost_packets != 0) {
      std::cout << "; zero-filled " << rep.lost_packets << " lost packets (" << rep.lost_bytes << " bytes in "
                << rep.lost.size() << " runs, first at stream byte " << rep.lost.front().first_byte << ")";
    }
    std::cout << "\n";
    in_path = reassembled.path;
  }

  const CaptureFormat in_format = capture_format_from_path(in_path);
  if (in_format == CaptureFormat::kNpy && capture.layout.has_value()) {
    throw InputError("--lanes/--real describe a DCA1000 .bin input; '" + o.input + "' is .npy");
  }
  if (in_format == CaptureFormat::kNpy && capture.q_first.has_value()) {
    throw InputError("--q-first/--i-first describe a DCA1000 .bin input; '" + o.input + "' is .npy");
  }
  if (in_format == CaptureFormat::kDca1000Bin && o.unsigned_words) {
    throw InputError("--unsigned-words applies to a .npy input holding unsigned words in floats; '" + o.input +
                     "' is .bin");
  }

  auto reader = open_capture(in_path, config, capture);
  const std::size_t frames = reader->frame_count();
  if (frames == 0) throw InputError("'" + o.input + "': the capture holds no frames; nothing to convert");
  auto writer = [&] {
    const CriticalSection creating;  // a file created after an interrupt's clean-up would stay
    return create_capture(out_path, config);  // the configuration's layout for .bin output
  }();
  FrameCube frame(reader->shape());
  const bool to_words = out_format == CaptureFormat::kDca1000Bin;
  std::size_t clipped = 0;
  for (std::size_t i = 0; i < frames; ++i) {
    reader->read_frame(i, frame);
    // A float .npy can hold NaN or infinity, which no ADC produces: the .bin writer would store
    // them as 0 or full scale and the .npy writer pass them on, a capture that looks valid. Values
    // beyond the int16 words of a .bin are clipped by the writer: counted and reported below.
    const float* v = reinterpret_cast<const float*>(frame.data());
    for (std::size_t k = 0; k < 2 * frame.size(); ++k) {
      if (!std::isfinite(v[k])) {
        throw InputError("'" + o.input + "' frame " + std::to_string(i) + ": sample " + std::to_string(k / 2) + " has " +
                         (k % 2 ? "Q" : "I") + " = " + std::to_string(v[k]) +
                         "; expected finite ADC values (a capture holds no NaN or infinity)");
      }
      if (to_words) clipped += v[k] < -32768.5f || v[k] >= 32767.5f;
    }
    writer->write_frame(frame);
  }
  {
    const CriticalSection moving;  // the .npy header is fixed and the file renamed: all or nothing
    writer->commit();
  }
  const CubeShape& s = reader->shape();
  std::cout << "converted " << frames << " frames of " << s.loops << " loops x " << s.slots << " slots x " << s.rx
            << " rx x " << s.samples << " samples from " << o.input << " (" << format_name(in_format) << ") to "
            << o.output << " (" << format_name(out_format) << ")\n";
  if (clipped != 0) {
    std::cout << "clipped " << clipped << " values outside the int16 range [-32768, 32767] of the .bin words\n";
  }
}

}  // namespace

void register_convert(CLI::App& app) {
  auto o = std::make_shared<ConvertOptions>();
  auto* cmd = app.add_subcommand(
      "convert", "Convert an ADC capture between DCA1000 .bin and NumPy .npy (format by extension), frame by frame");
  cmd->add_option("INPUT", o->input, "capture to read: .bin (DCA1000), .npy, or a packet recording with --packets")
      ->required();
  cmd->add_option("OUTPUT", o->output,
                  "capture to write: .npy (canonical frames x loops x slots x rx x samples complex64) or .bin "
                  "(the configuration's layout)")
      ->required();
  cmd->add_option("--radar", o->radar, "radar configuration: TI mmWave CLI .cfg or drn radar .json")->required();
  cmd->add_option("--board", o->board, "antenna geometry preset (see drn info)");
  auto* lanes = cmd->add_option("--lanes", o->lanes, "input .bin is complex over 2 (xWR16/18/68) or 4 (xWR12/14) LVDS lanes")
                    ->check(CLI::IsMember({2, 4}));
  auto* real = cmd->add_flag("--real", o->real, "input .bin holds real ADC samples (one word a sample)");
  lanes->excludes(real);
  auto* q = cmd->add_flag("--q-first", o->q_first, "input .bin (2-lane) stores Q before I (adcbufCfg SampleSwap 1)");
  auto* i = cmd->add_flag("--i-first", o->i_first, "input .bin (2-lane) stores I before Q (SampleSwap 0)");
  q->excludes(i);
  cmd->add_flag("--unsigned-words", o->unsigned_words,
                "input .npy holds unsigned 16-bit words in floats: map v > 32767 to v - 65536");
  auto* packets = cmd->add_flag("--packets", o->packets,
                                "input is a DCA1000 UDP packet recording: records [u32 seq][u48 byte count][payload]");
  cmd->add_option("--packet-bytes", o->packet_bytes, "payload bytes of a full packet (default: detected)")
      ->check(integer_range(1, 65497))
      ->needs(packets);
  cmd->add_flag("--zero-fill-lost", o->zero_fill_lost, "zero-fill lost packets instead of failing")->needs(packets);
  cmd->callback([o] { run_convert(*o); });
}

}  // namespace drn::cli
