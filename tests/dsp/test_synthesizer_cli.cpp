// `drn synth`: writes the capture, the .cfg and the truth beside it, and on bad input exits with
// code 2 leaving no output behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "drn/data/capture.hpp"
#include "drn/data/radar_config.hpp"
#include "drn/dsp/scene.hpp"
#include "drn/dsp/synthesizer.hpp"
#include "run_drn.hpp"
#include "test_files.hpp"

namespace drn {
namespace {

namespace fs = std::filesystem;
using test::Args;
using test::DrnRun;
using test::run_drn;

class SynthCli : public ::testing::Test {
 protected:
  const test::ScratchDir scratch_{"synth-cli", test::ScratchDir::Medium::kTempDir};
  const fs::path dir_ = scratch_.path();

  /// Runs `drn synth ARGS`; its stderr is kept apart from stdout (DrnRun::err).
  static DrnRun synth(const Args& args) {
    test::RunOptions options;
    options.merge_stderr = false;
    return run_drn(Args{"synth"} + args, options);
  }
  /// Files in the directory (drn's captured output is not kept there).
  std::vector<std::string> outputs() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    return names;
  }
};

TEST_F(SynthCli, WritesCaptureConfigAndTruth) {
  const fs::path out = dir_ / "cap.npy";
  const DrnRun r = synth({"--radar", "configs/awr1843_drone.cfg", "--scene", "scenes/default.json", "--out", out.string(),
                          "--frames", "2", "--seed", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out));
  ASSERT_TRUE(fs::exists(dir_ / "cap.cfg"));
  ASSERT_TRUE(fs::exists(dir_ / "cap.truth.json"));
  EXPECT_EQ(outputs().size(), 3u) << "no temporary files left";

  // The written .cfg reads back to the same capture.
  const RadarConfig original = load_radar("configs/awr1843_drone.cfg");
  const RadarConfig written = load_radar(dir_ / "cap.cfg");
  EXPECT_EQ(written.cube_shape(), original.cube_shape());
  EXPECT_DOUBLE_EQ(written.wavelength_m(), original.wavelength_m());

  // Truth: every target of the scene in every frame.
  std::ifstream tin(dir_ / "cap.truth.json");
  const auto truth = nlohmann::json::parse(tin);
  const Scene scene = load_scene("scenes/default.json");
  ASSERT_EQ(truth.at("frames").size(), 2u);
  for (const auto& f : truth.at("frames")) {
    ASSERT_EQ(f.at("targets").size(), scene.targets.size());
    EXPECT_EQ(f.at("targets")[0].at("name"), scene.targets[0].name);
    EXPECT_TRUE(f.at("targets")[0].contains("snr_integrated_db"));
  }

  // The capture holds exactly what the synthesizer makes in memory for that seed.
  auto reader = open_capture(out, original);
  ASSERT_EQ(reader->frame_count(), 2u);
  ChirpTrainSynthesizer synth_mem(original);
  FrameCube from_file, in_memory;
  for (std::size_t f = 0; f < 2; ++f) {
    reader->read_frame(f, from_file);
    synth_mem.synthesize_frame(scene, f, 3, in_memory);
    ASSERT_EQ(from_file.size(), in_memory.size());
    for (std::size_t k = 0; k < in_memory.size(); ++k) ASSERT_EQ(from_file.data()[k], in_memory.data()[k]) << f << " " << k;
    const auto t = synth_mem.frame_truth(scene, f);
    EXPECT_NEAR(truth["frames"][f]["targets"][0]["range_m"].get<double>(), t[0].range_m, 1e-9);
  }
}

TEST_F(SynthCli, WritesBinInTheConfigLayout) {
  const fs::path out = dir_ / "cap.bin";
  const DrnRun r = synth({"--radar", "configs/awr1843_drone.cfg", "--scene", "scenes/default.json", "--out", out.string(),
                          "--frames", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const RadarConfig config = load_radar("configs/awr1843_drone.cfg");
  EXPECT_EQ(fs::file_size(out), config.cube_shape().size() * 2 * sizeof(std::int16_t));
  auto reader = open_capture(out, config);
  FrameCube from_file, in_memory;
  reader->read_frame(0, from_file);
  ChirpTrainSynthesizer(config).synthesize_frame(load_scene("scenes/default.json"), 0, 1, in_memory);
  for (std::size_t k = 0; k < in_memory.size(); ++k) ASSERT_EQ(from_file.data()[k], in_memory.data()[k]) << k;
}

TEST_F(SynthCli, BadInputExitsTwoWithoutOutput) {
  std::ofstream(dir_ / "bad_scene.json") << R"({"targets": [{"range_m": 10, "rcs": 1}]})";
  const std::string bad_scene = (dir_ / "bad_scene.json").string();
  const std::string cap = (dir_ / "cap.npy").string();
  struct Case {
    Args args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--radar", "configs/awr1843_drone.cfg", "--scene", bad_scene, "--out", cap}, "targets[0].rcs"},
      {{"--radar", "configs/awr1843_drone.cfg", "--scene", "scenes/missing.json", "--out", cap}, "scenes/missing.json"},
      {{"--radar", "configs/missing.cfg", "--scene", "scenes/default.json", "--out", cap}, "missing.cfg"},
      {{"--radar", "configs/awr1843_drone.cfg", "--scene", "scenes/default.json", "--out", (dir_ / "cap.txt").string()}, "cap.txt"},
      {{"--radar", "configs/awr1843_drone.cfg", "--scene", "scenes/default.json", "--out",
        (dir_ / "nodir" / "cap.npy").string()},
       "nodir"},
      {{"--radar", "configs/awr1843_drone.cfg", "--board", "nosuchboard", "--scene", "scenes/default.json", "--out", cap},
       "nosuchboard"},
      {{"--radar", "configs/awr1843_drone.cfg", "--scene", "scenes/default.json", "--out", cap, "--frames", "0"}, "frames"},
  };
  for (const auto& c : cases) {
    const DrnRun r = synth(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\nstderr: " << r.err;
    auto left = outputs();
    std::erase(left, std::string("bad_scene.json"));
    EXPECT_TRUE(left.empty()) << c.args << " left " << left.front();
  }
}

}  // namespace
}  // namespace drn
