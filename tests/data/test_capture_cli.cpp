// drn convert end to end: the built executable on a hand-built 2-lane .bin (SIGNAL-MODEL.md word
// order), to .npy and back, compared byte for byte with what the formats prescribe; bad input gives
// exit code 2 and leaves no output file.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "run_drn.hpp"
#include "test_capture_util.hpp"

namespace drn {
namespace {

using test::Args;
using test::run_drn;
using test::ScratchDir;

// 4 loops, 2 slots (TX0, TX1), 4 RX, 16 samples; SampleSwap 0 (I first), complex 2-lane.
// Frame = 4*2*4*16 samples * 2 words * 2 bytes = 2048 bytes.
constexpr const char* kCfg =
    "% drn convert test radar\n"
    "sensorStop\n"
    "flushCfg\n"
    "dfeDataOutputMode 1\n"
    "channelCfg 15 3 0\n"
    "adcCfg 2 1\n"
    "adcbufCfg -1 0 0 1 1\n"
    "profileCfg 0 77 7 6 60 0 0 30 1 16 5000 0 0 30\n"
    "chirpCfg 0 0 0 0 0 0 0 1\n"
    "chirpCfg 1 1 0 0 0 0 0 2\n"
    "frameCfg 0 1 4 0 100 1 0\n"
    "sensorStart\n";
constexpr std::size_t kL = 4, kM = 2, kR = 4, kN = 16, kFrame = kL * kM * kR * kN;

struct Fixture {
  ScratchDir dir{"cli"};
  std::vector<std::int16_t> i_words, q_words;  // per sample, frame-major C order
  std::string bin;                             // the .bin bytes, I0 I1 Q0 Q1 per pair
  static constexpr std::size_t kFrames = 3;

  Fixture() {
    test::write_bytes(dir / "radar.cfg", kCfg);
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> w(-32768, 32767);
    for (std::size_t i = 0; i < kFrames * kFrame; ++i) {
      i_words.push_back(static_cast<std::int16_t>(w(rng)));
      q_words.push_back(static_cast<std::int16_t>(w(rng)));
    }
    // Chirps are blocks of kN samples (one RX channel of one chirp), in C order of the cube.
    std::vector<std::int16_t> words;
    for (std::size_t block = 0; block < kFrames * kFrame / kN; ++block)
      for (std::size_t n = 0; n < kN; n += 2) {
        const std::size_t s = block * kN + n;
        words.insert(words.end(), {i_words[s], i_words[s + 1], q_words[s], q_words[s + 1]});
      }
    bin.assign(reinterpret_cast<const char*>(words.data()), words.size() * 2);
    test::write_bytes(dir / "in.bin", bin);
  }
  std::string p(const std::string& name) const { return (dir / name).string(); }
};

TEST(ConvertCli, BinToNpyAndBackIsExact) {
  Fixture fx;
  ASSERT_EQ(run_drn({"convert", fx.p("in.bin"), fx.p("out.npy"), "--radar", fx.p("radar.cfg")}).exit_code, 0);
  const std::string npy = test::read_file(fx.dir / "out.npy");
  // .npy v1: 10-byte preamble, then the dict; the data section is complex64 pairs in C order.
  ASSERT_GT(npy.size(), 10u);
  const std::size_t header = 10 + (static_cast<unsigned char>(npy[8]) | static_cast<unsigned char>(npy[9]) << 8);
  const std::string dict = npy.substr(10, header - 10);
  EXPECT_NE(dict.find("'descr': '<c8'"), std::string::npos) << dict;
  EXPECT_NE(dict.find("'shape': (3, 4, 2, 4, 16)"), std::string::npos) << dict;
  ASSERT_EQ(npy.size(), header + Fixture::kFrames * kFrame * 8);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < Fixture::kFrames * kFrame; ++i) {
    float re, im;
    std::memcpy(&re, npy.data() + header + 8 * i, 4);
    std::memcpy(&im, npy.data() + header + 8 * i + 4, 4);
    bad += re != fx.i_words[i] || im != fx.q_words[i];
  }
  EXPECT_EQ(bad, 0u);

  ASSERT_EQ(run_drn({"convert", fx.p("out.npy"), fx.p("back.bin"), "--radar", fx.p("radar.cfg")}).exit_code, 0);
  EXPECT_EQ(test::read_file(fx.dir / "back.bin"), fx.bin);
  // The same .bin read as Q first swaps I and Q in the cube.
  ASSERT_EQ(run_drn({"convert", fx.p("in.bin"), fx.p("swapped.npy"), "--q-first", "--radar", fx.p("radar.cfg")}).exit_code,
            0);
  const std::string sw = test::read_file(fx.dir / "swapped.npy");
  float re0, im0;
  std::memcpy(&re0, sw.data() + header, 4);
  std::memcpy(&im0, sw.data() + header + 4, 4);
  EXPECT_EQ(re0, fx.q_words[0]);
  EXPECT_EQ(im0, fx.i_words[0]);
}

TEST(ConvertCli, PacketRecordingWithLossNeedsZeroFill) {
  Fixture fx;
  // Records [u32 seq][u48 bytes before][payload] of 1024 bytes; packet 2 lost.
  std::string rec;
  std::uint32_t seq = 1;
  for (std::size_t off = 0; off < fx.bin.size(); off += 1024, ++seq) {
    if (seq == 2) continue;
    for (int i = 0; i < 4; ++i) rec += static_cast<char>((seq >> (8 * i)) & 0xFF);
    for (int i = 0; i < 6; ++i) rec += static_cast<char>((static_cast<std::uint64_t>(off) >> (8 * i)) & 0xFF);
    rec += fx.bin.substr(off, 1024);
  }
  test::write_bytes(fx.dir / "rec.dat", rec);
  const Args args = {"convert", fx.p("rec.dat"), fx.p("out.npy"), "--packets", "--radar", fx.p("radar.cfg")};
  EXPECT_EQ(run_drn(args).exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(fx.dir / "out.npy"));
  ASSERT_EQ(run_drn(args + Args{"--zero-fill-lost"}).exit_code, 0);
  ASSERT_EQ(run_drn({"convert", fx.p("out.npy"), fx.p("back.bin"), "--radar", fx.p("radar.cfg")}).exit_code, 0);
  std::string want = fx.bin;
  std::fill(want.begin() + 1024, want.begin() + 2048, '\0');
  EXPECT_EQ(test::read_file(fx.dir / "back.bin"), want);
}

TEST(ConvertCli, BadInputExitsTwoAndLeavesNoOutput) {
  Fixture fx;
  const Args radar = {"--radar", fx.p("radar.cfg")};
  test::write_bytes(fx.dir / "short.bin", fx.bin.substr(0, fx.bin.size() - 6));  // not whole frames
  test::write_bytes(fx.dir / "junk.npy", std::string(300, 'j'));
  const Args cases[] = {
      Args{"convert", fx.p("short.bin"), fx.p("o.npy")} + radar,
      Args{"convert", fx.p("junk.npy"), fx.p("o.bin")} + radar,
      Args{"convert", fx.p("absent.bin"), fx.p("o.npy")} + radar,
      Args{"convert", fx.p("in.bin"), fx.p("o.txt")} + radar,                     // unknown output format
      Args{"convert", fx.p("in.bin"), fx.p("o.npy"), "--lanes", "3"} + radar,     // not 2 or 4
      Args{"convert", fx.p("in.bin"), fx.p("o.npy"), "--lanes", "4", "--real"} + radar,
      Args{"convert", fx.p("in.bin"), fx.p("o.npy"), "--lanes", "4", "--q-first"} + radar,
      Args{"convert", fx.p("in.bin"), fx.p("o.npy"), "--unsigned-words"} + radar,
      Args{"convert", fx.p("in.bin"), fx.p("o.npy"), "--radar", fx.p("absent.cfg")},
      Args{"convert", fx.p("in.bin"), fx.p("in.bin")} + radar,                    // output is the input
  };
  for (const auto& c : cases) {
    EXPECT_EQ(run_drn(c).exit_code, 2) << c;
    for (const auto& name : fx.dir.entries()) {
      EXPECT_TRUE(name == "radar.cfg" || name == "in.bin" || name == "short.bin" || name == "junk.npy")
          << "left behind: " << name << " by " << c;
    }
  }
  EXPECT_EQ(test::read_file(fx.dir / "in.bin"), fx.bin);
}

}  // namespace
}  // namespace drn
