// drn demo: the main job on its embedded defaults, no input files needed.
//   drn demo [--out DIR] [--slots N] [--runs N]   the full network demo: the default scenario (a city, a
//       drone, six UAV radars, six fixed radars, one terrestrial radar) in SIGNAL mode, every radar
//       synthesizing its ADC frame every slot and the DSP chain measuring -> DIR/scene.png (the article's
//       Fig. 3), DIR/summary.json, DIR/runs.csv.
//   drn demo --capture [--frames N]   the single-radar path: writes the embedded radar (.cfg) and scene,
//       synthesizes a capture with `drn synth` and processes it with `drn process` (child processes of
//       this executable, exactly as a user would type them).
//   drn demo --study range-law [--frames N] --out DIR   the signal mode's range error versus distance and
//       RCS against sigma_0r d^2 / sqrt(RCS) -> DIR/signal_range_law.csv, signal_range_law_{range,rcs}.png.
//   drn demo --study modes --scenario FILE [--runs N] --out DIR   the scenario in measurement and in signal
//       mode (the scenario's sensing, dynamic network) -> DIR/signal_modes.json and the RMSE ratio.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "demo_defaults.hpp"  // generated: kDefaultRadarCfg, kDefaultScene
#include "drn/data/errors.hpp"
#include "drn/sim/monte_carlo.hpp"
#include "drn/sim/scenario.hpp"
#include "drn/sim/scene_plot.hpp"
#include "drn/sim/signal_sensor.hpp"
#include "drn/sim/signal_study.hpp"
#include "interrupt.hpp"

namespace drn::cli {

namespace {

struct DemoOptions {
  std::string out = "out/demo";
  bool capture = false;
  std::string study;
  std::string scenario;
  int frames = 0;   ///< 0: the default of the path (capture 8, range-law 200)
  int slots = 120;
  int runs = 1;
  unsigned long seed = 1;
  int threads = 2;
};

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  if (!f) throw InputError("cannot write '" + path.string() + "'");
}

// Runs this executable with `args` and returns its exit code (-1 if it could not start).
int run_self(const std::vector<std::string>& args) {
  const std::string self = std::filesystem::canonical("/proc/self/exe").string();
  std::cout << "$ drn";
  for (const auto& a : args) std::cout << ' ' << a;
  std::cout << std::endl;
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(self.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // Started through the interrupt registry: on Ctrl-C the child cleans up its own outputs first.
  InterruptRegistry* registry = interrupt_registry();
  pid_t pid = -1;
  if (registry != nullptr) {
    pid = registry->start_child(self.c_str(), argv.data());
  } else {
    pid = fork();
    if (pid == 0) {
      execv(self.c_str(), argv.data());
      _exit(127);
    }
  }
  if (pid < 0) return -1;
  int status = 0;
  pid_t reaped = -1;
  do {
    reaped = waitpid(pid, &status, 0);
  } while (reaped < 0 && errno == EINTR);
  if (registry != nullptr) {
    registry->child_ended();
    // The child was interrupted (Ctrl-C reaches the whole job): so is this process, whose own
    // signal may not have been handled yet; without this it would report the child's failure.
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 0;
    const int sig = WIFSIGNALED(status) ? WTERMSIG(status) : code > 128 ? code - 128 : 0;
    if (reaped == pid && (sig == SIGINT || sig == SIGTERM)) registry->interrupt_self(sig);
  }
  if (reaped < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void run_capture_demo(const DemoOptions& o) {
  const std::filesystem::path dir(o.out);
  prepare_output_dir(dir, "--out");
  const auto radar = dir / "radar.cfg";
  const auto scene = dir / "scene.json";
  write_file(radar, kDefaultRadarCfg);
  write_file(scene, kDefaultScene);
  const auto capture = dir / "capture.npy";
  int rc = run_self({"synth", "--radar", radar.string(), "--scene", scene.string(), "--out", capture.string(),
                     "--frames", std::to_string(o.frames > 0 ? o.frames : 8), "--seed", std::to_string(o.seed)});
  if (rc != 0) throw InputError("demo: drn synth failed with exit code " + std::to_string(rc));
  rc = run_self({"process", capture.string(), "--radar", radar.string(), "--out", (dir / "processed").string(),
                 "--threads", std::to_string(o.threads)});
  if (rc != 0) throw InputError("demo: drn process failed with exit code " + std::to_string(rc));
  std::cout << "demo: pictures in " << (dir / "processed").string()
            << "/range_doppler.png and range_azimuth.png, detections in detections.csv, truth beside "
            << capture.string() << "\n";
}

void print_summaries(const sim::Scenario& scenario, const sim::MonteCarloResult& result) {
  std::printf("%-8s %-16s %6s %11s %13s %9s %8s %10s\n", "network", "sensing", "runs", "rmse_pos_m", "rmse_vel_mps",
              "coverage", "NLOS", "ms/slot");
  for (const sim::NetworkSummary& s : result.summaries)
    std::printf("%-8s %-16s %6d %11.2f %13.3f %9.3f %8.3f %10.1f\n", sim::to_string(s.config.network),
                sim::to_string(s.config.network == sim::NetworkKind::kSingle ? scenario.single_radar.sensing : s.config.sensing),
                s.runs, s.rmse_position_m, s.rmse_velocity_mps, s.coverage, s.nlos_fraction, 1e3 * s.wall_time_per_slot_s);
}

void run_network_demo(const DemoOptions& o) {
  sim::Scenario scenario;  // the built-in default = scenarios/default.json
  scenario.fidelity = sim::Fidelity::kSignal;
  scenario.time.slots = o.slots;
  scenario.time.warmup_s = std::min(scenario.time.warmup_s, 0.5 * o.slots * scenario.time.slot_s);
  sim::validate(scenario, "drn demo");
  const std::vector<sim::NetworkUnderTest> networks{{sim::NetworkKind::kDynamic, scenario.sensing},
                                                    {sim::NetworkKind::kFixed, scenario.sensing},
                                                    {sim::NetworkKind::kSingle, scenario.sensing}};
  sim::MonteCarloOptions mc;
  mc.runs = o.runs;
  mc.seed = o.seed;
  mc.threads = o.threads;
  mc.progress = true;
  mc.traced_runs = 1;
  StagedOutputs outputs(o.out, "--out");  // made (or refused) before the runs
  const std::string summary_file = outputs.file("summary.json"), runs_file = outputs.file("runs.csv"),
                    scene_file = outputs.file("scene.png");
  std::printf("demo: default scenario in signal mode, %d slots, %d run(s): every radar synthesizes its ADC frame "
              "(%s) every slot and the DSP chain measures\n",
              o.slots, o.runs, "160 samples x 255 loops x 3 TX x 4 RX");
  const sim::MonteCarloResult result = sim::run_monte_carlo(scenario, networks, mc);
  const std::filesystem::path dir(o.out);
  nlohmann::json summary;
  summary["mode"] = "signal";
  summary["runs"] = o.runs;
  summary["seed"] = o.seed;
  summary["networks"] = nlohmann::json::array();
  for (const sim::NetworkSummary& s : result.summaries) summary["networks"].push_back(sim::to_json(s));
  summary["timing"] = {{"wall_time_s", result.wall_time_s}, {"threads", o.threads}};
  summary["scenario"] = sim::to_json(scenario);
  sim::write_text_file(summary_file, summary.dump(2) + "\n");
  sim::write_runs_csv(runs_file, result);
  std::vector<const sim::RunResult*> first;
  for (std::size_t n = 0; n < networks.size(); ++n) first.push_back(&result.runs[n][0]);
  sim::write_scene_png(scene_file, scenario, first);
  outputs.commit();
  print_summaries(scenario, result);
  std::printf("demo: %.1f s; pictures: %s (top view: buildings, radars, UAV paths, true and estimated track, NLOS "
              "marked); numbers: %s\n",
              result.wall_time_s, (dir / "scene.png").c_str(), (dir / "summary.json").c_str());
}

void run_range_law_study(const DemoOptions& o) {
  const sim::SignalSettings settings;  // the built-in signal radar
  const std::vector<double> ranges{10, 14, 20, 28, 40, 56, 71, 80, 90, 100};
  const std::vector<double> rcs{0.1, 1.0, 10.0};
  const std::vector<double> rcs_sweep{0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0};
  const int frames = o.frames > 0 ? o.frames : 200;
  StagedOutputs outputs(o.out, "--out");
  const std::filesystem::path csv_file = outputs.file("signal_range_law.csv");
  outputs.file("signal_range_law_range.png");  // written by write_range_law_outputs beside the CSV
  outputs.file("signal_range_law_rcs.png");
  const auto t0 = std::chrono::steady_clock::now();
  const sim::RangeLawStudy s = sim::run_range_law_study(settings, ranges, rcs, 30.0, rcs_sweep, frames, o.seed);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  sim::write_range_law_outputs(s, csv_file.string(), (csv_file.parent_path() / "signal_range_law").string());
  outputs.commit();
  std::printf("%8s %8s %7s %12s %12s %8s %8s\n", "range_m", "rcs_m2", "Pd", "rms_err_m", "law_m", "ratio", "Pd_law");
  for (const auto* list : {&s.versus_range, &s.versus_rcs})
    for (const sim::RangeLawPoint& p : *list)
      std::printf("%8.1f %8.3f %7.3f %12.5f %12.5f %8.3f %8.3f\n", p.range_m, p.rcs_m2,
                  static_cast<double>(p.detected) / p.frames, p.rms_error_m, p.law_sigma_m, p.rms_error_m / p.law_sigma_m,
                  p.predicted_pd);
  std::printf("sigma_0r = %.3g m (1 m, 1 m^2); fitted slope vs distance %.3f over %d points with Pd >= 0.9 "
              "(law: 2); slope vs RCS at %.0f m %.3f (law: -0.5); 0.1 m^2: Pd 0.9 at %.1f m, Pd 0.5 at %.1f m\n",
              s.sigma_0r_m, s.slope, s.slope_points, s.rcs_range_m, s.rcs_slope, s.pd90_range_m_at_0p1,
              s.pd50_range_m_at_0p1);
  const int n_frames = static_cast<int>((s.versus_range.size() + s.versus_rcs.size()) * frames);
  std::printf("%d frames in %.1f s wall (%.2f ms per frame, synthesize + process); wrote %s/signal_range_law.csv, "
              "signal_range_law_range.png, signal_range_law_rcs.png\n",
              n_frames, wall, 1e3 * wall / n_frames, o.out.c_str());
}

void run_modes_study(const DemoOptions& o) {
  if (o.scenario.empty()) throw InputError("--study modes needs --scenario FILE.json (e.g. scenarios/signal_matched.json)");
  require_input_file(o.scenario, "--scenario");
  sim::Scenario base = sim::load_scenario(o.scenario);
  StagedOutputs outputs(o.out, "--out");
  const std::string modes_file = outputs.file("signal_modes.json");
  const std::vector<sim::NetworkUnderTest> networks{{sim::NetworkKind::kDynamic, base.sensing}};
  sim::MonteCarloOptions mc;
  mc.runs = o.runs;
  mc.seed = o.seed;
  mc.threads = o.threads;
  mc.progress = true;
  nlohmann::json out;
  out["scenario_file"] = o.scenario;
  out["runs"] = o.runs;
  out["seed"] = o.seed;
  double rmse[2] = {0, 0}, sem[2] = {0, 0};
  std::vector<double> per_run_rmse[2];
  for (int m = 0; m < 2; ++m) {
    sim::Scenario s = base;
    s.fidelity = m == 0 ? sim::Fidelity::kMeasurement : sim::Fidelity::kSignal;
    const sim::MonteCarloResult r = sim::run_monte_carlo(s, networks, mc);
    std::printf("mode %s:\n", sim::to_string(s.fidelity));
    print_summaries(s, r);
    rmse[m] = r.summaries[0].rmse_position_m;
    sem[m] = r.summaries[0].rmse_position_sem_m;
    out[sim::to_string(s.fidelity)] = sim::to_json(r.summaries[0]);
    nlohmann::json per_run = nlohmann::json::array();
    for (const sim::RunResult& run : r.runs[0]) {
      per_run.push_back(run.rmse_position_m);
      per_run_rmse[m].push_back(run.rmse_position_m);
    }
    out[std::string(sim::to_string(s.fidelity)) + "_per_run_rmse_position_m"] = per_run;
    for (const sim::RunResult& run : r.runs[0]) std::printf(" %.2f", run.rmse_position_m);
    std::printf("  <- per-run position RMSE (m)\n");
  }
  // Paired by run (same seed: same target path and UAV starts in both modes): the mean difference and
  // its standard error give the ratio's uncertainty without the between-run spread.
  double dsum = 0.0, d2 = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < per_run_rmse[0].size(); ++i) {
    if (!std::isfinite(per_run_rmse[0][i]) || !std::isfinite(per_run_rmse[1][i])) continue;
    const double d = per_run_rmse[1][i] - per_run_rmse[0][i];
    dsum += d;
    d2 += d * d;
    ++n;
  }
  const double dmean = n > 0 ? dsum / n : std::nan("");
  const double dsem = n > 1 ? std::sqrt((d2 / n - dmean * dmean) * n / (n - 1) / n) : std::nan("");
  out["paired_runs"] = n;
  out["paired_mean_difference_m"] = dmean;
  out["paired_difference_sem_m"] = dsem;
  std::printf("paired over %d runs: signal - measurement = %.3f +- %.3f m (1 + %.3f +- %.3f of the measurement RMSE)\n", n,
              dmean, dsem, dmean / rmse[0], dsem / rmse[0]);
  const double ratio = rmse[1] / rmse[0];
  // Standard error of the ratio by first-order propagation of the two means' standard errors.
  const double ratio_sem = ratio * std::sqrt(std::pow(sem[0] / rmse[0], 2) + std::pow(sem[1] / rmse[1], 2));
  out["rmse_ratio_signal_over_measurement"] = ratio;
  out["rmse_ratio_sem"] = ratio_sem;
  // The per-run RMSE is heavy-tailed (a run that loses the range-only track scores metres where the
  // others score centimetres), so the mean rests on a few runs. The median per-run RMSE (the typical
  // run) is reported beside it with a bootstrap 95 % interval of its ratio over the paired runs
  // (fixed seed: the study stays deterministic). A verdict is "inside"/"outside" the 25 % band only
  // when the whole 95 % interval is; otherwise "not resolved" at this number of runs.
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t k = v.size() / 2;
    return v.empty() ? std::nan("") : (v.size() % 2 ? v[k] : 0.5 * (v[k - 1] + v[k]));
  };
  std::vector<double> pm, ps;  // paired finite runs
  for (std::size_t i = 0; i < per_run_rmse[0].size() && i < per_run_rmse[1].size(); ++i)
    if (std::isfinite(per_run_rmse[0][i]) && std::isfinite(per_run_rmse[1][i])) {
      pm.push_back(per_run_rmse[0][i]);
      ps.push_back(per_run_rmse[1][i]);
    }
  const double median_ratio = median(ps) / median(pm);
  auto mean = [](const std::vector<double>& v) {
    double sum = 0.0;
    for (double x : v) sum += x;
    return v.empty() ? std::nan("") : sum / static_cast<double>(v.size());
  };
  // The ratio of means with a paired bootstrap interval: resampling whole runs keeps each run's two
  // modes together (same target path and UAV starts), which the first-order interval above ignores.
  std::vector<double> boot_mean;
  std::vector<double> boot;
  if (!pm.empty()) {
    std::mt19937_64 rng(20261214);
    std::uniform_int_distribution<std::size_t> pick(0, pm.size() - 1);
    std::vector<double> bm(pm.size()), bs(pm.size());
    for (int b = 0; b < 4000; ++b) {
      for (std::size_t i = 0; i < pm.size(); ++i) {
        const std::size_t j = pick(rng);
        bm[i] = pm[j];
        bs[i] = ps[j];
      }
      boot.push_back(median(bs) / median(bm));
      boot_mean.push_back(mean(bs) / mean(bm));
    }
    std::sort(boot.begin(), boot.end());
    std::sort(boot_mean.begin(), boot_mean.end());
  }
  // The 2.5 % and 97.5 % order statistics of a sorted bootstrap sample (NaN if empty).
  auto interval_95 = [](const std::vector<double>& sorted) {
    if (sorted.empty()) return std::pair<double, double>{std::nan(""), std::nan("")};
    return std::pair<double, double>{sorted[static_cast<std::size_t>(0.025 * sorted.size())],
                                     sorted[static_cast<std::size_t>(0.975 * sorted.size()) - 1]};
  };
  const auto [mean_lo, mean_hi] = interval_95(boot_mean);
  const auto [med_lo, med_hi] = interval_95(boot);
  auto verdict = [](double lo, double hi) {
    if (!(lo == lo) || !(hi == hi)) return "not resolved";
    if (lo >= 0.75 && hi <= 1.25) return "inside";
    if (hi < 0.75 || lo > 1.25) return "outside";
    return "not resolved";
  };
  const char* mean_verdict = verdict(mean_lo, mean_hi);
  const char* median_verdict = verdict(med_lo, med_hi);
  out["median_rmse_position_m"] = {{"measurement", median(pm)}, {"signal", median(ps)}};
  out["median_ratio_signal_over_measurement"] = median_ratio;
  out["median_ratio_bootstrap_95"] = {med_lo, med_hi};
  out["mean_ratio_bootstrap_95"] = {mean_lo, mean_hi};
  out["verdict_25_percent_band"] = {{"mean", mean_verdict}, {"median", median_verdict}};
  sim::write_text_file(modes_file, out.dump(2) + "\n");
  outputs.commit();
  std::printf("position RMSE: measurement %.3f +- %.3f m, signal %.3f +- %.3f m, ratio of means %.3f +- %.3f, "
              "paired bootstrap 95 %% [%.3f, %.3f] (vs the 25 %% band: %s); medians %.3f / %.3f m, ratio %.3f, "
              "bootstrap 95 %% [%.3f, %.3f] (%s); wrote %s/signal_modes.json\n",
              rmse[0], sem[0], rmse[1], sem[1], ratio, ratio_sem, mean_lo, mean_hi, mean_verdict, median(pm), median(ps),
              median_ratio, med_lo, med_hi, median_verdict, o.out.c_str());
}

void run_demo(const DemoOptions& o) {
  // Options of another path would be ignored without a word: refused instead.
  if (o.capture && !o.study.empty()) throw InputError("--capture and --study " + o.study + " exclude each other");
  if (!o.scenario.empty() && o.study != "modes") throw InputError("--scenario is used only by --study modes");
  if (o.capture) return run_capture_demo(o);
  if (o.study == "range-law") return run_range_law_study(o);
  if (o.study == "modes") return run_modes_study(o);
  if (!o.study.empty()) throw InputError("--study '" + o.study + "': expected range-law or modes");
  run_network_demo(o);
}

}  // namespace

void register_demo(CLI::App& app) {
  auto opts = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand("demo", "The full network demo on the embedded default scenario in signal mode (no "
                                         "input needed); --capture: one radar's capture synthesized and processed; "
                                         "--study range-law|modes: the signal mode's measured studies");
  cmd->add_option("--out", opts->out, "Output directory")->capture_default_str();
  cmd->add_flag("--capture", opts->capture, "Synthesize the embedded scene to a capture and process it (single radar)");
  cmd->add_option("--study", opts->study, "range-law (range error vs distance and RCS) or modes (measurement vs signal)");
  cmd->add_option("--scenario", opts->scenario, "Scenario for --study modes");
  cmd->add_option("--frames", opts->frames, "Frames (--capture: 8, --study range-law: 200 per point)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--slots", opts->slots, "Slots of the network demo")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_option("--runs", opts->runs, "Monte Carlo runs (network demo, --study modes)")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--seed", opts->seed, "Seed")->check(non_negative_integer())->capture_default_str();
  cmd->add_option("--threads", opts->threads, "Worker threads")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->callback([opts] { run_demo(*opts); });
}

}  // namespace drn::cli
