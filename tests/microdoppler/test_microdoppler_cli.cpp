// `drn microdoppler ...` end to end: synth -> classify on another profile than the training one,
// train/eval output contract, bad input -> exit code 2 with a clear message and no output.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "run_drn.hpp"
#include "test_files.hpp"

namespace {

namespace fs = std::filesystem;

using drn::test::DrnRun;
using drn::test::run_drn;

std::string last_line(const std::string& s) {
  std::string t = s;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  const auto nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

class MicroDopplerCli : public ::testing::Test {
 protected:
  // Per test and process, so that tests run in parallel by CTest do not remove each other's files.
  const drn::test::ScratchDir scratch_{"md-cli", drn::test::ScratchDir::Medium::kTempDir};
  const fs::path dir_ = scratch_.path();
};

TEST_F(MicroDopplerCli, SynthThenClassifyOnTheSecondProfile) {
  const std::string cube = (dir_ / "drone.npy").string(), out = (dir_ / "out").string();
  DrnRun s = run_drn({"microdoppler", "synth", "--class", "drone", "--radar", "configs/microdoppler_33khz_2rx.cfg", "--seed",
                      "11", "--snr-db", "20", "--out", cube});
  ASSERT_EQ(s.exit_code, 0) << s.out;
  DrnRun c = run_drn({"microdoppler", "classify", cube, "--radar", "configs/microdoppler_33khz_2rx.cfg", "--model",
                      "models/microdoppler_rtrees.yml.gz", "--out", out});
  ASSERT_EQ(c.exit_code, 0) << c.out;
  EXPECT_EQ(last_line(c.out).rfind("class=drone probability=", 0), 0u) << c.out;
  EXPECT_TRUE(fs::exists(fs::path(out) / "spectrogram.png"));
  EXPECT_GT(fs::file_size(fs::path(out) / "spectrogram.png"), 10000u);
}

TEST_F(MicroDopplerCli, TrainAndEvalPrintTheirContract) {
  const std::string model = (dir_ / "m.yml").string();
  DrnRun t = run_drn({"microdoppler", "train", "--dwells", "12", "--seed", "3", "--out", model});
  ASSERT_EQ(t.exit_code, 0) << t.out;
  DrnRun e = run_drn({"microdoppler", "eval", "--model", model, "--dwells", "8", "--seed", "9", "--snr-db", "20"});
  ASSERT_EQ(e.exit_code, 0) << e.out;
  EXPECT_NE(e.out.find("true \\ predicted"), std::string::npos) << e.out;
  const std::string last = last_line(e.out);
  ASSERT_EQ(last.rfind("accuracy=", 0), 0u) << e.out;
  const double a = std::stod(last.substr(9));
  EXPECT_GE(a, 0.0);
  EXPECT_LE(a, 1.0);
}

TEST_F(MicroDopplerCli, BadInputExitsWithTwoAndLeavesNoOutput) {
  const std::string cube = (dir_ / "d.npy").string(), out = (dir_ / "never").string();
  ASSERT_EQ(run_drn({"microdoppler", "synth", "--class", "bird", "--seed", "2", "--out", cube}).exit_code, 0);
  // a profile whose PRF cannot show micro-motion
  DrnRun c = run_drn({"microdoppler", "classify", cube, "--radar", "configs/awr1843_drone.cfg", "--model",
                      "models/microdoppler_rtrees.yml.gz", "--out", out});
  EXPECT_EQ(c.exit_code, 2) << c.out;
  EXPECT_NE(c.out.find("micro-Doppler needs at least +-10 m/s"), std::string::npos) << c.out;
  EXPECT_FALSE(fs::exists(out));
  // a model file of another version
  const std::string v1 = (dir_ / "v1.yml").string();
  ASSERT_EQ(run_drn({"microdoppler", "train", "--dwells", "8", "--seed", "4", "--out", v1}).exit_code, 0);
  std::string text = drn::test::read_file(v1);
  text.replace(text.find("format_version: 1"), 17, "format_version: 7");
  std::ofstream(dir_ / "v7.yml") << text;
  DrnRun e = run_drn({"microdoppler", "eval", "--model", (dir_ / "v7.yml").string(), "--dwells", "4"});
  EXPECT_EQ(e.exit_code, 2) << e.out;
  EXPECT_NE(e.out.find("format_version 7, but this drn reads version 1"), std::string::npos) << e.out;
  // capture of another shape than the profile
  DrnRun w = run_drn({"microdoppler", "classify", cube, "--radar", "configs/microdoppler_33khz_2rx.cfg", "--model",
                      "models/microdoppler_rtrees.yml.gz", "--out", out});
  EXPECT_EQ(w.exit_code, 2) << w.out;
  EXPECT_FALSE(fs::exists(out));
  // unknown class
  EXPECT_EQ(run_drn({"microdoppler", "synth", "--class", "plane", "--out", cube}).exit_code, 2);
}

}  // namespace
