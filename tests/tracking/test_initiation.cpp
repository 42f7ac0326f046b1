// Position fixes for track initiation: exact on noise-free data, the mirror ambiguity of three
// coplanar radars resolved by the altitude hint, and covariances consistent with the actual errors.
#include <gtest/gtest.h>

#include "drn/tracking/chi_square.hpp"
#include "drn/tracking/initiation.hpp"
#include "tracking_test_support.hpp"

namespace drn::tracking {
namespace {

const test::Sigmas kExact{1e-9, 1e-12, 1e-9};  // tiny but positive variances for noise-free fixes

StateVector target_at(double e, double n, double u) {
  StateVector x = StateVector::Zero();
  x.head<3>() << e, n, u;
  return x;
}

TEST(Initiation, RangeAndBearingFromOneRadar) {
  test::Gaussian g(41);
  const StateVector x = target_at(30.0, -40.0, 12.0);
  const RadarMeasurement z = test::measure(x, test::fixed_sensor(-5.0, 3.0, 50.0), 0, 0.0, kRangeBit | kBearingBits, kExact, g);
  const auto fix = locate_range_bearing(z);
  ASSERT_TRUE(fix);
  EXPECT_LT((fix->position_m - x.head<3>()).norm(), 1e-6);
  EXPECT_EQ(fix->residual_dof, 0);
  RadarMeasurement no_el = z;
  no_el.components = kRangeBit | kAzimuthBit;
  EXPECT_FALSE(locate_range_bearing(no_el));
}

TEST(Initiation, MultilaterationOfFourRadarsIsExactOnCleanRanges) {
  test::Gaussian g(42);
  const StateVector x = target_at(12.0, 25.0, 8.0);
  std::vector<RadarMeasurement> zs;
  const std::vector<SensorState> s = {test::fixed_sensor(70, 0, 55), test::fixed_sensor(-35, 60, 40),
                                      test::fixed_sensor(-35, -60, 65), test::fixed_sensor(5, 10, 90)};
  for (std::size_t i = 0; i < s.size(); ++i) zs.push_back(test::measure(x, s[i], int(i), 0.0, kRangeBit, kExact, g));
  const auto fix = multilaterate(zs, 20.0);
  ASSERT_TRUE(fix);
  EXPECT_LT((fix->position_m - x.head<3>()).norm(), 1e-6);
  EXPECT_EQ(fix->residual_dof, 1);
  zs.resize(2);
  EXPECT_FALSE(multilaterate(zs, 20.0));  // two ranges cannot fix a point
}

TEST(Initiation, ThreeCoplanarRadarsPickTheMirrorRootNearestTheAltitudeHint) {
  test::Gaussian g(43);
  const StateVector x = target_at(10.0, 5.0, 15.0);  // 35 m below the radars' plane at 50 m
  std::vector<RadarMeasurement> zs;
  const std::vector<SensorState> s = {test::fixed_sensor(60, 0, 50), test::fixed_sensor(-30, 50, 50),
                                      test::fixed_sensor(-30, -50, 50)};
  for (std::size_t i = 0; i < s.size(); ++i) zs.push_back(test::measure(x, s[i], int(i), 0.0, kRangeBit, kExact, g));
  const auto low = multilaterate(zs, 20.0);
  ASSERT_TRUE(low);
  EXPECT_LT((low->position_m - x.head<3>()).norm(), 1e-5);
  const auto high = multilaterate(zs, 100.0);  // the mirror image, 35 m above the plane
  ASSERT_TRUE(high);
  EXPECT_LT((high->position_m - Eigen::Vector3d(10.0, 5.0, 85.0)).norm(), 1e-5);
  // Collinear radars: no fix.
  const std::vector<SensorState> line = {test::fixed_sensor(0, 0, 50), test::fixed_sensor(10, 0, 50),
                                         test::fixed_sensor(20, 0, 50), test::fixed_sensor(30, 0, 50)};
  zs.clear();
  for (std::size_t i = 0; i < line.size(); ++i) zs.push_back(test::measure(x, line[i], int(i), 0.0, kRangeBit, kExact, g));
  EXPECT_FALSE(multilaterate(zs, 20.0));
}

TEST(Initiation, TriangulationOfTwoRadars) {
  test::Gaussian g(44);
  const StateVector x = target_at(-20.0, 35.0, 5.0);
  std::vector<RadarMeasurement> zs = {
      test::measure(x, test::fixed_sensor(50, 0, 50), 0, 0.0, kBearingBits, kExact, g),
      test::measure(x, test::fixed_sensor(-40, -30, 60), 1, 0.0, kBearingBits, kExact, g)};
  const auto fix = triangulate(zs);
  ASSERT_TRUE(fix);
  EXPECT_LT((fix->position_m - x.head<3>()).norm(), 1e-5);
  zs.resize(1);
  EXPECT_FALSE(triangulate(zs));
}

TEST(Initiation, AzimuthOnlyTriangulationTakesTheHeightFromThePrior) {
  test::Gaussian g(46);
  const StateVector x = target_at(-20.0, 35.0, 5.0);
  // Angle noise 1e-6 rad (not kExact's 1e-12): the height prior's information (1/900 m^-2) must stay
  // within the 1e-12 conditioning limit of the horizontal information (~1e9 m^-2 here).
  const test::Sigmas fine{1e-9, 1e-6, 1e-9};
  std::vector<RadarMeasurement> zs = {
      test::measure(x, test::fixed_sensor(50, 0, 50), 0, 0.0, kAzimuthBit, fine, g),
      test::measure(x, test::fixed_sensor(-40, -30, 60), 1, 0.0, kAzimuthBit, fine, g)};
  const auto fix = triangulate_azimuths(zs, HeightPrior{20.0, 30.0});
  ASSERT_TRUE(fix);
  EXPECT_LT((fix->position_m.head<2>() - x.head<2>()).norm(), 1e-3);  // ~1e-6 rad * 80 m, times 10
  EXPECT_NEAR(fix->position_m.z(), 20.0, 1e-9);  // azimuths say nothing about the height
  EXPECT_NEAR(fix->covariance_m2(2, 2), 900.0, 1e-6);
  EXPECT_FALSE(triangulate_azimuths(zs, HeightPrior{20.0, 0.0}));  // no prior: height unobservable
}

TEST(Initiation, FixCovarianceMatchesTheErrors) {
  // 400 noisy multilaterations (4 radars, sigma 1 m): sum of e^T C^-1 e ~ chi-square(3 * 400) when the
  // fix covariance C is right; the two-sided 99 % interval is the tolerance.
  test::Gaussian g(45);
  const StateVector x = target_at(12.0, 25.0, 8.0);
  const std::vector<SensorState> s = {test::fixed_sensor(70, 0, 55), test::fixed_sensor(-35, 60, 40),
                                      test::fixed_sensor(-35, -60, 65), test::fixed_sensor(5, 10, 90)};
  const int trials = 400;
  double sum = 0.0;
  for (int t = 0; t < trials; ++t) {
    std::vector<RadarMeasurement> zs;
    for (std::size_t i = 0; i < s.size(); ++i) zs.push_back(test::measure(x, s[i], int(i), 0.0, kRangeBit, test::Sigmas{1.0, 0.0, 0.0}, g));
    const auto fix = multilaterate(zs, 20.0);
    ASSERT_TRUE(fix);
    const Eigen::Vector3d e = fix->position_m - x.head<3>();
    sum += e.dot(fix->covariance_m2.inverse() * e);
  }
  EXPECT_GT(sum, chi_square_quantile(0.005, 3.0 * trials));
  EXPECT_LT(sum, chi_square_quantile(0.995, 3.0 * trials));
}

}  // namespace
}  // namespace drn::tracking
