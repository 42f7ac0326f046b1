// DCA1000 .bin captures: known-answer tests of each layout built from TI's documented word order
// (SIGNAL-MODEL.md, written here with plain loops, independent of the writer), writer -> reader
// round trips, bad input (sizes, options, random bytes), and UDP packet reassembly with loss.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>

#include "drn/data/capture.hpp"
#include "drn/data/dca1000.hpp"
#include "drn/data/errors.hpp"
#include "test_capture_util.hpp"

namespace drn {
namespace {

using test::ScratchDir;
using test::small_config;

// Pseudo-random but reproducible ADC words of sample (frame, loop, slot, rx, n); I and Q differ,
// so a swapped or shifted word order cannot match by accident.
std::int16_t ref_word(std::size_t f, std::size_t l, std::size_t m, std::size_t r, std::size_t n, bool q) {
  std::uint64_t h = (f + 1) * 0x9E3779B97F4A7C15ull ^ (l + 1) * 0xC2B2AE3D27D4EB4Full ^
                    (m + 1) * 0x165667B19E3779F9ull ^ (r + 1) * 0x27D4EB2F165667C5ull ^
                    (n + 1) * 0x94D049BB133111EBull ^ (q ? 0xD6E8FEB86659FD93ull : 0);
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 29;
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(h & 0xFFFF));
}

struct Dims {
  std::size_t frames, loops, slots, rx, samples;
};

// SIGNAL-MODEL.md: xWR16/18/68 complex 2 lanes. Chirps in transmit order frame -> loop -> slot; in a
// chirp all samples of RX0, then RX1, ...; every 4 words hold 2 consecutive samples: I0 I1 Q0 Q1
// (SampleSwap 0) or Q0 Q1 I0 I1 (SampleSwap 1). Odd Ns: our documented rule, last sample as I Q / Q I.
std::vector<std::int16_t> words_2lane(const Dims& d, bool q_first) {
  std::vector<std::int16_t> w;
  for (std::size_t f = 0; f < d.frames; ++f)
    for (std::size_t l = 0; l < d.loops; ++l)
      for (std::size_t m = 0; m < d.slots; ++m)
        for (std::size_t r = 0; r < d.rx; ++r) {
          std::size_t n = 0;
          for (; n + 1 < d.samples; n += 2) {
            const std::int16_t i0 = ref_word(f, l, m, r, n, false), i1 = ref_word(f, l, m, r, n + 1, false);
            const std::int16_t q0 = ref_word(f, l, m, r, n, true), q1 = ref_word(f, l, m, r, n + 1, true);
            if (q_first) {
              w.insert(w.end(), {q0, q1, i0, i1});
            } else {
              w.insert(w.end(), {i0, i1, q0, q1});
            }
          }
          if (n < d.samples) {
            const std::int16_t i0 = ref_word(f, l, m, r, n, false), q0 = ref_word(f, l, m, r, n, true);
            if (q_first) {
              w.insert(w.end(), {q0, i0});
            } else {
              w.insert(w.end(), {i0, q0});
            }
          }
        }
  return w;
}

// xWR12/14 complex 4 lanes: every 8 words one sample instant: I(rx0..rx3) Q(rx0..rx3).
std::vector<std::int16_t> words_4lane(const Dims& d) {
  std::vector<std::int16_t> w;
  for (std::size_t f = 0; f < d.frames; ++f)
    for (std::size_t l = 0; l < d.loops; ++l)
      for (std::size_t m = 0; m < d.slots; ++m)
        for (std::size_t n = 0; n < d.samples; ++n) {
          for (std::size_t r = 0; r < d.rx; ++r) w.push_back(ref_word(f, l, m, r, n, false));
          for (std::size_t r = 0; r < d.rx; ++r) w.push_back(ref_word(f, l, m, r, n, true));
        }
  return w;
}

// Real ADC: one word a sample, same chirp/RX order as 2-lane.
std::vector<std::int16_t> words_real(const Dims& d) {
  std::vector<std::int16_t> w;
  for (std::size_t f = 0; f < d.frames; ++f)
    for (std::size_t l = 0; l < d.loops; ++l)
      for (std::size_t m = 0; m < d.slots; ++m)
        for (std::size_t r = 0; r < d.rx; ++r)
          for (std::size_t n = 0; n < d.samples; ++n) w.push_back(ref_word(f, l, m, r, n, false));
  return w;
}

// Read every frame and compare every sample with ref_word (exact: int16 -> float is exact).
void expect_reference(CaptureReader& reader, const Dims& d, bool complex) {
  ASSERT_EQ(reader.frame_count(), d.frames);
  ASSERT_EQ(reader.shape(), (CubeShape{d.loops, d.slots, d.rx, d.samples}));
  FrameCube cube;
  std::size_t mismatches = 0;
  for (std::size_t f = 0; f < d.frames; ++f) {
    reader.read_frame(f, cube);
    ASSERT_EQ(cube.shape(), reader.shape());
    for (std::size_t l = 0; l < d.loops; ++l)
      for (std::size_t m = 0; m < d.slots; ++m)
        for (std::size_t r = 0; r < d.rx; ++r)
          for (std::size_t n = 0; n < d.samples; ++n) {
            const cf32 want(ref_word(f, l, m, r, n, false), complex ? ref_word(f, l, m, r, n, true) : 0);
            if (cube.at(l, m, r, n) != want && ++mismatches <= 5) {
              ADD_FAILURE() << "frame " << f << " loop " << l << " slot " << m << " rx " << r << " n " << n
                            << ": got " << cube.at(l, m, r, n) << ", want " << want;
            }
          }
  }
  EXPECT_EQ(mismatches, 0u);
}

TEST(Dca1000KnownAnswer, Complex2LaneIFirst) {
  ScratchDir dir("kat2i");
  const Dims d{3, 4, 3, 4, 8};
  test::write_vector(dir / "c.bin", words_2lane(d, false));
  const auto cfg = small_config(4, 3, 4, 8, BinLayout::kComplex2Lane, /*q_first=*/false);
  auto reader = open_capture(dir / "c.bin", cfg);
  expect_reference(*reader, d, true);
}

TEST(Dca1000KnownAnswer, Complex2LaneQFirstFromConfig) {
  ScratchDir dir("kat2q");
  const Dims d{2, 4, 3, 4, 8};
  test::write_vector(dir / "c.bin", words_2lane(d, true));
  const auto cfg = small_config(4, 3, 4, 8, BinLayout::kComplex2Lane, /*q_first=*/true);  // SampleSwap 1
  auto reader = open_capture(dir / "c.bin", cfg);
  expect_reference(*reader, d, true);
}

TEST(Dca1000KnownAnswer, Complex2LaneQFirstOverriddenByOption) {
  ScratchDir dir("kat2o");
  const Dims d{2, 2, 2, 4, 8};
  test::write_vector(dir / "c.bin", words_2lane(d, false));
  const auto cfg = small_config(2, 2, 4, 8, BinLayout::kComplex2Lane, /*q_first=*/true);
  CaptureOptions opt;
  opt.q_first = false;  // --i-first wins over the configuration's SampleSwap 1
  auto reader = open_capture(dir / "c.bin", cfg, opt);
  expect_reference(*reader, d, true);
}

TEST(Dca1000KnownAnswer, Complex2LaneOddSampleCount) {
  ScratchDir dir("kat2odd");
  for (bool q_first : {false, true}) {
    const Dims d{2, 2, 2, 3, 5};
    test::write_vector(dir / "c.bin", words_2lane(d, q_first));
    auto reader = open_capture(dir / "c.bin", small_config(2, 2, 3, 5, BinLayout::kComplex2Lane, q_first));
    expect_reference(*reader, d, true);
  }
}

TEST(Dca1000KnownAnswer, Complex4Lane) {
  ScratchDir dir("kat4");
  const Dims d{3, 4, 2, 4, 6};
  test::write_vector(dir / "c.bin", words_4lane(d));
  auto reader = open_capture(dir / "c.bin", small_config(4, 2, 4, 6, BinLayout::kComplex4Lane));
  expect_reference(*reader, d, true);
}

TEST(Dca1000KnownAnswer, Complex4LaneByOptionOverride) {
  ScratchDir dir("kat4o");
  const Dims d{2, 2, 3, 4, 4};
  test::write_vector(dir / "c.bin", words_4lane(d));
  CaptureOptions opt;
  opt.layout = BinLayout::kComplex4Lane;  // --lanes 4 over a 2-lane configuration
  auto reader = open_capture(dir / "c.bin", small_config(2, 3, 4, 4, BinLayout::kComplex2Lane), opt);
  expect_reference(*reader, d, true);
}

TEST(Dca1000KnownAnswer, Real) {
  ScratchDir dir("katr");
  const Dims d{3, 4, 2, 4, 7};
  test::write_vector(dir / "c.bin", words_real(d));
  auto reader = open_capture(dir / "c.bin", small_config(4, 2, 4, 7, BinLayout::kReal));
  expect_reference(*reader, d, false);
}

TEST(Dca1000KnownAnswer, FramesReadOutOfOrderAndRepeatedly) {
  // read_frame(index) seeks: any order gives the same frames.
  ScratchDir dir("katseek");
  const Dims d{4, 2, 2, 4, 8};
  test::write_vector(dir / "c.bin", words_2lane(d, false));
  auto reader = open_capture(dir / "c.bin", small_config(2, 2, 4, 8));
  FrameCube cube;
  for (std::size_t f : {3u, 0u, 2u, 2u, 1u}) {
    reader->read_frame(f, cube);
    EXPECT_EQ(cube.at(1, 1, 3, 7), cf32(ref_word(f, 1, 1, 3, 7, false), ref_word(f, 1, 1, 3, 7, true)));
    EXPECT_EQ(cube.at(0, 0, 0, 0), cf32(ref_word(f, 0, 0, 0, 0, false), ref_word(f, 0, 0, 0, 0, true)));
  }
  EXPECT_THROW(reader->read_frame(4, cube), std::out_of_range);
}

// ---- round trips writer -> reader -------------------------------------------------------------

FrameCube random_integer_frame(const CubeShape& s, std::mt19937& rng, bool complex) {
  FrameCube c(s);
  std::uniform_int_distribution<int> word(-32768, 32767);
  for (auto& x : c.samples()) x = cf32(static_cast<float>(word(rng)), complex ? static_cast<float>(word(rng)) : 0.f);
  c.samples()[0] = cf32(-32768.f, complex ? 32767.f : 0.f);  // the extremes survive
  return c;
}

struct LayoutCase {
  BinLayout layout;
  bool q_first;
  int samples;
};

class Dca1000RoundTrip : public ::testing::TestWithParam<LayoutCase> {};

TEST_P(Dca1000RoundTrip, WriterThenReaderIsExactForIntegerSamples) {
  const auto p = GetParam();
  ScratchDir dir("rt");
  const auto cfg = small_config(3, 2, 4, p.samples, p.layout, p.q_first);
  const CubeShape s = cfg.cube_shape();
  std::mt19937 rng(1234);
  std::vector<FrameCube> frames;
  for (int f = 0; f < 3; ++f) frames.push_back(random_integer_frame(s, rng, p.layout != BinLayout::kReal));
  {
    auto w = create_capture(dir / "rt.bin", cfg);
    for (const auto& fr : frames) w->write_frame(fr);
    w->commit();
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"rt.bin"});  // the temporary was renamed
  const std::size_t words_per_sample = p.layout == BinLayout::kReal ? 1 : 2;
  EXPECT_EQ(std::filesystem::file_size(dir / "rt.bin"), 3 * s.size() * words_per_sample * 2);
  auto r = open_capture(dir / "rt.bin", cfg);
  ASSERT_EQ(r->frame_count(), 3u);
  FrameCube got;
  for (std::size_t f = 0; f < 3; ++f) {
    r->read_frame(f, got);
    ASSERT_EQ(got.size(), frames[f].size());
    EXPECT_TRUE(std::equal(got.samples().begin(), got.samples().end(), frames[f].samples().begin()))
        << "frame " << f;
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, Dca1000RoundTrip,
                         ::testing::Values(LayoutCase{BinLayout::kComplex2Lane, false, 8},
                                           LayoutCase{BinLayout::kComplex2Lane, true, 8},
                                           LayoutCase{BinLayout::kComplex2Lane, false, 5},
                                           LayoutCase{BinLayout::kComplex2Lane, true, 5},
                                           LayoutCase{BinLayout::kComplex4Lane, false, 6},
                                           LayoutCase{BinLayout::kReal, false, 7}));

TEST(Dca1000Writer, RoundsToNearestAndClipsToInt16) {
  const auto cfg = small_config(1, 1, 1, 8);
  FrameCube c(cfg.cube_shape());
  const float in_re[8] = {1.4f, 1.6f, -1.6f, 2.5f, 40000.f, -40000.f, std::numeric_limits<float>::quiet_NaN(),
                          std::numeric_limits<float>::infinity()};
  // lrint's ties-to-even: 2.5 -> 2.
  const std::int16_t want_re[8] = {1, 2, -2, 2, 32767, -32768, 0, 32767};
  const std::int16_t want_im[8] = {-1, -2, 2, -2, -32768, 32767, 0, -32768};  // of -in_re
  for (int n = 0; n < 8; ++n) c.at(0, 0, 0, n) = cf32(in_re[n], -in_re[n]);
  std::vector<std::int16_t> words(16);
  pack_dca1000_frame(c, Dca1000Format{BinLayout::kComplex2Lane, false}, words);
  for (int n = 0; n < 8; ++n) {
    // I-first 2-lane: sample n's I at 4*(n/2) + n%2, Q two words later.
    EXPECT_EQ(words[4 * (n / 2) + n % 2], want_re[n]) << "n " << n;
    EXPECT_EQ(words[4 * (n / 2) + n % 2 + 2], want_im[n]) << "n " << n;
  }
}

TEST(Dca1000Writer, RealLayoutRefusesComplexSamples) {
  ScratchDir dir("realc");
  const auto cfg = small_config(1, 1, 1, 4, BinLayout::kReal);
  FrameCube c(cfg.cube_shape());
  c.at(0, 0, 0, 2) = cf32(1.f, 0.5f);
  auto w = create_capture(dir / "r.bin", cfg);
  EXPECT_THROW(w->write_frame(c), InputError);
}

TEST(Dca1000Writer, WithoutCommitLeavesNothing) {
  ScratchDir dir("nocommit");
  const auto cfg = small_config(2, 2, 4, 8);
  {
    auto w = create_capture(dir / "x.bin", cfg);
    w->write_frame(FrameCube(cfg.cube_shape()));
  }
  EXPECT_TRUE(dir.entries().empty());
}

TEST(Dca1000Writer, WrongFrameShapeIsInputError) {
  ScratchDir dir("wshape");
  const auto cfg = small_config(2, 2, 4, 8);
  auto w = create_capture(dir / "x.bin", cfg);
  EXPECT_THROW(w->write_frame(FrameCube(CubeShape{2, 2, 4, 6})), InputError);
}

// ---- bad input ---------------------------------------------------------------------------------

std::string error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Dca1000BadInput, SizeNotAWholeNumberOfFramesStatesSizes) {
  ScratchDir dir("size");
  const auto cfg = small_config(4, 3, 4, 8);  // frame = 4*3*4*8 samples * 4 bytes = 1536 bytes
  const std::size_t frame_bytes = 1536;
  std::vector<std::int16_t> words(2 * frame_bytes / 2 + 5);  // 2 frames + 10 bytes
  test::write_vector(dir / "over.bin", words);
  const std::string msg = error_of([&] { open_capture(dir / "over.bin", cfg); });
  EXPECT_NE(msg.find("1536"), std::string::npos) << msg;
  EXPECT_NE(msg.find(std::to_string(2 * frame_bytes + 10)), std::string::npos) << msg;
  EXPECT_NE(msg.find("remainder of 10 bytes"), std::string::npos) << msg;

  words.resize(frame_bytes / 2 - 1);  // truncated first frame
  test::write_vector(dir / "short.bin", words);
  EXPECT_THROW(open_capture(dir / "short.bin", cfg), InputError);
  test::write_bytes(dir / "odd.bin", std::string(frame_bytes + 1, '\0'));  // odd byte count
  EXPECT_THROW(open_capture(dir / "odd.bin", cfg), InputError);
  // The same file is a whole number of frames in the real layout (half the size).
  test::write_bytes(dir / "real.bin", std::string(frame_bytes, '\0'));
  CaptureOptions real;
  real.layout = BinLayout::kReal;
  EXPECT_EQ(open_capture(dir / "real.bin", cfg, real)->frame_count(), 2u);
}

TEST(Dca1000BadInput, MissingFileWrongExtensionAndConflictingOptions) {
  ScratchDir dir("misc");
  const auto cfg = small_config(2, 2, 4, 8);
  EXPECT_THROW(open_capture(dir / "absent.bin", cfg), InputError);
  test::write_bytes(dir / "c.dat", std::string(256, '\0'));
  EXPECT_THROW(open_capture(dir / "c.dat", cfg), InputError);
  EXPECT_THROW(open_capture(dir.path(), cfg), InputError);  // a directory
  test::write_bytes(dir / "c.bin", std::string(256, '\0'));
  CaptureOptions opt;
  opt.layout = BinLayout::kComplex4Lane;
  opt.q_first = true;  // SampleSwap does not apply to 4 lanes: say so rather than ignore it
  EXPECT_THROW(open_capture(dir / "c.bin", cfg, opt), InputError);
  auto interleaved = cfg;
  interleaved.chan_interleave = 0;
  EXPECT_THROW(open_capture(dir / "c.bin", interleaved), InputError);
  auto empty = small_config(0, 2, 4, 8);
  EXPECT_THROW(open_capture(dir / "c.bin", empty), InputError);
}

TEST(Dca1000BadInput, FileShrinkingAfterOpenIsInputErrorOnRead) {
  ScratchDir dir("shrink");
  const auto cfg = small_config(2, 2, 4, 8);
  test::write_bytes(dir / "c.bin", std::string(2 * 512, '\1'));
  auto r = open_capture(dir / "c.bin", cfg);
  std::filesystem::resize_file(dir / "c.bin", 700);
  FrameCube cube;
  r->read_frame(0, cube);
  EXPECT_THROW(r->read_frame(1, cube), InputError);
}

TEST(Dca1000BadInput, RandomBytesOnlyEverThrowInputError) {
  // Short fuzz loop: random sizes and contents in every layout. Whatever the bytes, the reader opens
  // (the size is a whole number of frames) and reads, or throws InputError; nothing else.
  ScratchDir dir("fuzz");
  std::mt19937 rng(7);
  const BinLayout layouts[3] = {BinLayout::kComplex2Lane, BinLayout::kComplex4Lane, BinLayout::kReal};
  int opened = 0, rejected = 0;
  for (int it = 0; it < 2000; ++it) {
    const auto cfg = small_config(1 + rng() % 3, 1 + rng() % 2, 1 + rng() % 4, 1 + rng() % 6, layouts[rng() % 3],
                                  rng() % 2);
    std::string bytes(rng() % 600, '\0');
    for (auto& b : bytes) b = static_cast<char>(rng());
    test::write_bytes(dir / "f.bin", bytes);
    try {
      auto r = open_capture(dir / "f.bin", cfg);
      FrameCube cube;
      for (std::size_t f = 0; f < r->frame_count(); ++f) r->read_frame(f, cube);
      ++opened;
    } catch (const InputError&) {
      ++rejected;
    }
  }
  EXPECT_GT(opened, 0);
  EXPECT_GT(rejected, 0);
}

// ---- UDP packet recordings ---------------------------------------------------------------------

// A recording per the documented container: [u32 seq][u48 bytes before][payload], written byte by
// byte here. `drop` lists sequence numbers left out (lost on the wire).
std::string packet_recording(const std::string& stream, std::size_t payload, const std::vector<std::uint32_t>& drop) {
  std::string rec;
  std::uint32_t seq = 1;
  for (std::size_t off = 0; off < stream.size(); off += payload, ++seq) {
    if (std::find(drop.begin(), drop.end(), seq) != drop.end()) continue;
    for (int i = 0; i < 4; ++i) rec += static_cast<char>((seq >> (8 * i)) & 0xFF);
    for (int i = 0; i < 6; ++i) rec += static_cast<char>((static_cast<std::uint64_t>(off) >> (8 * i)) & 0xFF);
    rec += stream.substr(off, payload);
  }
  return rec;
}

std::string random_stream(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (auto& c : s) c = static_cast<char>(rng() | 1);  // never zero, so zero fill is visible
  return s;
}

TEST(Dca1000Packets, CompleteRecordingReassemblesToTheStream) {
  ScratchDir dir("pk");
  const std::string stream = random_stream(1000, 1);  // 15 packets of 64 + one of 40
  test::write_bytes(dir / "rec.dat", packet_recording(stream, 64, {}));
  for (std::size_t given : {std::size_t{0}, std::size_t{64}}) {  // detected, then given
    Dca1000PacketOptions opt;
    opt.payload_bytes = given;
    const auto rep = reassemble_dca1000_packets(dir / "rec.dat", dir / "out.bin", opt);
    EXPECT_EQ(rep.payload_bytes, 64u);
    EXPECT_EQ(rep.packets_read, 16u);
    EXPECT_EQ(rep.lost_packets, 0u);
    EXPECT_EQ(rep.bytes_written, 1000u);
    EXPECT_EQ(test::read_file(dir / "out.bin"), stream);
  }
}

TEST(Dca1000Packets, LostPacketsAreReportedWithSequenceNumbersAndOffsets) {
  ScratchDir dir("pkloss");
  const std::string stream = random_stream(1000, 2);
  test::write_bytes(dir / "rec.dat", packet_recording(stream, 64, {3, 4, 9}));
  const std::string msg = error_of([&] { reassemble_dca1000_packets(dir / "rec.dat", dir / "out.bin"); });
  // packets 3..4 carried stream bytes 128..256, packet 9 bytes 512..576.
  EXPECT_NE(msg.find("3 lost packets"), std::string::npos) << msg;
  EXPECT_NE(msg.find("packets 3..4 (stream bytes 128..256)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("packet 9 (stream bytes 512..576)"), std::string::npos) << msg;
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"rec.dat"});  // no output, no temporary
}

TEST(Dca1000Packets, ZeroFillKeepsEveryByteAtItsOffset) {
  ScratchDir dir("pkfill");
  const std::string stream = random_stream(1000, 3);
  test::write_bytes(dir / "rec.dat", packet_recording(stream, 64, {1, 3, 4, 9}));  // also the first one
  Dca1000PacketOptions opt;
  opt.zero_fill_lost_packets = true;
  const auto rep = reassemble_dca1000_packets(dir / "rec.dat", dir / "out.bin", opt);
  EXPECT_EQ(rep.lost_packets, 4u);
  EXPECT_EQ(rep.lost_bytes, 4u * 64u);
  ASSERT_EQ(rep.lost.size(), 3u);
  EXPECT_EQ(rep.lost[0].first_sequence, 1u);
  EXPECT_EQ(rep.lost[1].first_sequence, 3u);
  EXPECT_EQ(rep.lost[1].last_sequence, 4u);
  EXPECT_EQ(rep.lost[1].first_byte, 128u);
  EXPECT_EQ(rep.lost[2].first_byte, 512u);
  std::string want = stream;
  for (auto [a, b] : {std::pair{0, 64}, std::pair{128, 256}, std::pair{512, 576}}) {
    std::fill(want.begin() + a, want.begin() + b, '\0');
  }
  EXPECT_EQ(test::read_file(dir / "out.bin"), want);
}

TEST(Dca1000Packets, ReassembledStreamReadsAsCapture) {
  ScratchDir dir("pkcap");
  const Dims d{2, 2, 2, 4, 8};
  const auto words = words_2lane(d, false);
  const std::string stream(reinterpret_cast<const char*>(words.data()), words.size() * 2);
  test::write_bytes(dir / "rec.dat", packet_recording(stream, 1456, {}));
  reassemble_dca1000_packets(dir / "rec.dat", dir / "adc.bin");
  auto r = open_capture(dir / "adc.bin", small_config(2, 2, 4, 8));
  expect_reference(*r, d, true);
}

TEST(Dca1000Packets, InconsistentHeadersAreInputErrors) {
  ScratchDir dir("pkbad");
  const std::string stream = random_stream(640, 4);
  std::string rec = packet_recording(stream, 64, {});
  auto expect_error = [&](const std::string& bytes, const std::string& needle, std::size_t payload = 64) {
    test::write_bytes(dir / "rec.dat", bytes);
    Dca1000PacketOptions opt;
    opt.payload_bytes = payload;
    const std::string msg = error_of([&] { reassemble_dca1000_packets(dir / "rec.dat", dir / "out.bin", opt); });
    EXPECT_NE(msg.find(needle), std::string::npos) << "want '" << needle << "' in: " << msg;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.bin"));
    EXPECT_FALSE(std::filesystem::exists(dir / "out.bin.partial"));
  };
  const std::size_t rs = 74;  // record size
  std::string back = rec;
  back[2 * rs] = 1;  // third record claims sequence 1 again
  expect_error(back, "sequence number 1 after 2");
  std::string jump = rec;
  jump[3 * rs + 4] = static_cast<char>(200);  // fourth record's byte count 192 -> 200, no sequence gap
  expect_error(jump, "expected 192");
  expect_error(rec.substr(0, 5 * rs + 6), "ends inside a packet header");
  expect_error(rec, "expected", 32);  // wrong payload size given
  expect_error(std::string(5, 'x'), "less than one");
}

TEST(Dca1000Packets, MutatedRecordingsOnlyEverThrowInputError) {
  ScratchDir dir("pkfuzz");
  const std::string rec = packet_recording(random_stream(700, 5), 64, {});
  std::mt19937 rng(11);
  int ok = 0, rejected = 0;
  for (int it = 0; it < 1500; ++it) {
    std::string m = rec;
    const int edits = 1 + rng() % 4;
    for (int e = 0; e < edits; ++e) {
      switch (rng() % 3) {
        case 0: m[rng() % m.size()] = static_cast<char>(rng()); break;
        case 1: m.resize(rng() % (m.size() + 1)); break;
        case 2: m.insert(rng() % (m.size() + 1), 1 + rng() % 12, static_cast<char>(rng())); break;
      }
      if (m.empty()) m = "x";
    }
    test::write_bytes(dir / "rec.dat", m);
    try {
      reassemble_dca1000_packets(dir / "rec.dat", dir / "out.bin");
      ++ok;
    } catch (const InputError&) {
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 0);
  EXPECT_GT(ok, 0);  // edits inside payloads leave a valid recording
}

}  // namespace
}  // namespace drn
