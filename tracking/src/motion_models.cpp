#include "drn/tracking/motion_models.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace drn::tracking {

namespace {
StateMatrix constant_velocity_transition(double dt) {
  StateMatrix F = StateMatrix::Identity();
  F.topRightCorner<3, 3>() = dt * Eigen::Matrix3d::Identity();
  return F;
}
// Fills the per-axis 2x2 blocks [a, b; b, c] for the three axes.
StateMatrix axis_blocks(double a, double b, double c) {
  StateMatrix Q = StateMatrix::Zero();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Q.topLeftCorner<3, 3>() = a * I;
  Q.topRightCorner<3, 3>() = b * I;
  Q.bottomLeftCorner<3, 3>() = b * I;
  Q.bottomRightCorner<3, 3>() = c * I;
  return Q;
}
void require_noise(double v, const char* what) {
  if (!(v >= 0.0) || !std::isfinite(v))
    throw std::invalid_argument(std::string(what) + " must be finite and >= 0, got " + std::to_string(v));
}
}  // namespace

StateVector MotionModel::predict(const StateVector& x, double dt_s, StateMatrix* J_x_x) const {
  const StateMatrix F = transition(dt_s);
  if (J_x_x) *J_x_x = F;
  return F * x;
}

NearlyConstantVelocityModel::NearlyConstantVelocityModel(double q) : q_(q), q_z_(q) {
  require_noise(q, "nearly-constant-velocity acceleration PSD (m^2/s^3)");
}
NearlyConstantVelocityModel::NearlyConstantVelocityModel(double q, double q_z) : q_(q), q_z_(q_z) {
  require_noise(q, "nearly-constant-velocity acceleration PSD (m^2/s^3)");
  require_noise(q_z, "nearly-constant-velocity vertical acceleration PSD (m^2/s^3)");
}
StateMatrix NearlyConstantVelocityModel::transition(double dt) const { return constant_velocity_transition(dt); }
StateMatrix NearlyConstantVelocityModel::process_noise(double dt) const {
  StateMatrix Q = axis_blocks(q_ * dt * dt * dt / 3.0, q_ * dt * dt / 2.0, q_ * dt);
  if (q_z_ != q_) {  // same expressions as the horizontal axes (bit-identical when q_z == q)
    Q(2, 2) = q_z_ * dt * dt * dt / 3.0;
    Q(2, 5) = Q(5, 2) = q_z_ * dt * dt / 2.0;
    Q(5, 5) = q_z_ * dt;
  }
  return Q;
}
std::unique_ptr<MotionModel> NearlyConstantVelocityModel::clone() const {
  return std::make_unique<NearlyConstantVelocityModel>(*this);
}

RandomWalkModel::RandomWalkModel(double sigma) : sigma_(sigma) {
  require_noise(sigma, "random-walk velocity noise (m/s per sqrt(s))");
}
StateMatrix RandomWalkModel::transition(double dt) const { return constant_velocity_transition(dt); }
StateMatrix RandomWalkModel::process_noise(double dt) const {
  const double s = sigma_ * sigma_ * dt;  // variance of the velocity increment (m^2/s^2)
  return axis_blocks(s * dt * dt, s * dt, s);
}
std::unique_ptr<MotionModel> RandomWalkModel::clone() const { return std::make_unique<RandomWalkModel>(*this); }

std::unique_ptr<MotionModel> make_motion_model(MotionModelKind kind, double noise, double vertical_noise) {
  if (kind == MotionModelKind::kRandomWalk) {
    if (!std::isnan(vertical_noise))
      throw std::invalid_argument("random-walk motion model: a vertical noise was given, but the model has one "
                                  "isotropic sigma (expected NaN; use the NCV model for a vertical PSD)");
    return std::make_unique<RandomWalkModel>(noise);
  }
  if (std::isnan(vertical_noise)) return std::make_unique<NearlyConstantVelocityModel>(noise);
  return std::make_unique<NearlyConstantVelocityModel>(noise, vertical_noise);
}

}  // namespace drn::tracking
