// drn simulate --scenario FILE.json [--mode measurement|signal] [--runs N] [--seed S] --out DIR:
// Monte Carlo runs of the scenario's networks (dynamic UAVs, fixed radars, the single terrestrial
// radar) -> DIR/summary.json, DIR/runs.csv, DIR/tracks/*.csv, DIR/scene.png.
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "drn/data/errors.hpp"
#include "drn/sim/monte_carlo.hpp"
#include "drn/sim/scenario.hpp"
#include "drn/sim/scene_plot.hpp"

namespace drn::cli {

namespace {

struct SimulateOptions {
  std::string scenario;
  std::string mode;  ///< empty: the scenario's own "mode"
  int runs = 20;
  std::uint64_t seed = 1;
  std::string out;
  int threads = 0;
  std::string sensing;
  std::string networks = "dynamic,fixed,single";
  int tracks = 10;
  std::string write_default;
};

std::vector<sim::NetworkUnderTest> parse_networks(const std::string& list, sim::Sensing sensing) {
  std::vector<sim::NetworkUnderTest> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const sim::NetworkKind kind = sim::parse_network_kind(item, "--networks");
    for (const auto& n : out)
      if (n.network == kind) throw InputError("--networks '" + list + "': network '" + item + "' is named twice");
    out.push_back({kind, sensing});
  }
  if (out.empty()) throw InputError("--networks '" + list + "': expected a list such as dynamic,fixed,single");
  return out;
}

void run_simulate(const SimulateOptions& o) {
  if (!o.write_default.empty()) {
    check_output_file(o.write_default, "--write-default-scenario", {o.scenario});
    sim::write_text_file(o.write_default, sim::to_json(sim::Scenario{}).dump(2) + "\n");
    std::printf("wrote the built-in default scenario to %s\n", o.write_default.c_str());
    return;
  }
  if (o.scenario.empty()) throw InputError("--scenario FILE.json is required");
  if (o.out.empty()) throw InputError("--out DIR is required");
  if (o.runs < 1 || o.runs > 100000) throw InputError("--runs " + std::to_string(o.runs) + ": expected 1..100000");
  if (o.tracks < 0) throw InputError("--tracks " + std::to_string(o.tracks) + ": expected >= 0");
  if (o.threads < 0 || o.threads > 256)
    throw InputError("--threads " + std::to_string(o.threads) + ": expected 1..256 (0: one per hardware thread)");
  require_input_file(o.scenario, "--scenario");
  sim::Scenario scenario = sim::load_scenario(o.scenario);
  if (!o.sensing.empty()) scenario.sensing = sim::parse_sensing(o.sensing, "--sensing");
  if (!o.mode.empty()) scenario.fidelity = sim::parse_fidelity(o.mode, "--mode");
  const std::vector<sim::NetworkUnderTest> networks = parse_networks(o.networks, scenario.sensing);

  sim::MonteCarloOptions mc;
  mc.runs = o.runs;
  mc.seed = o.seed;
  mc.threads = o.threads;
  mc.progress = true;
  // Run 0 is always traced: scene.png draws its paths, even with --tracks 0 (no track CSVs).
  const int track_csvs = std::min(o.tracks, o.runs);
  mc.traced_runs = std::max(1, track_csvs);
  // The output directory is made (or refused) before the runs; the files go to a staging
  // directory inside it and are moved into place together at the end.
  StagedOutputs outputs(o.out, "--out");
  const std::string summary_file = outputs.file("summary.json"), runs_file = outputs.file("runs.csv"),
                    scene_file = outputs.file("scene.png");
  std::vector<std::vector<std::string>> track_files(networks.size());
  for (std::size_t n = 0; n < networks.size(); ++n) {
    for (int r = 0; r < track_csvs; ++r) {
      char name[96];
      std::snprintf(name, sizeof name, "%s_%s_run%04d.csv", sim::to_string(networks[n].network),
                    sim::to_string(networks[n].network == sim::NetworkKind::kSingle ? scenario.single_radar.sensing
                                                                                     : networks[n].sensing),
                    r);
      track_files[n].push_back(outputs.file(std::filesystem::path("tracks") / name));
    }
  }
  const sim::MonteCarloResult result = sim::run_monte_carlo(scenario, networks, mc);

  nlohmann::json summary;
  summary["scenario_file"] = o.scenario;
  summary["mode"] = sim::to_string(scenario.fidelity);
  summary["runs"] = o.runs;
  summary["seed"] = o.seed;
  summary["rmse_definition"] =
      "per run: root mean square over live nodes with a tentative/confirmed track and slots after the warm-up; "
      "rmse_*: mean of the per-run values over runs; pooled_*: over all samples";
  summary["networks"] = nlohmann::json::array();
  for (const sim::NetworkSummary& s : result.summaries) summary["networks"].push_back(sim::to_json(s));
  summary["timing"] = {{"wall_time_s", result.wall_time_s},
                       {"threads", o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency())}};
  summary["scenario"] = sim::to_json(scenario);
  sim::write_text_file(summary_file, summary.dump(2) + "\n");
  sim::write_runs_csv(runs_file, result);
  std::vector<const sim::RunResult*> first;
  for (std::size_t n = 0; n < networks.size(); ++n) {
    for (int r = 0; r < track_csvs; ++r)
      sim::write_track_csv(track_files[n][static_cast<std::size_t>(r)], result.runs[n][static_cast<std::size_t>(r)]);
    first.push_back(&result.runs[n][0]);
  }
  sim::write_scene_png(scene_file, scenario, first);
  outputs.commit();

  std::printf("%-8s %-16s %6s %16s %18s %8s %9s %8s %10s\n", "network", "sensing", "runs", "rmse_pos_m",
              "rmse_vel_mps", "NEES", "coverage", "NLOS", "ms/slot");
  for (const sim::NetworkSummary& s : result.summaries) {
    std::printf("%-8s %-16s %6d %8.2f +- %4.2f %9.3f +- %5.3f %8.2f %9.3f %8.3f %10.3f\n", sim::to_string(s.config.network),
                sim::to_string(s.config.network == sim::NetworkKind::kSingle ? scenario.single_radar.sensing
                                                                              : s.config.sensing),
                s.runs, s.rmse_position_m, s.rmse_position_sem_m, s.rmse_velocity_mps, s.rmse_velocity_sem_mps,
                s.mean_nees, s.coverage, s.nlos_fraction, 1e3 * s.wall_time_per_slot_s);
  }
  std::printf("wrote %s/{summary.json,runs.csv,scene.png,tracks/}\n", o.out.c_str());
}

}  // namespace

void register_simulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  auto* cmd = app.add_subcommand("simulate", "Monte Carlo simulation of a scenario: dynamic UAV radar network, fixed "
                                             "radars and a single terrestrial radar tracking a drone in a city");
  cmd->add_option("--scenario", o->scenario, "scenario JSON (see scenarios/default.json); required");
  cmd->add_option("--mode", o->mode, "measurement (the article's noise models) or signal (synthesized ADC frames through the DSP chain); default: the scenario's \"mode\"");
  cmd->add_option("--runs", o->runs, "Monte Carlo runs per network (default 20)");
  cmd->add_option("--seed", o->seed, "master seed; run r uses a seed derived from (seed, r)")
      ->check(non_negative_integer());
  cmd->add_option("--out", o->out, "output directory; required");
  cmd->add_option("--write-default-scenario", o->write_default,
                  "write the built-in default scenario (every parameter) to this file and exit");
  cmd->add_option("--threads", o->threads, "worker threads (default: all cores); results do not depend on it");
  cmd->add_option("--sensing", o->sensing, "override the scenario's sensing: ranging, ranging_doppler, bearing, "
                                           "bearing_doppler, full");
  cmd->add_option("--networks", o->networks, "comma-separated subset of dynamic,fixed,single");
  cmd->add_option("--tracks", o->tracks, "per-slot track CSVs for the first N runs of each network (default 10)");
  cmd->callback([o] { run_simulate(*o); });
}

}  // namespace drn::cli
