// Scenario files: scenarios/default.json holds exactly the built-in defaults (the one place where every
// parameter is set), and bad files are refused with errors that name the key and the value.
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "drn/data/errors.hpp"
#include "drn/sim/scenario.hpp"
#include "scenario_rows.hpp"

namespace drn::sim {
namespace {

const std::string kDefault = std::string(DRN_SOURCE_DIR) + "/scenarios/default.json";

TEST(Scenario, DefaultFileEqualsBuiltInDefaults) {
  const Scenario from_file = load_scenario(kDefault);
  EXPECT_EQ(to_json(from_file), to_json(Scenario{}));
  // And the file spells every key out (nothing left implicit).
  std::ifstream in(kDefault);
  const nlohmann::json raw = nlohmann::json::parse(in);
  EXPECT_EQ(raw, to_json(Scenario{}));
}

TEST(Scenario, ArticleParametersAreTheDefaults) {
  const Scenario s;
  EXPECT_EQ(s.uavs.count, 6);
  EXPECT_EQ(s.fixed_radars.size(), 6u);
  EXPECT_DOUBLE_EQ(s.uavs.start_radius_m, 30.0);
  EXPECT_DOUBLE_EQ(s.uavs.start_centre_m.z(), 50.0);
  EXPECT_DOUBLE_EQ(s.target.speed_mps, 1.5);
  EXPECT_DOUBLE_EQ(s.target.rcs_m2, 0.1);
  EXPECT_DOUBLE_EQ(s.noise.range_sigma_ref_m, 0.001);
  EXPECT_DOUBLE_EQ(s.noise.bearing_sigma_deg, 10.0);
  EXPECT_DOUBLE_EQ(s.network.radio_range_m, 100.0);
  EXPECT_EQ(s.network.hop_limit, 1);
  EXPECT_DOUBLE_EQ(s.uavs.safety_distance_m, 50.0);
  EXPECT_EQ(s.single_radar.sensing, Sensing::kFull);
}

std::string error_of(const nlohmann::json& j) { return test::scenario_load_error(j, "test.json"); }

TEST(Scenario, BadInputNamesKeyAndValue) {
  nlohmann::json j = to_json(Scenario{});
  j["uavs"]["cuont"] = 3;
  EXPECT_NE(error_of(j).find("uavs.cuont"), std::string::npos) << error_of(j);

  j = to_json(Scenario{});
  j["target"]["rcs_m2"] = -1.0;
  const std::string e = error_of(j);
  EXPECT_NE(e.find("target.rcs_m2"), std::string::npos) << e;
  EXPECT_NE(e.find("-1"), std::string::npos) << e;

  j = to_json(Scenario{});
  j["sensing"] = "sonar";
  EXPECT_NE(error_of(j).find("sonar"), std::string::npos);

  j = to_json(Scenario{});
  j["buildings"][0]["min_m"] = {1, 2};
  EXPECT_NE(error_of(j).find("buildings[0].min_m"), std::string::npos) << error_of(j);

  j = to_json(Scenario{});
  j["network"]["packet_loss_probability"] = 1.5;
  EXPECT_NE(error_of(j).find("network.packet_loss_probability"), std::string::npos);

  // A target start without room for its turning circle (the default city's street crossing at 1.5 m/s
  // and 1 deg/s: radius 86 m) is refused at load time, naming the key and the radius.
  j = to_json(Scenario{});
  j["target"]["max_turn_rate_deg_per_s"] = 1.0;
  const std::string no_room = error_of(j);
  EXPECT_NE(no_room.find("target.start_m"), std::string::npos) << no_room;
  EXPECT_NE(no_room.find("turning circle"), std::string::npos) << no_room;

  // The target's sample-velocity convention: "tangent" (default) or "next_step"; anything else is
  // refused, naming the key and the value.
  j = to_json(Scenario{});
  j["target"]["sample_velocity"] = "forward";
  const std::string sv = error_of(j);
  EXPECT_NE(sv.find("target.sample_velocity"), std::string::npos) << sv;
  EXPECT_NE(sv.find("forward"), std::string::npos) << sv;
  j["target"]["sample_velocity"] = "next_step";
  EXPECT_EQ(scenario_from_json(j, "test").target.sample_velocity, TargetSettings::SampleVelocity::kNextStep);
  EXPECT_EQ(Scenario{}.target.sample_velocity, TargetSettings::SampleVelocity::kTangent);

  // The Doppler error law and the planner's information block.
  j = to_json(Scenario{});
  j["noise"]["radial_velocity_reference_range_m"] = -5.0;
  EXPECT_NE(error_of(j).find("noise.radial_velocity_reference_range_m"), std::string::npos) << error_of(j);
  EXPECT_NE(error_of(j).find(">= 0"), std::string::npos) << error_of(j);
  j = to_json(Scenario{});
  j["noise"]["radial_velocity_reference_rcs_m2"] = 0.0;
  EXPECT_NE(error_of(j).find("noise.radial_velocity_reference_rcs_m2"), std::string::npos) << error_of(j);
  j = to_json(Scenario{});
  j["planner"]["information"] = "velocity";
  const std::string info = error_of(j);
  EXPECT_NE(info.find("planner.information"), std::string::npos) << info;
  EXPECT_NE(info.find("velocity"), std::string::npos) << info;
  // ... and their valid values are read (an unknown key would be refused, naming it, as above).
  j = to_json(Scenario{});
  j["noise"]["radial_velocity_reference_range_m"] = 0.0;
  j["noise"]["radial_velocity_reference_rcs_m2"] = 2.5;
  j["planner"]["information"] = "position";
  const Scenario read = scenario_from_json(j, "test");
  EXPECT_EQ(read.noise.radial_velocity_reference_range_m, 0.0);
  EXPECT_EQ(read.noise.radial_velocity_reference_rcs_m2, 2.5);
  EXPECT_EQ(read.planner.information, "position");

  // The fixed-turn-rate IMM: "imm_ct" and its turn rate are read; bad values name the key.
  j = to_json(Scenario{});
  j["tracker"]["model"] = "imm_ct";
  j["tracker"]["turn_rate_deg_per_s"] = 6.0;
  j["tracker"]["imm_turn_noise_m2_per_s3"] = 0.02;
  const Scenario ct = scenario_from_json(j, "test");
  EXPECT_EQ(ct.tracker.model, "imm_ct");
  EXPECT_EQ(ct.tracker.turn_rate_deg_per_s, 6.0);
  EXPECT_EQ(ct.tracker.imm_turn_noise_m2_per_s3, 0.02);
  for (const double bad : {0.0, -8.0, 200.0}) {
    j["tracker"]["turn_rate_deg_per_s"] = bad;
    EXPECT_NE(error_of(j).find("tracker.turn_rate_deg_per_s"), std::string::npos) << error_of(j);
  }
  j["tracker"]["turn_rate_deg_per_s"] = 8.0;
  j["tracker"]["imm_turn_noise_m2_per_s3"] = -1.0;
  EXPECT_NE(error_of(j).find("tracker.imm_turn_noise_m2_per_s3"), std::string::npos) << error_of(j);
  j = to_json(Scenario{});
  j["tracker"]["model"] = "ct";
  EXPECT_NE(error_of(j).find("imm_ct"), std::string::npos) << error_of(j);

  EXPECT_THROW(load_scenario("does/not/exist.json"), InputError);
}

// Each bad value is refused at load, and the message names the file, the key and the value (and says
// what was expected). Every row was accepted (or crashed, hung, or failed only at run time without the
// file) before the checks of validate() / ObjectReader it exercises.
TEST(Scenario, BadInputTableNamesFileKeyAndValue) {
  using nlohmann::json;
  using Edit = std::function<void(json&)>;
  const auto set = [](const char* pointer, json value) -> Edit {
    return [=](json& j) { j[json::json_pointer(pointer)] = value; };
  };
  using Row = test::RefusedRow;
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Row> rows = {
      // (1) integers that int cannot hold (they used to wrap: 2^32 + 6 read as 6).
      {"uavs.count 2^32+6", set("/uavs/count", 4294967302LL), {"uavs.count", "4294967302", "2147483647"}},
      {"time.slots 2^32+6", set("/time/slots", 4294967302LL), {"time.slots", "4294967302"}},
      {"time.slots 2^64-1", set("/time/slots", std::uint64_t(18446744073709551615ULL)), {"time.slots", "18446744073709551615"}},
      {"time.slots -2^32+6", set("/time/slots", -4294967290LL), {"time.slots", "-4294967290"}},
      // (2) bounds on what allocates or loops.
      {"time.slots 2^31-1", set("/time/slots", 2147483647), {"time.slots", "2147483647", "100000"}},
      {"network.hop_limit 1e6", set("/network/hop_limit", 1000000), {"network.hop_limit", "1000000", "number of nodes"}},
      {"network.slots_per_hop 1e6", set("/network/slots_per_hop", 1000000), {"network.slots_per_hop", "1000000", "time.slots"}},
      {"planner.sphere_directions 1e8", set("/planner/sphere_directions", 100000000), {"planner.sphere_directions", "100000000", "10000"}},
      {"planner.ring_directions 1e8", set("/planner/ring_directions", 100000000), {"planner.ring_directions", "100000000"}},
      {"planner both 0",
       [](json& j) {
         j["planner"]["sphere_directions"] = 0;
         j["planner"]["ring_directions"] = 0;
       },
       {"planner.sphere_directions", "ring_directions >= 1"}},
      {"target.look_ahead_m 1e9", set("/target/look_ahead_m", 1e9), {"target.look_ahead_m", "1e+09", "diagonal"}},
      // (already refused before; kept so the table holds every count bound)
      {"uavs.count 65", set("/uavs/count", 65), {"uavs.count", "65", "1..64"}},
      // (3) buildings, radars inside them, failures.
      {"building without max_m", [](json& j) { j["buildings"][0].erase("max_m"); }, {"buildings[0].max_m", "both min_m and max_m"}},
      {"building without min_m", [](json& j) { j["buildings"][1].erase("min_m"); }, {"buildings[1].min_m", "both min_m and max_m"}},
      {"building of zero height", [](json& j) { j["buildings"][0]["max_m"][2] = j["buildings"][0]["min_m"][2]; },
       {"buildings[0].min_m", "< max_m"}},
      {"fixed radar inside a building", set("/fixed_radars/2/position_m", json::array({-60.0, -60.0, 5.0})),
       {"fixed_radars[2].position_m", "-60", "buildings[0]"}},
      {"single radar inside a building", set("/single_radar/position_m", json::array({60.0, 60.0, 5.0})),
       {"single_radar.position_m", "buildings[7]"}},
      {"failure of node 1000", set("/network/failures", json::array({{{"node", 1000}, {"time_s", 10.0}}})),
       {"network.failures[0].node", "1000", "0..5"}},
      {"failure at -5 s", set("/network/failures", json::array({{{"node", 0}, {"time_s", -5.0}}})),
       {"network.failures[0].time_s", "-5"}},
      {"failure after the run", set("/network/failures", json::array({{{"node", 0}, {"time_s", 1e6}}})),
       {"network.failures[0].time_s", "1e+06"}},
      // (5) UAV start sets that cannot be placed: refused at load with the file (the run-time placement
      // error of simulation.cpp does not know it).
      {"uavs.start_radius_m 1e9", set("/uavs/start_radius_m", 1e9), {"uavs.start_radius_m", "1e+09", "1e-3"}},
      {"start sphere above the band", set("/uavs/start_centre_m", json::array({15.0, -30.0, 200.0})),
       {"uavs.start_radius_m", "200", "35 .. 60"}},
      {"uavs.min_separation_m 1e6", set("/uavs/min_separation_m", 1e6), {"uavs.min_separation_m", "1e+06", "60 m"}},
      {"uavs.building_clearance_m 1e6", set("/uavs/building_clearance_m", 1e6), {"uavs.building_clearance_m", "1e+06", "buildings[0]"}},
      // A bad signal-radar path is refused in measurement mode too (it used to pass until mode: signal).
      {"signal.radar missing", set("/signal/radar", "/nonexistent.cfg"), {"signal.radar", "/nonexistent.cfg", "does not exist"}},
      {"signal.radar a directory", set("/signal/radar", DRN_SOURCE_DIR), {"signal.radar", "is a directory"}},
      // (4) finite pairs and physical ranges.
      {"altitude band with inf", set("/tracker/altitude_band_m", json::array({0.0, inf})),
       {"tracker.altitude_band_m", "2 finite numbers"}},
      {"bounds with inf", set("/target/bounds_min_m", json::array({-inf, -70.0})), {"target.bounds_min_m", "finite"}},
      {"altitude band 1e308", set("/tracker/altitude_band_m", json::array({1e308, 1.7e308})),
       {"tracker.altitude_band_m", "1.7e+308", "10000"}},
      {"uavs.min_altitude_m -100", set("/uavs/min_altitude_m", -100.0), {"uavs.min_altitude_m", "-100", "ground"}},
      {"target.rcs_m2 1e300", set("/target/rcs_m2", 1e300), {"target.rcs_m2", "1e+300", "1e4"}},
      {"noise.range_sigma_ref_m 1e300", set("/noise/range_sigma_ref_m", 1e300), {"noise.range_sigma_ref_m", "1e+300"}},
      {"noise.radial_velocity_sigma_mps 1e300", set("/noise/radial_velocity_sigma_mps", 1e300),
       {"noise.radial_velocity_sigma_mps", "1e+300", "343"}},
      {"tracker.motion_noise 1e300", set("/tracker/motion_noise_m2_per_s3", 1e300), {"tracker.motion_noise_m2_per_s3", "1e+300"}},
      {"uavs.max_speed_mps 1e300", set("/uavs/max_speed_mps", 1e300), {"uavs.max_speed_mps", "1e+300", "343"}},
      {"network.radio_range_m 1e-9", set("/network/radio_range_m", 1e-9), {"network.radio_range_m", "1e-09", ">= 1"}},
      {"noise.max_range_m 1e-9", set("/noise/max_range_m", 1e-9), {"noise.max_range_m", "1e-09", "[1, 1e5]"}},
      {"tracker.lost_after_s 1e-300", set("/tracker/lost_after_s", 1e-300), {"tracker.lost_after_s", "1e-300", "slot_s"}},
  };
  test::expect_rows_refused(rows, "test.json");
  // The limits themselves are accepted (the bounds are inclusive where stated).
  json j = to_json(Scenario{});
  j["time"]["slots"] = 100000;
  j["network"]["hop_limit"] = 6;
  j["network"]["slots_per_hop"] = 100000;
  j["planner"]["sphere_directions"] = 10000;
  j["planner"]["ring_directions"] = 0;
  j["uavs"]["min_altitude_m"] = 0.0;
  j["single_radar"]["position_m"] = {-60.0, -60.0, 16.0};  // on the roof of buildings[0]: sees out
  j["signal"]["radar"] = kDefault;  // a regular file: existence is what load checks (signal mode parses it)
  EXPECT_NO_THROW(scenario_from_json(j, "test.json")) << error_of(j);
}

// A directory given as the scenario is refused by name (it used to throw std::ios_base::failure).
TEST(Scenario, DirectoryIsRefusedByName) {
  const std::string dir = std::string(DRN_SOURCE_DIR) + "/scenarios";
  try {
    load_scenario(dir);
    FAIL() << "a directory was loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(dir), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

// Every scenario file of the repository loads (the dense city's 20 m streets need its own turn rate).
TEST(Scenario, RepositoryScenariosLoad) {
  for (const char* name : {"default", "faults", "faults_dense_city", "signal_matched"})
    EXPECT_NO_THROW(load_scenario(std::string(DRN_SOURCE_DIR) + "/scenarios/" + name + ".json")) << name;
}

TEST(Scenario, MissingKeysKeepDefaults) {
  const Scenario s = scenario_from_json(nlohmann::json{{"sensing", "bearing"}, {"uavs", {{"count", 3}}}}, "x");
  EXPECT_EQ(s.sensing, Sensing::kBearing);
  EXPECT_EQ(s.uavs.count, 3);
  EXPECT_DOUBLE_EQ(s.uavs.start_radius_m, 30.0);
  EXPECT_EQ(s.buildings.size(), default_city().size());
}

}  // namespace
}  // namespace drn::sim
