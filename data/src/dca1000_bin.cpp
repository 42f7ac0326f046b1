// TI DCA1000 raw captures: word orders of the .bin layouts (dca1000.hpp), the frame-streaming reader
// and writer, and the reassembly of UDP packet recordings.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "capture_io.hpp"
#include "drn/data/dca1000.hpp"
#include "drn/data/errors.hpp"

namespace drn {

namespace {

const char* layout_name(BinLayout layout) {
  switch (layout) {
    case BinLayout::kComplex2Lane: return "complex 2-lane";
    case BinLayout::kComplex4Lane: return "complex 4-lane";
    case BinLayout::kReal: return "real";
  }
  return "?";
}

std::string format_name(const Dca1000Format& f) {
  std::string s = layout_name(f.layout);
  if (f.layout == BinLayout::kComplex2Lane) s += f.q_first ? " Q-first" : " I-first";
  return s;
}

std::string shape_text(const CubeShape& s) {
  return std::to_string(s.loops) + " loops x " + std::to_string(s.slots) + " slots x " + std::to_string(s.rx) +
         " rx x " + std::to_string(s.samples) + " samples";
}

// Round to nearest (ties to even, the FPU default), clip to int16; NaN has no meaningful word: 0.
inline std::int16_t quantize(float v) {
  if (!(v == v)) return 0;
  if (v >= 32767.0f) return 32767;
  if (v <= -32768.0f) return -32768;
  return static_cast<std::int16_t>(std::lrint(v));
}

inline float f(std::int16_t w) { return static_cast<float>(w); }

}  // namespace

Dca1000Format resolve_dca1000_format(const RadarConfig& config, const CaptureOptions& options) {
  Dca1000Format fmt;
  fmt.layout = options.layout.value_or(config.bin_layout);
  if (options.q_first.has_value() && fmt.layout != BinLayout::kComplex2Lane) {
    throw InputError(std::string("the I/Q word order (SampleSwap, --q-first/--i-first) applies to the complex "
                                 "2-lane layout only, not to the ") + layout_name(fmt.layout) + " layout");
  }
  fmt.q_first = fmt.layout == BinLayout::kComplex2Lane && options.q_first.value_or(config.sample_swap != 0);
  if (fmt.layout != BinLayout::kComplex4Lane && config.chan_interleave != 1) {
    throw InputError("radar configuration '" + config.source + "': adcbufCfg chanInterleave " +
                     std::to_string(config.chan_interleave) + " is not supported for DCA1000 .bin captures in the " +
                     layout_name(fmt.layout) + " layout; expected 1 (non-interleaved)");
  }
  return fmt;
}

std::size_t dca1000_words_per_frame(const CubeShape& shape, BinLayout layout) {
  return shape.size() * (layout == BinLayout::kReal ? 1 : 2);
}

void unpack_dca1000_frame(std::span<const std::int16_t> words, const Dca1000Format& format, FrameCube& out) {
  const CubeShape& s = out.shape();
  if (words.size() != dca1000_words_per_frame(s, format.layout)) {
    throw std::invalid_argument("unpack_dca1000_frame: word count does not match the frame shape");
  }
  const std::int16_t* w = words.data();
  cf32* o = out.data();
  const std::size_t ns = s.samples;
  switch (format.layout) {
    case BinLayout::kComplex2Lane: {
      // Offsets of the I and Q word pairs inside a group of 4 words.
      const std::size_t oi = format.q_first ? 2 : 0;
      const std::size_t oq = format.q_first ? 0 : 2;
      const std::size_t pairs = ns / 2;
      const std::size_t blocks = s.loops * s.slots * s.rx;  // one RX channel of one chirp each
      for (std::size_t b = 0; b < blocks; ++b, w += 2 * ns, o += ns) {
        for (std::size_t k = 0; k < pairs; ++k) {
          const std::int16_t* g = w + 4 * k;
          o[2 * k] = cf32(f(g[oi]), f(g[oq]));
          o[2 * k + 1] = cf32(f(g[oi + 1]), f(g[oq + 1]));
        }
        if (ns % 2 != 0) {  // unpaired last sample: I Q (Q I when Q first)
          const std::int16_t* g = w + 4 * pairs;
          o[ns - 1] = format.q_first ? cf32(f(g[1]), f(g[0])) : cf32(f(g[0]), f(g[1]));
        }
      }
      break;
    }
    case BinLayout::kComplex4Lane: {
      const std::size_t nrx = s.rx;
      const std::size_t chirps = s.loops * s.slots;
      for (std::size_t c = 0; c < chirps; ++c, w += 2 * nrx * ns, o += nrx * ns) {
        for (std::size_t n = 0; n < ns; ++n) {
          const std::int16_t* g = w + 2 * nrx * n;
          for (std::size_t r = 0; r < nrx; ++r) o[r * ns + n] = cf32(f(g[r]), f(g[nrx + r]));
        }
      }
      break;
    }
    case BinLayout::kReal: {
      const std::size_t n = s.size();
      for (std::size_t i = 0; i < n; ++i) o[i] = cf32(f(w[i]), 0.0f);
      break;
    }
  }
}

void pack_dca1000_frame(const FrameCube& in, const Dca1000Format& format, std::span<std::int16_t> words) {
  const CubeShape& s = in.shape();
  if (words.size() != dca1000_words_per_frame(s, format.layout)) {
    throw std::invalid_argument("pack_dca1000_frame: word count does not match the frame shape");
  }
  std::int16_t* w = words.data();
  const cf32* x = in.data();
  const std::size_t ns = s.samples;
  switch (format.layout) {
    case BinLayout::kComplex2Lane: {
      const std::size_t oi = format.q_first ? 2 : 0;
      const std::size_t oq = format.q_first ? 0 : 2;
      const std::size_t pairs = ns / 2;
      const std::size_t blocks = s.loops * s.slots * s.rx;
      for (std::size_t b = 0; b < blocks; ++b, w += 2 * ns, x += ns) {
        for (std::size_t k = 0; k < pairs; ++k) {
          std::int16_t* g = w + 4 * k;
          g[oi] = quantize(x[2 * k].real());
          g[oi + 1] = quantize(x[2 * k + 1].real());
          g[oq] = quantize(x[2 * k].imag());
          g[oq + 1] = quantize(x[2 * k + 1].imag());
        }
        if (ns % 2 != 0) {
          std::int16_t* g = w + 4 * pairs;
          g[format.q_first ? 1 : 0] = quantize(x[ns - 1].real());
          g[format.q_first ? 0 : 1] = quantize(x[ns - 1].imag());
        }
      }
      break;
    }
    case BinLayout::kComplex4Lane: {
      const std::size_t nrx = s.rx;
      const std::size_t chirps = s.loops * s.slots;
      for (std::size_t c = 0; c < chirps; ++c, w += 2 * nrx * ns, x += nrx * ns) {
        for (std::size_t n = 0; n < ns; ++n) {
          std::int16_t* g = w + 2 * nrx * n;
          for (std::size_t r = 0; r < nrx; ++r) {
            g[r] = quantize(x[r * ns + n].real());
            g[nrx + r] = quantize(x[r * ns + n].imag());
          }
        }
      }
      break;
    }
    case BinLayout::kReal: {
      const std::size_t n = s.size();
      for (std::size_t i = 0; i < n; ++i) {
        if (x[i].imag() != 0.0f) {
          throw InputError("a real-ADC .bin layout cannot hold complex samples: sample " + std::to_string(i) +
                           " of the frame has imaginary part " + std::to_string(x[i].imag()));
        }
        w[i] = quantize(x[i].real());
      }
      break;
    }
  }
}

namespace detail {

namespace {

class Dca1000BinReader final : public CaptureReader {
 public:
  Dca1000BinReader(const std::filesystem::path& path, const RadarConfig& config, const CaptureOptions& options)
      : file_(path), shape_(checked_cube_shape(config)), format_(resolve_dca1000_format(config, options)) {
    frame_words_ = dca1000_words_per_frame(shape_, format_.layout);
    frame_bytes_ = checked_mul(frame_words_, sizeof(std::int16_t), file_.name());
    const std::uint64_t size = file_.size_bytes();
    if (size % frame_bytes_ != 0) {
      throw InputError("capture '" + file_.name() + "' is not a whole number of frames: the file has " +
                       std::to_string(size) + " bytes, a frame (" + shape_text(shape_) + ", " +
                       format_name(format_) + ", int16 words) is " + std::to_string(frame_bytes_) +
                       " bytes; " + std::to_string(size / frame_bytes_) + " frames leave a remainder of " +
                       std::to_string(size % frame_bytes_) + " bytes");
    }
    frames_ = size / frame_bytes_;
    words_.resize(frame_words_);
  }

  const CubeShape& shape() const override { return shape_; }
  std::size_t frame_count() const override { return frames_; }

  void read_frame(std::size_t index, FrameCube& out) override {
    if (index >= frames_) {
      throw std::out_of_range("frame " + std::to_string(index) + " of '" + file_.name() + "', which has " +
                              std::to_string(frames_) + " frames");
    }
    file_.read_at(static_cast<std::uint64_t>(index) * frame_bytes_, words_.data(), frame_bytes_, "frame",
                  static_cast<long long>(index));
    out.reshape(shape_);
    unpack_dca1000_frame(words_, format_, out);
  }

 private:
  InputFile file_;
  CubeShape shape_;
  Dca1000Format format_;
  std::size_t frame_words_ = 0;
  std::uint64_t frame_bytes_ = 0;
  std::size_t frames_ = 0;
  std::vector<std::int16_t> words_;  // one frame of file words, reused
};

class Dca1000BinWriter final : public CaptureWriter {
 public:
  Dca1000BinWriter(const std::filesystem::path& path, const RadarConfig& config, const CaptureOptions& options)
      : shape_(checked_cube_shape(config)), format_(resolve_dca1000_format(config, options)), out_(path) {
    words_.resize(dca1000_words_per_frame(shape_, format_.layout));
  }

  void write_frame(const FrameCube& frame) override {
    if (!(frame.shape() == shape_)) {
      throw InputError("frame of " + shape_text(frame.shape()) + " written to '" + out_.path().string() +
                       "', whose configuration has " + shape_text(shape_));
    }
    pack_dca1000_frame(frame, format_, words_);
    out_.write(words_.data(), words_.size() * sizeof(std::int16_t));
  }

  void commit() override { out_.commit(); }

 private:
  CubeShape shape_;
  Dca1000Format format_;
  TempOutputFile out_;
  std::vector<std::int16_t> words_;
};

}  // namespace

std::unique_ptr<CaptureReader> open_dca1000_bin(const std::filesystem::path& path, const RadarConfig& config,
                                                const CaptureOptions& options) {
  return std::make_unique<Dca1000BinReader>(path, config, options);
}

std::unique_ptr<CaptureWriter> create_dca1000_bin(const std::filesystem::path& path, const RadarConfig& config,
                                                  const CaptureOptions& options) {
  return std::make_unique<Dca1000BinWriter>(path, config, options);
}

}  // namespace detail

// ---- UDP packet recordings ----------------------------------------------------------------------

namespace {

constexpr std::size_t kPacketHeaderBytes = 10;    // u32 sequence + u48 byte count
constexpr std::size_t kMaxPayloadBytes = 65507 - kPacketHeaderBytes;  // largest UDP/IPv4 payload

struct PacketHeader {
  std::uint32_t sequence = 0;
  std::uint64_t byte_count = 0;
};

PacketHeader decode_header(const unsigned char* h) {
  PacketHeader p;
  p.sequence = static_cast<std::uint32_t>(h[0]) | static_cast<std::uint32_t>(h[1]) << 8 |
               static_cast<std::uint32_t>(h[2]) << 16 | static_cast<std::uint32_t>(h[3]) << 24;
  for (int i = 5; i >= 0; --i) p.byte_count = (p.byte_count << 8) | h[4 + i];
  return p;
}

std::size_t detect_payload_bytes(detail::InputFile& in, const PacketHeader& first) {
  const std::uint64_t size = in.size_bytes();
  const std::size_t window = static_cast<std::size_t>(std::min<std::uint64_t>(
      size, 2 * kPacketHeaderBytes + kMaxPayloadBytes));
  std::vector<unsigned char> buf(window);
  in.read_at(0, buf.data(), window, "the packet headers");
  for (std::size_t p = 1; kPacketHeaderBytes + p + kPacketHeaderBytes <= window; ++p) {
    const PacketHeader next = decode_header(buf.data() + kPacketHeaderBytes + p);
    if (next.sequence <= first.sequence) continue;
    const std::uint64_t jump = static_cast<std::uint64_t>(next.sequence - first.sequence) * p;
    if (next.byte_count == first.byte_count + jump) return p;
  }
  // No second header continues the first: a single-record file, whose payload is the rest.
  if (size > kPacketHeaderBytes && size - kPacketHeaderBytes <= kMaxPayloadBytes) {
    return static_cast<std::size_t>(size - kPacketHeaderBytes);
  }
  throw InputError("packet recording '" + in.name() + "': cannot detect the payload size (no header within " +
                   std::to_string(kMaxPayloadBytes) + " bytes continues the first one, sequence " +
                   std::to_string(first.sequence) + ", byte count " + std::to_string(first.byte_count) +
                   "); give the payload size explicitly (drn convert --packet-bytes)");
}

std::string run_text(const LostPacketRun& r) {
  std::string seq = r.first_sequence == r.last_sequence
                        ? "packet " + std::to_string(r.first_sequence)
                        : "packets " + std::to_string(r.first_sequence) + ".." + std::to_string(r.last_sequence);
  return seq + " (stream bytes " + std::to_string(r.first_byte) + ".." + std::to_string(r.first_byte + r.byte_count) +
         ")";
}

}  // namespace

Dca1000PacketReport reassemble_dca1000_packets(const std::filesystem::path& in_path,
                                               const std::filesystem::path& out_path,
                                               const Dca1000PacketOptions& options) {
  detail::InputFile in(in_path);
  const std::uint64_t size = in.size_bytes();
  const std::string name = "packet recording '" + in.name() + "'";
  if (size < kPacketHeaderBytes + 1) {
    throw InputError(name + " has " + std::to_string(size) + " bytes, less than one " +
                     std::to_string(kPacketHeaderBytes) + "-byte header and a payload");
  }
  unsigned char hbuf[kPacketHeaderBytes];
  in.read_at(0, hbuf, kPacketHeaderBytes, "the first packet header");
  const PacketHeader first = decode_header(hbuf);

  Dca1000PacketReport report;
  if (options.payload_bytes > kMaxPayloadBytes) {
    throw InputError(name + ": payload size " + std::to_string(options.payload_bytes) +
                     " bytes exceeds the largest UDP payload (" + std::to_string(kMaxPayloadBytes) + ")");
  }
  const std::size_t p = options.payload_bytes != 0 ? options.payload_bytes : detect_payload_bytes(in, first);
  report.payload_bytes = p;

  detail::TempOutputFile out(out_path);
  std::vector<unsigned char> record(kPacketHeaderBytes + p);  // one header + payload, reused
  const std::vector<unsigned char> zeros(std::min<std::size_t>(p, 65536), 0);
  bool writing = true;  // without zero fill, output stops at the first loss (it will be discarded)
  std::uint64_t offset = 0;
  std::uint64_t expected_count = 0;
  std::uint32_t prev_seq = 0;
  while (offset < size) {
    // Built only for a message: the per-packet path allocates nothing.
    const auto at = [offset] { return " (record at file offset " + std::to_string(offset) + ")"; };
    if (size - offset < kPacketHeaderBytes) {
      throw InputError(name + " ends inside a packet header: " + std::to_string(size - offset) + " of " +
                       std::to_string(kPacketHeaderBytes) + " bytes" + at());
    }
    // Every record holds P payload bytes except the last, which runs to the end of the file.
    const std::size_t avail = static_cast<std::size_t>(std::min<std::uint64_t>(size - offset, record.size()));
    in.read_at(offset, record.data(), avail, "a packet");
    const PacketHeader h = decode_header(record.data());
    const std::size_t len = avail - kPacketHeaderBytes;
    if (len == 0) throw InputError(name + ": packet " + std::to_string(h.sequence) + " has no payload" + at());
    if (h.sequence <= prev_seq) {
      throw InputError(name + ": sequence number " + std::to_string(h.sequence) + " after " +
                       std::to_string(prev_seq) + at() + "; sequence numbers count up from 1, duplicated or "
                       "reordered packets are not supported");
    }
    const std::uint64_t gap = static_cast<std::uint64_t>(h.sequence) - prev_seq - 1;
    if (h.byte_count < expected_count || h.byte_count - expected_count != gap * p) {
      throw InputError(name + ": packet " + std::to_string(h.sequence) + " says " + std::to_string(h.byte_count) +
                       " bytes were sent before it, expected " + std::to_string(expected_count + gap * p) + " (" +
                       std::to_string(expected_count) + " received up to packet " + std::to_string(prev_seq) +
                       " + " + std::to_string(gap) + " lost packets of " + std::to_string(p) + " bytes)" + at());
    }
    if (gap > 0) {
      LostPacketRun run{prev_seq + 1, h.sequence - 1, expected_count, h.byte_count - expected_count};
      report.lost.push_back(run);
      report.lost_packets += gap;
      report.lost_bytes += run.byte_count;
      if (options.zero_fill_lost_packets) {
        for (std::uint64_t left = run.byte_count; left > 0;) {
          const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(left, zeros.size()));
          out.write(zeros.data(), n);
          left -= n;
        }
        report.bytes_written += run.byte_count;
      } else {
        writing = false;
      }
    }
    if (writing) {
      out.write(record.data() + kPacketHeaderBytes, len);
      report.bytes_written += len;
    }
    ++report.packets_read;
    expected_count = h.byte_count + len;
    prev_seq = h.sequence;
    offset += kPacketHeaderBytes + len;
  }
  if (!report.lost.empty() && !options.zero_fill_lost_packets) {
    std::string list;
    const std::size_t shown = std::min<std::size_t>(report.lost.size(), 8);
    for (std::size_t i = 0; i < shown; ++i) list += (i ? ", " : "") + run_text(report.lost[i]);
    if (shown < report.lost.size()) list += ", and " + std::to_string(report.lost.size() - shown) + " more runs";
    throw InputError(name + ": " + std::to_string(report.lost_packets) + " lost packets (" +
                     std::to_string(report.lost_bytes) + " bytes): " + list +
                     "; zero-fill them explicitly (--zero-fill-lost) or use a complete recording");
  }
  out.commit();
  return report;
}

}  // namespace drn
