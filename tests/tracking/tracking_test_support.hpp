#pragma once
// Helpers shared by the tracking and network tests: a deterministic Gaussian generator, exact sampling
// of the linear motion models, and radar measurements made by plain formulas written here (not by the
// models under test), so that consistency tests check the models as well as the filters.
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include <Eigen/Eigenvalues>

#include "drn/tracking/motion_models.hpp"
#include "drn/tracking/radar_measurement.hpp"
#include "drn/tracking/state.hpp"

namespace drn::tracking::test {

/// Standard normal draws from a 64-bit Mersenne Twister by Box-Muller: identical on every platform.
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : rng_(seed) {}
  double uniform() { return (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53; }  // (0, 1)
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = uniform(), u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector() {
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v(i) = (*this)();
    return v;
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// A draw from N(mean, cov) for a symmetric positive semi-definite cov (eigen square root, so that the
/// rank-deficient random-walk Q works too).
inline StateVector sample(const StateVector& mean, const StateMatrix& cov, Gaussian& g) {
  Eigen::SelfAdjointEigenSolver<StateMatrix> es(cov);
  const StateVector sd = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return mean + es.eigenvectors() * sd.cwiseProduct(g.vector<kStateDim>());
}

/// Truth propagated exactly by a linear motion model over dt.
inline StateVector propagate_truth(const MotionModel& m, const StateVector& x, double dt, Gaussian& g) {
  return sample(m.transition(dt) * x, m.process_noise(dt), g);
}

/// Standard deviations of the four components (m, rad, rad, m/s).
struct Sigmas {
  double range_m = 1.0;
  double angle_rad = 0.02;
  double radial_velocity_mps = 0.1;
};

/// Noise-free value of component c by the textbook formulas (world ENU, az from East to North).
inline double true_value(Component c, const StateVector& x, const SensorState& s) {
  const Eigen::Vector3d d = x.head<3>() - s.position_m;
  switch (c) {
    case Component::kRange: return d.norm();
    case Component::kAzimuth: return std::atan2(d.y(), d.x());
    case Component::kElevation: return std::atan2(d.z(), std::hypot(d.x(), d.y()));
    case Component::kRadialVelocity: return d.dot(x.tail<3>() - s.velocity_mps) / d.norm();
  }
  return 0.0;
}

inline RadarMeasurement measure(const StateVector& truth, const SensorState& sensor, int sensor_id, double time_s,
                                ComponentMask mask, const Sigmas& sig, Gaussian& g) {
  RadarMeasurement z;
  z.sensor_id = sensor_id;
  z.time_s = time_s;
  z.sensor = sensor;
  const double sd[4] = {sig.range_m, sig.angle_rad, sig.angle_rad, sig.radial_velocity_mps};
  for (int i = 0; i < kNumComponents; ++i) {
    if (!(mask & (1u << i))) continue;
    const auto c = static_cast<Component>(i);
    double v = true_value(c, truth, sensor) + sd[i] * g();
    if (c == Component::kAzimuth) v = std::remainder(v, 2.0 * std::numbers::pi);
    z.set(c, v, sd[i] * sd[i]);
  }
  return z;
}

inline SensorState fixed_sensor(double e, double n, double u) {
  SensorState s;
  s.position_m = Eigen::Vector3d(e, n, u);
  return s;
}

/// Normalised estimation error squared e^T P^-1 e.
inline double nees(const StateVector& truth, const StateVector& x, const StateMatrix& P) {
  const StateVector e = truth - x;
  return e.dot(P.ldlt().solve(e));
}

}  // namespace drn::tracking::test
