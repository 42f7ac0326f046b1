#pragma once
// What a UAV tells its neighbours each slot: who measured, where it was, when, and what it measured
// (the detections with their noise variances). Fixed capacity, so a message is a plain value that is
// copied along the relay chain without heap allocation.
#include <array>
#include <cstdint>
#include <span>

#include "drn/tracking/radar_measurement.hpp"

namespace drn::network {

inline constexpr int kMaxDetectionsPerMessage = 8;

struct RadarMessage {
  int origin_id = -1;             ///< UAV whose radar took the measurement
  int sender_id = -1;             ///< UAV that transmitted this copy (origin or relay); set by the network
  std::uint64_t sequence = 0;     ///< per origin, assigned by the network at publish()
  int hops = 0;                   ///< radio links traversed when received; set by the network
  double measurement_time_s = 0;  ///< time the origin's radar took the frame (s)
  tracking::SensorState origin_pose;  ///< origin's position and velocity at measurement_time_s (ENU)
  int detection_count = 0;
  std::array<tracking::RadarMeasurement, kMaxDetectionsPerMessage> detections{};

  /// Appends a detection; false (message unchanged) when full.
  bool add(const tracking::RadarMeasurement& z) {
    if (detection_count >= kMaxDetectionsPerMessage) return false;
    detections[static_cast<std::size_t>(detection_count++)] = z;
    return true;
  }
  std::span<const tracking::RadarMeasurement> measurements() const {
    return {detections.data(), static_cast<std::size_t>(detection_count)};
  }
};

}  // namespace drn::network
