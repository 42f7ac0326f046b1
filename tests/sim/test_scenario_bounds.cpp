// Scenario keys that had no bound (time.slot_s, the target's area, planner.refine_max_evaluations) and
// the errors found only at run time (a UAV start set that cannot be placed, a signal radar file that
// does not parse): every one names the scenario file, the key, the value and what was expected.
// Each row of the first table was accepted before the bounds (sim/src/scenario.cpp says why each
// bound is where it is); the two run-time messages did not name the file.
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
#include "scenario_rows.hpp"

namespace drn::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Edit = std::function<void(json&)>;

std::string load_error(const json& j) { return test::scenario_load_error(j, "bounds.json"); }

// A target that does not move: large slots are then not refused by its turning circle first.
void hover(json& j, double slot_s) {
  j["target"]["speed_mps"] = 0.0;
  j["time"]["slot_s"] = slot_s;
  j["tracker"]["lost_after_s"] = slot_s;  // must be >= slot_s
}

TEST(ScenarioBounds, UnboundedKeysAreRefusedWithTheReason) {
  using Row = test::RefusedRow;
  const std::vector<Row> rows = {
      // 0.9 s per slot of target steering alone (1.3e7 look-ahead steps per candidate turn).
      {"time.slot_s 1 us", [](json& j) { j["time"]["slot_s"] = 1e-6; }, {"time.slot_s", "1e-06", "[0.001, 60]"}},
      {"time.slot_s 0.5 ms", [](json& j) { j["time"]["slot_s"] = 5e-4; }, {"time.slot_s", "0.0005", "1 ms"}},
      // Every RMSE NaN with exit code 0.
      {"time.slot_s 1e300 (hovering target)", [](json& j) { hover(j, 1e300); }, {"time.slot_s", "1e+300", "a minute"}},
      // The dynamic network tracks nothing any more at 60 s.
      {"time.slot_s 61 (hovering target)", [](json& j) { hover(j, 61.0); }, {"time.slot_s", "61", "[0.001, 60]"}},
      // The scene plot's 50 m grid never ends.
      {"target area +-1e300 m",
       [](json& j) {
         j["target"]["bounds_min_m"] = {-1e300, -1e300};
         j["target"]["bounds_max_m"] = {1e300, 1e300};
       },
       {"target.bounds_min_m", "-1e+300", "[-1e5, 1e5]", "noise.max_range_m"}},
      {"target.bounds_max_m east 100001 m", [](json& j) { j["target"]["bounds_max_m"][0] = 100001.0; },
       {"target.bounds_max_m", "100001", "[-1e5, 1e5]"}},
      {"target.bounds_min_m north -2e5 m", [](json& j) { j["target"]["bounds_min_m"][1] = -2e5; },
       {"target.bounds_min_m", "-200000"}},
      {"planner.refine_max_evaluations 10001", [](json& j) { j["planner"]["refine_max_evaluations"] = 10001; },
       {"planner.refine_max_evaluations", "10001", "0..10000"}},
      {"planner.refine_max_evaluations 2^31-1", [](json& j) { j["planner"]["refine_max_evaluations"] = 2147483647; },
       {"planner.refine_max_evaluations", "2147483647", "candidate direction"}},
  };
  test::expect_rows_refused(rows, "bounds.json");
}

TEST(ScenarioBounds, TheLimitsThemselvesAreAccepted) {
  const std::vector<std::pair<const char*, Edit>> edges = {
      {"time.slot_s 1 ms",
       [](json& j) {
         j["time"]["slot_s"] = 1e-3;
         j["time"]["warmup_s"] = 0.1;  // < slot_s * slots = 0.2 s
       }},
      {"time.slot_s 60 s (hovering target)", [](json& j) { hover(j, 60.0); }},
      {"target area +-1e5 m",
       [](json& j) {
         j["target"]["bounds_min_m"] = {-1e5, -1e5};
         j["target"]["bounds_max_m"] = {1e5, 1e5};
       }},
      {"planner.refine_max_evaluations 10000", [](json& j) { j["planner"]["refine_max_evaluations"] = 10000; }},
      {"planner.refine_max_evaluations 0", [](json& j) { j["planner"]["refine_max_evaluations"] = 0; }},
  };
  for (const auto& [what, edit] : edges) {
    json j = to_json(Scenario{});
    edit(j);
    EXPECT_EQ(load_error(j), "") << what;
  }
  // And the repository's scenario files still load (all use slot_s 1 s and the +-70 m district).
  for (const char* name : {"default", "faults", "faults_dense_city", "signal_matched"})
    EXPECT_NO_THROW(load_scenario(std::string(DRN_SOURCE_DIR) + "/scenarios/" + name + ".json")) << name;
}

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
