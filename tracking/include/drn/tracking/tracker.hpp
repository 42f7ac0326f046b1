#pragma once
// One UAV's target tracker: a single target, fed with its own radar's detections and the ones its
// neighbours relay (late by some slots), in any arrival order.
//
// Initiation, in order of preference: one radar with range + azimuth + elevation; ranges of three or
// more radars (multilateration); azimuth + elevation of two or more radars (triangulation); azimuth
// only of two or more radars (horizontal triangulation with the height prior init_altitude_hint_m
// +- init_altitude_sigma_m). Among the candidate fixes, the one that most other buffered detections
// agree with (inside the gate) wins, so that a false alarm rarely starts a track; the track starts
// tentative and is dropped if the next detections do not confirm it.
//
// Per step: measurements are grouped into frames (same sensor, same time); each frame is gated by the
// squared Mahalanobis distance of its detections against the track (chi-square quantile at
// gate_probability for the detection's dimension), the nearest gated one updates the track, the others
// are counted as false alarms. Track life: none -> tentative (initiated from the first detections) ->
// confirmed (after confirm_hits associated frames) -> lost (no associated detection for lost_after_s,
// the position uncertainty above max_position_sigma_m, or drop_after_missed_steps steps in which at
// least half of the frames missed the gate) -> re-initiated from fresh detections. A lost track coasts
// from its last position with its velocity reverted to the initiation prior (its estimate stays where
// the target was last known; the velocity prior is init_speed_sigma_mps horizontally,
// init_vertical_speed_sigma_mps vertically). reported_estimate() is what the node reports: confirmed or coasting,
// never tentative.
//
// Delayed measurements: the tracker keeps a short history, a checkpoint (time, state, covariance,
// track bookkeeping) at the end of every step for the last history_s seconds, and the measurements it
// accepted since the oldest checkpoint. A measurement older than the filter time rolls the filter back
// to the latest checkpoint not after it and re-filters forward through the stored measurements and the
// new ones, in time order. We re-filter rather than use an out-of-sequence update (Bar-Shalom's A1/B1)
// because re-filtering is exact for any lag and any number and order of late measurements (the result
// equals that of a filter that got everything in time order, which the tests check), it works
// unchanged for the UKF and for nonlinear measurements, and its cost is small here: with a hop limit of
// a few slots the history holds a few dozen measurements. The OOSM formulas are single-lag, EKF-only
// approximations that would save little at this size.
//
// Filter: an ImmFilter (imm.hpp). With TrackerConfig::imm false it has one mode and is the plain
// EKF/UKF bit for bit; with imm true, two NCV modes (straight flight, manoeuvre) or, with a turn rate,
// an NCV and two coordinated-turn modes (straight, left, right). Gating uses the
// innovation of its combined estimate (why: imm.hpp); the checkpoints hold every mode's state and
// the mode probabilities, so the re-filter still equals in-order filtering (tested).
//
// Invalid measurements (NaN/inf values, non-positive variances, ...) are rejected at add() and counted;
// they never reach the filter. Nothing here throws after construction.
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "drn/tracking/filter.hpp"
#include "drn/tracking/imm.hpp"
#include "drn/tracking/motion_models.hpp"
#include "drn/tracking/radar_measurement.hpp"

namespace drn::tracking {

enum class DelayPolicy {
  kRefilter,        ///< apply a late measurement at its own time (roll back and re-filter)
  kApplyAsCurrent,  ///< baseline for comparison only: treat a late measurement as taken now
  kDiscard,         ///< drop late measurements
};

struct TrackerConfig {
  FilterKind filter = FilterKind::kEkf;
  MotionModelKind motion = MotionModelKind::kNearlyConstantVelocity;
  double motion_noise = 0.5;        ///< q (m^2/s^3) for NCV, sigma (m/s per sqrt(s)) for random walk
  double gate_probability = 0.999;  ///< chi-square gate probability of the true detection
  DelayPolicy delay_policy = DelayPolicy::kRefilter;
  double history_s = 5.0;           ///< oldest measurement age that is still applied at its own time
  int max_checkpoints = 128;        ///< capacity of the checkpoint history (steps)
  int max_history_measurements = 2048;  ///< capacity of the stored accepted measurements
  int max_pending_measurements = 4096;  ///< capacity of the queue between add() and step()
  double init_window_s = 1.0;       ///< detections combined for an initiation are at most this far apart
  double init_speed_sigma_mps = 5.0;  ///< prior std of each horizontal velocity component at initiation
  /// Prior std of the vertical velocity at initiation (m/s); NaN: init_speed_sigma_mps (isotropic).
  /// Targets that hold their altitude climb far slower than they fly: the prior is about the target
  /// class, not the fix (a fix has no velocity). It also sets the vertical velocity a lost track
  /// coasts with, and widens an initiation fix vertically over the time spread of its measurements.
  double init_vertical_speed_sigma_mps = std::numeric_limits<double>::quiet_NaN();
  double init_altitude_hint_m = 20.0;  ///< picks the mirror root of a coplanar multilateration, and is
                                       ///< the height prior of an azimuth-only initiation
  double init_altitude_sigma_m = 30.0; ///< std of that height prior (azimuth-only initiation)
  int confirm_hits = 3;             ///< associated frames (including the initiating ones) to confirm
  double tentative_timeout_s = 3.0; ///< a tentative track without an update for this long is dropped
  double lost_after_s = 15.0;       ///< a confirmed track without an update for this long is lost
  double max_position_sigma_m = 150.0;  ///< sqrt(trace P_pos) above this: track lost
  /// A track whose steps received detections but in which at least half of the frames (sensor, time)
  /// had none inside the gate, this many steps in a row, is dropped (tentative) or lost (confirmed) and
  /// re-initiated from fresh detections: its estimate has left its own covariance (with a 0.999 gate,
  /// three steps of misses by chance have probability ~1e-9 per sensor in measurement mode). "Half",
  /// not "all": a sensor whose line of sight is across the error keeps gating a diverged track.
  /// 0 disables the rule.
  int drop_after_missed_steps = 3;
  EkfOptions ekf;                   ///< second-order terms and staged Doppler (filter.hpp)
  /// Vertical acceleration PSD of the NCV model(s) (m^2/s^3); NaN: motion_noise (isotropic).
  double vertical_motion_noise = std::numeric_limits<double>::quiet_NaN();
  /// Interacting multiple model (imm.hpp) with two NCV modes: straight flight with q = motion_noise
  /// and manoeuvres with q = imm_manoeuvre_motion_noise (both with vertical_motion_noise vertically),
  /// mean sojourn times imm_straight_sojourn_s and imm_manoeuvre_sojourn_s, starting from the chain's
  /// stationary probabilities. false: one model (motion, motion_noise), the plain EKF/UKF.
  bool imm = false;
  double imm_manoeuvre_motion_noise = 0.2;
  double imm_straight_sojourn_s = 20.0;
  double imm_manoeuvre_sojourn_s = 8.0;
  /// With imm true and a turn rate > 0: the fixed-turn-rate IMM instead, three modes {NCV straight
  /// (q = motion_noise), coordinated turn at +rate, coordinated turn at -rate} (motion_models.hpp;
  /// both turns with q = imm_turn_motion_noise, vertical_motion_noise vertically), mean sojourn times
  /// imm_straight_sojourn_s and imm_manoeuvre_sojourn_s (each turn), a mode left towards the other two
  /// equally (imm.hpp). imm_manoeuvre_motion_noise is then unused. 0: the two NCV modes above.
  /// Needs the NCV motion model (the random walk has no turn counterpart).
  double imm_turn_rate_rad_per_s = 0.0;
  double imm_turn_motion_noise = 0.01;
  /// Altitude band of the targets of interest (m, ENU up). At the end of every step an estimate
  /// outside the band is projected onto its edge (StateFilter::project_onto_constraint: an inequality
  /// constraint, active only when violated, covariance kept). Why: ranges from radars flying in one
  /// horizontal layer cannot tell a target below the layer from its mirror image above it; the bound
  /// removes the mirror without biasing tracks inside the band.
  double min_altitude_m = -1e300;
  double max_altitude_m = 1e300;
  /// Plausibility of an initiation fix: a fix farther than this from any radar whose detection it
  /// uses is rejected (that radar cannot have detected a target there), and so is a fix more than 3
  /// of its own sigmas outside the altitude band above. Why: two nearly parallel bearings triangulate
  /// to a point kilometres away, which started tracks 2-5 km off (measured with fixed radars).
  double init_max_range_m = 1e300;

  /// Empty if valid, else a sentence naming the first bad field, its value and what is expected.
  std::string check() const;
};

enum class TrackStatus : std::uint8_t { kNone, kTentative, kConfirmed, kLost };
const char* to_string(TrackStatus s);

struct TrackEstimate {
  TrackStatus status = TrackStatus::kNone;
  double time_s = 0.0;                         ///< time of x and P
  StateVector x = StateVector::Zero();         ///< [p; v] ENU (m, m/s); meaningful unless kNone
  StateMatrix P = StateMatrix::Identity();
  double last_update_s = 0.0;                  ///< time of the last associated measurement
  std::uint64_t track_id = 0;                  ///< increments at every (re-)initiation
};

struct TrackerCounters {
  std::uint64_t received = 0;              ///< measurements given to add()
  std::uint64_t rejected_invalid = 0;      ///< refused at add(): check_measurement() failed
  std::uint64_t rejected_too_old = 0;      ///< older than the history (or than the track)
  std::uint64_t rejected_overflow = 0;     ///< queue or history full
  std::uint64_t deferred = 0;              ///< step-measurement pairs held back: time beyond the step time
  std::uint64_t associated = 0;            ///< updates applied from associated detections
  std::uint64_t false_alarms = 0;          ///< detections of an associated frame left unused, or outside the gate
  std::uint64_t filter_refused = 0;        ///< associated but the filter refused the update
  std::uint64_t delayed_applied = 0;       ///< measurements that arrived late and were applied at their time
  std::uint64_t refilters = 0;             ///< roll-backs performed
  std::uint64_t initiations = 0;
  std::uint64_t tentative_dropped = 0;
  std::uint64_t losses = 0;
  std::uint64_t missed_step_drops = 0;     ///< tracks dropped or lost by drop_after_missed_steps (also in losses / tentative_dropped)
};

class Tracker {
 public:
  /// Throws std::invalid_argument with config.check()'s message if the configuration is invalid.
  explicit Tracker(const TrackerConfig& config);
  Tracker(const Tracker& other);  ///< deep copy (the filter is cloned)
  Tracker& operator=(const Tracker& other);
  Tracker(Tracker&&) noexcept = default;
  Tracker& operator=(Tracker&&) noexcept = default;
  ~Tracker() = default;

  /// Queues measurements for the next step (own or relayed, any order). Invalid ones are counted and
  /// dropped here.
  void add(const RadarMeasurement& z);
  void add(std::span<const RadarMeasurement> zs);

  /// Cued initiation: starts a confirmed track from a prior (x, P) at time_s handed over by another
  /// sensor or a detection stage (the article's "prior information at time 0"), replacing any track.
  /// Returns false (and changes nothing) if x is not finite or P not SPD.
  bool start_from_cue(const StateVector& x, const StateMatrix& P, double time_s);

  /// Processes the queued measurements with time <= now_s and predicts the track to now_s. Steps must
  /// have non-decreasing now_s (an earlier now_s is treated as the last one).
  const TrackEstimate& step(double now_s);

  /// The filter's current track (tentative, confirmed or lost-and-coasting), for pointing the radar
  /// and planning.
  const TrackEstimate& estimate() const { return estimate_; }
  /// The estimate the node reports (and the simulation scores): its confirmed track; otherwise its
  /// last confirmed track coasted by the motion model to the last step time (status kLost: after a
  /// loss, also while a tentative track is on trial or after one was dropped); kNone if it never had
  /// a confirmed track. A tentative track is not reported: one false alarm with range and bearing
  /// starts one (a 3-D fix), and it is a hypothesis until confirm_hits associated frames agree with it.
  TrackEstimate reported_estimate() const;
  const TrackerCounters& counters() const { return counters_; }
  const TrackerConfig& config() const { return config_; }
  /// The filter (meaningful while a track exists): an IMM, with one mode unless config().imm.
  const ImmFilter& filter() const { return filter_; }

 private:
  struct Bookkeeping {
    TrackStatus status = TrackStatus::kNone;
    int hits = 0;
    double last_update_s = 0.0;
    int missed_steps = 0;          ///< consecutive steps in which most frames found no detection in the gate
    int frames_this_step = 0;      ///< gated frames seen since the last step closed
    int frames_associated_this_step = 0;  ///< of those, frames with an associated detection
  };
  struct Checkpoint {
    double time_s = 0.0;
    ImmSnapshot filter;  ///< every mode's state and the mode probabilities
    Bookkeeping book;
  };
  void push_checkpoint();
  struct Entry {
    RadarMeasurement z;
    std::uint64_t order = 0;     ///< arrival order, for a deterministic sort
    bool preassociated = false;  ///< accepted before: re-applied in a replay without gating
    bool late = false;           ///< older than the filter time when it arrived
  };

  void process_active(double now_s);
  void replay(std::size_t checkpoint_index, double now_s);
  void process_frame(std::span<const Entry> frame);
  void close_step(double t_s);
  void try_initiate(double now_s);
  void drop_track();
  void coast_from_last_position();
  void trim_history(double now_s);
  void refresh_estimate();
  void remember_coast();  ///< stores the filter's (lost, coasting) state as the reported fall-back
  double gate_threshold(int dim) const { return gate_[static_cast<std::size_t>(dim)]; }
  /// The initiation prior's velocity covariance: diag(sh^2, sh^2, sz^2) (init_speed_sigma_mps,
  /// init_vertical_speed_sigma_mps).
  Eigen::Matrix3d velocity_prior_covariance() const;

  TrackerConfig config_;
  ImmFilter filter_;
  Bookkeeping book_;
  std::vector<Entry> pending_;      ///< added, not yet processed
  std::vector<Entry> incoming_;     ///< this step's measurements (scratch)
  std::vector<Entry> history_;      ///< accepted (associated) measurements, time-sorted
  std::vector<Entry> merged_;       ///< replay scratch
  std::vector<Entry> init_buffer_;  ///< candidates for initiation, time-sorted
  std::vector<Checkpoint> checkpoints_;
  std::vector<double> replay_times_;  ///< replay scratch
  std::array<double, kMaxMeasurementDim + 1> gate_{};
  TrackEstimate estimate_;
  // The last confirmed track after its loss, coasting (reported_estimate()): status kLost from a loss
  // until a track is confirmed again, kNone otherwise.
  TrackEstimate coast_;
  ModeVector coast_mu_;  ///< mode probabilities of coast_ (its prediction's process noise)
  TrackerCounters counters_;
  std::uint64_t next_order_ = 0;
  double last_step_s_ = -1e300;
};

}  // namespace drn::tracking
