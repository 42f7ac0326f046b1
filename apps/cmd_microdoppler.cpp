// drn microdoppler: synthetic micro-Doppler dwells, the cv::ml classifier and spectrograms.
//   drn microdoppler synth --class drone|bird|person|none --out FILE(.bin|.npy) [--radar CFG] [--seed S] [--snr-db X]
//   drn microdoppler train --out MODEL.yml [--dwells N] [--seed S] [--kind rtrees|svm]
//   drn microdoppler eval --model MODEL.yml [--dwells N] [--seed S] [--snr-db X]
//                         [--snr-sweep CSV [--plot PNG]]
//   drn microdoppler classify INPUT --radar CFG [--board NAME] --model MODEL.yml --out DIR
//   drn microdoppler rotor-study [--dwells N] [--seed S] [--snr-db X | --snr-min A --snr-max B] [--csv FILE]
// train/eval use the built-in profile (configs/microdoppler_50khz.cfg) unless --radar is given.
// eval prints the confusion matrix and a last line accuracy=A; classify writes DIR/spectrogram.png
// and prints a last line class=NAME probability=P.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "drn/data/capture.hpp"
#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"
#include "drn/microdoppler/classifier.hpp"
#include "drn/microdoppler/dwell.hpp"
#include "drn/microdoppler/features.hpp"
#include "drn/microdoppler/spectrogram.hpp"
#include "drn/microdoppler/study.hpp"

namespace drn::cli {
namespace {

namespace fs = std::filesystem;

struct CommonOptions {
  std::string radar, board;
  std::uint64_t seed = 1;
  std::size_t dwells = 0;
  std::optional<double> snr_db;
  int threads = 1;
};

RadarConfig radar_of(const CommonOptions& o) {
  if (o.radar.empty()) {
    if (!o.board.empty()) throw InputError("--board needs --radar");
    return default_micro_doppler_radar();
  }
  return load_radar(o.radar, o.board.empty() ? std::optional<std::string>{} : std::optional<std::string>{o.board});
}

/// Adds --radar, --board, --seed (returned), --threads and optionally --snr-db.
CLI::Option* add_common(CLI::App* cmd, CommonOptions& o, bool with_snr, const std::string& seed_help) {
  cmd->add_option("--radar", o.radar, "radar profile (.cfg or .json; default: built-in configs/microdoppler_50khz.cfg)");
  cmd->add_option("--board", o.board, "antenna geometry preset");
  CLI::Option* seed = cmd->add_option("--seed", o.seed, seed_help)->check(non_negative_integer());
  cmd->add_option("--threads", o.threads, "worker threads (result independent of it)")->check(integer_range(1, 256));
  if (with_snr) cmd->add_option("--snr-db", o.snr_db, "fixed dwell SNR (dB per range-compressed slow-time sample)");
  return seed;
}

// The dwell SNRs the generator is asked for (dB per range-compressed slow-time sample): NaN or
// infinity otherwise reach it as an invalid amplitude ("scaled source: needs a factor >= 0"), and
// beyond +-100 dB the float dwell is all clipping or all noise.
constexpr double kSnrMinDb = -100.0, kSnrMaxDb = 100.0;
void check_snr(double v, const std::string& option) { require_finite_in(v, kSnrMinDb, kSnrMaxDb, option, "dB"); }

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

/// Rotor-rate errors of the drone dwells of a study: all, and those whose rotor lines are resolved
/// (features.hpp criterion).
void print_rotor_summary(const LabelledDwells& d, const SlowTimeGeometry& g) {
  int n_all = 0, ok_all = 0, n_resolved = 0, ok_resolved = 0, blades_right = 0;
  for (std::size_t i = 0; i < d.labels.size(); ++i) {
    if (d.labels[i] != TargetClass::kDrone) continue;
    const RotorEstimate& r = d.rotors[i];
    const DwellTruth& t = d.truths[i];
    const double e = r.rotor_rate_hz > 0 ? std::abs(r.rotor_rate_hz - t.rotor_rate_hz) / t.rotor_rate_hz : 1.0;
    ++n_all;
    ok_all += e <= 0.05;
    if (rotor_line_resolution(t.rotor_rate_hz, t.blades, t.blade_length_m, t.blade_snr_db, g).resolved) {
      ++n_resolved;
      ok_resolved += e <= 0.05;
      blades_right += r.blade_count == t.blades;
    }
  }
  if (n_all == 0) return;
  std::cout << "rotor rate: within 5 % for " << ok_resolved << " of the " << n_resolved
            << " drones with resolved rotor lines (" << ok_all << " of all " << n_all << "); blade count right for "
            << blades_right << " of " << n_resolved << "\n";
}

// ---------------------------------------------------------------- synth

struct SynthArgs {
  CommonOptions common;
  std::string target_class = "drone", out;
  double snr = 15.0;
  bool equal_rotors = false, no_clutter = false;
  int blades = 0;
};

void run_synth(const SynthArgs& a) {
  check_snr(a.snr, "--snr-db");
  const RadarConfig radar = radar_of(a.common);
  const TargetClass cls = parse_class_name(a.target_class);
  capture_format_from_path(a.out);
  check_output_file(a.out, "--out", {a.common.radar});
  if (a.blades != 0 && cls != TargetClass::kDrone)
    throw InputError("--blades applies to --class drone, not " + a.target_class);
  micro_doppler_geometry(radar);  // refuse profiles that cannot show micro-motion before writing
  DwellGenerator gen(radar);
  DwellOptions opt;
  opt.snr_db = a.snr;
  opt.equal_rotor_rates = a.equal_rotors;
  opt.clutter = !a.no_clutter;
  if (a.blades != 0) {
    if (a.blades != 2 && a.blades != 3) throw InputError("--blades " + std::to_string(a.blades) + ": expected 2 or 3");
    opt.blades = a.blades;
  }
  DwellTruth truth;
  const Scene scene = gen.make_scene(cls, opt, a.common.seed, &truth);
  FrameCube cube;
  gen.synthesize(scene, a.common.seed, cube);
  auto writer = create_capture(a.out, radar);
  writer->write_frame(cube);
  writer->commit();
  std::cout << "wrote 1 dwell to " << a.out << "\n"
            << "truth: class=" << class_name(truth.target_class) << " range_m=" << truth.range_m
            << " radial_velocity_mps=" << truth.radial_velocity_mps << " snr_db=" << truth.snr_db;
  if (cls == TargetClass::kDrone) {
    std::cout << " rotors=" << truth.rotors << " blades=" << truth.blades << " rotor_rate_hz=" << truth.rotor_rate_hz
              << " tip_speed_mps=" << truth.tip_speed_mps;
  }
  if (cls == TargetClass::kBird) std::cout << " wingbeat_hz=" << truth.wingbeat_hz;
  if (cls == TargetClass::kPerson) std::cout << " cadence_steps_per_s=" << truth.cadence_steps_per_s;
  std::cout << "\n";
}

// ---------------------------------------------------------------- train

struct TrainArgs {
  CommonOptions common;
  std::string out, kind = "rtrees";
};

void run_train(TrainArgs a) {
  if (a.common.dwells == 0) a.common.dwells = 2000;
  const RadarConfig radar = radar_of(a.common);
  const ModelKind kind = parse_model_kind(a.kind);
  if (fs::path(a.out).has_parent_path() && !fs::is_directory(fs::path(a.out).parent_path())) {
    throw InputError("--out " + a.out + ": directory " + fs::path(a.out).parent_path().string() + " does not exist");
  }
  check_output_file(a.out, "--out", {a.common.radar});
  StudySpec spec;
  spec.seed = a.common.seed;
  spec.dwells = a.common.dwells;
  spec.threads = a.common.threads;
  const auto t0 = std::chrono::steady_clock::now();
  const LabelledDwells d = generate_labelled_dwells(radar, spec);
  const auto t1 = std::chrono::steady_clock::now();
  MicroDopplerClassifier model = MicroDopplerClassifier::train(d.features, d.labels, kind, a.common.seed);
  const auto t2 = std::chrono::steady_clock::now();
  std::string provenance = "drn microdoppler train --dwells " + std::to_string(spec.dwells) + " --seed " +
                           std::to_string(spec.seed) + " --kind " + a.kind;
  if (!a.common.radar.empty()) provenance += " --radar " + a.common.radar;
  provenance += "; dwell SNR uniform in [-5, 25] dB; radar " + radar.source;
  model.set_provenance(provenance);
  model.save(a.out);
  const ConfusionMatrix cm = evaluate(model, d);
  std::cout << "trained " << a.kind << " on " << spec.dwells << " dwells (seed " << spec.seed << ") of " << radar.source
            << "\n"
            << fmt("synthesis %.1f ms/dwell, spectrogram+features %.1f ms/dwell; ", d.synth_ms_per_dwell,
                   d.features_ms_per_dwell)
            << fmt("generation %.1f s, training %.2f s\n", std::chrono::duration<double>(t1 - t0).count(),
                   std::chrono::duration<double>(t2 - t1).count())
            << fmt("training-set accuracy %.4f (not a held-out figure; use eval)\n", cm.accuracy())
            << "wrote " << a.out << "\n";
}

// ---------------------------------------------------------------- eval

struct EvalArgs {
  CommonOptions common;
  std::string model, sweep_csv, plot_png;
  double sweep_lo = -5, sweep_hi = 25, sweep_step = 2.5;
};

void run_eval(EvalArgs a) {
  if (a.common.dwells == 0) a.common.dwells = 400;
  if (a.common.snr_db) check_snr(*a.common.snr_db, "--snr-db");
  if (!a.sweep_csv.empty()) {
    check_snr(a.sweep_lo, "--snr-min");
    check_snr(a.sweep_hi, "--snr-max");
    require_finite_in(a.sweep_step, 1e-3, kSnrMaxDb - kSnrMinDb, "--snr-step", "dB");
    if (a.sweep_hi < a.sweep_lo) throw InputError("--snr-max must be >= --snr-min");
    if ((a.sweep_hi - a.sweep_lo) / a.sweep_step > 1000)
      throw InputError("--snr-min/--snr-max/--snr-step: the sweep has more than 1000 points; expected a coarser step");
    check_output_file(a.sweep_csv, "--snr-sweep", {a.model, a.common.radar});
    if (!a.plot_png.empty()) check_output_file(a.plot_png, "--plot", {a.model, a.common.radar, a.sweep_csv});
  }
  const RadarConfig radar = radar_of(a.common);
  require_input_file(a.model, "--model");
  const MicroDopplerClassifier model = MicroDopplerClassifier::load(a.model);
  StudySpec spec;
  spec.seed = a.common.seed;
  spec.dwells = a.common.dwells;
  spec.threads = a.common.threads;
  if (a.sweep_csv.empty()) {
    if (!a.plot_png.empty()) throw InputError("--plot needs --snr-sweep");
    spec.snr_db = a.common.snr_db;
    if (!spec.snr_db) {
      spec.snr_lo_db = 10.0;
      spec.snr_hi_db = 25.0;
    }
    const LabelledDwells d = generate_labelled_dwells(radar, spec);
    const ConfusionMatrix cm = evaluate(model, d);
    std::cout << "model " << a.model << " (" << model_kind_name(model.kind()) << "), " << spec.dwells
              << " dwells of seed " << spec.seed << " on " << radar.source << ", SNR "
              << (spec.snr_db ? fmt("%g dB", *spec.snr_db) : fmt("uniform in [%g, %g] dB", spec.snr_lo_db, spec.snr_hi_db))
              << "\n"
              << fmt("synthesis %.1f ms/dwell, spectrogram+features %.1f ms/dwell\n", d.synth_ms_per_dwell,
                     d.features_ms_per_dwell)
              << cm.format();
    print_rotor_summary(d, micro_doppler_geometry(radar));
    std::cout << fmt("accuracy=%.4f\n", cm.accuracy());
    return;
  }
  if (a.common.snr_db) throw InputError("--snr-db and --snr-sweep exclude each other");
  if (!(a.sweep_step > 0) || a.sweep_hi < a.sweep_lo) throw InputError("--snr-step must be > 0 and --snr-max >= --snr-min");
  std::vector<AccuracyPoint> curve;
  std::ostringstream csv;
  csv << "snr_db,accuracy,ci95_lo,ci95_hi,dwells,recall_drone,recall_bird,recall_person,recall_none\n";
  ConfusionMatrix all;
  for (double snr = a.sweep_lo; snr <= a.sweep_hi + 1e-9; snr += a.sweep_step) {
    spec.snr_db = snr;  // same seeds at every SNR: paired scenes, only the SNR changes
    const LabelledDwells d = generate_labelled_dwells(radar, spec);
    const ConfusionMatrix cm = evaluate(model, d);
    AccuracyPoint p;
    p.snr_db = snr;
    p.accuracy = cm.accuracy();
    p.dwells = cm.total();
    int right = 0;
    for (int c = 0; c < kTargetClassCount; ++c) {
      right += cm.counts[c][c];
      for (int j = 0; j < kTargetClassCount; ++j) all.counts[c][j] += cm.counts[c][j];
    }
    wilson_interval(right, p.dwells, p.ci_lo, p.ci_hi);
    curve.push_back(p);
    csv << fmt("%g,%.4f,%.4f,", snr, p.accuracy, p.ci_lo) << fmt("%.4f,", p.ci_hi) << p.dwells;
    for (int c = 0; c < kTargetClassCount; ++c) {
      int row = 0;
      for (int j = 0; j < kTargetClassCount; ++j) row += cm.counts[c][j];
      csv << fmt(",%.4f", row > 0 ? static_cast<double>(cm.counts[c][c]) / row : 0.0);
    }
    csv << "\n";
    std::cout << fmt("snr_db=%g accuracy=%.4f (95 %% interval %.3f..", snr, p.accuracy, p.ci_lo)
              << fmt("%.3f), ", p.ci_hi) << p.dwells << " dwells\n" << std::flush;
  }
  {
    const fs::path tmp = a.sweep_csv + ".partial";
    std::ofstream f(tmp);
    f << csv.str();
    f.close();
    if (!f) throw InputError("cannot write " + a.sweep_csv);
    fs::rename(tmp, a.sweep_csv);
  }
  if (!a.plot_png.empty()) {
    write_accuracy_curve_png(a.plot_png, curve,
                             "micro-Doppler accuracy vs SNR (" + std::to_string(spec.dwells) + " dwells per point, seed " +
                                 std::to_string(spec.seed) + ")");
  }
  std::cout << "wrote " << a.sweep_csv << (a.plot_png.empty() ? "" : " and " + a.plot_png) << "\n"
            << "all SNRs pooled:\n" << all.format() << fmt("accuracy=%.4f\n", all.accuracy());
}

// ---------------------------------------------------------------- rotor-study

struct RotorStudyArgs {
  CommonOptions common;
  std::string csv;
  double snr_lo = 10, snr_hi = 25;
  bool equal_rotors = false;
};

void run_rotor_study_cmd(RotorStudyArgs a) {
  if (a.common.dwells == 0) a.common.dwells = 200;
  const RadarConfig radar = radar_of(a.common);
  StudySpec spec;
  spec.seed = a.common.seed;
  spec.dwells = a.common.dwells;
  spec.threads = a.common.threads;
  spec.snr_db = a.common.snr_db;
  spec.snr_lo_db = a.snr_lo;
  spec.snr_hi_db = a.snr_hi;
  spec.options.equal_rotor_rates = a.equal_rotors;
  if (spec.snr_db) {
    check_snr(*spec.snr_db, "--snr-db");
  } else {
    check_snr(a.snr_lo, "--snr-min");
    check_snr(a.snr_hi, "--snr-max");
    if (!(a.snr_hi >= a.snr_lo)) throw InputError("--snr-max must be >= --snr-min");
  }
  if (!a.csv.empty()) check_output_file(a.csv, "--csv", {a.common.radar});
  const SlowTimeGeometry g = micro_doppler_geometry(radar);
  const std::vector<RotorTrial> trials = run_rotor_study(radar, spec);
  std::ostringstream csv;
  csv << "index,seed,snr_db,blade_snr_db,line_snr_db,rotors,blades,rotor_rate_hz,rate_spread,blade_length_m,"
         "tip_speed_mps,tip_over_vmax,radial_velocity_mps,resolved,est_rate_hz,est_blades,line_spacing_hz,"
         "flash_period_s,periodicity,sign_overlap_ratio,odd_even_ratio,odd_even_band_ratio,half_flash,rate_error\n";
  int resolved = 0, within = 0, blades_right = 0, within_all = 0;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const RotorTrial& t = trials[i];
    const bool ok = t.rate_error <= 0.05;
    within_all += ok;
    if (t.resolution.resolved) {
      ++resolved;
      within += ok;
      blades_right += t.estimate.blade_count == t.truth.blades;
    }
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%zu,%llu,%.2f,%.2f,%.2f,%d,%d,%.3f,%.4f,%.4f,%.2f,%.3f,%.3f,%d,%.3f,%d,%.3f,%.6f,%.3f,%.4f,%.4f,%.4f,%.4f,%.4f\n", i,
                  static_cast<unsigned long long>(t.seed), t.truth.snr_db, t.truth.blade_snr_db, t.resolution.line_snr_db,
                  t.truth.rotors, t.truth.blades, t.truth.rotor_rate_hz, t.truth.rotor_rate_spread, t.truth.blade_length_m,
                  t.truth.tip_speed_mps, t.truth.tip_speed_mps / g.max_velocity_mps, t.truth.radial_velocity_mps,
                  t.resolution.resolved ? 1 : 0, t.estimate.rotor_rate_hz, t.estimate.blade_count,
                  t.estimate.line_spacing_hz, t.estimate.flash_period_s, t.estimate.periodicity,
                  t.estimate.sign_overlap_ratio, t.estimate.odd_even_ratio, t.estimate.odd_even_band_ratio,
                  t.estimate.half_flash_correlation, t.rate_error);
    csv << buf;
  }
  if (!a.csv.empty()) {
    const fs::path tmp = a.csv + ".partial";
    std::ofstream f(tmp);
    f << csv.str();
    f.close();
    if (!f) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError("cannot write " + a.csv);
    }
    fs::rename(tmp, a.csv);
  }
  double lo = 0, hi = 1;
  wilson_interval(within, resolved, lo, hi);
  std::cout << trials.size() << " drones of seed " << spec.seed << " on " << radar.source << ", SNR "
            << (spec.snr_db ? fmt("%g dB", *spec.snr_db) : fmt("uniform in [%g, %g] dB", spec.snr_lo_db, spec.snr_hi_db))
            << (a.equal_rotors ? ", rotors at one rate" : ", rotors within +-3 %") << "\n"
            << resolved << " with resolved rotor lines (features.hpp criterion)\n"
            << "within 5 %: " << within << " of " << resolved << " resolved"
            << fmt(" (95 %% Wilson interval %.3f..%.3f); ", lo, hi) << within_all << " of " << trials.size() << " overall\n"
            << "blade count right: " << blades_right << " of " << resolved << " resolved\n"
            << (a.csv.empty() ? "" : "wrote " + a.csv + "\n")
            << fmt("rotor_within_5pct=%.4f\n", resolved > 0 ? static_cast<double>(within) / resolved : 0.0);
}

// ---------------------------------------------------------------- classify

struct ClassifyArgs {
  std::string input, radar, board, model, out;
  std::size_t frame = 0;
  bool unsigned_words = false;
};

void run_classify(const ClassifyArgs& a) {
  const RadarConfig radar = load_radar(a.radar, a.board.empty() ? std::optional<std::string>{} : std::optional<std::string>{a.board});
  FeatureExtractor extractor(radar);  // refuses a profile that cannot show micro-motion
  require_input_file(a.model, "--model");
  const MicroDopplerClassifier model = MicroDopplerClassifier::load(a.model);
  CaptureOptions copt;
  copt.reinterpret_unsigned = a.unsigned_words;
  auto reader = open_capture(a.input, radar, copt);
  if (a.frame >= reader->frame_count()) {
    throw InputError(a.input + ": frame " + std::to_string(a.frame) + " asked for, the capture holds " +
                     std::to_string(reader->frame_count()) + " frames");
  }
  prepare_output_dir(a.out, "--out");
  check_output_file(fs::path(a.out) / "spectrogram.png", "--out");
  FrameCube cube;
  reader->read_frame(a.frame, cube);
  const auto t0 = std::chrono::steady_clock::now();
  const DwellFeatures& f = extractor.run(cube);
  const Prediction p = model.predict(f.values);
  const auto t1 = std::chrono::steady_clock::now();
  const Spectrogram& s = extractor.spectrogram();
  const fs::path png = fs::path(a.out) / "spectrogram.png";
  write_spectrogram_png(png, s,
                        "Micro-Doppler, frame " + std::to_string(a.frame) + " of " + fs::path(a.input).filename().string() +
                            fmt(": target at %.2f m", s.target_range_m) + " (" +
                            std::to_string(s.range_bins_summed) + " range bins)");
  const SlowTimeGeometry& g = extractor.geometry();
  std::cout << "dwell: " << g.samples << " slow-time samples at " << fmt("%.4g kHz", 1e-3 / g.interval_s) << " ("
            << fmt("%.4g s, +-%.3g m/s", g.dwell_s, g.max_velocity_mps) << "), STFT "
            << g.window_samples << " samples hop " << g.hop_samples << "\n"
            << fmt("strongest moving target: range %.2f m", s.target_range_m) << " (bin " << s.target_range_bin << "), "
            << fmt("body velocity %.2f m/s, %.1f dB above the median range bin\n", f.body_velocity_mps, s.target_to_median_db);
  for (std::size_t i = 0; i < kFeatureCount; ++i) {
    std::cout << "  " << feature_names()[i] << " = " << f.values[i] << "\n";
  }
  if (p.target_class == TargetClass::kDrone && f.rotor.flash_period_s > 0) {
    std::cout << fmt("rotor: flash period %.3f ms, ", 1e3 * f.rotor.flash_period_s) << "blades " << f.rotor.blade_count << ", "
              << fmt("rotor rate %.1f rev/s (%.0f RPM)\n", f.rotor.rotor_rate_hz, 60 * f.rotor.rotor_rate_hz);
  }
  std::cout << "wrote " << png.string() << fmt("; classification %.2f ms\n", std::chrono::duration<double, std::milli>(t1 - t0).count());
  std::cout << "class=" << class_name(p.target_class) << fmt(" probability=%.3f\n", p.probability);
}

}  // namespace

void register_microdoppler(CLI::App& app) {
  auto* md = app.add_subcommand("microdoppler", "Micro-Doppler: synthetic dwells, classifier training and evaluation, "
                                                "spectrogram and class of the strongest moving target of a capture");
  md->require_subcommand(1);

  auto sa = std::make_shared<SynthArgs>();
  auto* synth = md->add_subcommand("synth", "Synthesize one micro-Doppler dwell (one frame) of a random target");
  add_common(synth, sa->common, false, "seed of the scene and the noise (default 1)");
  synth->add_option("--class", sa->target_class, "drone, bird, person or none")->required();
  synth->add_option("--out", sa->out, "output capture (.bin or .npy)")->required();
  synth->add_option("--snr-db", sa->snr, "dwell SNR (dB per range-compressed slow-time sample), default 15");
  synth->add_flag("--equal-rotors", sa->equal_rotors, "all rotors of a drone at one rate");
  synth->add_option("--blades", sa->blades, "force the blade count of a drone (2 or 3)");
  synth->add_flag("--no-clutter", sa->no_clutter, "no static or swaying clutter");
  synth->callback([sa] { run_synth(*sa); });

  auto ta = std::make_shared<TrainArgs>();
  auto* train = md->add_subcommand("train", "Train the classifier on synthetic dwells (random parameters, SNR -5..25 dB)");
  add_common(train, ta->common, false, "study seed (default 1; dwell i uses seed hash(S, i))");
  train->add_option("--out", ta->out, "model file (.yml)")->required();
  train->add_option("--dwells", ta->common.dwells, "number of dwells (default 2000)")->check(integer_range(1, 10000000));
  train->add_option("--kind", ta->kind, "rtrees (default) or svm");
  train->callback([ta] { run_train(*ta); });

  auto ea = std::make_shared<EvalArgs>();
  auto* eval = md->add_subcommand("eval", "Confusion matrix and accuracy on fresh dwells (default seed 1000, SNR 10..25 dB)");
  ea->common.seed = 1000;  // not the training default: held-out dwells unless asked otherwise
  add_common(eval, ea->common, true, "study seed (default 1000; dwell i uses seed hash(S, i))");
  eval->add_option("--model", ea->model, "model file from drn microdoppler train")->required();
  eval->add_option("--dwells", ea->common.dwells, "number of dwells (default 400; per SNR with --snr-sweep)")
      ->check(integer_range(1, 10000000));
  eval->add_option("--snr-sweep", ea->sweep_csv, "accuracy versus SNR to this CSV (--snr-min..--snr-max step --snr-step)");
  eval->add_option("--snr-min", ea->sweep_lo, "sweep start (dB, default -5)");
  eval->add_option("--snr-max", ea->sweep_hi, "sweep end (dB, default 25)");
  eval->add_option("--snr-step", ea->sweep_step, "sweep step (dB, default 2.5)");
  eval->add_option("--plot", ea->plot_png, "PNG plot of the sweep");
  eval->callback([ea] { run_eval(*ea); });

  auto ra = std::make_shared<RotorStudyArgs>();
  auto* rs = md->add_subcommand("rotor-study", "Rotor rate and blade count of random drones against the truth "
                                               "(fraction within 5 % among those with resolved rotor lines)");
  ra->common.seed = 3000;
  add_common(rs, ra->common, true, "study seed (default 3000; drone i uses seed hash(S, i))");
  rs->add_option("--dwells", ra->common.dwells, "number of drones (default 200)")->check(integer_range(1, 10000000));
  rs->add_option("--snr-min", ra->snr_lo, "SNR range start (dB, default 10)");
  rs->add_option("--snr-max", ra->snr_hi, "SNR range end (dB, default 25)");
  rs->add_flag("--equal-rotors", ra->equal_rotors, "all rotors of a drone at one rate (else within +-3 %)");
  rs->add_option("--csv", ra->csv, "one line per drone: truth, resolution criterion, estimate");
  rs->callback([ra] { run_rotor_study_cmd(*ra); });

  auto ca = std::make_shared<ClassifyArgs>();
  auto* cl = md->add_subcommand("classify", "Spectrogram and class of the strongest moving target of a dwell");
  cl->add_option("input", ca->input, "capture (.bin or .npy)")->required();
  cl->add_option("--radar", ca->radar, "radar configuration of the capture (.cfg or .json)")->required();
  cl->add_option("--board", ca->board, "antenna geometry preset");
  cl->add_option("--model", ca->model, "model file from drn microdoppler train")->required();
  cl->add_option("--out", ca->out, "output directory (spectrogram.png)")->required();
  cl->add_option("--frame", ca->frame, "frame of the capture to use as the dwell (default 0)")
      ->check(non_negative_integer());
  cl->add_flag("--unsigned-words", ca->unsigned_words, ".npy holds unsigned 16-bit words: reinterpret as int16");
  cl->callback([ca] { run_classify(*ca); });
}

}  // namespace drn::cli
