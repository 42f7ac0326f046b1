// Filter consistency: over 100 seeded Monte Carlo runs of a simple scenario, the average NEES of the
// 6-D state at the last step lies inside the two-sided 95 % interval of chi-square(6 * runs) / runs,
// for range-only (4 radars), bearing-only (3 radars) and range + Doppler (3 radars) sensing, for the EKF
// and the UKF, on the nearly-constant-velocity model and (two cases) on the random walk. The truth
// follows the filter's own motion model (sampled exactly), the measurements are
// made by the plain formulas of tracking_test_support.hpp, the initial state is drawn from the prior.
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drn/tracking/chi_square.hpp"
#include "drn/tracking/filter.hpp"
#include "tracking_test_support.hpp"

namespace drn::tracking {
namespace {

struct Sensing {
  const char* name;
  ComponentMask mask;
  std::vector<SensorState> sensors;
};

std::vector<SensorState> radars(int n) {
  // Around the target's area at different heights (so ranges alone fix the height too).
  const std::vector<SensorState> all = {test::fixed_sensor(70.0, 0.0, 55.0), test::fixed_sensor(-35.0, 60.0, 40.0),
                                        test::fixed_sensor(-35.0, -60.0, 65.0), test::fixed_sensor(5.0, 10.0, 90.0)};
  return {all.begin(), all.begin() + n};
}

struct McResult {
  double anees = 0.0;
  double rmse_position_m = 0.0;
  double rmse_velocity_mps = 0.0;
};

McResult run_monte_carlo(FilterKind kind, const MotionModel& model, const Sensing& sensing, int runs, std::uint64_t seed) {
  constexpr double kDt = 0.5;  // slot (s)
  constexpr int kSteps = 40;
  const test::Sigmas sig{1.0, 2.0 * std::numbers::pi / 180.0, 0.05};  // 1 m, 2 deg, 5 cm/s
  StateMatrix P0 = StateMatrix::Zero();
  P0.diagonal() << 25.0, 25.0, 25.0, 1.0, 1.0, 1.0;
  StateVector x_start;
  x_start << 0.0, 0.0, 20.0, 1.5, 0.5, 0.0;
  double nees_sum = 0.0, ep2 = 0.0, ev2 = 0.0;
  for (int run = 0; run < runs; ++run) {
    test::Gaussian g(seed * 1000003u + static_cast<std::uint64_t>(run));
    StateVector truth = x_start;
    auto f = make_filter(kind, model.clone());
    EXPECT_TRUE(f->initialize(test::sample(truth, P0, g), P0, 0.0));
    for (int k = 1; k <= kSteps; ++k) {
      truth = test::propagate_truth(model, truth, kDt, g);
      const double t = k * kDt;
      for (std::size_t s = 0; s < sensing.sensors.size(); ++s) {
        const RadarMeasurement z = test::measure(truth, sensing.sensors[s], static_cast<int>(s), t, sensing.mask, sig, g);
        EXPECT_EQ(f->update(z), UpdateStatus::kApplied);
      }
    }
    nees_sum += test::nees(truth, f->state(), f->covariance());
    ep2 += (truth.head<3>() - f->state().head<3>()).squaredNorm();
    ev2 += (truth.tail<3>() - f->state().tail<3>()).squaredNorm();
  }
  return {nees_sum / runs, std::sqrt(ep2 / runs), std::sqrt(ev2 / runs)};
}

struct Case {
  FilterKind kind;
  int sensing;  // 0 range-only, 1 bearing-only, 2 range + Doppler
  bool random_walk = false;  // truth and filter on the article's random walk instead of NCV
};

class Consistency : public ::testing::TestWithParam<Case> {};

TEST_P(Consistency, AverageNeesInsideTheChiSquareInterval) {
  const std::vector<Sensing> sensings = {{"range-only", kRangeBit, radars(4)},
                                         {"bearing-only", kBearingBits, radars(3)},
                                         {"range+Doppler", kRangeBit | kRadialVelocityBit, radars(3)}};
  const Case c = GetParam();
  const Sensing& sensing = sensings[static_cast<std::size_t>(c.sensing)];
  constexpr int kRuns = 100;
  // NCV with q = 0.05 m^2/s^3; random walk with sigma = 0.3 m/s per sqrt(s) (the truth is sampled with
  // the same slot, as the discrete model requires).
  const NearlyConstantVelocityModel ncv(0.05);
  const RandomWalkModel rw(0.3);
  const MotionModel& model = c.random_walk ? static_cast<const MotionModel&>(rw) : ncv;
  const McResult r = run_monte_carlo(c.kind, model, sensing, kRuns, 7 + static_cast<std::uint64_t>(c.sensing) + (c.random_walk ? 100 : 0));
  // Sum of kRuns independent NEES of a consistent filter ~ chi-square(6 kRuns).
  const double lo = chi_square_quantile(0.025, 6.0 * kRuns) / kRuns;
  const double hi = chi_square_quantile(0.975, 6.0 * kRuns) / kRuns;
  std::printf("[ %s %s %s ] ANEES %.3f in [%.3f, %.3f], RMSE %.3f m %.3f m/s\n", c.kind == FilterKind::kEkf ? "EKF" : "UKF",
              model.name(), sensing.name, r.anees, lo, hi, r.rmse_position_m, r.rmse_velocity_mps);
  EXPECT_GT(r.anees, lo);
  EXPECT_LT(r.anees, hi);
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  static const char* const kNames[] = {"RangeOnly", "BearingOnly", "RangeDoppler"};
  return std::string(info.param.kind == FilterKind::kEkf ? "Ekf" : "Ukf") + kNames[info.param.sensing] +
         (info.param.random_walk ? "RandomWalk" : "");
}

INSTANTIATE_TEST_SUITE_P(Sensings, Consistency,
                         ::testing::Values(Case{FilterKind::kEkf, 0}, Case{FilterKind::kEkf, 1}, Case{FilterKind::kEkf, 2},
                                           Case{FilterKind::kUkf, 0}, Case{FilterKind::kUkf, 1}, Case{FilterKind::kUkf, 2},
                                           Case{FilterKind::kEkf, 2, true}, Case{FilterKind::kUkf, 1, true}),
                         case_name);

}  // namespace
}  // namespace drn::tracking
