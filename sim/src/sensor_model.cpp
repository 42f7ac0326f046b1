#include "drn/sim/sensor_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "drn/data/errors.hpp"
#include "drn/sim/signal_sensor.hpp"
#include "drn/tracking/measurement_models.hpp"

namespace drn::sim {

namespace {

using tracking::Component;
using tracking::RadarMeasurement;

// The article's noise law with a detection range limit: beyond max_range the radar detects nothing,
// so the planner must not count on it there either.
class RangeLimitedNoise final : public planning::MeasurementNoiseModel {
 public:
  explicit RangeLimitedNoise(const NoiseSettings& n)
      : article_(planning::ArticleNoiseParameters{n.range_sigma_ref_m, n.reference_range_m, n.reference_rcs_m2,
                                                  n.bearing_sigma_deg * std::numbers::pi / 180.0,
                                                  n.radial_velocity_sigma_mps, 1e-6,
                                                  n.radial_velocity_reference_range_m,
                                                  n.radial_velocity_reference_rcs_m2}),
        max_range_m_(n.max_range_m) {}
  bool variances(double range_m, double rcs_m2, planning::ComponentVariances& v) const override {
    if (!(range_m <= max_range_m_)) return false;
    return article_.variances(range_m, rcs_m2, v);
  }

 private:
  planning::ArticleNoiseModel article_;
  double max_range_m_;
};

class MeasurementSensor final : public SensorModel {
 public:
  MeasurementSensor(const Scenario& s, std::uint64_t seed) : noise_(s.noise), rcs_m2_(s.target.rcs_m2), rng_(seed) {}

  bool measure(const SensorContext& ctx, const TargetSample& target, std::vector<RadarMeasurement>& out) override {
    const double range = (target.position_m - ctx.pose.position_m).norm();
    planning::ComponentVariances var{};
    if (!(ctx.line_of_sight && range > tracking::kMinRange_m && noise_.variances(range, rcs_m2_, var))) return false;
    tracking::StateVector x_true;
    x_true << target.position_m, target.velocity_mps;
    RadarMeasurement z;
    z.sensor_id = ctx.node_id;
    z.time_s = ctx.time_s;
    z.sensor = ctx.pose;
    for (int c = 0; c < tracking::kNumComponents; ++c) {
      if (!(ctx.components & (1u << c))) continue;
      const Component comp = static_cast<Component>(c);
      double h = 0.0;
      tracking::evaluate_component(comp, x_true, z.sensor, h);
      double value = h + std::sqrt(var[static_cast<std::size_t>(c)]) * gauss_(rng_);
      if (tracking::is_angle(comp)) value = tracking::wrap_angle(value);
      if (comp == Component::kElevation) value = std::clamp(value, -std::numbers::pi / 2, std::numbers::pi / 2);
      z.set(comp, value, var[static_cast<std::size_t>(c)]);
    }
    out.push_back(z);
    return true;
  }

  const planning::MeasurementNoiseModel& planning_noise() const override { return noise_; }

 private:
  RangeLimitedNoise noise_;
  double rcs_m2_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
};

}  // namespace

std::unique_ptr<SensorModel> make_measurement_sensor(const Scenario& s, std::uint64_t noise_seed) {
  return std::make_unique<MeasurementSensor>(s, noise_seed);
}

std::unique_ptr<SensorModel> make_sensor_model(const Scenario& s, const World& world, std::uint64_t noise_seed) {
  switch (s.fidelity) {
    case Fidelity::kMeasurement: return make_measurement_sensor(s, noise_seed);
    case Fidelity::kSignal: return make_signal_sensor(s, world, noise_seed);
  }
  throw InputError("scenario: unknown fidelity mode");
}

}  // namespace drn::sim
