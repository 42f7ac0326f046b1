#include "drn/planning/noise_models.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "drn/data/errors.hpp"

namespace drn::planning {
namespace {

void require_positive(double v, const char* key) {
  if (!(std::isfinite(v) && v > 0.0)) {
    throw ConfigError(std::string("noise model: ") + key + " = " + std::to_string(v) +
                      ", expected a finite value > 0");
  }
}
void require_non_negative(double v, const char* key) {
  if (!(std::isfinite(v) && v >= 0.0)) {
    throw ConfigError(std::string("noise model: ") + key + " = " + std::to_string(v) +
                      ", expected a finite value >= 0");
  }
}
const char* kComponentNames[tracking::kNumComponents] = {"range", "azimuth", "elevation", "radial_velocity"};

// Geometry inputs the models accept; anything else means "no measurement".
bool usable(double range_m, double rcs_m2) {
  return std::isfinite(range_m) && range_m > 0.0 && std::isfinite(rcs_m2) && rcs_m2 > 0.0;
}

}  // namespace

ConstantNoiseModel::ConstantNoiseModel(const ComponentVariances& sigma) {
  for (int c = 0; c < tracking::kNumComponents; ++c) {
    const std::string key = std::string("sigma.") + kComponentNames[c];
    require_positive(sigma[c], key.c_str());
    variance_[c] = sigma[c] * sigma[c];
  }
}

bool ConstantNoiseModel::variances(double range_m, double rcs_m2, ComponentVariances& variance) const {
  if (!usable(range_m, rcs_m2)) return false;
  variance = variance_;
  return true;
}

ArticleNoiseModel::ArticleNoiseModel(const ArticleNoiseParameters& p) : p_(p) {
  require_positive(p.range_sigma_ref_m, "range_sigma_ref_m");
  require_positive(p.reference_range_m, "reference_range_m");
  require_positive(p.reference_rcs_m2, "reference_rcs_m2");
  require_positive(p.bearing_sigma_rad, "bearing_sigma_rad");
  require_positive(p.radial_velocity_sigma_mps, "radial_velocity_sigma_mps");
  require_positive(p.min_range_sigma_m, "min_range_sigma_m");
  require_non_negative(p.radial_velocity_reference_range_m, "radial_velocity_reference_range_m");
  require_positive(p.radial_velocity_reference_rcs_m2, "radial_velocity_reference_rcs_m2");
}

bool ArticleNoiseModel::variances(double range_m, double rcs_m2, ComponentVariances& variance) const {
  if (!usable(range_m, rcs_m2)) return false;
  const double d = range_m / p_.reference_range_m;
  double sigma_r = p_.range_sigma_ref_m * d * d / std::sqrt(rcs_m2 / p_.reference_rcs_m2);
  if (!(sigma_r >= p_.min_range_sigma_m)) sigma_r = p_.min_range_sigma_m;  // also catches underflow to 0
  if (!std::isfinite(sigma_r)) return false;  // astronomically far: no usable range
  const double var_b = p_.bearing_sigma_rad * p_.bearing_sigma_rad;
  variance[static_cast<int>(tracking::Component::kRange)] = sigma_r * sigma_r;
  variance[static_cast<int>(tracking::Component::kAzimuth)] = var_b;
  variance[static_cast<int>(tracking::Component::kElevation)] = var_b;
  double sigma_rr = p_.radial_velocity_sigma_mps;
  if (p_.radial_velocity_reference_range_m > 0.0) {
    const double d_rr = range_m / p_.radial_velocity_reference_range_m;
    sigma_rr *= d_rr * d_rr / std::sqrt(rcs_m2 / p_.radial_velocity_reference_rcs_m2);
    if (!std::isfinite(sigma_rr)) return false;  // astronomically far, as for the range
    sigma_rr = std::max(sigma_rr, 1e-9);  // at the radar itself: positive, like min_range_sigma_m
  }
  variance[static_cast<int>(tracking::Component::kRadialVelocity)] = sigma_rr * sigma_rr;
  return std::isfinite(variance[0]) && variance[0] > 0.0;
}

SnrNoiseModel::SnrNoiseModel(const SnrNoiseParameters& p) : p_(p) {
  require_positive(p.reference_snr, "reference_snr");
  require_positive(p.reference_range_m, "reference_range_m");
  require_positive(p.reference_rcs_m2, "reference_rcs_m2");
  require_non_negative(p.min_detection_snr, "min_detection_snr");
  for (int c = 0; c < tracking::kNumComponents; ++c) {
    const std::string k1 = std::string("sigma_at_reference.") + kComponentNames[c];
    const std::string k2 = std::string("sigma_floor.") + kComponentNames[c];
    require_positive(p.sigma_at_reference[c], k1.c_str());
    require_non_negative(p.sigma_floor[c], k2.c_str());
  }
}

double SnrNoiseModel::snr(double range_m, double rcs_m2) const {
  // Ranges below 1 mm are taken as 1 mm so that the SNR, and with it 1/variance, stays finite.
  const double d = std::max(range_m, 1e-3) / p_.reference_range_m;
  return p_.reference_snr * (rcs_m2 / p_.reference_rcs_m2) / (d * d * d * d);
}

bool SnrNoiseModel::variances(double range_m, double rcs_m2, ComponentVariances& variance) const {
  if (!usable(range_m, rcs_m2)) return false;
  const double s = snr(range_m, rcs_m2);
  if (!(s > 0.0) || s < p_.min_detection_snr) return false;
  const double scale = p_.reference_snr / s;  // var ~ 1 / SNR
  for (int c = 0; c < tracking::kNumComponents; ++c) {
    const double v = p_.sigma_at_reference[c] * p_.sigma_at_reference[c] * scale + p_.sigma_floor[c] * p_.sigma_floor[c];
    if (!(std::isfinite(v) && v > 0.0)) return false;
    variance[c] = v;
  }
  return true;
}

}  // namespace drn::planning
