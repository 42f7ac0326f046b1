#pragma once
// A scene for the chirp-train synthesizer: targets made of point scatterers that move, seen by one
// radar. Positions are in the radar ARRAY frame (h, v, b) metres (SIGNAL-MODEL.md, "Frames and
// units") unless the scene gives a radar pose, in which case they are world East-North-Up metres.
//
// Extension point for moving parts (micro-Doppler, issue 5): a target is anything implementing
// ScattererSource, which says where its scatterers are at a time t. The synthesizer asks once per
// chirp (motion within one chirp is ignored, SIGNAL-MODEL.md), so rotating blades, flapping wings
// or swinging limbs only need their own ScattererSource; nothing in the synthesizer changes.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "drn/data/radar_config.hpp"

namespace drn {

/// One point scatterer at one instant.
struct ScattererState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  ///< scene frame (array frame, or world ENU with a pose)
  double rcs_m2 = 0.0;     ///< mean radar cross-section (a Swerling fluctuation is applied on top)
  double phase_rad = 0.0;  ///< constant reflection phase of this scatterer
};

/// Where a target's scatterers are at time t. Implementations must be cheap and must not allocate
/// in scatterers_at() (it runs once per chirp per target on the hot path) and must be thread-safe
/// for concurrent const calls.
class ScattererSource {
 public:
  virtual ~ScattererSource() = default;
  /// Number of scatterers; constant over the source's lifetime.
  virtual std::size_t scatterer_count() const = 0;
  /// Writes the scatterer_count() scatterer states at time `t_s` (s from the scenario start) to `out`.
  /// Precondition: out.size() == scatterer_count().
  virtual void scatterers_at(double t_s, std::span<ScattererState> out) const = 0;
  /// The target's reference point (what truth.json reports) at time `t_s`, scene frame.
  virtual Eigen::Vector3d reference_position_at(double t_s) const = 0;
  /// Velocity of the reference point at time `t_s` (m/s, scene frame).
  virtual Eigen::Vector3d reference_velocity_at(double t_s) const = 0;
};

/// Constant-acceleration motion of a reference point: p(t) = p0 + v0 t + a t^2 / 2 (t from 0 s).
struct Trajectory {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();        ///< at t = 0
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();      ///< at t = 0
  Eigen::Vector3d acceleration_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d position_at(double t_s) const {
    return position_m + velocity_mps * t_s + 0.5 * t_s * t_s * acceleration_mps2;
  }
  Eigen::Vector3d velocity_at(double t_s) const { return velocity_mps + acceleration_mps2 * t_s; }
};

/// A point scatterer fixed to a rigid body: offset from the body's reference point (scene frame;
/// the body translates, it does not rotate).
struct ScattererOffset {
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
  double rcs_m2 = 0.0;
  double phase_rad = 0.0;
};

/// A translating rigid body: scatterers at fixed offsets from a reference point on a Trajectory.
class RigidTarget final : public ScattererSource {
 public:
  /// Throws InputError if `scatterers` is empty or an RCS is negative or not finite.
  RigidTarget(Trajectory trajectory, std::vector<ScattererOffset> scatterers);
  std::size_t scatterer_count() const override { return scatterers_.size(); }
  void scatterers_at(double t_s, std::span<ScattererState> out) const override;
  Eigen::Vector3d reference_position_at(double t_s) const override { return trajectory_.position_at(t_s); }
  Eigen::Vector3d reference_velocity_at(double t_s) const override { return trajectory_.velocity_at(t_s); }
  const Trajectory& trajectory() const { return trajectory_; }
  const std::vector<ScattererOffset>& scatterers() const { return scatterers_; }

 private:
  Trajectory trajectory_;
  std::vector<ScattererOffset> scatterers_;
};

/// RCS fluctuation model.
enum class SwerlingCase {
  k0,  ///< constant RCS, constant phase (non-fluctuating)
  k1,  ///< each scatterer's complex gain ~ CN(0, 1) per frame (|g|^2 ~ Exp(1), uniform phase), seeded
};

struct Target {
  std::string name;
  SwerlingCase swerling = SwerlingCase::k0;
  std::shared_ptr<const ScattererSource> source;  ///< never null in a loaded scene
};

/// Pose of the radar in the world (ENU) frame. The array axes are the columns of
/// `world_from_array` (h, v, b as world vectors; orthonormal, right-handed: h x v = b).
/// The array centre (origin of the antenna positions) moves as position_m + velocity_mps t.
struct RadarPose {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();    ///< at t = 0, world ENU
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  ///< world ENU (platform motion; no rotation)
  Eigen::Matrix3d world_from_array = Eigen::Matrix3d::Identity();
  /// A world point at time t expressed in the array frame.
  Eigen::Vector3d to_array(const Eigen::Vector3d& world_m, double t_s) const {
    return world_from_array.transpose() * (world_m - position_m - velocity_mps * t_s);
  }
  /// A world velocity expressed in the array frame, relative to the radar.
  Eigen::Vector3d velocity_to_array(const Eigen::Vector3d& world_mps) const {
    return world_from_array.transpose() * (world_mps - velocity_mps);
  }
};

/// What the synthesizer models. Defaults: a realistic capture.
struct SynthesisOptions {
  bool noise = true;            ///< complex circular Gaussian thermal noise k T0 F fs (times rx gain)
  bool quantization = true;     ///< round to integer ADC counts and clip to the ADC range
  bool phase_noise = false;     ///< range-correlated residual LO phase noise (Wiener model)
  bool range_migration = true;  ///< beat frequency follows R(t) chirp to chirp; off: frozen at frame start
};

/// Scene-level overrides of RadarConfig::hardware (only the fields given are replaced).
struct HardwareOverrides {
  std::optional<double> tx_power_dbm, tx_antenna_gain_dbi, rx_antenna_gain_dbi, noise_figure_db,
      system_loss_db, adc_full_scale_dbm, phase_noise_dbc_per_hz;
  std::optional<int> adc_bits;
  RadarHardware apply(RadarHardware hardware) const;
};

struct Scene {
  std::string source;  ///< file it came from (for messages)
  std::string description;
  std::vector<Target> targets;
  /// When set, target positions and velocities are world ENU and are moved into the array frame
  /// with this pose; when empty they are already in the array frame.
  std::optional<RadarPose> radar_pose;
  SynthesisOptions options;
  HardwareOverrides hardware;
};

/// Read a scene JSON file (format: scenes/README.md). Throws InputError naming the file, the key
/// path (e.g. `targets[1].velocity_mps`), the value and what was expected; unknown keys are errors.
Scene load_scene(const std::filesystem::path& path);
Scene parse_scene(const std::string& json_text, const std::string& source_name);

}  // namespace drn
