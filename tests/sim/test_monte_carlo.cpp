// Monte Carlo runner: determinism across thread counts, and a small Table-1 study showing the
// article's orderings with a paired statistical margin.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "drn/sim/monte_carlo.hpp"
#include "drn/sim/simulation.hpp"
#include "drn/sim/world.hpp"

namespace drn::sim {
namespace {

Scenario short_scenario(int slots) {
  Scenario s;
  s.time.slots = slots;
  s.time.warmup_s = 10.0;
  return s;
}

nlohmann::json without_timing(const NetworkSummary& s) {
  nlohmann::json j = to_json(s);
  j.erase("timing");
  return j;
}

TEST(MonteCarlo, SameResultsWithOneAndTwoThreads) {
  const Scenario s = short_scenario(40);
  const std::vector<NetworkUnderTest> nets{{NetworkKind::kDynamic, Sensing::kRanging},
                                           {NetworkKind::kFixed, Sensing::kBearing}};
  MonteCarloOptions o;
  o.runs = 3;
  o.seed = 42;
  o.threads = 1;
  const MonteCarloResult a = run_monte_carlo(s, nets, o);
  o.threads = 2;
  const MonteCarloResult b = run_monte_carlo(s, nets, o);
  ASSERT_EQ(a.summaries.size(), b.summaries.size());
  for (std::size_t i = 0; i < a.summaries.size(); ++i) {
    EXPECT_EQ(without_timing(a.summaries[i]), without_timing(b.summaries[i]));
    for (int r = 0; r < o.runs; ++r) {
      // Bit-identical per run (not just close): the same seed gives the same arithmetic.
      EXPECT_EQ(a.runs[i][r].rmse_position_m, b.runs[i][r].rmse_position_m);
      EXPECT_EQ(a.runs[i][r].samples, b.runs[i][r].samples);
    }
  }
  // A different master seed gives different runs (the seed is really used).
  o.seed = 43;
  const MonteCarloResult c = run_monte_carlo(s, nets, o);
  EXPECT_NE(a.runs[0][0].rmse_position_m, c.runs[0][0].rmse_position_m);
}

// One-sided paired t-test on log RMSE (the networks differ by a factor, and the log makes the paired
// differences of runs with very different difficulty comparable): mean(log worse - log better) >
// t * sd / sqrt(n), t = t_{0.95, n-1}. n = 8 runs -> t_{0.95, 7} = 1.895 (the seed is fixed, so the
// test is deterministic; the level says how strong the evidence of the ordering is, 95 % one-sided).
void expect_paired_better(const std::vector<RunResult>& better, const std::vector<RunResult>& worse, const char* what) {
  ASSERT_EQ(better.size(), worse.size());
  std::vector<double> d;
  for (std::size_t r = 0; r < better.size(); ++r) {
    ASSERT_TRUE(std::isfinite(better[r].rmse_position_m)) << what << " run " << r;
    ASSERT_TRUE(std::isfinite(worse[r].rmse_position_m)) << what << " run " << r;
    d.push_back(std::log(worse[r].rmse_position_m) - std::log(better[r].rmse_position_m));
  }
  double m = 0.0;
  for (double x : d) m += x;
  m /= static_cast<double>(d.size());
  double v = 0.0;
  for (double x : d) v += (x - m) * (x - m);
  const double sd = std::sqrt(v / static_cast<double>(d.size() - 1));
  ASSERT_EQ(d.size(), 8u);  // the t quantile below is for 7 degrees of freedom
  const double margin = 1.895 * sd / std::sqrt(static_cast<double>(d.size()));
  EXPECT_GT(m, margin) << what << ": mean paired log-RMSE difference " << m << ", 95 % one-sided margin " << margin;
}

// Doppler: with the second-order EKF terms (tracking/filter.hpp, EkfOptions) ranging + Doppler beats
// ranging alone on the same paths (before them the first-order EKF trusted the 0.1 m/s Doppler far
// beyond its ~1 m/s linearisation error and did worse).
// Full-length runs (200 slots): in 100-slot runs the fixed ranging network's error (10 m) is not yet
// clearly above the dynamic one's (8 m) in 8 runs (paired margin missed); over 200 slots it is.
TEST(MonteCarlo, SmallTable1DynamicBeatsFixed) {
  const Scenario s = short_scenario(200);
  const std::vector<NetworkUnderTest> nets{{NetworkKind::kFixed, Sensing::kRanging},
                                           {NetworkKind::kDynamic, Sensing::kRanging},
                                           {NetworkKind::kFixed, Sensing::kBearing},
                                           {NetworkKind::kDynamic, Sensing::kBearing},
                                           {NetworkKind::kDynamic, Sensing::kRangingDoppler}};
  MonteCarloOptions o;
  o.runs = 8;
  o.seed = 2024;
  const MonteCarloResult r = run_monte_carlo(s, nets, o);
  for (const NetworkSummary& x : r.summaries)
    std::printf("%s/%s: RMSE %.2f +- %.2f m, %.3f m/s, coverage %.2f, NEES %.1f\n", to_string(x.config.network),
                to_string(x.config.sensing), x.rmse_position_m, x.rmse_position_sem_m, x.rmse_velocity_mps, x.coverage,
                x.mean_nees);
  expect_paired_better(r.runs[1], r.runs[0], "ranging: dynamic vs fixed");
  expect_paired_better(r.runs[3], r.runs[2], "bearing: dynamic vs fixed");
  expect_paired_better(r.runs[4], r.runs[1], "dynamic: ranging + Doppler vs ranging");
}

// Mean |sin elevation| of the UAVs' lines of sight to the target (node-slots in line of sight after the
// warm-up) in one dynamic bearing + Doppler run.
double mean_look_down(const Scenario& s, std::uint64_t seed) {
  const World world(s.buildings, s.uavs.building_clearance_m);
  const RunResult r = simulate_run(s, world, {NetworkKind::kDynamic, Sensing::kBearingDoppler}, seed, true);
  double sum = 0.0;
  int n = 0;
  for (const SlotTrace& t : r.trace) {
    if (t.truth.time_s < s.time.warmup_s) continue;
    for (std::size_t i = 0; i < t.alive.size(); ++i) {
      if (!t.alive[i] || !t.line_of_sight[i]) continue;
      sum += std::abs((t.truth.position_m - t.node_position_m[i]).normalized().z());
      ++n;
    }
  }
  return n > 0 ? sum / n : std::nan("");
}

// planner.information "state": with Doppler the UAVs plan on position and velocity, and lower their
// line of sight to see the horizontal velocity. Measured over 20 runs (seeds 1, 1001; 200 slots): the
// position marginal keeps 0.87-0.90 in every run (bearing alone wants the view from above), "state"
// 0.53-0.59; 0.73 sits between. 80 slots here (0.54 / 0.87 on this run): the geometry settles within
// the first 20 s.
TEST(Planner, WholeStateCriterionLowersTheLookDownWithDoppler) {
  Scenario s = short_scenario(80);
  const double state = mean_look_down(s, mix_seed(1, 0));
  s.planner.information = "position";
  const double position = mean_look_down(s, mix_seed(1, 0));
  EXPECT_LT(state, 0.73) << "position: " << position;
  EXPECT_GT(position, 0.73) << "state: " << state;
}

TEST(Faults, LostTimeOfARadarThatNeverSeesTheTarget) {
  // The single radar detects nothing (max range 1 m): its cued track (t = 0) is lost at the first
  // step more than lost_after_s = 15 s (tracking::TrackerConfig default) after its last update, t = 16 s.
  // Scored slots t = 10..39: tracked 10..15 (6 slots), lost 16..39 (24 s), one gap of 24 s.
  Scenario s = short_scenario(40);
  s.noise.max_range_m = 1.0;
  MonteCarloOptions o;
  o.runs = 1;
  o.seed = 5;
  const MonteCarloResult r = run_monte_carlo(s, {{NetworkKind::kSingle, Sensing::kFull}}, o);
  const RunResult& run = r.runs[0][0];
  EXPECT_DOUBLE_EQ(run.track_lost_s, 24.0);
  EXPECT_DOUBLE_EQ(run.longest_gap_s, 24.0);
  EXPECT_DOUBLE_EQ(run.coverage, 6.0 / 30.0);
  EXPECT_DOUBLE_EQ(run.nlos_fraction, 1.0);
  EXPECT_EQ(run.associated, 0u);
  EXPECT_EQ(run.losses, 1u);
  EXPECT_EQ(run.samples, 30);  // the coasting estimate is still scored
}

TEST(Faults, FailedUavAndPacketLossDoNotBreakTheOthersTracks) {
  // UAV 0 fails at 20 s; 30 % of the packets are lost. The live UAVs keep (or recover) their tracks:
  // coverage of the live node-slots stays above 0.8 (measured: 0.956 without faults, 0.876 with them;
  // printed), and no live UAV is without a track for the whole run.
  Scenario s = short_scenario(60);
  s.sensing = Sensing::kBearing;
  MonteCarloOptions o;
  o.runs = 4;
  o.seed = 11;
  const MonteCarloResult clean = run_monte_carlo(s, {{NetworkKind::kDynamic, Sensing::kBearing}}, o);
  s.network.failures.push_back({0, 20.0});
  s.network.packet_loss_probability = 0.3;
  const MonteCarloResult faulty = run_monte_carlo(s, {{NetworkKind::kDynamic, Sensing::kBearing}}, o);
  std::printf("clean: coverage %.3f lost %.1f s RMSE %.2f m; faulty: coverage %.3f lost %.1f s RMSE %.2f m\n",
              clean.summaries[0].coverage, clean.summaries[0].track_lost_s, clean.summaries[0].rmse_position_m,
              faulty.summaries[0].coverage, faulty.summaries[0].track_lost_s, faulty.summaries[0].rmse_position_m);
  EXPECT_GT(faulty.summaries[0].coverage, 0.8);
  EXPECT_EQ(faulty.summaries[0].runs_without_track, 0);
  for (const RunResult& run : faulty.runs[0]) EXPECT_LE(run.longest_gap_s, 50.0);  // never lost for the whole run
}

}  // namespace
}  // namespace drn::sim
