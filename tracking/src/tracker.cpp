#include "drn/tracking/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "drn/tracking/chi_square.hpp"
#include "drn/tracking/initiation.hpp"
#include "drn/tracking/measurement_models.hpp"

namespace drn::tracking {

namespace {
constexpr double kTimeEps_s = 1e-9;

bool entry_less(const RadarMeasurement& a, std::uint64_t oa, const RadarMeasurement& b, std::uint64_t ob) {
  if (a.time_s != b.time_s) return a.time_s < b.time_s;
  if (a.sensor_id != b.sensor_id) return a.sensor_id < b.sensor_id;
  return oa < ob;
}

// Cap on the combinations of per-sensor detections tried for a multi-sensor initiation.
constexpr std::size_t kMaxInitCombinations = 256;
// Cap on the single-measurement (range + bearing) candidates tried for an initiation.
constexpr std::size_t kMaxInitCandidates = 64;
}  // namespace

std::string TrackerConfig::check() const {
  std::ostringstream os;
  auto bad = [&](const char* key, double v, const char* expected) {
    os << "tracker config: " << key << " = " << v << ", expected " << expected;
  };
  if (!(motion_noise >= 0.0) || !std::isfinite(motion_noise)) bad("motion_noise", motion_noise, "finite and >= 0");
  else if (!std::isnan(vertical_motion_noise) && (!(vertical_motion_noise >= 0.0) || !std::isfinite(vertical_motion_noise)))
    bad("vertical_motion_noise", vertical_motion_noise, "NaN (same as motion_noise) or finite and >= 0");
  else if (!std::isnan(vertical_motion_noise) && motion == MotionModelKind::kRandomWalk)
    bad("vertical_motion_noise", vertical_motion_noise, "NaN with the random-walk model (it has one isotropic sigma)");
  else if (imm && (!(imm_manoeuvre_motion_noise >= 0.0) || !std::isfinite(imm_manoeuvre_motion_noise)))
    bad("imm_manoeuvre_motion_noise", imm_manoeuvre_motion_noise, "finite and >= 0");
  else if (imm && !(imm_straight_sojourn_s > 0.0 && std::isfinite(imm_straight_sojourn_s)))
    bad("imm_straight_sojourn_s", imm_straight_sojourn_s, "finite and > 0");
  else if (imm && !(imm_manoeuvre_sojourn_s > 0.0 && std::isfinite(imm_manoeuvre_sojourn_s)))
    bad("imm_manoeuvre_sojourn_s", imm_manoeuvre_sojourn_s, "finite and > 0");
  else if (imm && (!(imm_turn_rate_rad_per_s >= 0.0) || !std::isfinite(imm_turn_rate_rad_per_s) ||
                    imm_turn_rate_rad_per_s > std::numbers::pi))
    bad("imm_turn_rate_rad_per_s", imm_turn_rate_rad_per_s, "finite, in [0, pi] (0: no turn modes)");
  else if (imm && imm_turn_rate_rad_per_s > 0.0 && (!(imm_turn_motion_noise >= 0.0) || !std::isfinite(imm_turn_motion_noise)))
    bad("imm_turn_motion_noise", imm_turn_motion_noise, "finite and >= 0");
  else if (imm && imm_turn_rate_rad_per_s > 0.0 && motion != MotionModelKind::kNearlyConstantVelocity)
    bad("imm_turn_rate_rad_per_s", imm_turn_rate_rad_per_s, "0 unless the motion model is NCV");
  else if (!(gate_probability > 0.0 && gate_probability < 1.0)) bad("gate_probability", gate_probability, "in (0, 1)");
  else if (!(history_s >= 0.0) || !std::isfinite(history_s)) bad("history_s", history_s, "finite and >= 0");
  else if (max_checkpoints < 2) bad("max_checkpoints", max_checkpoints, ">= 2");
  else if (max_history_measurements < 1) bad("max_history_measurements", max_history_measurements, ">= 1");
  else if (max_pending_measurements < 1) bad("max_pending_measurements", max_pending_measurements, ">= 1");
  else if (!(init_window_s >= 0.0) || !std::isfinite(init_window_s)) bad("init_window_s", init_window_s, "finite and >= 0");
  else if (!(init_speed_sigma_mps > 0.0) || !std::isfinite(init_speed_sigma_mps))
    bad("init_speed_sigma_mps", init_speed_sigma_mps, "finite and > 0");
  else if (!std::isnan(init_vertical_speed_sigma_mps) &&
           (!(init_vertical_speed_sigma_mps > 0.0) || !std::isfinite(init_vertical_speed_sigma_mps)))
    bad("init_vertical_speed_sigma_mps", init_vertical_speed_sigma_mps, "NaN (same as init_speed_sigma_mps) or finite and > 0");
  else if (!std::isfinite(init_altitude_hint_m)) bad("init_altitude_hint_m", init_altitude_hint_m, "finite");
  else if (!(init_altitude_sigma_m > 0.0) || !std::isfinite(init_altitude_sigma_m))
    bad("init_altitude_sigma_m", init_altitude_sigma_m, "finite and > 0");
  else if (confirm_hits < 1) bad("confirm_hits", confirm_hits, ">= 1");
  else if (!(tentative_timeout_s > 0.0)) bad("tentative_timeout_s", tentative_timeout_s, "> 0");
  else if (!(lost_after_s > 0.0)) bad("lost_after_s", lost_after_s, "> 0");
  else if (!(max_position_sigma_m > 0.0)) bad("max_position_sigma_m", max_position_sigma_m, "> 0");
  else if (drop_after_missed_steps < 0) bad("drop_after_missed_steps", drop_after_missed_steps, ">= 0");
  else if (!(min_altitude_m <= max_altitude_m)) bad("min_altitude_m", min_altitude_m, "<= max_altitude_m");
  else if (!(init_max_range_m > 0.0)) bad("init_max_range_m", init_max_range_m, "> 0");

  return os.str();
}

const char* to_string(TrackStatus s) {
  switch (s) {
    case TrackStatus::kNone: return "none";
    case TrackStatus::kTentative: return "tentative";
    case TrackStatus::kConfirmed: return "confirmed";
    case TrackStatus::kLost: return "lost";
  }
  return "?";
}

namespace {
// The tracker's filter: one mode (the plain EKF/UKF) or the two-mode IMM of the config.
ImmFilter make_tracker_filter(const TrackerConfig& c) {
  if (const std::string err = c.check(); !err.empty()) throw std::invalid_argument(err);
  auto motion = [&](double q) { return make_motion_model(c.motion, q, c.vertical_motion_noise); };
  std::vector<std::unique_ptr<StateFilter>> models;
  models.push_back(make_filter(c.filter, motion(c.motion_noise), c.ekf));
  if (!c.imm) return ImmFilter(std::move(models), ModeVector::Constant(1, 1.0), ModeVector::Constant(1, 1.0));
  if (c.imm_turn_rate_rad_per_s > 0.0) {
    const double q_z = std::isnan(c.vertical_motion_noise) ? c.imm_turn_motion_noise : c.vertical_motion_noise;
    for (const double w : {c.imm_turn_rate_rad_per_s, -c.imm_turn_rate_rad_per_s})
      models.push_back(make_filter(c.filter, std::make_unique<CoordinatedTurnModel>(w, c.imm_turn_motion_noise, q_z), c.ekf));
    ModeVector sojourn(3);
    sojourn << c.imm_straight_sojourn_s, c.imm_manoeuvre_sojourn_s, c.imm_manoeuvre_sojourn_s;
    return ImmFilter(std::move(models), sojourn, stationary_mode_probabilities(sojourn));
  }
  models.push_back(make_filter(c.filter, motion(c.imm_manoeuvre_motion_noise), c.ekf));
  ModeVector sojourn(2);
  sojourn << c.imm_straight_sojourn_s, c.imm_manoeuvre_sojourn_s;
  return ImmFilter(std::move(models), sojourn, stationary_mode_probabilities(sojourn));
}
}  // namespace

Tracker::Tracker(const TrackerConfig& config) : config_(config), filter_(make_tracker_filter(config)) {
  pending_.reserve(static_cast<std::size_t>(config_.max_pending_measurements));
  incoming_.reserve(static_cast<std::size_t>(config_.max_pending_measurements));
  history_.reserve(static_cast<std::size_t>(config_.max_history_measurements));
  merged_.reserve(static_cast<std::size_t>(config_.max_history_measurements + config_.max_pending_measurements));
  init_buffer_.reserve(static_cast<std::size_t>(config_.max_pending_measurements));
  checkpoints_.reserve(static_cast<std::size_t>(config_.max_checkpoints));
  replay_times_.reserve(static_cast<std::size_t>(config_.max_checkpoints));
  gate_[0] = 0.0;
  for (int d = 1; d <= kMaxMeasurementDim; ++d) gate_[static_cast<std::size_t>(d)] = chi_square_quantile(config_.gate_probability, d);
}

Tracker::Tracker(const Tracker& o)
    : config_(o.config_), filter_(o.filter_), book_(o.book_), pending_(o.pending_), incoming_(o.incoming_),
      history_(o.history_), merged_(o.merged_), init_buffer_(o.init_buffer_), checkpoints_(o.checkpoints_),
      replay_times_(o.replay_times_), gate_(o.gate_), estimate_(o.estimate_), coast_(o.coast_), counters_(o.counters_),
      next_order_(o.next_order_), last_step_s_(o.last_step_s_) {
  // Copies keep the reserved capacities of the original's buffers (vector copies do not).
  pending_.reserve(o.pending_.capacity());
  incoming_.reserve(o.incoming_.capacity());
  history_.reserve(o.history_.capacity());
  merged_.reserve(o.merged_.capacity());
  init_buffer_.reserve(o.init_buffer_.capacity());
  checkpoints_.reserve(o.checkpoints_.capacity());
  replay_times_.reserve(o.replay_times_.capacity());
}

Tracker& Tracker::operator=(const Tracker& o) {
  if (this != &o) {
    Tracker copy(o);
    *this = std::move(copy);
  }
  return *this;
}

void Tracker::add(const RadarMeasurement& z) {
  ++counters_.received;
  if (check_measurement(z) != MeasurementFault::kNone) {
    ++counters_.rejected_invalid;
    return;
  }
  if (pending_.size() >= static_cast<std::size_t>(config_.max_pending_measurements)) {
    ++counters_.rejected_overflow;
    return;
  }
  pending_.push_back(Entry{z, next_order_++, false, false});
}

void Tracker::add(std::span<const RadarMeasurement> zs) {
  for (const RadarMeasurement& z : zs) add(z);
}

const TrackEstimate& Tracker::step(double now_s) {
  if (!std::isfinite(now_s) || now_s < last_step_s_) now_s = last_step_s_;
  last_step_s_ = now_s;
  // Move the measurements due by now into incoming_; later ones wait for their step.
  incoming_.clear();
  std::size_t keep = 0;
  for (std::size_t i = 0; i < pending_.size(); ++i) {
    if (pending_[i].z.time_s <= now_s + kTimeEps_s) incoming_.push_back(pending_[i]);
    else pending_[keep++] = pending_[i];
  }
  counters_.deferred += pending_.size() - incoming_.size();
  pending_.resize(keep);
  std::sort(incoming_.begin(), incoming_.end(),
            [](const Entry& a, const Entry& b) { return entry_less(a.z, a.order, b.z, b.order); });

  if (book_.status == TrackStatus::kTentative || book_.status == TrackStatus::kConfirmed) {
    process_active(now_s);
  } else {
    if (book_.status == TrackStatus::kLost) filter_.predict(now_s);  // coast while lost
    try_initiate(now_s);
  }
  trim_history(now_s);
  refresh_estimate();
  return estimate_;
}

bool Tracker::start_from_cue(const StateVector& x, const StateMatrix& P, double time_s) {
  if (!filter_.initialize(x, P, time_s)) return false;
  coast_.status = TrackStatus::kNone;
  ++counters_.initiations;
  ++estimate_.track_id;
  book_ = Bookkeeping{TrackStatus::kConfirmed, config_.confirm_hits, time_s};
  checkpoints_.clear();
  history_.clear();
  init_buffer_.clear();
  push_checkpoint();
  last_step_s_ = std::max(last_step_s_, time_s);
  refresh_estimate();
  return true;
}

void Tracker::refresh_estimate() {
  estimate_.status = book_.status;
  estimate_.time_s = filter_.time_s();
  estimate_.x = filter_.state();
  estimate_.P = filter_.covariance();
  estimate_.last_update_s = book_.last_update_s;
  if (book_.status == TrackStatus::kConfirmed) coast_.status = TrackStatus::kNone;  // the fall-back is no longer needed
}

void Tracker::remember_coast() {
  coast_ = TrackEstimate{TrackStatus::kLost, filter_.time_s(), filter_.state(), filter_.covariance(),
                         book_.last_update_s, estimate_.track_id};
  coast_mu_ = filter_.mode_probabilities();
}

TrackEstimate Tracker::reported_estimate() const {
  if (book_.status == TrackStatus::kConfirmed || book_.status == TrackStatus::kLost) return estimate_;
  if (coast_.status == TrackStatus::kNone) return TrackEstimate{};
  // Coast the stored track to the last step time, as the filter coasts a lost track (predict only).
  // (IMM: with the mode probabilities kept, sum_j mu_j Q_j.)
  const double dt = std::max(0.0, last_step_s_ - coast_.time_s);
  const StateMatrix F = filter_.transition(dt);
  TrackEstimate r = coast_;
  r.time_s = coast_.time_s + dt;
  r.x = F * coast_.x;
  r.P = F * coast_.P * F.transpose() + filter_.process_noise(dt, coast_mu_);
  return r;
}

void Tracker::process_active(double now_s) {
  const double t_filter = filter_.time_s();
  // A measurement is late if the last checkpoint (the filter time at the start of this step) already
  // covers its time: it must go in before that checkpoint.
  auto is_late = [&](const Entry& e) { return e.z.time_s <= t_filter + kTimeEps_s; };
  bool any_late = !incoming_.empty() && is_late(incoming_.front());
  if (any_late) {
    for (Entry& e : incoming_) e.late = is_late(e);
    if (config_.delay_policy == DelayPolicy::kDiscard) {
      const auto before = incoming_.size();
      std::erase_if(incoming_, [](const Entry& e) { return e.late; });
      counters_.rejected_too_old += before - incoming_.size();
      any_late = false;
    } else if (config_.delay_policy == DelayPolicy::kApplyAsCurrent) {
      // Baseline only: pretend a late measurement was taken at the step time.
      for (Entry& e : incoming_)
        if (e.late) e.z.time_s = now_s;
      std::sort(incoming_.begin(), incoming_.end(),
                [](const Entry& a, const Entry& b) { return entry_less(a.z, a.order, b.z, b.order); });
      any_late = false;
    }
  }
  if (any_late) {
    // Roll back to the latest checkpoint strictly before the earliest late measurement. Invariant:
    // checkpoint k includes exactly the accepted measurements with time <= its time.
    const double t_first = incoming_.front().z.time_s;
    std::size_t j = checkpoints_.size();
    for (std::size_t k = checkpoints_.size(); k-- > 0;) {
      if (checkpoints_[k].time_s < t_first - kTimeEps_s) {
        j = k;
        break;
      }
    }
    if (j == checkpoints_.size()) {
      // Older than the history (or than the track): drop those that no checkpoint precedes.
      const double t_oldest = checkpoints_.empty() ? t_filter : checkpoints_.front().time_s;
      const auto before = incoming_.size();
      std::erase_if(incoming_, [&](const Entry& e) { return e.z.time_s <= t_oldest + kTimeEps_s; });
      counters_.rejected_too_old += before - incoming_.size();
      if (!incoming_.empty() && incoming_.front().late) {
        process_active(now_s);  // recurse once: now a checkpoint precedes every late measurement
        return;
      }
    } else {
      replay(j, now_s);
      return;
    }
  }
  for (std::size_t i = 0; i < incoming_.size();) {
    std::size_t end = i + 1;
    while (end < incoming_.size() && incoming_[end].z.time_s == incoming_[i].z.time_s &&
           incoming_[end].z.sensor_id == incoming_[i].z.sensor_id)
      ++end;
    process_frame(std::span<const Entry>(incoming_.data() + i, end - i));
    if (book_.status == TrackStatus::kNone) return;
    i = end;
  }
  close_step(now_s);
}

void Tracker::replay(std::size_t j, double now_s) {
  ++counters_.refilters;
  const Checkpoint& cp = checkpoints_[j];
  filter_.restore(cp.filter);
  book_ = cp.book;
  replay_times_.clear();
  for (std::size_t k = j + 1; k < checkpoints_.size(); ++k) replay_times_.push_back(checkpoints_[k].time_s);
  checkpoints_.resize(j + 1);
  // Accepted measurements after the checkpoint are re-applied without re-association.
  merged_.clear();
  std::size_t keep = 0;
  for (std::size_t i = 0; i < history_.size(); ++i) {
    if (history_[i].z.time_s > cp.time_s) {
      merged_.push_back(history_[i]);
      merged_.back().preassociated = true;
    } else {
      history_[keep++] = history_[i];
    }
  }
  history_.resize(keep);
  for (const Entry& e : incoming_) merged_.push_back(e);
  std::sort(merged_.begin(), merged_.end(), [](const Entry& a, const Entry& b) {
    if (a.preassociated != b.preassociated && a.z.time_s == b.z.time_s && a.z.sensor_id == b.z.sensor_id)
      return a.preassociated;  // frames of the same sensor and time: the accepted ones first
    return entry_less(a.z, a.order, b.z, b.order);
  });
  std::size_t i = 0;
  auto run_until = [&](double t_end) {
    while (i < merged_.size() && merged_[i].z.time_s <= t_end + kTimeEps_s) {
      std::size_t end = i + 1;
      while (end < merged_.size() && merged_[end].z.time_s == merged_[i].z.time_s &&
             merged_[end].z.sensor_id == merged_[i].z.sensor_id &&
             merged_[end].preassociated == merged_[i].preassociated)
        ++end;
      process_frame(std::span<const Entry>(merged_.data() + i, end - i));
      i = end;
      if (book_.status == TrackStatus::kNone) return false;
    }
    return true;
  };
  for (double t_k : replay_times_) {
    if (!run_until(t_k)) return;
    close_step(t_k);
    if (book_.status != TrackStatus::kTentative && book_.status != TrackStatus::kConfirmed) return;
  }
  if (!run_until(now_s)) return;
  close_step(now_s);
}

void Tracker::process_frame(std::span<const Entry> frame) {
  const double t = frame.front().z.time_s;
  if (t > filter_.time_s() && !filter_.predict(t)) {
    counters_.filter_refused += frame.size();
    return;
  }
  auto accept = [&](const Entry& e) {
    if (history_.size() >= static_cast<std::size_t>(config_.max_history_measurements)) {
      history_.erase(history_.begin());  // oldest first: it is the least likely to be replayed
      ++counters_.rejected_overflow;
    }
    Entry stored = e;
    stored.preassociated = true;
    stored.late = false;
    history_.push_back(stored);
    ++book_.hits;
    book_.last_update_s = std::max(book_.last_update_s, t);
    if (book_.status == TrackStatus::kTentative && book_.hits >= config_.confirm_hits)
      book_.status = TrackStatus::kConfirmed;
  };
  ++book_.frames_this_step;
  if (frame.front().preassociated) {
    bool any = false;
    for (const Entry& e : frame)
      if (filter_.update(e.z) == UpdateStatus::kApplied) {
        accept(e);
        any = true;
      }
    book_.frames_associated_this_step += any ? 1 : 0;
    return;
  }
  // Nearest neighbour among the gated detections of this frame.
  std::size_t best = frame.size();
  double best_d2 = 0.0;
  Innovation inn;
  for (std::size_t k = 0; k < frame.size(); ++k) {
    if (filter_.innovation(frame[k].z, inn) != UpdateStatus::kApplied) continue;
    if (inn.mahalanobis2 <= gate_threshold(inn.dim) && (best == frame.size() || inn.mahalanobis2 < best_d2)) {
      best = k;
      best_d2 = inn.mahalanobis2;
    }
  }
  counters_.false_alarms += frame.size() - (best == frame.size() ? 0 : 1);
  if (best == frame.size()) return;
  if (filter_.update(frame[best].z) != UpdateStatus::kApplied) {
    ++counters_.filter_refused;
    return;
  }
  ++counters_.associated;
  if (frame[best].late) ++counters_.delayed_applied;
  accept(frame[best]);
  ++book_.frames_associated_this_step;
}

void Tracker::close_step(double t_s) {
  if (t_s > filter_.time_s()) filter_.predict(t_s);
  // A missed step: at least half of the step's frames (sensor, time) found no detection inside the
  // gate. Not only "none associated": a track that has left the target can keep one or two sensors'
  // detections inside the gate, those whose line of sight is across the error (a range does not see
  // an error across it), while the other sensors' detections fall outside; their updates then keep
  // the track confirmed and wrong (measured in range-only tracking after a sudden turn of the target:
  // one of four ranges gated for 12 s while the error grew to 19 m; in signal mode two of four for
  // 11 s). With a 0.999 gate, half of the true detections outside it by chance in 3 steps in a row is
  // as unlikely as before (below 1e-8 for two frames a step).
  if (book_.frames_this_step > 0) {
    const bool missed = 2 * book_.frames_associated_this_step <= book_.frames_this_step;
    book_.missed_steps = missed ? book_.missed_steps + 1 : 0;
  }
  book_.frames_this_step = 0;
  book_.frames_associated_this_step = 0;
  if (config_.drop_after_missed_steps > 0 && book_.missed_steps >= config_.drop_after_missed_steps &&
      (book_.status == TrackStatus::kTentative || book_.status == TrackStatus::kConfirmed)) {
    ++counters_.missed_step_drops;
    if (book_.status == TrackStatus::kTentative) {
      ++counters_.tentative_dropped;
      drop_track();
    } else {
      ++counters_.losses;
      book_.status = TrackStatus::kLost;
      book_.missed_steps = 0;
      checkpoints_.clear();
      history_.clear();
      coast_from_last_position();
    }
    return;
  }
  if (book_.status == TrackStatus::kTentative && t_s - book_.last_update_s > config_.tentative_timeout_s) {
    ++counters_.tentative_dropped;
    drop_track();
    return;
  }
  if (book_.status == TrackStatus::kConfirmed) {
    const double pos_sigma = std::sqrt(filter_.covariance().topLeftCorner<3, 3>().trace());
    if (t_s - book_.last_update_s > config_.lost_after_s || !(pos_sigma <= config_.max_position_sigma_m)) {
      ++counters_.losses;
      book_.status = TrackStatus::kLost;
      checkpoints_.clear();
      history_.clear();
      coast_from_last_position();
      return;
    }
  }
  const double z = filter_.state()(2);
  if (z < config_.min_altitude_m || z > config_.max_altitude_m) {
    RowJacobian a = RowJacobian::Zero();
    a(2) = 1.0;
    const double edge = z < config_.min_altitude_m ? config_.min_altitude_m : config_.max_altitude_m;
    filter_.project_onto_constraint(a, edge);
  }
  if (checkpoints_.size() >= static_cast<std::size_t>(config_.max_checkpoints)) checkpoints_.erase(checkpoints_.begin());
  push_checkpoint();
}

void Tracker::push_checkpoint() {
  checkpoints_.emplace_back();
  Checkpoint& cp = checkpoints_.back();
  cp.time_s = filter_.time_s();
  filter_.save(cp.filter);
  cp.book = book_;
}

Eigen::Matrix3d Tracker::velocity_prior_covariance() const {
  const double sh = config_.init_speed_sigma_mps;
  const double sz = std::isnan(config_.init_vertical_speed_sigma_mps) ? sh : config_.init_vertical_speed_sigma_mps;
  return Eigen::Vector3d(sh * sh, sh * sh, sz * sz).asDiagonal();
}

void Tracker::coast_from_last_position() {
  // A lost track's velocity is not to be trusted (it is what let the estimate leave): revert it to
  // the initiation prior (zero mean, velocity_prior_covariance(), uncorrelated with the position),
  // so the coasting estimate stays where the target was last known and its covariance grows with the
  // prior speed, instead of flying off along a wrong velocity.
  // Keeping the last velocity (coasting on by the motion model) or decaying it towards the prior's
  // zero mean (an Ornstein-Uhlenbeck velocity with 42 s, the heading correlation time that the IMM's
  // mode chain of +-8 deg/s turns implies) is the better estimator only while that velocity still
  // tells something about the target's. Measured
  // (18 Dec, single radar of the default scenario, 30 runs, 56 losses): at the loss a track's velocity
  // is 0.83 m/s rms against the target's 1.5, its mean dot product with the true velocity 0.41 m^2/s^2
  // of 2.25 (0.95 with the target's velocity 15 s earlier: the hidden target has turned since);
  // over the lost slots kept / decayed gave a velocity error of 1.471 / 1.468 m/s against the reset's
  // 1.500, Table 1 (100 runs) single 1.160 -> 1.158 / 1.157 m/s (paired s.e. 0.006), and keeping it
  // raised the single radar's NEES 4.34 -> 5.47 (the motion model's covariance does not grow with the
  // turns the target makes while hidden). Not adopted: no gain to pay for a second coasting model.
  StateVector x = filter_.state();
  StateMatrix P = filter_.covariance();
  x.tail<3>().setZero();
  P.topRightCorner<3, 3>().setZero();
  P.bottomLeftCorner<3, 3>().setZero();
  P.bottomRightCorner<3, 3>() = velocity_prior_covariance();
  filter_.initialize(x, P, filter_.time_s());
}

void Tracker::drop_track() {
  book_ = Bookkeeping{};
  checkpoints_.clear();
  history_.clear();
}

void Tracker::trim_history(double now_s) {
  const double horizon = now_s - config_.history_s;
  std::size_t drop = 0;
  while (drop + 1 < checkpoints_.size() && checkpoints_[drop + 1].time_s <= horizon) ++drop;
  if (drop > 0) checkpoints_.erase(checkpoints_.begin(), checkpoints_.begin() + static_cast<std::ptrdiff_t>(drop));
  if (!checkpoints_.empty()) {
    const double t0 = checkpoints_.front().time_s;
    std::erase_if(history_, [&](const Entry& e) { return e.z.time_s <= t0; });
  }
}

// ------------------------------------------------------------------------------------ initiation

namespace {
// Squared Mahalanobis distance of z against a candidate state (x0, P0) at t0, predicted without
// process noise to z's time (the velocity prior already spreads the position over the window).
std::optional<double> candidate_distance(const StateVector& x0, const StateMatrix& P0, double t0,
                                         const RadarMeasurement& z, int& dim) {
  StateMatrix F = StateMatrix::Identity();
  const double dt = z.time_s - t0;
  F.topRightCorner<3, 3>() = dt * Eigen::Matrix3d::Identity();
  const StateVector x = F * x0;
  const StateMatrix P = F * P0 * F.transpose();
  MeasurementVector h;
  MeasurementJacobian H;
  if (!predict_measurement(x, z.sensor, z.components, h, &H)) return std::nullopt;
  const MeasurementVector nu = measurement_residual(measured_values(z), h, z.components);
  const MeasurementMatrix S = H * P * H.transpose() + noise_covariance(z);
  Eigen::LLT<MeasurementMatrix> llt(S);
  if (llt.info() != Eigen::Success) return std::nullopt;
  dim = static_cast<int>(h.rows());
  return nu.dot(llt.solve(nu));
}
}  // namespace

void Tracker::try_initiate(double now_s) {
  for (const Entry& e : incoming_) init_buffer_.push_back(e);
  if (init_buffer_.empty()) return;
  std::sort(init_buffer_.begin(), init_buffer_.end(),
            [](const Entry& a, const Entry& b) { return entry_less(a.z, a.order, b.z, b.order); });
  const double t_newest = init_buffer_.back().z.time_s;
  std::erase_if(init_buffer_, [&](const Entry& e) { return e.z.time_s < t_newest - config_.init_window_s; });

  const Eigen::Matrix3d P_vv = velocity_prior_covariance();
  struct Candidate {
    StateVector x;
    StateMatrix P;
    double t0 = 0.0;
    int support = -1;
    double chi2 = 0.0;
    std::vector<std::uint64_t> used;  // orders of the measurements in the fix
  };
  std::optional<Candidate> best;
  auto consider = [&](const PositionFix& fix, const std::vector<const Entry*>& used) {
    if (fix.residual_dof > 0 && fix.residual_chi2 > chi_square_quantile(config_.gate_probability, fix.residual_dof))
      return;
    for (const Entry* e : used)
      if (!((fix.position_m - e->z.sensor.position_m).norm() <= config_.init_max_range_m)) return;
    const double sz = std::sqrt(std::max(0.0, fix.covariance_m2(2, 2)));
    if (fix.position_m.z() < config_.min_altitude_m - 3.0 * sz || fix.position_m.z() > config_.max_altitude_m + 3.0 * sz)
      return;
    Candidate c;
    double t_min = used.front()->z.time_s, t_max = t_min;
    for (const Entry* e : used) {
      t_min = std::min(t_min, e->z.time_s);
      t_max = std::max(t_max, e->z.time_s);
      c.used.push_back(e->order);
    }
    // The fix treats its measurements as simultaneous: widen it by how far the target can move over
    // their time spread at the prior velocity (per axis: a level target's fix widens little vertically).
    const double spread = t_max - t_min;
    c.t0 = t_max;
    c.x = StateVector::Zero();
    c.x.head<3>() = fix.position_m;
    c.P = StateMatrix::Zero();
    c.P.topLeftCorner<3, 3>() = fix.covariance_m2 + spread * spread * P_vv;
    c.P.bottomRightCorner<3, 3>() = P_vv;
    c.chi2 = fix.residual_chi2;
    c.support = 0;
    for (const Entry& e : init_buffer_) {
      if (std::find(c.used.begin(), c.used.end(), e.order) != c.used.end()) continue;
      int dim = 0;
      const std::optional<double> d2 = candidate_distance(c.x, c.P, c.t0, e.z, dim);
      if (d2 && *d2 <= gate_threshold(dim)) ++c.support;
    }
    if (!best || c.support > best->support || (c.support == best->support && c.chi2 < best->chi2)) best = std::move(c);
  };

  // (a) one radar with range and bearing.
  std::size_t tried = 0;
  const ComponentMask rb = kRangeBit | kBearingBits;
  for (std::size_t k = init_buffer_.size(); k-- > 0 && tried < kMaxInitCandidates;) {
    const Entry& e = init_buffer_[k];
    if ((e.z.components & rb) != rb) continue;
    ++tried;
    if (std::optional<PositionFix> fix = locate_range_bearing(e.z)) consider(*fix, {&e});
  }
  // (b) multilateration over >= 3 sensors' ranges, (c) triangulation over >= 2 sensors' bearings:
  // each sensor contributes one detection of its newest frame; combinations of the detections are tried.
  enum class Fix { kRanges, kBearings, kAzimuths };
  auto multi_sensor = [&](ComponentMask need, std::size_t min_sensors, Fix kind) {
    // The fix solves the measurements as simultaneous. Relayed detections arrive a hop late, so the
    // newest frame of each sensor mixes times (own at t, the neighbours' at t - 1 s): with centimetre
    // ranges a target moving 1.5 m/s makes such a set inconsistent and its fix fails the residual
    // test (measured: lost range-only tracks re-initiated only after 10-20 s). Prefer the newest
    // time at which min_sensors sensors have a frame; only if there is none, the newest frames.
    std::optional<double> t_ref;
    {
      std::vector<std::pair<double, int>> frames;  // (time, sensor) of each usable detection
      for (const Entry& e : init_buffer_)
        if ((e.z.components & need) == need) frames.emplace_back(e.z.time_s, e.z.sensor_id);
      std::sort(frames.begin(), frames.end());
      frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
      for (std::size_t k = frames.size(); k-- > 0 && !t_ref;) {
        std::size_t count = 0;
        for (std::size_t j = k + 1; j-- > 0 && frames[j].first == frames[k].first;) ++count;
        if (count >= min_sensors) t_ref = frames[k].first;
      }
    }
    std::vector<std::vector<const Entry*>> per_sensor;  // newest frame of each sensor (at t_ref if set)
    std::vector<int> ids;
    for (std::size_t k = init_buffer_.size(); k-- > 0;) {
      const Entry& e = init_buffer_[k];
      if ((e.z.components & need) != need) continue;
      if (t_ref && e.z.time_s != *t_ref) continue;
      auto it = std::find(ids.begin(), ids.end(), e.z.sensor_id);
      if (it == ids.end()) {
        ids.push_back(e.z.sensor_id);
        per_sensor.push_back({&e});
      } else {
        auto& frame = per_sensor[static_cast<std::size_t>(it - ids.begin())];
        if (frame.front()->z.time_s == e.z.time_s) frame.push_back(&e);
      }
    }
    if (per_sensor.size() < min_sensors) return;
    std::vector<std::size_t> idx(per_sensor.size(), 0);
    std::vector<RadarMeasurement> zs(per_sensor.size());
    std::vector<const Entry*> used(per_sensor.size());
    for (std::size_t combo = 0; combo < kMaxInitCombinations; ++combo) {
      for (std::size_t s = 0; s < per_sensor.size(); ++s) {
        used[s] = per_sensor[s][idx[s]];
        zs[s] = used[s]->z;
      }
      std::optional<PositionFix> fix;
      if (kind == Fix::kRanges) fix = multilaterate(zs, config_.init_altitude_hint_m);
      else if (kind == Fix::kBearings) fix = triangulate(zs);
      else fix = triangulate_azimuths(zs, HeightPrior{config_.init_altitude_hint_m, config_.init_altitude_sigma_m});
      if (fix) consider(*fix, used);
      std::size_t s = 0;  // mixed-radix increment
      while (s < idx.size() && ++idx[s] == per_sensor[s].size()) idx[s++] = 0;
      if (s == idx.size()) break;
    }
  };
  if (!best) multi_sensor(kRangeBit, 3, Fix::kRanges);
  if (!best) multi_sensor(kBearingBits, 2, Fix::kBearings);
  if (!best) multi_sensor(kAzimuthBit, 2, Fix::kAzimuths);
  if (!best) return;

  // A lost track being replaced by a tentative one stays the reported estimate until the new one is
  // confirmed (reported_estimate()).
  if (book_.status == TrackStatus::kLost) remember_coast();
  // Start the track at the fix time; the buffer's newer measurements are processed as this step's.
  if (!filter_.initialize(best->x, best->P, best->t0)) return;
  ++counters_.initiations;
  ++estimate_.track_id;
  book_ = Bookkeeping{config_.confirm_hits <= 1 ? TrackStatus::kConfirmed : TrackStatus::kTentative, 1, best->t0};
  checkpoints_.clear();
  history_.clear();
  push_checkpoint();
  incoming_.clear();
  for (const Entry& e : init_buffer_) {
    if (e.z.time_s > best->t0 + kTimeEps_s) {
      incoming_.push_back(e);
      incoming_.back().late = false;
    }
  }
  init_buffer_.clear();
  process_active(now_s);
}

}  // namespace drn::tracking
