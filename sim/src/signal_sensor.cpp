// The signal-fidelity SensorModel (see signal_sensor.hpp): synthesized ADC frames through the DSP chain.
#include "drn/sim/signal_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "drn/data/errors.hpp"
#include "drn/tracking/measurement_models.hpp"

namespace drn::sim {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kMaxMisses = 6;

// The chain's law for the planner, with the anti-alias range limit (no echo, no information beyond).
class SignalPlanningNoise final : public planning::MeasurementNoiseModel {
 public:
  SignalPlanningNoise(const planning::SnrNoiseParameters& p, double max_range_m) : law_(p), max_range_m_(max_range_m) {}
  bool variances(double range_m, double rcs_m2, planning::ComponentVariances& v) const override {
    if (!(range_m <= max_range_m_)) return false;
    return law_.variances(range_m, rcs_m2, v);
  }

 private:
  planning::SnrNoiseModel law_;
  double max_range_m_;
};

class SignalSensor final : public SensorModel {
 public:
  // The radar file is read here, at run time: its errors are said with the scenario file and key (a
  // function-try-block: the members' own constructors throw them).
  SignalSensor(const Scenario& s, std::uint64_t seed) try
      : settings_(s.signal),
        radar_config_(signal_radar_config(s.signal)),
        options_(signal_processing_options(s.signal)),
        law_(radar_config_, options_),
        planning_(law_.planning_parameters(), law_.max_echo_range_m()),
        radar_(radar_config_, options_),
        rcs_m2_(s.target.rcs_m2),
        seed_(seed) {
    search_centre_m_ = Eigen::Vector3d(0.5 * (s.target.bounds_min_m[0] + s.target.bounds_max_m[0]),
                                       0.5 * (s.target.bounds_min_m[1] + s.target.bounds_max_m[1]), s.target.start_m.z());
    fov_az_rad_ = s.signal.fov_azimuth_deg * kDeg;
    fov_el_rad_ = s.signal.fov_elevation_deg * kDeg;
  } catch (const InputError& e) {
    if (s.signal.radar.empty()) throw InputError(s.source + ": mode signal with the built-in radar: " + e.what());
    throw InputError(s.source + ": key 'signal.radar' has value \"" + s.signal.radar +
                     "\", expected a radar configuration the signal mode can use: " + e.what());
  }

  bool measure(const SensorContext& ctx, const TargetSample& target,
               std::vector<tracking::RadarMeasurement>& out) override {
    const Eigen::Vector3d& p = ctx.pose.position_m;
    RadarPose pose;
    pose.position_m = p;
    pose.velocity_mps = ctx.pose.velocity_mps;
    const std::size_t node = static_cast<std::size_t>(ctx.node_id) % misses_.size();
    pose.world_from_array = gimbal_axes(boresight(ctx, misses_[node]));
    // Is the target's echo in the frame?
    const Eigen::Vector3d rel_a = pose.to_array(target.position_m, 0.0);
    const double range = rel_a.norm();
    bool echo = ctx.line_of_sight && range > 0.1 && range < law_.max_echo_range_m() && rel_a.z() > 0.0;
    if (echo) {
      const double az = std::atan2(rel_a.x(), rel_a.z());
      const double el = std::asin(std::clamp(rel_a.y() / range, -1.0, 1.0));
      echo = std::abs(az) <= fov_az_rad_ && std::abs(el) <= fov_el_rad_;
    }
    const std::uint64_t key = (static_cast<std::uint64_t>(ctx.slot) << 16) ^ static_cast<std::uint64_t>(ctx.node_id);
    const std::vector<Detection>& dets =
        radar_.observe(pose, target.position_m, target.velocity_mps, rcs_m2_, echo, key, seed_);
    bool detected = false, near_prediction = false;
    const double gate_m = 2.0 * law_.range_bin_m();
    const bool tracking = ctx.predicted_target_m.allFinite();
    const double predicted_range = (ctx.predicted_target_m - p).norm();
    for (const Detection& d : dets) {
      tracking::RadarMeasurement z = to_world_measurement(d, pose.world_from_array, ctx.components, fov_el_rad_);
      if (z.components == 0) continue;
      for (int c = 0; c < tracking::kNumComponents; ++c)
        z.variance[static_cast<std::size_t>(c)] = std::max(z.variance[static_cast<std::size_t>(c)], 1e-12);
      z.sensor_id = ctx.node_id;
      z.time_s = ctx.time_s;
      z.sensor = ctx.pose;
      out.push_back(z);
      detected = detected || (echo && std::abs(d.range_m - range) < gate_m);
      // The radar's own notion of "found what I pointed at": a detection within the track's reach.
      if (tracking) {
        const Eigen::Vector3d u_a(std::sin(d.azimuth_rad) * std::cos(d.elevation_rad), std::sin(d.elevation_rad),
                                  std::cos(d.azimuth_rad) * std::cos(d.elevation_rad));
        const Eigen::Vector3d where = p + d.range_m * (pose.world_from_array * u_a);
        near_prediction = near_prediction || (where - ctx.predicted_target_m).norm() < std::max(15.0, 0.3 * predicted_range);
      }
    }
    misses_[node] = tracking && !near_prediction ? std::min(misses_[node] + 1, 1 << 20) : 0;
    return detected;
  }

  const planning::MeasurementNoiseModel& planning_noise() const override { return planning_; }

 private:
  // Where the gimbal points: at the predicted target, or the search pattern (signal_sensor.hpp).
  // After `misses` frames without a detection near the predicted target, the boresight steps around the
  // prediction (up, down, left, right by 1.5 elevation half-widths, at most 30 deg, then the centre): the track may
  // be off by more than the narrow elevation field of view (a coarse cue, a drifting prediction). After
  // kMaxMisses the radar no longer trusts that track (hidden target, or a track made of false alarms) and
  // searches until one of its detections falls near the prediction again.
  Eigen::Vector3d boresight(const SensorContext& ctx, int misses) const {
    const Eigen::Vector3d& p = ctx.pose.position_m;
    if (ctx.predicted_target_m.allFinite() && (ctx.predicted_target_m - p).norm() > 1.0 && misses < kMaxMisses) {
      const Eigen::Vector3d b = ctx.predicted_target_m - p;
      const int step = misses % 5;
      if (step == 0) return b;
      const Eigen::Matrix3d axes = gimbal_axes(b);
      const double off = std::min(1.5 * fov_el_rad_, 30.0 * kDeg);
      const double az = step == 3 ? off : step == 4 ? -off : 0.0, el = step == 1 ? off : step == 2 ? -off : 0.0;
      return axes * Eigen::Vector3d(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
    }
    Eigen::Vector3d to_centre = search_centre_m_ - p;
    const double horizontal = std::max(std::hypot(to_centre.x(), to_centre.y()), 20.0);
    const double centre_az = std::hypot(to_centre.x(), to_centre.y()) > 1.0 ? std::atan2(to_centre.y(), to_centre.x()) : 0.0;
    const int sector = ctx.slot % 3;  // 0: centre, 1: left, 2: right
    const double az = centre_az + (sector == 0 ? 0.0 : sector == 1 ? 2.0 * fov_az_rad_ : -2.0 * fov_az_rad_);
    const double tilt = std::atan2(search_centre_m_.z() - p.z(), horizontal);
    return Eigen::Vector3d(std::cos(tilt) * std::cos(az), std::cos(tilt) * std::sin(az), std::sin(tilt));
  }

  SignalSettings settings_;
  RadarConfig radar_config_;
  ProcessingOptions options_;
  SignalErrorLaw law_;
  SignalPlanningNoise planning_;
  SignalRadar radar_;
  double rcs_m2_;
  std::uint64_t seed_;
  Eigen::Vector3d search_centre_m_ = Eigen::Vector3d::Zero();
  double fov_az_rad_ = 1.0, fov_el_rad_ = 0.35;
  std::vector<int> misses_ = std::vector<int>(128, 0);  ///< per node: frames without a detection near its track
};

}  // namespace

std::unique_ptr<SensorModel> make_signal_sensor(const Scenario& s, const World&, std::uint64_t noise_seed) {
  return std::make_unique<SignalSensor>(s, noise_seed);
}

}  // namespace drn::sim
