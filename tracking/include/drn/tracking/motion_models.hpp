#pragma once
// Target motion models on the state [p; v] (world ENU). Both are linear: x(t+dt) = F(dt) x(t) + w,
// w ~ N(0, Q(dt)), with F(dt) = [I, dt I; 0, I]; they differ in how the noise enters.
#include <limits>
#include <memory>

#include "drn/tracking/state.hpp"

namespace drn::tracking {

/// Interface of a linear motion model (so the filters are independent of the model).
class MotionModel {
 public:
  virtual ~MotionModel() = default;
  /// F(dt) = dx(t+dt)/dx(t); dt_s >= 0.
  virtual StateMatrix transition(double dt_s) const = 0;
  /// Q(dt), symmetric positive semi-definite (m^2, m^2/s, m^2/s^2 blocks).
  virtual StateMatrix process_noise(double dt_s) const = 0;
  /// x(t+dt) = F x, and optionally J_x_x = F.
  StateVector predict(const StateVector& x, double dt_s, StateMatrix* J_x_x = nullptr) const;
  virtual std::unique_ptr<MotionModel> clone() const = 0;
  virtual const char* name() const = 0;
};

/// Nearly constant velocity: continuous white-noise acceleration a(t) with power spectral density
/// q (m^2/s^3) per axis, E[a(t) a(s)] = q delta(t-s) I. Exact discretisation:
///   Q(dt) = q [dt^3/3 I, dt^2/2 I; dt^2/2 I, dt I].
/// Time-consistent: predicting dt1 then dt2 equals predicting dt1 + dt2 (what the delayed-measurement
/// re-filter relies on). Physical choice: a target that changes its velocity by about dv (m/s) over a
/// manoeuvre time T (s) has q ~ dv^2 / T; the velocity random-walk density sigma (m/s per sqrt(s))
/// of the same process is sqrt(q).
/// The vertical axis may have its own PSD q_z (default: q): a drone that holds its altitude accelerates
/// vertically far less than it does horizontally when it turns, and a q_z near 0 lets the filter
/// average the vertical velocity down (exact discretisation per axis, still time-consistent).
class NearlyConstantVelocityModel final : public MotionModel {
 public:
  /// Precondition: accel_psd_m2_per_s3 >= 0 and finite (throws std::invalid_argument otherwise).
  explicit NearlyConstantVelocityModel(double accel_psd_m2_per_s3);
  /// Horizontal (east, north) PSD q and vertical PSD q_z; both >= 0 and finite.
  NearlyConstantVelocityModel(double accel_psd_m2_per_s3, double vertical_accel_psd_m2_per_s3);
  StateMatrix transition(double dt_s) const override;
  StateMatrix process_noise(double dt_s) const override;
  std::unique_ptr<MotionModel> clone() const override;
  const char* name() const override { return "ncv"; }
  double accel_psd_m2_per_s3() const { return q_; }
  double vertical_accel_psd_m2_per_s3() const { return q_z_; }

 private:
  double q_;    ///< horizontal acceleration PSD (m^2/s^3)
  double q_z_;  ///< vertical acceleration PSD (m^2/s^3)
};

/// Random walk (the article's target model, a discrete velocity random walk): at the start of each
/// step the velocity takes a Gaussian increment w ~ N(0, sigma^2 dt I) and is then held over the step,
///   v(t+dt) = v(t) + w,   p(t+dt) = p(t) + dt v(t+dt),
/// with sigma in m/s per sqrt(s) (the velocity spreads by sigma sqrt(t) after t seconds). Hence
///   Q(dt) = sigma^2 dt [dt^2 I, dt I; dt I, I]   (rank 3: one increment drives p and v).
/// This is a discrete-time model: one step of dt is not the same as two steps of dt/2, so it fits a
/// target simulated slot by slot with the same dt; for predictions to arbitrary times (delayed
/// measurements) prefer NearlyConstantVelocityModel with q = sigma^2.
class RandomWalkModel final : public MotionModel {
 public:
  /// Precondition: velocity_noise_mps_per_sqrt_s >= 0 and finite (throws std::invalid_argument).
  explicit RandomWalkModel(double velocity_noise_mps_per_sqrt_s);
  StateMatrix transition(double dt_s) const override;
  StateMatrix process_noise(double dt_s) const override;
  std::unique_ptr<MotionModel> clone() const override;
  const char* name() const override { return "random_walk"; }
  double velocity_noise_mps_per_sqrt_s() const { return sigma_; }

 private:
  double sigma_;  ///< velocity random-walk density (m/s per sqrt(s))
};

/// Coordinated turn with a KNOWN turn rate omega (rad/s, > 0 counter-clockwise seen from above, < 0
/// clockwise): the horizontal velocity rotates at omega, dv_h/dt = omega J v_h (J the +90 deg
/// rotation), the vertical axis is NCV. The state stays [p; v], so F is linear (the standard CT
/// transition, Bar-Shalom et al. sec. 11.7.1):
///   p_h += (sin(w dt)/w) v_h + ((1 - cos(w dt))/w) J v_h,   v_h <- R(w dt) v_h.
/// Why: the simulated target flies its U-turns at a constant rate (its turn limit) for ~20 s, which
/// an NCV model can only follow by a large q (lagging and noisy). In an IMM, modes at +omega and
/// -omega beside a straight NCV mode follow such turns without lag.
/// Process noise: continuous white acceleration of PSD q per horizontal axis (q_z vertically)
/// entering the velocity, discretised exactly through the rotating dynamics,
///   Q = q int_0^dt Phi(s) [0; I] [0; I]^T Phi(s)^T ds,
/// which in closed form is (S = sin(w dt), C = cos(w dt))
///   Q_pp = 2 q (dt - S/w) / w^2 I,  Q_pv = q [(1 - C)/w^2 I - (dt - S/w)/w J],  Q_vv = q dt I
/// (-> the NCV blocks dt^3/3, dt^2/2, dt as w -> 0). Time-consistent like the NCV model (F is a
/// matrix exponential and Q its exact integral). Series expansions for |w dt| < 1e-2 keep it exact to
/// round-off near w = 0.
class CoordinatedTurnModel final : public MotionModel {
 public:
  /// Preconditions: turn_rate finite (0 allowed: NCV); q, q_z finite and >= 0 (throws
  /// std::invalid_argument otherwise).
  CoordinatedTurnModel(double turn_rate_rad_per_s, double accel_psd_m2_per_s3, double vertical_accel_psd_m2_per_s3);
  StateMatrix transition(double dt_s) const override;
  StateMatrix process_noise(double dt_s) const override;
  std::unique_ptr<MotionModel> clone() const override;
  const char* name() const override { return "coordinated_turn"; }
  double turn_rate_rad_per_s() const { return omega_; }
  double accel_psd_m2_per_s3() const { return q_; }
  double vertical_accel_psd_m2_per_s3() const { return q_z_; }

 private:
  double omega_;  ///< turn rate (rad/s), + counter-clockwise
  double q_;      ///< horizontal acceleration PSD (m^2/s^3)
  double q_z_;    ///< vertical acceleration PSD (m^2/s^3)
};

enum class MotionModelKind { kNearlyConstantVelocity, kRandomWalk };

/// Makes a model; `noise` is q (m^2/s^3) for NCV and sigma (m/s per sqrt(s)) for the random walk.
/// `vertical_noise` is NCV's vertical PSD q_z (NaN: q, isotropic); the random walk has none, so a
/// non-NaN value with it throws std::invalid_argument.
std::unique_ptr<MotionModel> make_motion_model(MotionModelKind kind, double noise,
                                               double vertical_noise = std::numeric_limits<double>::quiet_NaN());

}  // namespace drn::tracking
