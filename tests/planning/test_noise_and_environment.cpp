// Noise models against their formulas, the box world against hand-worked segment cases.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "drn/data/errors.hpp"
#include "drn/planning/environment.hpp"
#include "drn/planning/noise_models.hpp"

namespace {

using namespace drn::planning;

TEST(NoiseModels, ArticleRangingLawAndConstantBearing) {
  const ArticleNoiseModel m;
  ComponentVariances v{};
  ASSERT_TRUE(m.variances(50.0, 0.1, v));
  // sigma_r = 0.001 m * 50^2 / sqrt(0.1) = 7.9057 m (the article's setting at the 50 m safety distance).
  const double sigma_r = 0.001 * 2500.0 / std::sqrt(0.1);
  EXPECT_NEAR(std::sqrt(v[0]), sigma_r, 1e-12 * sigma_r);
  EXPECT_NEAR(std::sqrt(v[1]), 10.0 * M_PI / 180.0, 1e-15);
  EXPECT_NEAR(std::sqrt(v[2]), 10.0 * M_PI / 180.0, 1e-15);
  EXPECT_NEAR(std::sqrt(v[3]), 0.1, 1e-15);
  ComponentVariances v2{};
  ASSERT_TRUE(m.variances(100.0, 0.4, v2));  // d x2 -> sigma x4, RCS x4 -> sigma /2
  EXPECT_NEAR(std::sqrt(v2[0]) / std::sqrt(v[0]), 2.0, 1e-12);
  EXPECT_EQ(v2[1], v[1]);
  EXPECT_FALSE(m.variances(0.0, 0.1, v));
  EXPECT_FALSE(m.variances(50.0, -1.0, v));
  EXPECT_FALSE(m.variances(std::nan(""), 0.1, v));
}

TEST(NoiseModels, ArticleDopplerErrorGrowsLikeTheRangeErrorWhenItHasAReference) {
  // radial_velocity_reference_range_m > 0: sigma_rr = 0.1 m/s (d / 50 m)^2 / sqrt(RCS / 0.1 m^2),
  // written out here; the other components as with the constant law.
  ArticleNoiseParameters p;
  p.radial_velocity_reference_range_m = 50.0;
  p.radial_velocity_reference_rcs_m2 = 0.1;
  const ArticleNoiseModel m(p);
  const ArticleNoiseModel constant;
  for (const double d : {12.5, 50.0, 100.0, 280.0}) {
    for (const double rcs : {0.1, 0.4, 2.0}) {
      ComponentVariances v{}, c{};
      ASSERT_TRUE(m.variances(d, rcs, v));
      ASSERT_TRUE(constant.variances(d, rcs, c));
      const double expected = 0.1 * (d / 50.0) * (d / 50.0) / std::sqrt(rcs / 0.1);
      EXPECT_NEAR(std::sqrt(v[3]), expected, 1e-13 * expected) << d << " m, " << rcs << " m^2";
      EXPECT_EQ(v[0], c[0]);
      EXPECT_EQ(v[1], c[1]);
      EXPECT_EQ(v[2], c[2]);
      EXPECT_NEAR(std::sqrt(c[3]), 0.1, 1e-15);  // the default stays constant
    }
  }
  ArticleNoiseParameters bad;
  bad.radial_velocity_reference_range_m = -1.0;
  try {
    ArticleNoiseModel b(bad);
    FAIL() << "no error";
  } catch (const drn::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("radial_velocity_reference_range_m"), std::string::npos) << e.what();
  }
  bad = {};
  bad.radial_velocity_reference_rcs_m2 = 0.0;
  EXPECT_THROW(ArticleNoiseModel{bad}, drn::ConfigError);
}

TEST(NoiseModels, SnrModelFollowsRadarEquation) {
  SnrNoiseParameters p;
  p.reference_snr = 400.0;
  p.reference_range_m = 40.0;
  p.reference_rcs_m2 = 0.5;
  p.sigma_at_reference = {0.04, 0.02, 0.03, 0.05};
  p.sigma_floor = {0.01, 0.0, 0.0, 0.0};
  const SnrNoiseModel m(p);
  EXPECT_NEAR(m.snr(40.0, 0.5), 400.0, 1e-9);
  EXPECT_NEAR(m.snr(80.0, 0.5), 400.0 / 16.0, 1e-9);
  EXPECT_NEAR(m.snr(80.0, 1.0), 400.0 / 8.0, 1e-9);
  ComponentVariances v{};
  ASSERT_TRUE(m.variances(80.0, 0.5, v));
  // var = sigma_ref^2 * SNR_ref / SNR + floor^2: x16 at twice the distance.
  EXPECT_NEAR(v[0], 0.04 * 0.04 * 16.0 + 0.01 * 0.01, 1e-15);
  EXPECT_NEAR(v[1], 0.02 * 0.02 * 16.0, 1e-15);
  EXPECT_NEAR(v[3], 0.05 * 0.05 * 16.0, 1e-15);
  // sigma grows as d^2 / sqrt(RCS) where the floor is negligible: the article's law.
  ComponentVariances a{}, b{};
  ASSERT_TRUE(m.variances(20.0, 0.5, a));
  ASSERT_TRUE(m.variances(60.0, 0.5, b));
  EXPECT_NEAR(std::sqrt(b[2] / a[2]), 9.0, 1e-12);
}

TEST(NoiseModels, InvalidParametersNameTheField) {
  ArticleNoiseParameters p;
  p.bearing_sigma_rad = -1.0;
  try {
    ArticleNoiseModel m(p);
    FAIL() << "no error";
  } catch (const drn::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bearing_sigma_rad"), std::string::npos) << e.what();
  }
  SnrNoiseParameters s;
  s.sigma_at_reference[2] = 0.0;
  try {
    SnrNoiseModel m(s);
    FAIL() << "no error";
  } catch (const drn::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sigma_at_reference.elevation"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ConstantNoiseModel({1.0, 0.0, 1.0, 1.0}), drn::ConfigError);
}

AxisAlignedBox box(double x0, double y0, double z0, double x1, double y1, double z1) {
  AxisAlignedBox b;
  b.min_m = Eigen::Vector3d(x0, y0, z0);
  b.max_m = Eigen::Vector3d(x1, y1, z1);
  return b;
}

TEST(Environment, SegmentBoxCases) {
  const AxisAlignedBox b = box(0, 0, 0, 10, 10, 10);
  using V = Eigen::Vector3d;
  EXPECT_TRUE(segment_intersects_box(V(-5, 5, 5), V(15, 5, 5), b));     // straight through
  EXPECT_FALSE(segment_intersects_box(V(-5, 5, 5), V(-1, 5, 5), b));    // stops short
  EXPECT_FALSE(segment_intersects_box(V(-5, 15, 5), V(15, 15, 5), b));  // passes beside
  EXPECT_TRUE(segment_intersects_box(V(5, 5, 5), V(5, 5, 5), b));       // a point inside
  EXPECT_TRUE(segment_intersects_box(V(-5, 10, 5), V(15, 10, 5), b));   // along a face: closed box meets
  EXPECT_FALSE(segment_intersects_box(V(-5, 10, 5), V(15, 10, 5), b, true));  // open box does not
  EXPECT_FALSE(segment_intersects_box(V(5, 5, 10), V(5, 5, 30), b, true));    // starts on the roof
  EXPECT_TRUE(segment_intersects_box(V(5, 5, 10), V(5, 5, 30), b));
  EXPECT_TRUE(segment_intersects_box(V(-5, -5, -5), V(15, 15, 15), b, true));  // diagonal through
  EXPECT_TRUE(segment_intersects_box(V(-1, 9, 5), V(9, -1, 5), b));     // clips the corner x+y = 8
  EXPECT_FALSE(segment_intersects_box(V(-1, 0.5, 5), V(0.5, -1, 5), b)); // misses it: x+y = -0.5 < 0
}

TEST(Environment, BoxWorldLineOfSightAndFlightClearance) {
  const BoxWorld world({box(0, 0, 0, 10, 10, 30)}, 2.0);
  using V = Eigen::Vector3d;
  EXPECT_FALSE(world.line_of_sight(V(-20, 5, 10), V(30, 5, 10)));  // building in between
  EXPECT_TRUE(world.line_of_sight(V(-20, 5, 40), V(30, 5, 40)));   // over the roof
  EXPECT_TRUE(world.line_of_sight(V(5, 5, 30), V(50, 50, 40)));    // radar on the roof, looking up
  EXPECT_FALSE(world.line_of_sight(V(5, 5, 30), V(50, 50, 10)));   // ... and down through its own roof
  EXPECT_FALSE(world.line_of_sight(V(-20, 5, 10), V(5, 5, 10)));   // target inside the building
  EXPECT_TRUE(world.inside_obstacle(V(5, 5, 10)));
  EXPECT_TRUE(world.segment_is_free(V(-20, 5, 33), V(30, 5, 33)));   // 3 m above the roof
  EXPECT_FALSE(world.segment_is_free(V(-20, 5, 31), V(30, 5, 31)));  // 1 m above: inside the clearance
  EXPECT_FALSE(world.segment_is_free(V(5, 5, 10), V(5, 5, 10)));
  EXPECT_FALSE(world.line_of_sight(V(std::nan(""), 0, 0), V(1, 1, 1)));
  EXPECT_THROW(BoxWorld({box(0, 0, 0, -1, 1, 1)}), drn::InputError);
  EXPECT_THROW(BoxWorld({}, -1.0), drn::InputError);
}

}  // namespace
