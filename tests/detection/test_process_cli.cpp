// `drn process` end to end: a synthesized .npy capture in, CSV and PNGs out; bad input -> exit 2
// and no output files.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "detection_test_util.hpp"
#include "drn/data/capture.hpp"

namespace drn {
namespace {

namespace fs = std::filesystem;

struct CliResult {
  int exit_code;
  std::string out;
};

CliResult run_drn(const std::string& args, const fs::path& dir) {
  const fs::path log = dir / "stdout.txt";
  const std::string cmd = std::string(DRN_BINARY_DIR) + "/apps/drn " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream f(log);
  std::stringstream ss;
  ss << f.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

class ProcessCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(DRN_BINARY_DIR) / "test_process_cli" / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    cfg_ = dir_ / "radar.cfg";
    std::ofstream(cfg_) << test::radar_cfg_text(64, 32, {0, 2, 1});
    const RadarConfig radar = load_radar(cfg_);
    ChirpTrainSynthesizer synth(radar);
    std::vector<test::PointTarget> targets = {{40, 1.5, 0.3, 0.1, 0}, {90, -2.0, -0.2, 0.0, 0}};
    for (auto& t : targets) t.rcs_m2 = test::rcs_for_snr(synth, t.range_m, 0.0);
    const Scene scene = test::point_scene(radar, targets);
    auto writer = create_capture(dir_ / "capture.npy", radar);
    FrameCube frame;
    for (std::size_t i = 0; i < 3; ++i) {
      synth.synthesize_frame(scene, i, 3, frame);
      writer->write_frame(frame);
    }
    writer->commit();
  }
  fs::path dir_, cfg_;
};

TEST_F(ProcessCli, WritesCsvAndReadablePngs) {
  const fs::path out = dir_ / "out";
  const auto r = run_drn("process " + (dir_ / "capture.npy").string() + " --radar " + cfg_.string() + " --out " +
                             out.string() + " --fft-plan estimate --threads 2",
                         dir_);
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

TEST_F(ProcessCli, BadInputExitsTwoAndWritesNothing) {
  const fs::path out = dir_ / "out";
  fs::create_directories(out);
  // a truncated .npy: the header promises more frames than the file holds
  {
    std::ifstream in(dir_ / "capture.npy", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir_ / "short.npy", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  const std::string common = " --radar " + cfg_.string() + " --out " + out.string() + " --fft-plan estimate";
  for (const std::string& args :
       {"process " + (dir_ / "missing.npy").string() + common, "process " + (dir_ / "short.npy").string() + common,
        "process " + (dir_ / "capture.npy").string() + common + " --pfa 2",
        "process " + (dir_ / "capture.npy").string() + common + " --cfar xx",
        "process " + (dir_ / "capture.npy").string() + " --radar " + (dir_ / "nope.cfg").string() + " --out " + out.string()}) {
    const auto r = run_drn(args, dir_);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.out;
    EXPECT_TRUE(fs::is_empty(out)) << args;
  }
}

}  // namespace
}  // namespace drn
