#include "drn/tracking/radar_measurement.hpp"

#include <cmath>

namespace drn::tracking {

MeasurementFault check_measurement(const RadarMeasurement& z) {
  if ((z.components & ~kAllComponentBits) != 0) return MeasurementFault::kUnknownComponentBits;
  if ((z.components & kAllComponentBits) == 0) return MeasurementFault::kEmptyMask;
  if (!std::isfinite(z.time_s)) return MeasurementFault::kNonFiniteTime;
  if (!z.sensor.position_m.allFinite() || !z.sensor.velocity_mps.allFinite())
    return MeasurementFault::kNonFiniteSensorState;
  for (int i = 0; i < kNumComponents; ++i) {
    if (!z.has(static_cast<Component>(i))) continue;
    if (!std::isfinite(z.value[i])) return MeasurementFault::kNonFiniteValue;
    // NaN compares false, so !(v > 0) also catches a NaN variance.
    if (!(z.variance[i] > 0.0) || !std::isfinite(z.variance[i])) return MeasurementFault::kNonPositiveVariance;
  }
  return MeasurementFault::kNone;
}

const char* to_string(MeasurementFault f) {
  switch (f) {
    case MeasurementFault::kNone: return "none";
    case MeasurementFault::kEmptyMask: return "no component present";
    case MeasurementFault::kUnknownComponentBits: return "unknown component bits";
    case MeasurementFault::kNonFiniteValue: return "non-finite value";
    case MeasurementFault::kNonPositiveVariance: return "variance not positive and finite";
    case MeasurementFault::kNonFiniteSensorState: return "non-finite sensor position or velocity";
    case MeasurementFault::kNonFiniteTime: return "non-finite time";
  }
  return "?";
}

}  // namespace drn::tracking
