#pragma once
// The measurement a radar hands to the trackers, in the world frame.
//
// Conventions (SIGNAL-MODEL.md: world frame East-North-Up, SI units, radians):
//   d = p_target - p_sensor (world ENU, m), r = |d|, rho = sqrt(d_e^2 + d_n^2)
//   range            r                                   (m)
//   azimuth          atan2(d_n, d_e), in (-pi, pi]        (rad) measured in the horizontal plane from
//                    +x (East) towards +y (North): counter-clockwise seen from above, 0 = East,
//                    +pi/2 = North. NOT a compass bearing.
//   elevation        atan2(d_u, rho), in [-pi/2, pi/2]   (rad) positive above the sensor's horizon
//   radial velocity  d . (v_target - v_sensor) / r      (m/s) positive when the range grows (receding)
//   so the unit line of sight is u = (cos el cos az, cos el sin az, sin el).
// The radar measures angles in its array frame (h, v, b); the simulator rotates them into these world
// angles (with the sensor's attitude) before they reach the tracker, so the tracker needs no attitude.
// Noise is zero-mean Gaussian with the given variances, independent between components.
#include <array>
#include <cstdint>

#include <Eigen/Core>

namespace drn::tracking {

/// Index of a measurement component in RadarMeasurement::value / variance and in stacked vectors.
enum class Component : std::uint8_t { kRange = 0, kAzimuth = 1, kElevation = 2, kRadialVelocity = 3 };
inline constexpr int kNumComponents = 4;

/// Bit set of present components; bit i <-> Component(i).
using ComponentMask = std::uint8_t;
inline constexpr ComponentMask component_bit(Component c) {
  return static_cast<ComponentMask>(1u << static_cast<unsigned>(c));
}
inline constexpr ComponentMask kRangeBit = component_bit(Component::kRange);
inline constexpr ComponentMask kAzimuthBit = component_bit(Component::kAzimuth);
inline constexpr ComponentMask kElevationBit = component_bit(Component::kElevation);
inline constexpr ComponentMask kRadialVelocityBit = component_bit(Component::kRadialVelocity);
inline constexpr ComponentMask kBearingBits = kAzimuthBit | kElevationBit;
inline constexpr ComponentMask kAllComponentBits = 0x0F;

/// Number of components in a mask (only the four defined bits count).
inline constexpr int component_count(ComponentMask m) {
  int n = 0;
  for (int i = 0; i < kNumComponents; ++i) n += (m >> i) & 1;
  return n;
}
inline constexpr bool is_angle(Component c) { return c == Component::kAzimuth || c == Component::kElevation; }

/// Position and velocity of the measuring radar in the world ENU frame at the measurement time.
struct SensorState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();     ///< ENU (m)
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();   ///< ENU (m/s)
};

/// One detection of one radar at one time. A radar frame with several detections (the target and false
/// alarms) is several RadarMeasurements with the same sensor_id and time_s.
struct RadarMeasurement {
  int sensor_id = -1;            ///< radar / UAV id
  double time_s = 0.0;           ///< time the radar took the measurement (s, scenario time)
  SensorState sensor;            ///< radar pose at time_s (world ENU)
  ComponentMask components = 0;  ///< which of value/variance are present
  std::array<double, kNumComponents> value{};     ///< (m, rad, rad, m/s), indexed by Component
  std::array<double, kNumComponents> variance{};  ///< (m^2, rad^2, rad^2, (m/s)^2), indexed by Component

  void set(Component c, double v, double var) {
    value[static_cast<int>(c)] = v;
    variance[static_cast<int>(c)] = var;
    components = static_cast<ComponentMask>(components | component_bit(c));
  }
  bool has(Component c) const { return (components & component_bit(c)) != 0; }
  int dimension() const { return component_count(components); }
};

/// Why a measurement cannot be used at all (independent of the target state).
enum class MeasurementFault : std::uint8_t {
  kNone = 0,
  kEmptyMask,             ///< no component present
  kUnknownComponentBits,  ///< bits above the four defined components set
  kNonFiniteValue,        ///< NaN or infinite value of a present component
  kNonPositiveVariance,   ///< variance <= 0, NaN or infinite for a present component
  kNonFiniteSensorState,  ///< sensor position or velocity not finite
  kNonFiniteTime,         ///< time_s NaN or infinite
};

/// Checks a measurement without throwing; the first fault found is returned.
MeasurementFault check_measurement(const RadarMeasurement& z);
const char* to_string(MeasurementFault f);

}  // namespace drn::tracking
