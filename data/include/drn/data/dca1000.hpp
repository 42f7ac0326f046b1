#pragma once
// TI DCA1000 raw ADC captures (SIGNAL-MODEL.md, "TI DCA1000 raw captures"): the word orders of the
// `.bin` layouts, and the reassembly of a recording of DCA1000 UDP packets (port 4098) into a `.bin`.
//
// Word order of one frame (little-endian int16), chirps in transmit order loop -> slot, and within a
// chirp (Ns samples, R enabled RX channels):
//  - kComplex2Lane (xWR16/18/68): RX0's Ns samples, then RX1's, ...; each pair of samples n, n+1 as
//    `I(n) I(n+1) Q(n) Q(n+1)`, or `Q(n) Q(n+1) I(n) I(n+1)` when Q first (adcbufCfg SampleSwap = 1).
//    Odd Ns (TI requires an even count for 2 lanes): the last, unpaired sample is stored as the two
//    words `I Q` (`Q I` when Q first), so a chirp always takes 2*Ns words. This is our definition.
//  - kComplex4Lane (xWR12/14): per sample instant n, `I(rx0) .. I(rx R-1) Q(rx0) .. Q(rx R-1)`
//    (R = 4 on those devices; other R follow the same rule). SampleSwap does not apply.
//  - kReal: one word a sample, RX0's Ns samples, then RX1's, ...; read with imaginary part 0.
// Frame size in bytes = loops * slots * R * Ns * (2 complex | 1 real) * 2.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "drn/data/capture.hpp"

namespace drn {

/// The resolved word order of a `.bin` capture.
struct Dca1000Format {
  BinLayout layout = BinLayout::kComplex2Lane;
  bool q_first = false;  ///< 2-lane complex only: Q words before I words
};

/// Layout from the configuration (bin_layout, sample_swap), overridden by `options`. Throws
/// InputError when an explicit q_first is given for a layout it does not apply to, or when the
/// configuration asks for channel-interleaved data (chanInterleave 0) in a non-interleaved layout.
Dca1000Format resolve_dca1000_format(const RadarConfig& config, const CaptureOptions& options);

/// int16 words of one frame of `shape` in `layout`.
std::size_t dca1000_words_per_frame(const CubeShape& shape, BinLayout layout);

/// Words -> samples in ADC counts. Preconditions: words.size() == dca1000_words_per_frame(out.shape(),
/// format.layout). No allocation.
void unpack_dca1000_frame(std::span<const std::int16_t> words, const Dca1000Format& format, FrameCube& out);

/// Samples -> words, rounded to nearest and clipped to [-32768, 32767] (NaN -> 0). For kReal the
/// imaginary parts must be 0 (InputError otherwise: a real layout cannot hold complex samples).
/// Precondition: words.size() == dca1000_words_per_frame(in.shape(), format.layout). No allocation.
void pack_dca1000_frame(const FrameCube& in, const Dca1000Format& format, std::span<std::int16_t> words);

// ---- DCA1000 UDP packet recordings ----------------------------------------------------------
//
// Container (what the DCA1000 CLI's raw logging mode writes, and what a dump of the UDP payloads of
// port 4098 looks like): back-to-back records `[u32 sequence][u48 byte count][payload]`, all
// little-endian, the sequence number counting packets sent from 1, the byte count the number of ADC
// bytes sent before this packet. Every payload has the same length P except the last record's, which
// runs to the end of the file (1..P bytes). P is given, or detected from the first two records as the
// one length for which the second header continues the first one (byte count = count0 + P*(seq1 - seq0)).
// pcap files are not read; extract the UDP payloads first.

struct Dca1000PacketOptions {
  std::size_t payload_bytes = 0;        ///< P; 0 = detect from the first two records
  bool zero_fill_lost_packets = false;  ///< write zeros for lost packets instead of failing
};

/// One run of consecutive lost packets.
struct LostPacketRun {
  std::uint32_t first_sequence = 0;  ///< sequence number of the first lost packet
  std::uint32_t last_sequence = 0;
  std::uint64_t first_byte = 0;      ///< offset of the missing data in the ADC stream
  std::uint64_t byte_count = 0;
};

struct Dca1000PacketReport {
  std::size_t payload_bytes = 0;     ///< P used
  std::size_t packets_read = 0;
  std::size_t lost_packets = 0;
  std::uint64_t lost_bytes = 0;
  std::uint64_t bytes_written = 0;   ///< ADC stream bytes in the output, zero fill included
  std::vector<LostPacketRun> lost;   ///< every run of lost packets, in stream order
};

/// Reassemble the ADC byte stream of the packet recording `in` into the raw `.bin` `out` (written via
/// a temporary file, renamed at the end). Lost packets (gaps in the sequence numbers and byte counts)
/// are zero-filled when asked, else an InputError names their sequence numbers and stream offsets and
/// no output is left. Inconsistent headers (sequence going back, byte counts that overlap or jump
/// without a sequence gap, a truncated header) are InputErrors naming the record's file offset.
/// Streams; memory use is one packet.
Dca1000PacketReport reassemble_dca1000_packets(const std::filesystem::path& in, const std::filesystem::path& out,
                                               const Dca1000PacketOptions& options = {});

}  // namespace drn
