#pragma once
// Monte Carlo runner: many independent runs of several networks, in parallel on all cores.
//
// Determinism: run r of every network uses the seed mix_seed(seed, r), whatever thread executes it, and
// results are stored by (network, run) index and reduced in that order, so the statistics are
// bit-identical for any thread count. Work is handed out by an atomic counter (no static partition).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "drn/sim/simulation.hpp"

namespace drn::sim {

struct MonteCarloOptions {
  int runs = 10;
  std::uint64_t seed = 1;
  int threads = 0;               ///< 0 = std::thread::hardware_concurrency()
  bool progress = false;         ///< progress bar with ETA on stderr
  int traced_runs = 0;           ///< the first traced_runs runs of each network keep their slot traces
};

/// Statistics of one network over the runs.
struct NetworkSummary {
  NetworkUnderTest config;
  int runs = 0;
  int runs_without_track = 0;        ///< runs whose RMSE is undefined (never tracked after the warm-up)
  double rmse_position_m = 0.0;      ///< mean over runs of the per-run RMSE (the article's "averaged over runs")
  double rmse_position_sem_m = 0.0;  ///< standard error of that mean
  double rmse_velocity_mps = 0.0;
  double rmse_velocity_sem_mps = 0.0;
  double pooled_rmse_position_m = 0.0;  ///< root of the mean square error over all runs' samples
  double pooled_rmse_velocity_mps = 0.0;
  double mean_nees = 0.0;
  double coverage = 0.0;
  double nlos_fraction = 0.0;
  double track_lost_s = 0.0;         ///< mean per node and run (s)
  double longest_gap_s = 0.0;        ///< the longest over runs (s)
  double wall_time_per_slot_s = 0.0; ///< mean (s), measured
};

struct MonteCarloResult {
  std::vector<NetworkSummary> summaries;         ///< one per network, in the order given
  std::vector<std::vector<RunResult>> runs;      ///< [network][run]
  double wall_time_s = 0.0;
};

MonteCarloResult run_monte_carlo(const Scenario& scenario, const std::vector<NetworkUnderTest>& networks,
                                 const MonteCarloOptions& options);

/// Summary statistics of a set of runs (NaN RMSEs counted as runs without a track and left out).
NetworkSummary summarise(const NetworkUnderTest& config, const std::vector<RunResult>& runs);

/// JSON of a summary (timing under "timing", everything else deterministic).
nlohmann::json to_json(const NetworkSummary& s);

/// Writes text to path through a temporary file renamed into place (no damaged file on failure);
/// throws drn::InputError naming the path.
void write_text_file(const std::string& path, const std::string& text);

/// Writes the per-run metrics of all networks as CSV (network,sensing,run,seed,rmse_position_m,...).
void write_runs_csv(const std::string& path, const MonteCarloResult& result);

/// Writes one traced run's per-slot tracks as CSV: time, truth, and per node position, estimate, status.
void write_track_csv(const std::string& path, const RunResult& run);

}  // namespace drn::sim
