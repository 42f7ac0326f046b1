// Scenario files: scenarios/default.json holds exactly the built-in defaults (the one place where every
// parameter is set), and bad files are refused with errors that name the key and the value.
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "drn/data/errors.hpp"
#include "drn/sim/scenario.hpp"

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

std::string error_of(const nlohmann::json& j) {
  try {
    scenario_from_json(j, "test.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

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
