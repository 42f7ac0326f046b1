// Bad input across the drn subcommands (apps/cli_checks.hpp and the checks in each cmd_*.cpp):
// each case was found by trying it on the previous build, where it crashed with exit code 1
// ("internal error: filesystem error"), hung, destroyed an input file, left part of its outputs
// behind or silently gave a wrong answer. Every case must now exit with 2, name the option or key
// and leave the output directory as it was. Each command stops at its checks, so the suite takes
// about a second (the commands that run anything use 2 runs of a 6-slot scenario).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "run_drn.hpp"
#include "test_files.hpp"

namespace {

namespace fs = std::filesystem;

using drn::test::Args;
using drn::test::DrnRun;

class CliBadInput : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = ::drn::test::fresh_test_dir("test_cli_bad_input"); }
  // Runs drn from the repository root under a 60 s limit and a 102.4 MB limit per written file: a
  // hang (as --snr-step 1e-300 was) fails the test with code 124 instead of stalling the suite, and a
  // regression of the disk-space check dies of SIGXFSZ instead of filling the disk (the previous
  // build wrote 52 GB in 60 s for --frames 10000000). (The limit is what `ulimit -f 200000` set
  // under /bin/sh, dash, which counts 512-byte blocks.) Output: stdout and stderr interleaved.
  static DrnRun drn(const Args& args) {
    ::drn::test::RunOptions options;
    options.working_dir = DRN_SOURCE_DIR;
    options.timeout_s = 60;
    options.max_file_bytes = 200000 * 512;
    return ::drn::test::run_drn(args, options);
  }
  std::string p(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> entries(const fs::path& d) const {
    std::vector<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(d)) names.push_back(fs::relative(e.path(), d).string());
    std::sort(names.begin(), names.end());
    return names;
  }
  // A 6-slot version of the default scenario (runs in ~0.1 s).
  std::string short_scenario() const {
    std::string text = ::drn::test::read_file(std::string(DRN_SOURCE_DIR) + "/scenarios/default.json");
    const auto at = text.find("\"slots\": 200");
    EXPECT_NE(at, std::string::npos);
    text.replace(at, 12, "\"slots\": 6");
    const auto w = text.find("\"warmup_s\": 10.0");
    EXPECT_NE(w, std::string::npos);
    text.replace(w, 16, "\"warmup_s\": 1.0");
    std::ofstream(dir_ / "short.json") << text;
    return p("short.json");
  }
  fs::path dir_;
};

#define EXPECT_REFUSED(r, needle)                                                                    \
  do {                                                                                               \
    EXPECT_EQ((r).exit_code, 2) << (r).out;                                                          \
    EXPECT_NE((r).out.find(needle), std::string::npos) << "expected '" << (needle) << "' in: " << (r).out; \
  } while (0)

// A float .npy of the default radar's cube shape (frames, 128, 3, 4, 256), every value `fill`.
void write_npy(const fs::path& path, std::size_t frames, float fill) {
  std::string header = "{'descr': '<c8', 'fortran_order': False, 'shape': (" + std::to_string(frames) +
                       ", 128, 3, 4, 256), }";
  header.append(64 - (10 + header.size() + 1) % 64, ' ');
  header += '\n';
  std::ofstream f(path, std::ios::binary);
  f.write("\x93NUMPY\x01\x00", 8);
  const unsigned short n = static_cast<unsigned short>(header.size());
  f.write(reinterpret_cast<const char*>(&n), 2);
  f << header;
  std::vector<float> v(2 * 128 * 3 * 4 * 256 * frames, fill);
  f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
}

const char* const kRadar = "configs/awr1843_drone.cfg";
const char* const kScene = "scenes/default.json";

// synth: outputs that collide with inputs, with each other or with directories were written anyway
// (--truth equal to the radar file replaced it with the truth JSON, exit 0) or failed after the
// capture had been committed (exit 1); a negative seed wrapped to 2^64 - 1; a capture larger than
// the disk filled it.
TEST_F(CliBadInput, SynthRefusesCollidingOutputsBeforeWriting) {
  fs::copy_file(std::string(DRN_SOURCE_DIR) + "/" + kRadar, dir_ / "r.cfg");
  const Args synth = {"synth", "--scene", kScene, "--frames", "1"};
  fs::create_directories(dir_ / "d.npy");
  fs::create_directories(dir_ / "c.cfg");
  const std::vector<std::pair<Args, std::string>> cases = {
      {{"--radar", p("r.cfg"), "--out", p("c2.npy"), "--truth", p("r.cfg")}, "would destroy the input"},
      {{"--radar", p("r.cfg"), "--out", p("d.npy")}, "is a directory"},
      {{"--radar", p("r.cfg"), "--out", p("c.npy")}, "c.cfg' is a directory"},
      {{"--radar", p("r.cfg"), "--out", p("e.npy"), "--truth", p("e.npy")}, "expected a separate file"},
      {{"--radar", p("r.cfg"), "--out", p("f.npy"), "--seed", "-1"}, "--seed"},
  };
  for (const auto& [args, needle] : cases) {
    const DrnRun r = drn(synth + args);
    EXPECT_REFUSED(r, needle);
    EXPECT_EQ(entries(dir_), (std::vector<std::string>{"c.cfg", "d.npy", "r.cfg"})) << args;
  }
  std::ifstream radar(dir_ / "r.cfg");
  std::string first;
  std::getline(radar, first);
  EXPECT_EQ(first.rfind("% drn default radar", 0), 0u) << "the radar file was overwritten: " << first;
  // 10^7 frames of the default radar are 31 TB (8 bytes x 393216 samples each): more than any test
  // machine's free space, refused before the first frame.
  EXPECT_REFUSED(drn({"synth", "--radar", kRadar, "--scene", kScene, "--out", p("big.npy"), "--frames", "10000000"}),
                 "MB free");
  EXPECT_FALSE(fs::exists(dir_ / "big.npy.partial"));
}

// convert / process: NaN or infinite samples became zero words in a .bin (exit 0) and a frame of
// no detections in drn process (exit 0); a capture of zero frames became an empty output file.
TEST_F(CliBadInput, NonFiniteSamplesAndEmptyCapturesAreRefused) {
  write_npy(dir_ / "nan.npy", 1, std::numeric_limits<float>::quiet_NaN());
  write_npy(dir_ / "inf.npy", 1, std::numeric_limits<float>::infinity());
  write_npy(dir_ / "empty.npy", 0, 0.0f);
  const Args radar = {"--radar", kRadar};
  fs::create_directories(dir_ / "out");
  EXPECT_REFUSED(drn(Args{"convert", p("nan.npy"), p("out/n.bin")} + radar), "frame 0: sample 0 has I = nan");
  EXPECT_REFUSED(drn(Args{"convert", p("inf.npy"), p("out/i.npy")} + radar), "expected finite ADC values");
  EXPECT_REFUSED(drn(Args{"convert", p("empty.npy"), p("out/e.bin")} + radar), "holds no frames");
  for (const char* in : {"nan.npy", "inf.npy"}) {
    EXPECT_REFUSED(drn(Args{"process", p(in)} + radar + Args{"--out", p("out"), "--fft-plan", "estimate", "--threads", "1"}),
                   "frame 0: the frame's range-Doppler map has 32768 of 32768 cells NaN or infinite");
  }
  EXPECT_TRUE(fs::is_empty(dir_ / "out"));
}

// simulate: an --out that is a file failed with exit 1 after the whole run; a file name taken by a
// directory failed half way and left summary.json and runs.csv; --threads -1 and --seed -5 were
// accepted (the seed wrapped); a directory as --scenario was "internal error:
// basic_filebuf::underflow"; --tracks 0 still wrote one track CSV per network.
TEST_F(CliBadInput, SimulateChecksItsFilesAndNumbersBeforeRunning) {
  const std::string sc = short_scenario();
  std::ofstream(dir_ / "afile") << "x";
  fs::create_directories(dir_ / "o" / "scene.png");
  const Args run = {"simulate", "--scenario", sc, "--runs", "2", "--threads", "1"};
  EXPECT_REFUSED(drn(run + Args{"--out", p("afile")}), "exists and is not a directory");
  EXPECT_REFUSED(drn(run + Args{"--out", p("o")}), "scene.png' is a directory");
  EXPECT_EQ(entries(dir_ / "o"), std::vector<std::string>{"scene.png"});  // nothing else written
  EXPECT_REFUSED(drn({"simulate", "--scenario", sc, "--runs", "2", "--threads", "-1", "--out", p("t")}), "--threads -1");
  EXPECT_REFUSED(drn(run + Args{"--seed", "-5", "--out", p("t")}), "--seed");
  EXPECT_REFUSED(drn({"simulate", "--scenario", sc, "--runs", "1000000000", "--out", p("t")}), "expected 1..100000");
  EXPECT_REFUSED(drn({"simulate", "--scenario", dir_.string(), "--out", p("t")}), "is a directory; expected a file");
  EXPECT_REFUSED(drn(run + Args{"--networks", "fixed,fixed", "--out", p("t")}), "named twice");
  EXPECT_FALSE(fs::exists(dir_ / "t"));
  const DrnRun ok = drn(run + Args{"--tracks", "0", "--out", p("ok")});
  ASSERT_EQ(ok.exit_code, 0) << ok.out;
  EXPECT_EQ(entries(dir_ / "ok"), (std::vector<std::string>{"runs.csv", "scene.png", "summary.json"}));
}

// reproduce and demo: the same file checks; demo ignored --study with --capture and --scenario
// without --study modes.
TEST_F(CliBadInput, ReproduceAndDemoChecksBeforeRunning) {
  const std::string sc = short_scenario();
  std::ofstream(dir_ / "afile") << "x";
  fs::create_directories(dir_ / "r" / "table1.md");
  EXPECT_REFUSED(drn({"reproduce", "table1", "--runs", "2", "--threads", "1", "--scenario", sc, "--out", p("r")}),
                 "table1.md' is a directory");
  EXPECT_EQ(entries(dir_ / "r"), std::vector<std::string>{"table1.md"});
  EXPECT_REFUSED(drn({"reproduce", "table1", "--runs", "2", "--threads", "-4", "--scenario", sc, "--out", p("r2")}), "--threads -4");
  EXPECT_REFUSED(drn({"reproduce", "fig4", "--runs", "2", "--scenario", sc, "--out", p("afile")}), "not a directory");
  EXPECT_REFUSED(drn({"demo", "--capture", "--frames", "1", "--out", p("afile")}), "not a directory");
  EXPECT_REFUSED(drn({"demo", "--capture", "--study", "modes", "--out", p("d")}), "exclude each other");
  EXPECT_REFUSED(drn({"demo", "--capture", "--scenario", sc, "--out", p("d")}), "only by --study modes");
  EXPECT_FALSE(fs::exists(dir_ / "r2"));
  EXPECT_FALSE(fs::exists(dir_ / "d"));
}

// microdoppler: --snr-step 1e-300 and --snr-max inf looped for ever, --snr-min nan wrote an empty
// sweep (exit 0), --snr-db nan said only "scaled source: needs a source and a factor >= 0",
// --blades with a bird was ignored, and a --plot in a missing directory failed after the sweep CSV
// had been written.
TEST_F(CliBadInput, MicroDopplerSnrsSweepsAndOutputs) {
  const Args eval = {"microdoppler", "eval", "--model", "models/microdoppler_rtrees.yml.gz", "--dwells", "4"};
  EXPECT_REFUSED(drn(eval + Args{"--snr-sweep", p("a.csv"), "--snr-min", "0", "--snr-max", "1", "--snr-step", "1e-300"}), "--snr-step");
  EXPECT_REFUSED(drn(eval + Args{"--snr-sweep", p("b.csv"), "--snr-max", "inf"}), "--snr-max inf");
  EXPECT_REFUSED(drn(eval + Args{"--snr-sweep", p("c.csv"), "--snr-min", "nan"}), "--snr-min nan");
  EXPECT_REFUSED(drn(eval + Args{"--snr-db", "nan"}), "--snr-db nan: expected a finite number");
  EXPECT_REFUSED(drn(eval + Args{"--snr-sweep", p("d.csv"), "--snr-min", "0", "--snr-max", "0", "--plot", p("nodir/p.png")}),
                 "does not exist");
  EXPECT_REFUSED(drn({"microdoppler", "synth", "--class", "bird", "--blades", "3", "--out", p("b.npy")}), "--blades applies to --class drone");
  EXPECT_REFUSED(drn({"microdoppler", "synth", "--class", "drone", "--snr-db", "1000", "--out", p("s.npy")}), "--snr-db 1000");
  EXPECT_TRUE(entries(dir_).empty()) << entries(dir_).front();
}

}  // namespace
