// `drn process` end to end: a synthesized .npy capture in, CSV and PNGs out; bad input -> exit 2
// and no output files.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "detection_test_util.hpp"
#include "drn/data/capture.hpp"
#include "run_drn.hpp"
#include "test_files.hpp"

namespace drn {
namespace {

namespace fs = std::filesystem;

using test::Args;
using test::read_file;
using test::run_drn;

class ProcessCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_test_dir("test_process_cli");
    cfg_ = dir_ / "radar.cfg";
    std::ofstream(cfg_) << test::radar_cfg_text(64, 32, {0, 2, 1});
    test::write_point_target_capture(dir_ / "capture.npy", load_radar(cfg_),
                                     {{40, 1.5, 0.3, 0.1, 0}, {90, -2.0, -0.2, 0.0, 0}}, 3);
  }
  fs::path dir_, cfg_;
};

TEST_F(ProcessCli, WritesCsvAndReadablePngs) {
  const fs::path out = dir_ / "out";
  const auto r = run_drn({"process", (dir_ / "capture.npy").string(), "--radar", cfg_.string(), "--out", out.string(),
                          "--fft-plan", "estimate", "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::ifstream csv(out / "detections.csv");
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header.substr(0, header.find(",range_std_m")),
            "frame,range_m,velocity_mps,azimuth_deg,elevation_deg,snr_db,range_bin,doppler_bin");
  int rows = 0;
  while (std::getline(csv, row)) ++rows;
  EXPECT_GE(rows, 6);  // both targets in each of the 3 frames
  // summary: the last line
  std::string last = r.out.substr(0, r.out.find_last_not_of('\n') + 1);
  last = last.substr(last.find_last_of('\n') + 1);
  EXPECT_TRUE(std::regex_match(last, std::regex("frames=3 detections=" + std::to_string(rows) + " ms_per_frame=[0-9.]+")))
      << last;
  for (const char* png : {"range_doppler.png", "range_azimuth.png"}) {
    const cv::Mat img = cv::imread((out / png).string());
    ASSERT_FALSE(img.empty()) << png;
    EXPECT_GT(img.cols, 600);
    EXPECT_GT(img.rows, 400);
  }
}

// The workers hand frames to the CSV writer out of order; the file must not depend on their number.
TEST_F(ProcessCli, CsvDoesNotDependOnTheThreadCount) {
  const Args common = {"process", (dir_ / "capture.npy").string(), "--radar", cfg_.string(), "--fft-plan", "estimate",
                       "--out"};
  ASSERT_EQ(run_drn(common + Args{(dir_ / "t1").string(), "--threads", "1", "--no-plots"}).exit_code, 0);
  ASSERT_EQ(run_drn(common + Args{(dir_ / "t3").string(), "--threads", "3", "--no-plots"}).exit_code, 0);
  const std::string one = read_file(dir_ / "t1" / "detections.csv");
  EXPECT_GT(std::count(one.begin(), one.end(), '\n'), 6);
  EXPECT_EQ(one, read_file(dir_ / "t3" / "detections.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "t1" / "range_doppler.png"));  // --no-plots
}

// The per-user FFTW wisdom cache: the first run measures and writes it, the next one plans from it
// (and gives the same CSV, the plans being the same); a corrupt cache or one that cannot be
// written never fails the run; --no-wisdom-cache plans without it.
TEST_F(ProcessCli, WisdomCacheWrittenOnceReusedAndNeverFatal) {
  const fs::path cache = dir_ / "cache";
  auto run = [&](const std::string& xdg_cache_home, const std::string& out, const Args& extra = {}) {
    test::RunOptions options;
    options.env = {{"XDG_CACHE_HOME", xdg_cache_home}};
    return run_drn(Args{"process", (dir_ / "capture.npy").string(), "--radar", cfg_.string(), "--out",
                        (dir_ / out).string(), "--threads", "1", "--no-plots", "--timings"} +
                       extra,
                   options);
  };
  const std::string env = cache.string();
  const auto first = run(env, "w1");
  ASSERT_EQ(first.exit_code, 0) << first.out;
  EXPECT_NE(first.out.find("measured, written"), std::string::npos) << first.out;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(cache / "drn")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].filename().string().rfind("fftw-wisdom-fftw-3", 0), 0u) << files[0];
  const auto second = run(env, "w2");
  ASSERT_EQ(second.exit_code, 0) << second.out;
  EXPECT_NE(second.out.find("loaded; all plans from wisdom"), std::string::npos) << second.out;
  EXPECT_EQ(read_file(dir_ / "w1" / "detections.csv"), read_file(dir_ / "w2" / "detections.csv"));

  std::ofstream(files[0], std::ios::trunc) << "not wisdom at all (\n";
  const auto corrupt = run(env, "w3");
  ASSERT_EQ(corrupt.exit_code, 0) << corrupt.out;
  EXPECT_NE(corrupt.out.find("not loaded; measured, written"), std::string::npos) << corrupt.out;
  const std::string w1 = read_file(dir_ / "w1" / "detections.csv"), w3 = read_file(dir_ / "w3" / "detections.csv");
  EXPECT_EQ(std::count(w1.begin(), w1.end(), '\n'), std::count(w3.begin(), w3.end(), '\n'));

  const fs::path blocker = dir_ / "not_a_dir";
  std::ofstream(blocker) << "x";
  const auto unwritable = run(blocker.string(), "w4");
  ASSERT_EQ(unwritable.exit_code, 0) << unwritable.out;
  EXPECT_NE(unwritable.out.find("measured, not written"), std::string::npos) << unwritable.out;

  const auto off = run(env, "w5", {"--no-wisdom-cache"});
  ASSERT_EQ(off.exit_code, 0) << off.out;
  EXPECT_NE(off.out.find("wisdom: (none)"), std::string::npos) << off.out;
}

TEST_F(ProcessCli, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = dir_ / "out";
  fs::create_directories(out);
  // a truncated .npy: the header promises more frames than the file holds
  {
    const std::string bytes = read_file(dir_ / "capture.npy");
    std::ofstream(dir_ / "short.npy", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  const Args common = {"--radar", cfg_.string(), "--out", out.string(), "--fft-plan", "estimate"};
  for (const Args& args :
       {Args{"process", (dir_ / "missing.npy").string()} + common, Args{"process", (dir_ / "short.npy").string()} + common,
        Args{"process", (dir_ / "capture.npy").string()} + common + Args{"--pfa", "2"},
        Args{"process", (dir_ / "capture.npy").string()} + common + Args{"--cfar", "xx"},
        Args{"process", (dir_ / "capture.npy").string(), "--radar", (dir_ / "nope.cfg").string(), "--out", out.string()}}) {
    const auto r = run_drn(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.out;
    EXPECT_TRUE(fs::is_empty(out)) << args;
  }
}

}  // namespace
}  // namespace drn
