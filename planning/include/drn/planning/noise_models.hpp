#pragma once
// Measurement noise of a radar as a function of the geometry, for the planner's Fisher information
// (and for a measurement-level simulator that wants the same law). A model answers one question:
// with what variances would this radar measure a target of RCS `rcs_m2` at distance `range_m`, and
// would it detect it at all?
//
// Variances are indexed by drn::tracking::Component: range (m^2), azimuth (rad^2), elevation (rad^2),
// radial velocity ((m/s)^2). Models are immutable after construction and safe to share between
// threads; their parameters are validated once, in the constructor (drn::ConfigError naming the field).
#include <array>

#include "drn/tracking/radar_measurement.hpp"

namespace drn::planning {

using ComponentVariances = std::array<double, tracking::kNumComponents>;

class MeasurementNoiseModel {
 public:
  virtual ~MeasurementNoiseModel() = default;
  /// Fills `variance` (all four components, each > 0 and finite) for a target at `range_m` (> 0) with
  /// radar cross-section `rcs_m2` (> 0). Returns false if the radar would not detect the target there
  /// (then the sensor carries no information and `variance` is unspecified). Never throws.
  virtual bool variances(double range_m, double rcs_m2, ComponentVariances& variance) const = 0;
};

/// Variances that do not depend on the geometry (the textbook setting of the optimal-geometry results).
class ConstantNoiseModel final : public MeasurementNoiseModel {
 public:
  /// Standard deviations (m, rad, rad, m/s), indexed by Component; each > 0 and finite.
  explicit ConstantNoiseModel(const ComponentVariances& sigma);
  bool variances(double range_m, double rcs_m2, ComponentVariances& variance) const override;

 private:
  ComponentVariances variance_{};
};

/// The article's model (Guerra, Dardari, Djuric, "Dynamic radar networks of UAVs"):
///   sigma_r = sigma_0r * (d / d_ref)^2 / sqrt(RCS / RCS_ref),  sigma_0r = 1 mm at d_ref = 1 m, 1 m^2;
///   bearing (azimuth and elevation) 10 degrees whatever the distance and RCS;
///   radial velocity: the article states none; we take 0.1 m/s, about the velocity-bin width
///   lambda / (2 L M Tc) = 0.12 m/s of the default AWR1843 drone configuration (128 loops x 3 TDM
///   slots x 42 us) over sqrt(12) plus margin. Constant like the bearing error when
///   radial_velocity_reference_range_m = 0; otherwise it grows like the range error,
///     sigma_rr = radial_velocity_sigma_mps * (d / d_rr)^2 / sqrt(RCS / RCS_rr),
///   the 1 / sqrt(SNR) of a frequency estimate's CRLB with the radar equation's SNR ~ RCS / d^4 (the
///   law the signal chain's SnrNoiseModel follows for every component).
/// The range variance is floored at min_range_sigma_m^2 so that it stays positive at d -> 0.
struct ArticleNoiseParameters {
  double range_sigma_ref_m = 0.001;          ///< sigma_0r (m) at the reference distance and RCS
  double reference_range_m = 1.0;            ///< d_ref (m)
  double reference_rcs_m2 = 1.0;             ///< RCS_ref (m^2)
  double bearing_sigma_rad = 0.17453292519943295;  ///< 10 degrees
  double radial_velocity_sigma_mps = 0.1;    ///< our stated Doppler error (m/s), at d_rr and RCS_rr if d_rr > 0
  double min_range_sigma_m = 1e-6;           ///< floor of sigma_r (m)
  // Last, so that positional initialisers written before them keep their meaning.
  double radial_velocity_reference_range_m = 0.0;  ///< d_rr (m); 0 = the Doppler error is constant
  double radial_velocity_reference_rcs_m2 = 1.0;   ///< RCS_rr (m^2), used when d_rr > 0
};

class ArticleNoiseModel final : public MeasurementNoiseModel {
 public:
  explicit ArticleNoiseModel(const ArticleNoiseParameters& p = {});
  bool variances(double range_m, double rcs_m2, ComponentVariances& variance) const override;
  const ArticleNoiseParameters& parameters() const { return p_; }

 private:
  ArticleNoiseParameters p_;
};

/// The signal-level chain's law. The detection stage reports CRLB-like variances, each inversely
/// proportional to the detection SNR (range: var ~ (c / 2B)^2 / SNR, angle: var ~ (lambda / aperture)^2
/// / SNR, Doppler: var ~ (lambda / 2 T_frame)^2 / SNR, with constants fixed by the waveform), and the
/// radar equation gives SNR ~ RCS / d^4. So, from one calibration point, the variances measured (or
/// computed) at SNR_ref for a target of RCS_ref at d_ref:
///   SNR(d, RCS)  = SNR_ref * (RCS / RCS_ref) * (d_ref / d)^4
///   var_c(d,RCS) = sigma_ref_c^2 * SNR_ref / SNR(d, RCS) + sigma_floor_c^2
/// i.e. every sigma grows as d^2 / sqrt(RCS), the article's ranging law, now for all components. The
/// floor stands for what the CRLB ignores at high SNR (bin quantisation, calibration, interpolation
/// bias). Below min_detection_snr the CFAR would miss the target: no detection, no information.
/// The waveform-specific constants stay in the detection stage: the simulator calibrates this model
/// by running the chain (or its CRLB formula) once at the reference point.
struct SnrNoiseParameters {
  double reference_snr = 1000.0;           ///< linear SNR (not dB) of the detection at the reference
  double reference_range_m = 50.0;         ///< d_ref (m)
  double reference_rcs_m2 = 0.1;           ///< RCS_ref (m^2)
  ComponentVariances sigma_at_reference{0.05, 0.01, 0.02, 0.02};  ///< (m, rad, rad, m/s) at SNR_ref
  ComponentVariances sigma_floor{0.0, 0.0, 0.0, 0.0};             ///< (m, rad, rad, m/s), >= 0
  double min_detection_snr = 0.0;          ///< linear; 0 = always detected
};

class SnrNoiseModel final : public MeasurementNoiseModel {
 public:
  explicit SnrNoiseModel(const SnrNoiseParameters& p = {});
  bool variances(double range_m, double rcs_m2, ComponentVariances& variance) const override;
  /// Linear detection SNR predicted for a target at range_m with rcs_m2.
  double snr(double range_m, double rcs_m2) const;
  const SnrNoiseParameters& parameters() const { return p_; }

 private:
  SnrNoiseParameters p_;
};

}  // namespace drn::planning
