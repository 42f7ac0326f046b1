#pragma once
// Shared helpers of the detection tests: small radar configurations and point-target scenes.
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "drn/data/capture.hpp"
#include "drn/data/radar_config.hpp"
#include "drn/dsp/scene.hpp"
#include "drn/dsp/synthesizer.hpp"

namespace drn::test {

/// An AWR1843BOOST-class .cfg: 10 MHz/us slope at 10 Msps, `samples` x `loops`, TDM slots
/// transmitting on the given TX antennas in order (0, 1, 2 = TX0, TX1, TX2).
inline std::string radar_cfg_text(int samples, int loops, const std::vector<int>& tx_order, bool clutter = false) {
  std::ostringstream s;
  unsigned tx_mask = 0;
  for (int t : tx_order) tx_mask |= 1u << t;
  s << "sensorStop\nflushCfg\ndfeDataOutputMode 1\n"
    << "channelCfg 15 " << tx_mask << " 0\n"
    << "adcCfg 2 1\nadcbufCfg -1 0 1 1 1\n"
    << "profileCfg 0 77 10 5 32 0 0 10 1 " << samples << " 10000 0 0 30\n";
  for (std::size_t i = 0; i < tx_order.size(); ++i)
    s << "chirpCfg " << i << " " << i << " 0 0 0 0 0 " << (1u << tx_order[i]) << "\n";
  s << "frameCfg 0 " << tx_order.size() - 1 << " " << loops << " 0 100 1 0\n"
    << "clutterRemoval -1 " << (clutter ? 1 : 0) << "\nsensorStart\n";
  return s.str();
}

inline RadarConfig small_radar(int samples, int loops, const std::vector<int>& tx_order) {
  return parse_ti_cfg(radar_cfg_text(samples, loops, tx_order), "test radar");
}

/// A point target at (range, az, el) at the middle of frame 0's chirp train, moving radially.
struct PointTarget {
  double range_m, velocity_mps, azimuth_rad, elevation_rad, rcs_m2;
  double phase_rad = 0.0;
};

inline Eigen::Vector3d direction(double az, double el) {
  return {std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el)};
}

inline Scene point_scene(const RadarConfig& radar, const std::vector<PointTarget>& targets) {
  const double t_mid = 0.5 * radar.num_loops() * radar.num_slots() * radar.chirp_period_s();
  Scene scene;
  scene.source = "test scene";
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const PointTarget& p = targets[i];
    const Eigen::Vector3d u = direction(p.azimuth_rad, p.elevation_rad);
    Trajectory traj;
    traj.velocity_mps = p.velocity_mps * u;
    traj.position_m = (p.range_m - p.velocity_mps * t_mid) * u;
    Target t;
    t.name = "t" + std::to_string(i);
    t.swerling = SwerlingCase::k0;
    t.source = std::make_shared<RigidTarget>(traj, std::vector<ScattererOffset>{{Eigen::Vector3d::Zero(), p.rcs_m2, p.phase_rad}});
    scene.targets.push_back(std::move(t));
  }
  return scene;
}

/// RCS giving a per-sample SNR of `snr_per_sample_db` at `range_m` (the synthesizer's calibration).
inline double rcs_for_snr(const ChirpTrainSynthesizer& synth, double range_m, double snr_per_sample_db) {
  const double p1 = synth.received_power_w(1.0, range_m);
  return std::pow(10.0, snr_per_sample_db / 10.0) * synth.thermal_noise_power_w() / p1;
}

/// `count` synthesized frames (frame indices 0, 1, ..., noise seed `seed`) of point targets, each
/// target's RCS set for `snr_per_sample_db` per-sample SNR at its range (the `rcs_m2` given is replaced).
inline std::vector<FrameCube> point_target_frames(const RadarConfig& radar, std::vector<PointTarget> targets,
                                                  std::size_t count, double snr_per_sample_db, std::uint64_t seed) {
  ChirpTrainSynthesizer synth(radar);
  for (auto& t : targets) t.rcs_m2 = rcs_for_snr(synth, t.range_m, snr_per_sample_db);
  const Scene scene = point_scene(radar, targets);
  std::vector<FrameCube> frames(count);
  for (std::size_t i = 0; i < count; ++i) synth.synthesize_frame(scene, i, seed, frames[i]);
  return frames;
}

/// Writes `frames` synthesized frames of point targets to a capture file (format by extension), each
/// target's RCS set for 0 dB per-sample SNR at its range (the `rcs_m2` given is replaced).
inline void write_point_target_capture(const std::filesystem::path& file, const RadarConfig& radar,
                                       std::vector<PointTarget> targets, std::size_t frames) {
  ChirpTrainSynthesizer synth(radar);
  for (auto& t : targets) t.rcs_m2 = rcs_for_snr(synth, t.range_m, 0.0);
  const Scene scene = point_scene(radar, targets);
  auto writer = create_capture(file, radar);
  FrameCube frame;
  for (std::size_t i = 0; i < frames; ++i) {
    synth.synthesize_frame(scene, i, frames, frame);
    writer->write_frame(frame);
  }
  writer->commit();
}

}  // namespace drn::test
