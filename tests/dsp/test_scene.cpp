// Scene JSON: what a valid file means, and that every bad input names the key, the value and
// what was expected.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Geometry>

#include "drn/data/errors.hpp"
#include "drn/dsp/scene.hpp"

namespace drn {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// The InputError message of parsing `text`, or "" if it parsed.
std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "scene.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, ParsesPointAndExtendedTargets) {
  const Scene s = parse_scene(R"({
    "description": "two",
    "options": {"noise": false, "phase_noise": true},
    "hardware": {"noise_figure_db": 11.5, "adc_bits": 12},
    "targets": [
      {"name": "a", "range_m": 40, "azimuth_deg": 30, "elevation_deg": -10, "radial_velocity_mps": 2, "rcs_m2": 0.1},
      {"position_m": [1, 2, 30], "velocity_mps": [0, 0, -1], "acceleration_mps2": [0, 0.5, 0], "swerling": 1,
       "scatterers": [{"offset_m": [0, 0.1, 0], "rcs_m2": 0.2, "phase_deg": 90}, {"rcs_m2": 0.3}]}
    ]})", "x.json");
  EXPECT_EQ(s.description, "two");
  EXPECT_FALSE(s.options.noise);
  EXPECT_TRUE(s.options.quantization);
  EXPECT_TRUE(s.options.phase_noise);
  EXPECT_TRUE(s.options.range_migration);
  EXPECT_EQ(*s.hardware.noise_figure_db, 11.5);
  EXPECT_EQ(s.hardware.apply(RadarHardware{}).adc_bits, 12);
  EXPECT_EQ(s.hardware.apply(RadarHardware{}).tx_power_dbm, RadarHardware{}.tx_power_dbm);
  ASSERT_EQ(s.targets.size(), 2u);
  EXPECT_EQ(s.targets[0].name, "a");
  EXPECT_EQ(s.targets[1].name, "target1");
  EXPECT_EQ(s.targets[1].swerling, SwerlingCase::k1);

  // Polar form: u = (sin az cos el, sin el, cos az cos el), velocity along u.
  const auto& a = *s.targets[0].source;
  const Eigen::Vector3d u(std::sin(30 * kDeg) * std::cos(-10 * kDeg), std::sin(-10 * kDeg), std::cos(30 * kDeg) * std::cos(-10 * kDeg));
  EXPECT_LT((a.reference_position_at(0.0) - 40.0 * u).norm(), 1e-12);
  EXPECT_LT((a.reference_velocity_at(1.0) - 2.0 * u).norm(), 1e-12);

  // Constant acceleration: p(t) = p0 + v t + a t^2 / 2; scatterers ride on it.
  const auto& b = *s.targets[1].source;
  ASSERT_EQ(b.scatterer_count(), 2u);
  std::vector<ScattererState> st(2);
  b.scatterers_at(2.0, st);
  EXPECT_LT((st[0].position_m - Eigen::Vector3d(1, 2 + 1.0 + 0.1, 30 - 2)).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(st[0].rcs_m2, 0.2);
  EXPECT_NEAR(st[0].phase_rad, std::numbers::pi / 2, 1e-15);
  EXPECT_LT((st[1].position_m - Eigen::Vector3d(1, 3, 28)).norm(), 1e-12);
}

TEST(Scene, RadarPoseBuildsARightHandedArrayFrame) {
  const Scene s = parse_scene(R"({
    "radar_pose": {"position_m": [10, 5, 2], "boresight": [0, 2, 0], "up": [0, 0.3, 1]},
    "targets": [{"range_m": 30, "azimuth_deg": 90, "rcs_m2": 1}]})", "x.json");
  ASSERT_TRUE(s.radar_pose.has_value());
  const Eigen::Matrix3d& r = s.radar_pose->world_from_array;
  EXPECT_LT((r.col(2) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);  // b = North
  EXPECT_LT((r.col(1) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);  // v = Up (made orthogonal)
  EXPECT_LT((r.col(0) - r.col(1).cross(r.col(2))).norm(), 1e-12);  // h = v x b
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // Polar targets are relative to the radar: azimuth 90 deg is along +h (West here).
  const Eigen::Vector3d p = s.targets[0].source->reference_position_at(0.0);
  EXPECT_LT((p - Eigen::Vector3d(10 - 30, 5, 2)).norm(), 1e-9);
  EXPECT_LT((s.radar_pose->to_array(p, 0.0) - Eigen::Vector3d(30, 0, 0)).norm(), 1e-9);
}

TEST(Scene, DefaultSceneLoads) {
  const Scene s = load_scene("scenes/default.json");
  ASSERT_GE(s.targets.size(), 3u);
  for (const auto& t : s.targets) {
    const double range = t.source->reference_position_at(0.0).norm();
    EXPECT_GT(range, 1.0) << t.name;
    EXPECT_LT(range, 150.0) << t.name << " beyond the default radar's 150 m";
    const Eigen::Vector3d p = t.source->reference_position_at(0.0);
    const double vr = p.dot(t.source->reference_velocity_at(0.0)) / p.norm();
    EXPECT_LT(std::abs(vr), 7.7) << t.name << " beyond the default radar's +-7.7 m/s";
  }
}

TEST(Scene, ErrorsNameTheKeyAndValue) {
  struct Case {
    const char* text;
    std::vector<std::string> must_contain;
  };
  const std::vector<Case> cases = {
      {R"({"targets": [], "colour": 1})", {"unknown key 'colour'", "targets"}},
      {R"({"targets": [{"range_m": 10, "rcs_m2": 1, "velocity": [0,0,1]}]})", {"unknown key 'targets[0].velocity'", "velocity_mps"}},
      {R"({"targets": [{"position_m": [1, 2], "rcs_m2": 1}]})", {"targets[0].position_m", "[1,2]", "3 finite numbers"}},
      {R"({"targets": [{"position_m": [1, "a", 3], "rcs_m2": 1}]})", {"targets[0].position_m"}},
      {R"({"targets": [{"range_m": -5, "rcs_m2": 1}]})", {"targets[0].range_m", "-5", "range"}},
      {R"({"targets": [{"range_m": 5, "rcs_m2": -1}]})", {"targets[0].rcs_m2", "-1"}},
      {R"({"targets": [{"range_m": 5}]})", {"targets[0]", "rcs_m2", "scatterers"}},
      {R"({"targets": [{"range_m": 5, "position_m": [0,0,5], "rcs_m2": 1}]})", {"targets[0]", "exactly one of 'position_m'"}},
      {R"({"targets": [{"range_m": 5, "rcs_m2": 1, "swerling": 3}]})", {"targets[0].swerling", "3", "0 or 1"}},
      {R"({"targets": [{"range_m": 5, "rcs_m2": 1, "azimuth_deg": 200}]})", {"targets[0].azimuth_deg", "200"}},
      {R"({"targets": [{"range_m": 5, "scatterers": [{"rcs_m2": 1, "offset": [0,0,0]}]}]})", {"targets[0].scatterers[0].offset"}},
      {R"({"targets": [{"range_m": 5, "scatterers": []}]})", {"targets[0].scatterers", "non-empty"}},
      {R"({"targets": [{"position_m": [0, 0, 0], "rcs_m2": 1}]})", {"targets[0].position_m", "away from the radar"}},
      {R"({"targets": [{"range_m": 5, "rcs_m2": 1, "velocity_mps": [0,0,1], "radial_velocity_mps": 1}]})", {"radial_velocity_mps", "not both"}},
      {R"({"options": {"noise": "yes"}, "targets": []})", {"options.noise", "\"yes\"", "true or false"}},
      {R"({"options": {"noize": true}, "targets": []})", {"unknown key 'options.noize'"}},
      {R"({"hardware": {"adc_bits": 20}, "targets": []})", {"hardware.adc_bits", "20"}},
      {R"({"hardware": {"noise_figure_db": "high"}, "targets": []})", {"hardware.noise_figure_db", "\"high\""}},
      {R"({"radar_pose": {"boresight": [0,1,0], "up": [0,2,0]}, "targets": []})", {"radar_pose.up", "not parallel"}},
      {R"({"radar_pose": {"up": [0,0,1]}, "targets": []})", {"radar_pose.boresight"}},
      {R"({"description": "no targets"})", {"'targets'", "array of targets"}},
      {R"({"targets": {}})", {"'targets'", "array"}},
      {R"([1, 2])", {"JSON object"}},
      {R"({"targets": [)", {"not valid JSON"}},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(c.text);
    ASSERT_FALSE(msg.empty()) << "accepted: " << c.text;
    EXPECT_NE(msg.find("scene.json"), std::string::npos) << msg;
    for (const auto& part : c.must_contain) EXPECT_NE(msg.find(part), std::string::npos) << "'" << part << "' not in: " << msg;
  }
}

TEST(Scene, MissingFileIsAnInputError) {
  try {
    load_scene("scenes/no_such_scene.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scenes/no_such_scene.json"), std::string::npos);
  }
}

}  // namespace
}  // namespace drn
