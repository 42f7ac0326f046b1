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
// Writes the vertical (z) axis's NCV blocks of PSD q_z into Q: the NCV model with its own vertical PSD
// and the coordinated turn, whose vertical axis is NCV, share them.
void set_vertical_ncv_noise(StateMatrix& Q, double q_z, double dt) {
  Q(2, 2) = q_z * dt * dt * dt / 3.0;
  Q(2, 5) = Q(5, 2) = q_z * dt * dt / 2.0;
  Q(5, 5) = q_z * dt;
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
    set_vertical_ncv_noise(Q, q_z_, dt);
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

namespace {
// The CT model's scalar functions of (w, dt), x = w dt, with series below |x| = 1e-2 (the truncation
// error, ~x^6 relative, is below 1e-12): S/w, (1-C)/w, (1-C)/w^2, (dt - S/w)/w, (dt - S/w)/w^2.
struct TurnTerms {
  double S, C;  ///< sin(w dt), cos(w dt): the velocity rotation
  double s_w, c_w, c_w2, r_w, r_w2;
};
TurnTerms turn_terms(double w, double dt) {
  const double x = w * dt;
  const double S = std::sin(x), C = std::cos(x);
  if (std::abs(x) < 1e-2) {
    const double x2 = x * x;
    return {S, C, dt * (1.0 - x2 / 6.0 + x2 * x2 / 120.0), dt * x * (0.5 - x2 / 24.0 + x2 * x2 / 720.0),
            dt * dt * (0.5 - x2 / 24.0 + x2 * x2 / 720.0), dt * dt * x * (1.0 / 6.0 - x2 / 120.0 + x2 * x2 / 5040.0),
            dt * dt * dt * (1.0 / 6.0 - x2 / 120.0 + x2 * x2 / 5040.0)};
  }
  const double r = dt - S / w;
  return {S, C, S / w, (1.0 - C) / w, (1.0 - C) / (w * w), r / w, r / (w * w)};
}
}  // namespace

CoordinatedTurnModel::CoordinatedTurnModel(double omega, double q, double q_z) : omega_(omega), q_(q), q_z_(q_z) {
  if (!std::isfinite(omega))
    throw std::invalid_argument("coordinated-turn turn rate (rad/s) must be finite, got " + std::to_string(omega));
  require_noise(q, "coordinated-turn acceleration PSD (m^2/s^3)");
  require_noise(q_z, "coordinated-turn vertical acceleration PSD (m^2/s^3)");
}
StateMatrix CoordinatedTurnModel::transition(double dt) const {
  const TurnTerms t = turn_terms(omega_, dt);
  StateMatrix F = StateMatrix::Identity();
  // positions (0 east, 1 north) from the velocities (3, 4); J v = (-v_n, v_e)
  F(0, 3) = t.s_w;
  F(0, 4) = -t.c_w;
  F(1, 3) = t.c_w;
  F(1, 4) = t.s_w;
  F(2, 5) = dt;
  F(3, 3) = t.C;
  F(3, 4) = -t.S;
  F(4, 3) = t.S;
  F(4, 4) = t.C;
  return F;
}
StateMatrix CoordinatedTurnModel::process_noise(double dt) const {
  const TurnTerms t = turn_terms(omega_, dt);
  StateMatrix Q = StateMatrix::Zero();
  Q(0, 0) = Q(1, 1) = 2.0 * q_ * t.r_w2;
  Q(3, 3) = Q(4, 4) = q_ * dt;
  // Q_pv = q [c_w2 I - r_w J], J = [0 -1; 1 0]; rows p (0, 1), columns v (3, 4)
  Q(0, 3) = Q(1, 4) = q_ * t.c_w2;
  Q(0, 4) = q_ * t.r_w;
  Q(1, 3) = -q_ * t.r_w;
  for (int i = 0; i < 2; ++i)
    for (int j = 3; j < 5; ++j) Q(j, i) = Q(i, j);
  set_vertical_ncv_noise(Q, q_z_, dt);
  return Q;
}
std::unique_ptr<MotionModel> CoordinatedTurnModel::clone() const { return std::make_unique<CoordinatedTurnModel>(*this); }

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
