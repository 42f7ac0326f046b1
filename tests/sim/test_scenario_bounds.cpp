// Scenario errors found only at run time (a UAV start set that cannot be placed, a signal radar file
// that does not parse) name the scenario file, the key, the value and what was expected; both
// messages used to leave the file out.
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "drn/data/errors.hpp"
#include "drn/sim/monte_carlo.hpp"
#include "drn/sim/scenario.hpp"

namespace drn::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Edit = std::function<void(json&)>;

class ScenarioRunTimeErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(DRN_BINARY_DIR) / "test_scenario_bounds" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  // A 6-slot scenario file with `edit` applied.
  std::string scenario_file(const Edit& edit) const {
    json j = to_json(Scenario{});
    j["time"]["slots"] = 6;
    j["time"]["warmup_s"] = 1.0;
    edit(j);
    const std::string path = (dir_ / "scenario.json").string();
    std::ofstream(path) << j.dump(2);
    return path;
  }
  static std::string run_error(const Scenario& s) {
    MonteCarloOptions mc;
    mc.runs = 1;
    mc.threads = 1;
    try {
      run_monte_carlo(s, {{NetworkKind::kDynamic, s.sensing}}, mc);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

// 64 UAVs 9 m apart cannot fit in a ball of radius 5 m (passes the load-time checks: 9 <= 2 * 5; the
// placement draws fail): the run-time error used to begin "scenario: cannot place UAV 1".
TEST_F(ScenarioRunTimeErrors, UavPlacementNamesTheFileKeyValueAndWhatWasExpected) {
  const std::string path = scenario_file([](json& j) {
    j["uavs"]["count"] = 64;
    j["uavs"]["start_radius_m"] = 5.0;
    j["uavs"]["min_separation_m"] = 9.0;
  });
  const Scenario s = load_scenario(path);
  const std::string e = run_error(s);
  ASSERT_FALSE(e.empty()) << "64 UAVs were placed 9 m apart in a 5 m ball";
  for (const std::string& part : {path, std::string("key 'uavs.start_radius_m' has value 5"), std::string("uavs.count 64"),
                                 std::string("uavs.min_separation_m 9"), std::string("expected a start sphere with room")})
    EXPECT_NE(e.find(part), std::string::npos) << part << " not in: " << e;
}

// A signal.radar file that exists (what load checks) but does not parse: read when the signal radars
// are built, where the error named only the radar file.
TEST_F(ScenarioRunTimeErrors, SignalRadarFileErrorNamesTheScenarioAndKey) {
  const std::string radar = (dir_ / "broken.cfg").string();
  std::ofstream(radar) << "profileCfg 0 77\n";
  const std::string path = scenario_file([&](json& j) {
    j["mode"] = "signal";
    j["signal"]["radar"] = radar;
  });
  const Scenario s = load_scenario(path);
  const std::string e = run_error(s);
  ASSERT_FALSE(e.empty()) << "a broken radar file was used";
  for (const std::string& part : {path, "key 'signal.radar' has value \"" + radar + "\"",
                                 std::string("expected a radar configuration"), std::string("profileCfg")})
    EXPECT_NE(e.find(part), std::string::npos) << part << " not in: " << e;
}

}  // namespace
}  // namespace drn::sim
