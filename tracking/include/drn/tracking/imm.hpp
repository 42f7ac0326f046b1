#pragma once
// Interacting multiple model (IMM) estimator (Bar-Shalom, Li, Kirubarajan, "Estimation with
// Applications to Tracking and Navigation", sec. 11.6.6) over N <= kMaxModes model-matched filters
// (EKF or UKF, each with its own motion model), for a target that switches between flying straight
// and manoeuvring.
//
// The modes are a continuous-time Markov chain: mode i is left at the rate 1/tau_i (tau_i its mean
// sojourn time, s) towards the other modes equally, so the transition matrix over dt is
// Pi(dt) = expm(Lambda dt) with Lambda_ii = -1/tau_i, Lambda_ij = 1/(tau_i (N-1)). Why continuous
// time: measurements arrive at arbitrary times (own slot, relayed ones, several sensors at the same
// time); Pi(0) = I, so frames of several sensors at one time are sequential Bayes updates of the mode
// probabilities without mixing in between, and Pi(dt1) Pi(dt2) = Pi(dt1 + dt2).
//
// One cycle = predict(t) then update(z) at t:
//   predict: mixing with Pi(dt) (c_j = sum_i pi_ij mu_i, mu_i|j = pi_ij mu_i / c_j, x0_j, P0_j the
//            mixed moments) and each model's own prediction to t; the mode probabilities become c_j.
//   update:  each model's update; mu_j <- c_j L_j / sum_k c_k L_k with L_j = N(nu_j; 0, S_j), the
//            model's innovation likelihood (computed in logs, so a far outlier cannot underflow all).
// After every operation the combined (moment-matched) estimate x = sum mu_j x_j,
// P = sum mu_j (P_j + (x_j - x)(x_j - x)^T) is what state()/covariance() return. A refused operation
// (any model refusing) leaves every model and the probabilities as they were. Nothing allocates
// after construction; nothing throws after construction.
//
// Gating (innovation()): the innovation of the combined estimate, i.e. of the mixture's first two
// moments, against one chi-square threshold. Why the combined estimate and not the mixture's
// likelihood: the chi-square gate probability is defined for one Gaussian, and the moment-matched
// Gaussian has exactly the mixture's mean and covariance (the spread of the model means included, so
// a detection the manoeuvre model expects is not gated out while the straight model dominates); the
// nearest-neighbour rule and the missed-step rule of the tracker then work unchanged; and it costs
// one innovation per detection instead of N.
#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "drn/tracking/filter.hpp"

namespace drn::tracking {

inline constexpr int kMaxModes = 3;

using ModeVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxModes, 1>;
using ModeMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxModes, kMaxModes>;

/// Pi(dt) = expm(Lambda dt) of the chain above; rows sum to 1. sojourn_s: one entry per mode, > 0
/// (+inf: a mode that is never left). Scaling and squaring with a 16-term Taylor series: exact to
/// round-off for these sizes.
ModeMatrix mode_transition_matrix(const ModeVector& sojourn_s, double dt_s);
/// Stationary distribution of the chain: mu_j proportional to tau_j (uniform if any tau is +inf).
ModeVector stationary_mode_probabilities(const ModeVector& sojourn_s);

/// Everything the IMM needs to resume (the tracker's checkpoints).
struct ImmSnapshot {
  double time_s = 0.0;
  int modes = 0;
  ModeVector mu;
  std::array<StateVector, kMaxModes> x{};
  std::array<StateMatrix, kMaxModes> P{};
};

class ImmFilter {
 public:
  /// models: 1..kMaxModes filters (their states are ignored: initialize() sets them); sojourn_s and
  /// initial_mu one entry per model (initial_mu >= 0, summing to 1 within 1e-9). Throws
  /// std::invalid_argument on a bad argument.
  ImmFilter(std::vector<std::unique_ptr<StateFilter>> models, const ModeVector& sojourn_s, const ModeVector& initial_mu);
  ImmFilter(const ImmFilter& other);
  ImmFilter& operator=(const ImmFilter& other);
  ImmFilter(ImmFilter&&) noexcept = default;
  ImmFilter& operator=(ImmFilter&&) noexcept = default;
  ~ImmFilter() = default;

  /// Every model at (x, P), mode probabilities at their initial values. False (nothing changed) if x
  /// is not finite or P not SPD.
  bool initialize(const StateVector& x, const StateMatrix& P, double time_s);
  bool initialized() const { return initialized_; }

  /// Mixing and model-matched predictions to to_time_s (>= time_s(); earlier: no-op, false; equal:
  /// nothing to do, true). False, state unchanged, if a model's prediction fails.
  bool predict(double to_time_s);
  /// predict(z.time_s) if later, then every model's update and the mode probabilities. Not kApplied
  /// (state unchanged) if any model refuses.
  UpdateStatus update(const RadarMeasurement& z);
  /// Innovation of z against the combined estimate (see the file comment). No change.
  UpdateStatus innovation(const RadarMeasurement& z, Innovation& out) const;
  /// Every model's mean onto the plane a x = value (StateFilter::project_onto_constraint), so the
  /// combined mean lands on it too. False, state unchanged, if a model refuses.
  bool project_onto_constraint(const RowJacobian& a, double value);

  const StateVector& state() const { return x_; }
  const StateMatrix& covariance() const { return P_; }
  double time_s() const { return time_s_; }
  const ModeVector& mode_probabilities() const { return mu_; }
  int mode_count() const { return static_cast<int>(models_.size()); }
  const StateFilter& model(int j) const { return *models_[static_cast<std::size_t>(j)]; }
  const ModeVector& sojourn_s() const { return sojourn_s_; }
  const ModeVector& initial_mode_probabilities() const { return initial_mu_; }
  /// Sum of the models' counters.
  FilterHealth health() const;

  /// F(dt) of the first (straight-flight) model. With NCV modes it is common to all; with coordinated-
  /// turn modes (TrackerConfig::imm_turn_rate_rad_per_s) the look-aheads and coasts outside the filter
  /// thus extrapolate straight, the turns entering only through process_noise's mixture (a chosen
  /// simplification: a coasted track has no fresh evidence of which way it turns).
  StateMatrix transition(double dt_s) const;
  /// Process noise of a prediction of the combined estimate over dt with mode probabilities mu kept
  /// (sum_j mu_j Q_j(dt)): for look-aheads and coasting outside the filter.
  StateMatrix process_noise(double dt_s, const ModeVector& mu) const;
  StateMatrix process_noise(double dt_s) const { return process_noise(dt_s, mu_); }

  void save(ImmSnapshot& out) const;
  /// Restores a snapshot of a filter with the same models. False (nothing changed) if it does not fit.
  bool restore(const ImmSnapshot& s);

 private:
  void combine();

  std::vector<std::unique_ptr<StateFilter>> models_;
  std::unique_ptr<StateFilter> gate_filter_;  ///< holds the combined estimate for innovation()
  ModeVector sojourn_s_;
  ModeVector initial_mu_;
  ModeVector mu_;
  StateVector x_ = StateVector::Zero();
  StateMatrix P_ = StateMatrix::Identity();
  double time_s_ = 0.0;
  bool initialized_ = false;
};

}  // namespace drn::tracking
