// NumPy .npy cubes: the reader on hand-built headers for each accepted shape and dtype (format
// versions 1.0, 2.0, 3.0), the unsigned-word reinterpretation, the real OpenRadar capture, writer
// round trips, and bad input (dtype, shape, order, truncation, random and mutated bytes).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <random>

#include "drn/data/capture.hpp"
#include "drn/data/errors.hpp"
#include "drn/data/npy.hpp"
#include "test_capture_util.hpp"
#include "test_files.hpp"

namespace drn {
namespace {

using test::ScratchDir;
using test::small_config;

// An .npy file per the format spec (numpy.lib.format), built here byte by byte: magic, version,
// little-endian header length (u16 for 1.0, u32 for 2.0/3.0), the dict padded with spaces to a
// multiple of 64 bytes in total and ended by '\n', then the data.
std::string npy_file(int major, const std::string& dict, const std::string& data) {
  const std::size_t pre = major == 1 ? 10 : 12;
  std::string d = dict;
  while ((pre + d.size() + 1) % 64 != 0) d += ' ';
  d += '\n';
  std::string h = "\x93NUMPY";
  h += static_cast<char>(major);
  h += '\0';
  const std::size_t n = d.size();
  h += static_cast<char>(n & 0xFF);
  h += static_cast<char>((n >> 8) & 0xFF);
  if (major != 1) {
    h += static_cast<char>((n >> 16) & 0xFF);
    h += static_cast<char>((n >> 24) & 0xFF);
  }
  return h + d + data;
}

std::string dict_of(const std::string& descr, const std::string& shape) {
  return "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
}

// Reference component values of sample i (flat C-order index over all frames): distinct integers
// in int16 range, exactly representable in every dtype.
float ref_re(std::size_t i) { return static_cast<float>(static_cast<int>((i * 7919) % 65536) - 32768); }
float ref_im(std::size_t i) { return static_cast<float>(static_cast<int>((i * 104729 + 12345) % 65536) - 32768); }

template <class T>
void append(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

std::string data_c8(std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    append(s, ref_re(i));
    append(s, ref_im(i));
  }
  return s;
}
std::string data_c16(std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    append(s, static_cast<double>(ref_re(i)));
    append(s, static_cast<double>(ref_im(i)));
  }
  return s;
}
std::string data_i2(std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    append(s, static_cast<std::int16_t>(ref_re(i)));
    append(s, static_cast<std::int16_t>(ref_im(i)));
  }
  return s;
}

// Loops 3, slots 2, rx 4, samples 5.
constexpr std::size_t kL = 3, kM = 2, kR = 4, kN = 5, kFrame = kL * kM * kR * kN;
RadarConfig cfg() { return small_config(kL, kM, kR, kN); }

void expect_reference(CaptureReader& r, std::size_t frames) {
  ASSERT_EQ(r.frame_count(), frames);
  FrameCube cube;
  std::size_t bad = 0;
  for (std::size_t f = 0; f < frames; ++f) {
    r.read_frame(f, cube);
    ASSERT_EQ(cube.shape(), (CubeShape{kL, kM, kR, kN}));
    for (std::size_t l = 0; l < kL; ++l)
      for (std::size_t m = 0; m < kM; ++m)
        for (std::size_t x = 0; x < kR; ++x)
          for (std::size_t n = 0; n < kN; ++n) {
            const std::size_t i = f * kFrame + (((l * kM) + m) * kR + x) * kN + n;  // C order
            if (cube.at(l, m, x, n) != cf32(ref_re(i), ref_im(i)) && ++bad <= 5) {
              ADD_FAILURE() << "frame " << f << " (" << l << "," << m << "," << x << "," << n << ")";
            }
          }
  }
  EXPECT_EQ(bad, 0u);
}

struct NpyCase {
  std::string name;
  std::string descr;
  std::string shape;
  std::size_t frames;
};

class NpyAcceptedShapes : public ::testing::TestWithParam<std::tuple<NpyCase, int>> {};

TEST_P(NpyAcceptedShapes, ReadsEverySample) {
  const auto& [c, major] = GetParam();
  ScratchDir dir("npyok");
  const std::size_t n = c.frames * kFrame;
  const std::string data = c.descr == "<c8" ? data_c8(n) : c.descr == "<c16" ? data_c16(n) : data_i2(n);
  test::write_bytes(dir / "a.npy", npy_file(major, dict_of(c.descr, c.shape), data));
  auto r = open_capture(dir / "a.npy", cfg());
  expect_reference(*r, c.frames);
}

INSTANTIATE_TEST_SUITE_P(
    ShapesDtypesVersions, NpyAcceptedShapes,
    ::testing::Combine(::testing::Values(NpyCase{"canonical_c8", "<c8", "(4, 3, 2, 4, 5)", 4},
                                         NpyCase{"one_frame_c8", "<c8", "(3, 2, 4, 5)", 1},
                                         NpyCase{"virtual_c8", "<c8", "(3, 8, 5)", 1},
                                         NpyCase{"frames_virtual_c8", "<c8", "(2, 3, 8, 5)", 2},
                                         NpyCase{"canonical_c16", "<c16", "(2, 3, 2, 4, 5)", 2},
                                         NpyCase{"virtual_c16", "<c16", "(3, 8, 5)", 1},
                                         NpyCase{"canonical_i2", "<i2", "(2, 3, 2, 4, 5, 2)", 2},
                                         NpyCase{"one_frame_i2", "<i2", "(3, 2, 4, 5, 2)", 1},
                                         NpyCase{"virtual_i2", "<i2", "(3, 8, 5, 2)", 1},
                                         NpyCase{"zero_frames", "<c8", "(0, 3, 2, 4, 5)", 0}),
                       ::testing::Values(1, 2, 3)),
    [](const auto& info) {
      return std::get<0>(info.param).name + "_v" + std::to_string(std::get<1>(info.param));
    });

TEST(NpyHeaderParser, AcceptsNumpyVariantsOfTheDict) {
  // Key order, double quotes, no trailing comma, Python 2 long literals, tab whitespace.
  for (const std::string& dict : {
           std::string("{'shape': (3, 8, 5), 'fortran_order': False, 'descr': '<c8'}"),
           std::string("{\"descr\": \"<c8\", \"fortran_order\": False, \"shape\": (3L, 8L, 5L)}"),
           std::string("{'descr':'<c8','fortran_order':False,'shape':(3,8,5,),}"),
           std::string("{ 'descr' :\t'<c8' , 'fortran_order' : False , 'shape' : ( 3 , 8 , 5 ) }"),
       }) {
    const std::string file = npy_file(1, dict, "");
    const auto h = parse_npy_header({reinterpret_cast<const unsigned char*>(file.data()), file.size()}, "t");
    EXPECT_EQ(h.dtype, NpyDtype::kComplex64) << dict;
    EXPECT_EQ(h.shape, (std::vector<std::uint64_t>{3, 8, 5})) << dict;
    EXPECT_EQ(h.data_offset, file.size()) << dict;
    EXPECT_EQ(h.data_offset % 64, 0u);
  }
}

std::string error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string open_error(const std::string& file_bytes, const CaptureOptions& opt = {}) {
  ScratchDir dir("npybad");
  test::write_bytes(dir / "a.npy", file_bytes);
  return error_of([&] { open_capture(dir / "a.npy", cfg(), opt); });
}

TEST(NpyBadInput, RejectedDtypesAndOrdersSayWhy) {
  const std::string d = data_c8(kFrame);
  struct Bad {
    std::string dict, needle;
  } cases[] = {
      {dict_of(">c8", "(3, 2, 4, 5)"), "big-endian dtype '>c8'"},
      {dict_of("<f4", "(3, 2, 4, 5, 2)"), "unsupported dtype '<f4'"},
      {dict_of("<i4", "(3, 2, 4, 5, 2)"), "unsupported dtype '<i4'"},
      {dict_of("<u2", "(3, 2, 4, 5, 2)"), "unsupported dtype '<u2'"},
      {"{'descr': [('re', '<f4'), ('im', '<f4')], 'fortran_order': False, 'shape': (3, 2, 4, 5), }",
       "structured dtypes"},
      {"{'descr': '<c8', 'fortran_order': True, 'shape': (3, 2, 4, 5), }", "fortran_order True"},
      {"{'descr': '<c8', 'shape': (3, 2, 4, 5), }", "missing key 'fortran_order'"},
      {"{'descr': '<c8', 'fortran_order': False, 'shape': (3, 2, 4, 5), 'x': 1}", "unexpected key 'x'"},
      {"{'descr': '<c8', 'fortran_order': 0, 'shape': (3, 2, 4, 5), }", "True or False"},
      {"{'descr': '<c8', 'fortran_order': False, 'shape': (3, -2, 4, 5), }", "non-negative integers"},
      {"{'descr': '<c8', 'fortran_order': False, 'shape': (99999999999999999999, 5), }", "overflows"},
      {"{'descr': '<c8', 'fortran_order': False, 'shape': (4294967296, 4294967296, 2), }", "overflows"},
      {"{'descr': '<c8', 'fortran_order': False, 'shape': (3, 2, 4, 5), } junk", "after the dict"},
  };
  for (const auto& c : cases) {
    const std::string msg = open_error(npy_file(1, c.dict, d));
    EXPECT_NE(msg.find(c.needle), std::string::npos) << "want '" << c.needle << "' in: " << msg;
  }
}

TEST(NpyBadInput, WrongShapeStatesExpectedAndActual) {
  const std::string msg = open_error(npy_file(1, dict_of("<c8", "(3, 2, 4, 6)"), data_c8(3 * 2 * 4 * 6)));
  EXPECT_NE(msg.find("(3, 2, 4, 6)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected (frames, 3, 2, 4, 5)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(3, 8, 5)"), std::string::npos) << msg;
  // int16 without the I/Q axis, and with an axis of 3.
  EXPECT_NE(open_error(npy_file(1, dict_of("<i2", "(3, 2, 4, 5)"), std::string(240, '\0'))).find("I/Q axis of 2"),
            std::string::npos);
  EXPECT_FALSE(open_error(npy_file(1, dict_of("<i2", "(3, 2, 4, 5, 3)"), std::string(720, '\0'))).empty());
  EXPECT_FALSE(open_error(npy_file(1, dict_of("<c8", "()"), std::string(8, '\0'))).empty());
  EXPECT_FALSE(open_error(npy_file(1, dict_of("<c8", "(120,)"), data_c8(120))).empty());
}

TEST(NpyBadInput, TruncatedOrOversizedFilesStateSizes) {
  const std::string good = npy_file(1, dict_of("<c8", "(2, 3, 2, 4, 5)"), data_c8(2 * kFrame));
  // Data one byte short and one byte long: "implies 1920 data bytes ... the file holds 1919".
  std::string msg = open_error(good.substr(0, good.size() - 1));
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1920"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1919"), std::string::npos) << msg;
  msg = open_error(good + "x");
  EXPECT_NE(msg.find("trailing"), std::string::npos) << msg;
  // Cut inside the header dict, inside the preamble, empty file.
  msg = open_error(good.substr(0, 40));
  EXPECT_NE(msg.find("truncated inside the .npy header: the header needs 128 bytes, the file has 40"),
            std::string::npos)
      << msg;
  EXPECT_NE(open_error(good.substr(0, 9)).find("truncated"), std::string::npos);
  EXPECT_NE(open_error(std::string()).find("truncated"), std::string::npos);
  EXPECT_NE(open_error("NOTNUMPY" + good.substr(8)).find("not a NumPy .npy file"), std::string::npos);
  std::string v4 = good;
  v4[6] = 4;
  EXPECT_NE(open_error(v4).find("unsupported .npy format version 4.0"), std::string::npos);
  std::string huge = good;  // header length field claims 60000 bytes of dict
  huge[8] = static_cast<char>(0x60);
  huge[9] = static_cast<char>(0xEA);
  EXPECT_NE(open_error(huge).find("truncated"), std::string::npos);
}

TEST(NpyBadInput, RandomAndMutatedBytesOnlyEverThrowInputError) {
  // Short fuzz loop: mutations of a valid file (header and data) and plain random bytes. Whatever the
  // bytes, the reader opens and reads every frame, or throws InputError.
  ScratchDir dir("npyfuzz");
  const std::string good = npy_file(1, dict_of("<c8", "(2, 3, 2, 4, 5)"), data_c8(2 * kFrame));
  std::mt19937 rng(99);
  int ok = 0, rejected = 0;
  for (int it = 0; it < 3000; ++it) {
    std::string m;
    if (it % 4 == 0) {
      m.resize(rng() % 300);
      for (auto& c : m) c = static_cast<char>(rng());
    } else {
      m = good;
      const int edits = 1 + rng() % 3;
      for (int e = 0; e < edits; ++e) {
        const std::size_t pos = rng() % std::min<std::size_t>(m.size() + 1, it % 2 ? 128 : m.size() + 1);
        switch (rng() % 3) {
          case 0: if (pos < m.size()) m[pos] = static_cast<char>(rng()); break;
          case 1: m.resize(pos); break;
          case 2: m.insert(pos, 1 + rng() % 4, static_cast<char>(" ()',:0123456789{}"[rng() % 18])); break;
        }
      }
    }
    test::write_bytes(dir / "f.npy", m);
    CaptureOptions opt;
    opt.reinterpret_unsigned = rng() % 2;
    try {
      auto r = open_capture(dir / "f.npy", cfg(), opt);
      FrameCube cube;
      for (std::size_t f = 0; f < r->frame_count(); ++f) r->read_frame(f, cube);
      ++ok;
    } catch (const InputError&) {
      ++rejected;
    }
  }
  EXPECT_GT(ok, 0);
  EXPECT_GT(rejected, 0);
}

// ---- unsigned 16-bit words stored as floats ------------------------------------------------------

TEST(NpyUnsignedWords, ReinterpretationMapsWordsAbove32767) {
  // Words w and the int16 they encode: w <= 32767 -> w, else w - 65536.
  const double words[4] = {0.0, 32767.0, 32768.0, 65535.0};
  const float want[4] = {0.f, 32767.f, -32768.f, -1.f};
  std::string data;
  for (std::size_t i = 0; i < kFrame; ++i) {
    append(data, words[i % 4]);
    append(data, words[(i + 1) % 4]);
  }
  const std::string file = npy_file(1, dict_of("<c16", "(3, 8, 5)"), data);
  ScratchDir dir("uw");
  test::write_bytes(dir / "u.npy", file);
  CaptureOptions opt;
  opt.reinterpret_unsigned = true;
  auto r = open_capture(dir / "u.npy", cfg(), opt);
  FrameCube cube;
  r->read_frame(0, cube);
  for (std::size_t i = 0; i < kFrame; ++i) {
    ASSERT_EQ(cube.samples()[i], cf32(want[i % 4], want[(i + 1) % 4])) << i;
  }
  // Without the option the words are refused (they cannot be signed 16-bit ADC counts).
  const std::string msg = error_of([&] { open_capture(dir / "u.npy", cfg()); });
  EXPECT_NE(msg.find("unsigned 16-bit words"), std::string::npos) << msg;
}

TEST(NpyUnsignedWords, NonWordValuesAreRefusedWithTheOption) {
  CaptureOptions opt;
  opt.reinterpret_unsigned = true;
  for (double bad : {1.5, -1.0, 65536.0, std::nan("")}) {
    std::string data;
    for (std::size_t i = 0; i < kFrame; ++i) {
      append(data, static_cast<float>(i == 7 ? bad : 3.0));
      append(data, 4.0f);
    }
    ScratchDir dir("uwbad");
    test::write_bytes(dir / "u.npy", npy_file(1, dict_of("<c8", "(3, 2, 4, 5)"), data));
    auto r = open_capture(dir / "u.npy", cfg(), opt);
    FrameCube cube;
    const std::string msg = error_of([&] { r->read_frame(0, cube); });
    EXPECT_NE(msg.find("sample 7 (real)"), std::string::npos) << bad << ": " << msg;
  }
}

TEST(NpyRealCapture, OpenRadarDopplerExampleLoadsWithReinterpretation) {
  const std::filesystem::path path = test::shared_data("openradar/doppler_example_1.npy");
  DRN_SKIP_IF_ABSENT(path);
  // (128, 8, 128) complex128: 128 loops, 8 virtual channels = 2 TX slots x 4 RX, 128 samples.
  const auto config = small_config(128, 2, 4, 128);
  CaptureOptions opt;
  opt.reinterpret_unsigned = true;
  auto r = open_capture(path, config, opt);
  ASSERT_EQ(r->frame_count(), 1u);
  FrameCube cube;
  r->read_frame(0, cube);

  // Independent check: the raw doubles read plainly from the file, mapped by the formula.
  const std::string bytes = test::read_file(path);
  const std::size_t n = 128 * 8 * 128;
  ASSERT_EQ(bytes.size(), 128 + 16 * n);  // v1 header of 128 bytes, then the data
  std::size_t bad = 0, above = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double re, im;
    std::memcpy(&re, bytes.data() + 128 + 16 * i, 8);
    std::memcpy(&im, bytes.data() + 128 + 16 * i + 8, 8);
    above += (re > 32767) + (im > 32767);
    const cf32 want(static_cast<float>(re > 32767 ? re - 65536 : re), static_cast<float>(im > 32767 ? im - 65536 : im));
    const cf32 got = cube.samples()[i];
    const bool integral_in_range = got.real() == std::floor(got.real()) && got.imag() == std::floor(got.imag()) &&
                                   std::abs(got.real()) <= 32768 && std::abs(got.imag()) <= 32768;
    if ((got != want || !integral_in_range) && ++bad <= 5) ADD_FAILURE() << "sample " << i << ": " << got;
  }
  EXPECT_EQ(bad, 0u);
  EXPECT_GT(above, 0u) << "the capture holds unsigned words, some above 32767";
  // The same file without the option is refused, naming the option.
  const std::string msg = error_of([&] { open_capture(path, config); });
  EXPECT_NE(msg.find("--unsigned-words"), std::string::npos) << msg;
  // And it does not fit a configuration of other dimensions.
  EXPECT_THROW(open_capture(path, small_config(128, 3, 4, 128), opt), InputError);
}

// ---- writer ----------------------------------------------------------------------------------------

TEST(NpyWriter, CanonicalComplex64RoundTripAndHeaderPatchedAtCommit) {
  ScratchDir dir("npyw");
  const auto config = cfg();
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0.f, 1000.f);
  std::vector<FrameCube> frames(3, FrameCube(config.cube_shape()));
  for (auto& fr : frames)
    for (auto& x : fr.samples()) x = cf32(g(rng), g(rng));  // arbitrary floats: complex64 is lossless
  {
    auto w = create_capture(dir / "o.npy", config);
    for (const auto& fr : frames) w->write_frame(fr);
    EXPECT_FALSE(std::filesystem::exists(dir / "o.npy"));  // only the temporary exists before commit
    w->commit();
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"o.npy"});
  const std::string bytes = test::read_file(dir / "o.npy");
  const auto h = parse_npy_header({reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size()}, "o.npy");
  EXPECT_EQ(h.major_version, 1);
  EXPECT_EQ(h.descr, "<c8");
  EXPECT_EQ(h.shape, (std::vector<std::uint64_t>{3, kL, kM, kR, kN}));
  EXPECT_EQ(h.data_offset % 64, 0u);
  ASSERT_EQ(bytes.size(), h.data_offset + 3 * kFrame * 8);
  // The data section is the frames' float pairs in C order, compared plainly.
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(std::memcmp(bytes.data() + h.data_offset + f * kFrame * 8, frames[f].data(), kFrame * 8), 0) << f;
  }
  auto r = open_capture(dir / "o.npy", config);
  ASSERT_EQ(r->frame_count(), 3u);
  FrameCube got;
  for (std::size_t f = 0; f < 3; ++f) {
    r->read_frame(f, got);
    EXPECT_TRUE(std::equal(got.samples().begin(), got.samples().end(), frames[f].samples().begin())) << f;
  }
}

TEST(NpyWriter, WithoutCommitLeavesNothingAndWrongShapeIsRefused) {
  ScratchDir dir("npyw2");
  {
    auto w = create_capture(dir / "o.npy", cfg());
    w->write_frame(FrameCube(cfg().cube_shape()));
    EXPECT_THROW(w->write_frame(FrameCube(CubeShape{3, 2, 4, 6})), InputError);
  }
  EXPECT_TRUE(dir.entries().empty());
  EXPECT_THROW(create_capture(dir / "missing-dir" / "o.npy", cfg()), InputError);
}

}  // namespace
}  // namespace drn
