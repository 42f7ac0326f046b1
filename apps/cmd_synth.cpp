// drn synth --radar CFG [--board NAME] --scene SCENE.json --out OUTPUT(.bin|.npy) [--frames N]
// [--seed S] [--truth PATH]: synthesize a capture of a scene (drn/dsp/synthesizer.hpp) and write,
// beside it, the radar .cfg it used (OUTPUT_STEM.cfg) and the ground truth of every target per frame
// (OUTPUT_STEM.truth.json unless --truth). All three appear together or not at all: everything is
// written to temporary files first and moved into place at the end.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "drn/data/capture.hpp"
#include "drn/data/errors.hpp"
#include "drn/data/radar_config.hpp"
#include "drn/dsp/scene.hpp"
#include "drn/dsp/synthesizer.hpp"
#include "interrupt.hpp"

namespace drn::cli {

namespace {

struct SynthOptions {
  std::string radar, board, scene, out, truth;
  std::size_t frames = 0;  // 0: frameCfg's numFrames, or 10 when that is 0 (infinite)
  std::uint64_t seed = 1;
};

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

/// A text file written to `path.partial` and moved into place by commit(); removed otherwise.
class PendingTextFile {
 public:
  PendingTextFile(std::filesystem::path path, const std::string& text)
      : path_(std::move(path)), temp_(path_.string() + ".partial") {
    std::ofstream out(temp_, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(temp_, ec);
      throw InputError("cannot write '" + path_.string() + "' (temporary '" + temp_.string() + "')");
    }
  }
  PendingTextFile(const PendingTextFile&) = delete;
  PendingTextFile& operator=(const PendingTextFile&) = delete;
  ~PendingTextFile() {
    if (!committed_) {
      std::error_code ec;
      std::filesystem::remove(temp_, ec);
    }
  }
  void commit() {
    std::filesystem::rename(temp_, path_);
    committed_ = true;
  }

 private:
  std::filesystem::path path_, temp_;
  bool committed_ = false;
};

void run_synth(const SynthOptions& o) {
  // Everything that can be wrong with the input is checked before any output is created.
  const std::filesystem::path out_path(o.out);
  capture_format_from_path(out_path);  // throws InputError unless .bin or .npy
  require_input_file(o.scene, "--scene");
  const std::optional<std::string> board = o.board.empty() ? std::nullopt : std::optional<std::string>(o.board);
  RadarConfig config = load_radar(o.radar, board);
  const Scene scene = load_scene(o.scene);
  config.hardware = scene.hardware.apply(config.hardware);
  const std::size_t frames = o.frames > 0 ? o.frames
                             : config.frame.num_frames > 0 ? static_cast<std::size_t>(config.frame.num_frames)
                                                           : 10;
  std::filesystem::path cfg_path = out_path;
  cfg_path.replace_extension(".cfg");
  std::filesystem::path truth_path = out_path;
  truth_path.replace_extension(".truth.json");
  if (!o.truth.empty()) truth_path = o.truth;
  // The three outputs: each in an existing directory, none a directory, none an input (the written
  // .cfg or truth would replace the radar file or the scene), and three distinct files (a --truth
  // equal to --out or to the .cfg beside it would be overwritten by the other at commit).
  check_output_file(out_path, "--out", {o.radar, o.scene});
  check_output_file(cfg_path, "--out (the .cfg written beside it)", {o.radar, o.scene});
  check_output_file(truth_path, o.truth.empty() ? "--out (the .truth.json written beside it)" : "--truth",
                    {o.radar, o.scene});
  const auto normal = [](const std::filesystem::path& p) { return std::filesystem::absolute(p).lexically_normal(); };
  if (normal(truth_path) == normal(out_path) || normal(truth_path) == normal(cfg_path)) {
    throw InputError("--truth '" + truth_path.string() + "' is the capture or the .cfg written beside it ('" +
                     out_path.string() + "', '" + cfg_path.string() + "'); expected a separate file");
  }
  // The capture's size is known now: refuse one that cannot fit on the file system rather than
  // filling it (a typo of --frames 1000000 is ~3 TB for the default radar).
  {
    const double bytes_per_frame = static_cast<double>(config.num_loops()) * config.num_slots() * config.num_rx() *
                                   config.num_samples() *
                                   (capture_format_from_path(out_path) == CaptureFormat::kNpy ? 8.0 : 4.0);
    const double need = bytes_per_frame * static_cast<double>(frames);
    std::error_code ec;
    const auto dir = out_path.parent_path().empty() ? std::filesystem::path(".") : out_path.parent_path();
    const auto space = std::filesystem::space(dir, ec);
    if (!ec && need > static_cast<double>(space.available)) {
      throw InputError("--frames " + std::to_string(frames) + ": the capture needs " + std::to_string(need / 1e6) +
                       " MB, the file system of '" + dir.string() + "' has " +
                       std::to_string(static_cast<double>(space.available) / 1e6) + " MB free");
    }
  }

  ChirpTrainSynthesizer synth(config);
  // Ctrl-C removes the three temporary files (capture.hpp's "<path>.partial" and PendingTextFile's).
  const CleanupPath capture_partial(out_path.string() + ".partial"), cfg_partial(cfg_path.string() + ".partial"),
      truth_partial(truth_path.string() + ".partial");
  // Files created after an interrupt's clean-up would stay: each creation is a critical section.
  auto writer = [&] {
    const CriticalSection creating;
    return create_capture(out_path, config);
  }();
  FrameCube cube(synth.shape());
  nlohmann::json truth;
  truth["radar"] = o.radar;
  truth["board"] = config.geometry.board;
  truth["scene"] = o.scene;
  truth["capture"] = out_path.filename().string();
  truth["seed"] = o.seed;
  truth["frame_count"] = frames;
  truth["conventions"] = {
      {"frame", "radar array frame (h, v, b); azimuth atan2(h, b) towards +h, elevation asin(v / R) towards +v"},
      {"time_s", "middle of the frame's chirp train, t_frame + L M Tc / 2"},
      {"radial_velocity_mps", "positive receding"},
      {"snr_per_sample_db", "mean echo power of one complex sample via one TX over k T0 F fs"},
      {"snr_integrated_db", "expected SNR after ideal coherent integration over the frame: "
                            "snr_per_sample * Ns * L * (TX of all slots) * N_rx, no window loss"}};
  std::size_t clipped_total = 0;
  nlohmann::json frame_list = nlohmann::json::array();
  for (std::size_t f = 0; f < frames; ++f) {
    const SynthesisStats stats = synth.synthesize_frame(scene, f, o.seed, cube);
    writer->write_frame(cube);
    clipped_total += stats.clipped_samples;
    nlohmann::json targets = nlohmann::json::array();
    double time_s = 0.0;
    for (const TargetTruth& t : synth.frame_truth(scene, f)) {
      time_s = t.time_s;
      targets.push_back({{"name", t.name},
                         {"range_m", t.range_m},
                         {"radial_velocity_mps", t.radial_velocity_mps},
                         {"azimuth_deg", t.azimuth_rad * kRadToDeg},
                         {"elevation_deg", t.elevation_rad * kRadToDeg},
                         {"snr_per_sample_db", t.snr_per_sample_db},
                         {"snr_integrated_db", t.snr_integrated_db}});
    }
    if (targets.empty()) {
      time_s = static_cast<double>(f) * config.frame.frame_period_s +
               0.5 * static_cast<double>(config.num_loops() * config.num_slots()) * config.chirp_period_s();
    }
    frame_list.push_back({{"frame", f}, {"time_s", time_s}, {"clipped_samples", stats.clipped_samples}, {"targets", targets}});
  }
  truth["frames"] = std::move(frame_list);
  truth["clipped_samples"] = clipped_total;

  {
    // An interrupt waits until the .cfg and truth are written and the three are in place.
    const CriticalSection all_three;
    PendingTextFile cfg_file(cfg_path, to_ti_cfg(config));
    PendingTextFile truth_file(truth_path, truth.dump(2) + "\n");
    writer->commit();
    cfg_file.commit();
    truth_file.commit();
  }

  const CubeShape& s = synth.shape();
  std::cout << "wrote " << frames << " frames of (" << s.loops << " loops, " << s.slots << " slots, " << s.rx
            << " rx, " << s.samples << " samples) to " << out_path.string() << "\n"
            << "radar config: " << cfg_path.string() << "\n"
            << "truth: " << truth_path.string() << "\n";
  for (const TargetTruth& t : synth.frame_truth(scene, 0)) {
    std::cout << "  " << t.name << ": " << t.range_m << " m, " << t.radial_velocity_mps << " m/s, az "
              << t.azimuth_rad * kRadToDeg << " deg, el " << t.elevation_rad * kRadToDeg << " deg, SNR "
              << t.snr_per_sample_db << " dB per sample, " << t.snr_integrated_db << " dB integrated\n";
  }
  std::cout << "clipped samples: " << clipped_total << (clipped_total > 0 ? " (ADC saturated)" : "") << "\n";
}

}  // namespace

void register_synth(CLI::App& app) {
  auto o = std::make_shared<SynthOptions>();
  auto* cmd = app.add_subcommand("synth", "Synthesize an ADC capture of a scene (chirp-train model of SIGNAL-MODEL.md), "
                                          "with the radar .cfg used and a truth.json of every target per frame");
  cmd->add_option("--radar", o->radar, "radar configuration: TI mmWave CLI .cfg or drn radar .json")->required();
  std::string boards;
  for (const auto& b : known_boards()) boards += (boards.empty() ? "" : ", ") + b;
  cmd->add_option("--board", o->board, "antenna geometry preset (" + boards + ")");
  cmd->add_option("--scene", o->scene, "scene JSON (scenes/README.md), e.g. scenes/default.json")->required();
  cmd->add_option("--out", o->out, "output capture, .bin (DCA1000 layout of the .cfg) or .npy (complex64)")->required();
  cmd->add_option("--frames", o->frames, "number of frames (default: frameCfg numFrames, or 10 if that is 0)")
      ->check(integer_range(1, 10000000));
  cmd->add_option("--seed", o->seed, "seed of the noise and Swerling draws (default 1)")->check(non_negative_integer());
  cmd->add_option("--truth", o->truth, "truth file (default: OUTPUT_STEM.truth.json)");
  cmd->callback([o] { run_synth(*o); });
}

}  // namespace drn::cli
