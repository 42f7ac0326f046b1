// drn reproduce table1|fig4 [--runs N] [--mode measurement|signal] [--scenario FILE] --out DIR:
// the article's Table 1 (fixed vs dynamic radars for four sensing kinds, and the single terrestrial
// radar) and Fig. 4 (RMSE versus the number of UAVs and versus the target RCS), by Monte Carlo.
#include <cmath>
#include <cstdio>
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

struct ReproduceOptions {
  std::string what;
  std::string mode;  ///< empty: the scenario's own "mode"
  int runs = 100;
  std::uint64_t seed = 1;
  std::string out;
  std::string scenario;
  int threads = 0;
};

// The article's Table 1 (position m, velocity m/s) and the single terrestrial radar.
struct PaperRow {
  sim::Sensing sensing;
  double fixed_pos, fixed_vel, dyn_pos, dyn_vel;
};
constexpr PaperRow kPaper[] = {{sim::Sensing::kRanging, 15.12, 0.24, 3.94, 0.18},
                               {sim::Sensing::kRangingDoppler, 14.50, 0.21, 2.58, 0.14},
                               {sim::Sensing::kBearing, 9.76, 0.34, 3.03, 0.17},
                               {sim::Sensing::kBearingDoppler, 5.37, 0.21, 2.22, 0.13}};
constexpr double kPaperSinglePos = 32.47, kPaperSingleVel = 0.32;

sim::Scenario scenario_of(const ReproduceOptions& o) {
  if (o.runs < 2 || o.runs > 100000) throw InputError("--runs " + std::to_string(o.runs) + ": expected 2..100000");
  if (o.threads < 0 || o.threads > 256)
    throw InputError("--threads " + std::to_string(o.threads) + ": expected 1..256 (0: one per hardware thread)");
  if (!o.scenario.empty()) require_input_file(o.scenario, "--scenario");
  sim::Scenario s = o.scenario.empty() ? sim::Scenario{} : sim::load_scenario(o.scenario);
  if (!o.mode.empty()) s.fidelity = sim::parse_fidelity(o.mode, "--mode");
  return s;
}

sim::MonteCarloOptions mc_options(const ReproduceOptions& o) {
  sim::MonteCarloOptions mc;
  mc.runs = o.runs;
  mc.seed = o.seed;
  mc.threads = o.threads;
  mc.progress = true;
  return mc;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

void run_table1(const ReproduceOptions& o) {
  const sim::Scenario scenario = scenario_of(o);
  std::vector<sim::NetworkUnderTest> networks;
  for (const PaperRow& row : kPaper) {
    networks.push_back({sim::NetworkKind::kFixed, row.sensing});
    networks.push_back({sim::NetworkKind::kDynamic, row.sensing});
  }
  networks.push_back({sim::NetworkKind::kSingle, scenario.single_radar.sensing});
  // Output directory made (or refused) before the runs; files staged and moved in together.
  StagedOutputs outputs(o.out, "--out");
  const std::string csv_file = outputs.file("table1.csv"), md_file = outputs.file("table1.md"),
                    json_file = outputs.file("table1_summary.json"), runs_file = outputs.file("table1_runs.csv");
  const sim::MonteCarloResult result = sim::run_monte_carlo(scenario, networks, mc_options(o));

  std::ostringstream csv, md;
  csv << "sensing,network,rmse_position_m,rmse_velocity_mps\n";
  for (const sim::NetworkSummary& s : result.summaries)
    csv << sim::to_string(s.config.sensing) << ',' << sim::to_string(s.config.network) << ','
        << fmt("%.4f", s.rmse_position_m) << ',' << fmt("%.4f", s.rmse_velocity_mps) << '\n';

  // Paired per-run comparison of fixed and dynamic (same target path in run r): mean ratio and the
  // fraction of runs where dynamic wins.
  auto paired = [&](std::size_t fixed_index) {
    const auto& f = result.runs[fixed_index];
    const auto& d = result.runs[fixed_index + 1];
    int wins = 0, n = 0;
    for (std::size_t r = 0; r < f.size(); ++r) {
      if (!std::isfinite(f[r].rmse_position_m) || !std::isfinite(d[r].rmse_position_m)) continue;
      ++n;
      wins += d[r].rmse_position_m < f[r].rmse_position_m;
    }
    return std::pair<int, int>{wins, n};
  };
  md << "RMSE of target position [m] / velocity [m/s], mean over " << o.runs << " runs (+- standard error), "
     << sim::to_string(scenario.fidelity) << " mode, seed " << o.seed << "; the article's values beside ours.\n\n";
  md << "| sensing | fixed (ours) | fixed (article) | dynamic (ours) | dynamic (article) | fixed/dynamic position (ours, article) | runs dynamic < fixed |\n";
  md << "|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < 4; ++i) {
    const sim::NetworkSummary& f = result.summaries[2 * i];
    const sim::NetworkSummary& d = result.summaries[2 * i + 1];
    const auto [wins, n] = paired(2 * i);
    md << "| " << sim::to_string(kPaper[i].sensing) << " | " << fmt("%.2f", f.rmse_position_m) << " +- "
       << fmt("%.2f", f.rmse_position_sem_m) << " / " << fmt("%.3f", f.rmse_velocity_mps) << " | "
       << fmt("%.2f", kPaper[i].fixed_pos) << " / " << fmt("%.2f", kPaper[i].fixed_vel) << " | "
       << fmt("%.2f", d.rmse_position_m) << " +- " << fmt("%.2f", d.rmse_position_sem_m) << " / "
       << fmt("%.3f", d.rmse_velocity_mps) << " | " << fmt("%.2f", kPaper[i].dyn_pos) << " / "
       << fmt("%.2f", kPaper[i].dyn_vel) << " | " << fmt("%.2f", f.rmse_position_m / d.rmse_position_m) << ", "
       << fmt("%.2f", kPaper[i].fixed_pos / kPaper[i].dyn_pos) << " | " << wins << "/" << n << " |\n";
  }
  const sim::NetworkSummary& single = result.summaries.back();
  md << "\nSingle terrestrial radar, " << sim::to_string(single.config.sensing) << " sensing: "
     << fmt("%.2f", single.rmse_position_m) << " +- " << fmt("%.2f", single.rmse_position_sem_m) << " m / "
     << fmt("%.3f", single.rmse_velocity_mps) << " m/s (article: " << fmt("%.2f", kPaperSinglePos) << " m / "
     << fmt("%.2f", kPaperSingleVel) << " m/s).\n\n";
  md << "Track coverage (fraction of node-slots after the warm-up with a track) and mean NEES (6-D, 6 if consistent):\n\n";
  md << "| sensing | network | coverage | NLOS fraction | mean NEES | runs without track |\n|---|---|---|---|---|---|\n";
  for (const sim::NetworkSummary& s : result.summaries)
    md << "| " << sim::to_string(s.config.sensing) << " | " << sim::to_string(s.config.network) << " | "
       << fmt("%.3f", s.coverage) << " | " << fmt("%.3f", s.nlos_fraction) << " | " << fmt("%.2f", s.mean_nees)
       << " | " << s.runs_without_track << " |\n";
  md << "\nWall time " << fmt("%.1f", result.wall_time_s) << " s on "
     << (o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency())) << " threads.\n";

  nlohmann::json j;
  j["runs"] = o.runs;
  j["seed"] = o.seed;
  j["mode"] = sim::to_string(scenario.fidelity);
  j["wall_time_s"] = result.wall_time_s;
  j["networks"] = nlohmann::json::array();
  for (const sim::NetworkSummary& s : result.summaries) j["networks"].push_back(sim::to_json(s));
  j["scenario"] = sim::to_json(scenario);

  sim::write_text_file(csv_file, csv.str());
  sim::write_text_file(md_file, md.str());
  sim::write_text_file(json_file, j.dump(2) + "\n");
  sim::write_runs_csv(runs_file, result);
  outputs.commit();
  std::cout << md.str();
}

void run_fig4(const ReproduceOptions& o) {
  const sim::Scenario base = scenario_of(o);
  StagedOutputs outputs(o.out, "--out");
  const std::string csv_file = outputs.file("fig4.csv"), count_png = outputs.file("fig4_uav_count.png"),
                    rcs_png = outputs.file("fig4_rcs.png");
  const std::vector<sim::Sensing> kinds{sim::Sensing::kRanging, sim::Sensing::kBearing};
  std::ostringstream csv;
  csv << "study,value,sensing,rmse_position_m,rmse_position_sem_m,rmse_velocity_mps,coverage\n";
  nlohmann::json j;
  std::vector<double> counts, rcs_values{0.01, 0.1, 1.0, 10.0};
  for (int n = 2; n <= 10; ++n) counts.push_back(n);
  std::vector<sim::PlotSeries> by_count, by_rcs;
  for (sim::Sensing k : kinds) {
    by_count.push_back({std::string(sim::to_string(k)), {}});
    by_rcs.push_back({std::string(sim::to_string(k)), {}});
  }
  auto study = [&](const std::string& name, double value, sim::Scenario sc, std::vector<sim::PlotSeries>& series) {
    std::vector<sim::NetworkUnderTest> nets;
    for (sim::Sensing k : kinds) nets.push_back({sim::NetworkKind::kDynamic, k});
    std::fprintf(stderr, "%s = %g\n", name.c_str(), value);
    const sim::MonteCarloResult r = sim::run_monte_carlo(sc, nets, mc_options(o));
    for (std::size_t i = 0; i < kinds.size(); ++i) {
      const sim::NetworkSummary& s = r.summaries[i];
      csv << name << ',' << value << ',' << sim::to_string(kinds[i]) << ',' << s.rmse_position_m << ','
          << s.rmse_position_sem_m << ',' << s.rmse_velocity_mps << ',' << s.coverage << '\n';
      series[i].y.push_back(s.rmse_position_m);
    }
  };
  for (double n : counts) {
    sim::Scenario sc = base;
    sc.uavs.count = static_cast<int>(n);
    study("uav_count", n, sc, by_count);
  }
  for (double rcs : rcs_values) {
    sim::Scenario sc = base;
    sc.target.rcs_m2 = rcs;
    study("rcs_m2", rcs, sc, by_rcs);
  }
  sim::write_text_file(csv_file, csv.str());
  sim::write_line_plot_png(count_png,
                           "Dynamic network: position RMSE vs number of UAVs (" + std::to_string(o.runs) + " runs)",
                           "number of UAVs", "RMSE position (m)", counts, by_count, false);
  sim::write_line_plot_png(rcs_png,
                           "Dynamic network: position RMSE vs target RCS (" + std::to_string(o.runs) + " runs)",
                           "RCS (m^2, log scale)", "RMSE position (m)", rcs_values, by_rcs, true);
  outputs.commit();
  std::cout << csv.str();
}

}  // namespace

void register_reproduce(CLI::App& app) {
  auto o = std::make_shared<ReproduceOptions>();
  auto* cmd = app.add_subcommand("reproduce", "Reproduce the article's results: table1 (fixed vs dynamic radars) "
                                              "or fig4 (RMSE vs number of UAVs and vs RCS)");
  cmd->add_option("what", o->what, "table1 or fig4")->required()->check(CLI::IsMember({"table1", "fig4"}));
  cmd->add_option("--runs", o->runs, "Monte Carlo runs per configuration (default 100)");
  cmd->add_option("--mode", o->mode, "measurement or signal; default: the scenario's \"mode\" (measurement)");
  cmd->add_option("--seed", o->seed, "master seed")->check(non_negative_integer());
  cmd->add_option("--scenario", o->scenario, "scenario JSON (default: the built-in default scenario, "
                                             "identical to scenarios/default.json)");
  cmd->add_option("--threads", o->threads, "worker threads (default: all cores)");
  cmd->add_option("--out", o->out, "output directory")->required();
  cmd->callback([o] {
    if (o->what == "table1") run_table1(*o);
    else run_fig4(*o);
  });
}

}  // namespace drn::cli
