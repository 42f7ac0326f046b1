#include "drn/tracking/imm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace drn::tracking {

namespace {
constexpr double kTimeTolerance_s = 1e-6;  // as StateFilter::update
constexpr double kLog2Pi = 1.8378770664093454836;

// log N(nu; 0, S) of an innovation (S SPD: the filter checked it before applying the update).
double log_likelihood(const Innovation& inn) {
  Eigen::LLT<MeasurementMatrix> llt(inn.S);
  const auto L = llt.matrixL();
  double log_det = 0.0;
  for (int i = 0; i < inn.dim; ++i) log_det += 2.0 * std::log(L(i, i));
  return -0.5 * (inn.mahalanobis2 + log_det + inn.dim * kLog2Pi);
}
}  // namespace

ModeMatrix mode_transition_matrix(const ModeVector& sojourn_s, double dt_s) {
  const int n = static_cast<int>(sojourn_s.size());
  ModeMatrix A = ModeMatrix::Zero(n, n);  // Lambda dt
  if (n > 1) {
    for (int i = 0; i < n; ++i) {
      const double rate = std::isinf(sojourn_s(i)) ? 0.0 : 1.0 / sojourn_s(i);
      A(i, i) = -rate * dt_s;
      for (int j = 0; j < n; ++j)
        if (j != i) A(i, j) = rate * dt_s / (n - 1);
    }
  }
  // Scaling and squaring: ||A / 2^s|| <= 1/2, then a Taylor series of 16 terms (remainder below
  // 0.5^17 / 17! ~ 5e-20), squared s times.
  const double norm = A.cwiseAbs().rowwise().sum().maxCoeff();
  int s = 0;
  while (norm / std::ldexp(1.0, s) > 0.5) ++s;
  const ModeMatrix B = A / std::ldexp(1.0, s);
  ModeMatrix E = ModeMatrix::Identity(n, n);
  ModeMatrix term = ModeMatrix::Identity(n, n);
  for (int k = 1; k <= 16; ++k) {
    term = (term * B) / static_cast<double>(k);
    E += term;
  }
  for (int k = 0; k < s; ++k) E = (E * E).eval();
  return E;
}

ModeVector stationary_mode_probabilities(const ModeVector& sojourn_s) {
  const int n = static_cast<int>(sojourn_s.size());
  if (sojourn_s.array().isInf().any()) return ModeVector::Constant(n, 1.0 / n);
  return sojourn_s / sojourn_s.sum();
}

ImmFilter::ImmFilter(std::vector<std::unique_ptr<StateFilter>> models, const ModeVector& sojourn_s,
                     const ModeVector& initial_mu)
    : models_(std::move(models)), sojourn_s_(sojourn_s), initial_mu_(initial_mu), mu_(initial_mu) {
  const int n = static_cast<int>(models_.size());
  if (n < 1 || n > kMaxModes)
    throw std::invalid_argument("ImmFilter: needs 1.." + std::to_string(kMaxModes) + " models, got " + std::to_string(n));
  for (const auto& m : models_)
    if (!m) throw std::invalid_argument("ImmFilter: null model filter");
  if (sojourn_s_.size() != n || initial_mu_.size() != n)
    throw std::invalid_argument("ImmFilter: sojourn times and initial probabilities need one entry per model");
  for (int i = 0; i < n; ++i) {
    if (!(sojourn_s_(i) > 0.0) || std::isnan(sojourn_s_(i)))
      throw std::invalid_argument("ImmFilter: mean sojourn time of mode " + std::to_string(i) + " = " +
                                  std::to_string(sojourn_s_(i)) + " s, expected > 0");
    if (!(initial_mu_(i) >= 0.0) || !std::isfinite(initial_mu_(i)))
      throw std::invalid_argument("ImmFilter: initial probability of mode " + std::to_string(i) + " = " +
                                  std::to_string(initial_mu_(i)) + ", expected finite and >= 0");
  }
  if (!(std::abs(initial_mu_.sum() - 1.0) <= 1e-9))
    throw std::invalid_argument("ImmFilter: initial mode probabilities sum to " + std::to_string(initial_mu_.sum()) +
                                ", expected 1");
  gate_filter_ = models_.front()->clone();
}

ImmFilter::ImmFilter(const ImmFilter& o)
    : gate_filter_(o.gate_filter_->clone()), sojourn_s_(o.sojourn_s_), initial_mu_(o.initial_mu_), mu_(o.mu_), x_(o.x_),
      P_(o.P_), time_s_(o.time_s_), initialized_(o.initialized_) {
  models_.reserve(o.models_.size());
  for (const auto& m : o.models_) models_.push_back(m->clone());
}

ImmFilter& ImmFilter::operator=(const ImmFilter& o) {
  if (this != &o) {
    ImmFilter copy(o);
    *this = std::move(copy);
  }
  return *this;
}

bool ImmFilter::initialize(const StateVector& x, const StateMatrix& P, double time_s) {
  // The first model validates (its initialize() changes nothing on failure); the others then accept
  // the same arguments.
  if (!models_.front()->initialize(x, P, time_s)) return false;
  for (std::size_t j = 1; j < models_.size(); ++j) models_[j]->initialize(x, P, time_s);
  mu_ = initial_mu_;
  initialized_ = true;
  combine();
  return true;
}

void ImmFilter::save(ImmSnapshot& out) const {
  out.time_s = time_s_;
  out.modes = mode_count();
  out.mu = mu_;
  for (int j = 0; j < mode_count(); ++j) {
    out.x[static_cast<std::size_t>(j)] = models_[static_cast<std::size_t>(j)]->state();
    out.P[static_cast<std::size_t>(j)] = models_[static_cast<std::size_t>(j)]->covariance();
  }
}

bool ImmFilter::restore(const ImmSnapshot& s) {
  if (s.modes != mode_count()) return false;
  // The snapshot's states came out of these filters, so initialize() accepts them (same symmetrised P).
  for (int j = 0; j < mode_count(); ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (!models_[u]->initialize(s.x[u], s.P[u], s.time_s)) return false;
  }
  mu_ = s.mu;
  initialized_ = true;
  combine();
  return true;
}

void ImmFilter::combine() {
  const int n = mode_count();
  time_s_ = models_.front()->time_s();
  x_ = mu_(0) * models_[0]->state();
  for (int j = 1; j < n; ++j) x_ += mu_(j) * models_[static_cast<std::size_t>(j)]->state();
  P_.setZero();
  for (int j = 0; j < n; ++j) {
    const StateFilter& m = *models_[static_cast<std::size_t>(j)];
    const StateVector d = m.state() - x_;
    P_ += mu_(j) * (m.covariance() + d * d.transpose());
  }
  if (n > 1) gate_filter_->initialize(x_, P_, time_s_);
}

bool ImmFilter::predict(double to_time_s) {
  if (!initialized_ || !std::isfinite(to_time_s) || to_time_s < time_s_) return false;
  const double dt = to_time_s - time_s_;
  if (dt == 0.0) return true;
  const int n = mode_count();
  ImmSnapshot before;
  save(before);
  // Mixing (Bar-Shalom et al. eq. 11.6.6-6 to -10).
  const ModeMatrix Pi = mode_transition_matrix(sojourn_s_, dt);
  ModeVector c = ModeVector::Zero(n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) c(j) += Pi(i, j) * mu_(i);
  std::array<StateVector, kMaxModes> x0{};
  std::array<StateMatrix, kMaxModes> P0{};
  for (int j = 0; j < n; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    if (!(c(j) > 0.0)) {  // a mode nobody moves into keeps its own estimate (its weight stays 0)
      x0[uj] = before.x[uj];
      P0[uj] = before.P[uj];
      continue;
    }
    x0[uj].setZero();
    for (int i = 0; i < n; ++i) x0[uj] += (Pi(i, j) * mu_(i) / c(j)) * before.x[static_cast<std::size_t>(i)];
    P0[uj].setZero();
    for (int i = 0; i < n; ++i) {
      const StateVector d = before.x[static_cast<std::size_t>(i)] - x0[uj];
      P0[uj] += (Pi(i, j) * mu_(i) / c(j)) * (before.P[static_cast<std::size_t>(i)] + d * d.transpose());
    }
  }
  for (int j = 0; j < n; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    // A mode that mixes in nothing (mu_j|j = 1: one mode, or the others at probability 0) keeps its
    // state as it is (re-initialising would only re-symmetrise P).
    const bool own = c(j) > 0.0 && Pi(j, j) * mu_(j) / c(j) == 1.0;
    if ((!own && !models_[uj]->initialize(x0[uj], P0[uj], time_s_)) || !models_[uj]->predict(to_time_s)) {
      restore(before);
      return false;
    }
  }
  mu_ = c / c.sum();
  combine();
  return true;
}

UpdateStatus ImmFilter::update(const RadarMeasurement& z) {
  if (!initialized_) return UpdateStatus::kNotInitialized;
  if (check_measurement(z) != MeasurementFault::kNone) {
    // Counted by the first model's health (as a single filter counts it).
    return models_.front()->update(z);
  }
  if (z.time_s < time_s_ - kTimeTolerance_s) return models_.front()->update(z);  // counts kOutOfOrder
  ImmSnapshot before;
  save(before);
  if (z.time_s > time_s_ && !predict(z.time_s)) return UpdateStatus::kNotPositiveDefinite;
  const int n = mode_count();
  std::array<double, kMaxModes> log_l{};
  Innovation inn;
  for (int j = 0; j < n; ++j) {
    const UpdateStatus s = models_[static_cast<std::size_t>(j)]->update(z, &inn);
    if (s != UpdateStatus::kApplied) {
      restore(before);
      return s;
    }
    log_l[static_cast<std::size_t>(j)] = log_likelihood(inn);
  }
  // mu_j <- c_j L_j / sum_k c_k L_k, scaled by the largest likelihood (one model: exactly 1).
  const double log_max = *std::max_element(log_l.begin(), log_l.begin() + n);
  ModeVector w(n);
  for (int j = 0; j < n; ++j) w(j) = mu_(j) * std::exp(log_l[static_cast<std::size_t>(j)] - log_max);
  const double sum = w.sum();
  if (!(sum > 0.0) || !std::isfinite(sum)) {
    restore(before);
    return UpdateStatus::kNotPositiveDefinite;
  }
  mu_ = w / sum;
  combine();
  return UpdateStatus::kApplied;
}

UpdateStatus ImmFilter::innovation(const RadarMeasurement& z, Innovation& out) const {
  if (!initialized_) return UpdateStatus::kNotInitialized;
  if (mode_count() == 1) return models_.front()->innovation(z, out);  // the combined estimate is model 0's
  return gate_filter_->innovation(z, out);
}

bool ImmFilter::project_onto_constraint(const RowJacobian& a, double value) {
  if (!initialized_) return false;
  ImmSnapshot before;
  save(before);
  for (auto& m : models_)
    if (!m->project_onto_constraint(a, value)) {
      restore(before);
      return false;
    }
  combine();
  return true;
}

FilterHealth ImmFilter::health() const {
  FilterHealth h;
  for (const auto& m : models_) {
    const FilterHealth& g = m->health();
    h.predictions += g.predictions;
    h.updates_applied += g.updates_applied;
    h.rejected_invalid += g.rejected_invalid;
    h.rejected_degenerate += g.rejected_degenerate;
    h.rejected_not_spd += g.rejected_not_spd;
    h.rejected_out_of_order += g.rejected_out_of_order;
    h.prediction_faults += g.prediction_faults;
    h.last_fault_bits |= g.last_fault_bits;
  }
  return h;
}

StateMatrix ImmFilter::transition(double dt_s) const { return models_.front()->motion_model().transition(dt_s); }

StateMatrix ImmFilter::process_noise(double dt_s, const ModeVector& mu) const {
  StateMatrix Q = mu(0) * models_[0]->motion_model().process_noise(dt_s);
  for (int j = 1; j < mode_count(); ++j) Q += mu(j) * models_[static_cast<std::size_t>(j)]->motion_model().process_noise(dt_s);
  return Q;
}

}  // namespace drn::tracking
