#include "drn/sim/simulation.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>

#include <Eigen/Cholesky>

#include "drn/data/errors.hpp"
#include "drn/network/in_process_network.hpp"
#include "drn/planning/waypoint_planner.hpp"
#include "drn/sim/sensor_model.hpp"
#include "drn/tracking/measurement_models.hpp"
#include "drn/tracking/tracker.hpp"

namespace drn::sim {

namespace {

using tracking::Component;
using tracking::RadarMeasurement;
using tracking::TrackStatus;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Prior sigma of the target's vertical velocity (m/s), of the cue and of every re-initiation from
// detections alike: it is about the target (drones of interest hold their altitude, the simulated one
// flies level; TrackerSettings::vertical_motion_noise_m2_per_s3), not about how the track started. It
// fits the tracker's altitude band: 0.3 m/s moves a coasting track 4.5 m over the 15 s of lost_after_s,
// inside the 0..35 m band, where tracker.init_speed_sigma_mps (5 m/s) would move it 75 m.
constexpr double kTargetVerticalSpeedSigma_mps = 0.3;

struct Node {
  int id = 0;
  bool is_uav = false;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  std::uint8_t mask = 0;
  double failure_time_s = std::numeric_limits<double>::infinity();
  std::unique_ptr<tracking::Tracker> tracker;
  // Last known pose of every other node (from the messages it received) and its time.
  std::vector<tracking::SensorState> known_pose;
  std::vector<double> known_time_s;
  bool alive(double t) const { return t < failure_time_s; }
};

std::vector<Eigen::Vector3d> uav_start_positions(const Scenario& s, const World& world, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  const UavSettings& c = s.uavs;
  for (int i = 0; i < c.count; ++i) {
    bool placed = false;
    for (int attempt = 0; attempt < 10000 && !placed; ++attempt) {
      const Eigen::Vector3d d(u(rng), u(rng), u(rng));
      if (d.squaredNorm() > 1.0) continue;  // uniform in the ball by rejection from the cube
      const Eigen::Vector3d p = c.start_centre_m + c.start_radius_m * d;
      if (p.z() < c.min_altitude_m || p.z() > c.max_altitude_m) continue;
      if (world.blocked_point(p, c.building_clearance_m)) continue;
      bool separated = true;
      for (const Eigen::Vector3d& q : out) separated = separated && (p - q).norm() >= c.min_separation_m;
      if (!separated) continue;
      out.push_back(p);
      placed = true;
    }
    if (!placed) {
      // Said with the file: the load-time checks (scenario.cpp, validate) refuse the start sets that
      // certainly or almost surely fail; one that fails by chance, or is too crowded, ends here.
      std::ostringstream os;
      os << s.source << ": key 'uavs.start_radius_m' has value " << c.start_radius_m << " with uavs.start_centre_m ["
         << c.start_centre_m.x() << ", " << c.start_centre_m.y() << ", " << c.start_centre_m.z() << "]: UAV " << i
         << " of uavs.count " << c.count << " found no place in 10000 random tries inside the start sphere, within "
         << "uavs.min_altitude_m .. max_altitude_m (" << c.min_altitude_m << " .. " << c.max_altitude_m
         << " m), uavs.building_clearance_m " << c.building_clearance_m << " m clear of buildings and uavs.min_separation_m "
         << c.min_separation_m << " m from the UAVs placed before it; expected a start sphere with room for "
         << c.count << " UAVs (a larger start_radius_m, a smaller min_separation_m or building_clearance_m)";
      throw InputError(os.str());
    }
  }
  return out;
}

// Whether the UAVs plan on the whole state (planner.information "state" with Doppler sensing): the
// 6x6 information, the radial velocity counted by what it tells about the velocity.
bool plans_on_state(const Scenario& s, std::uint8_t mask) {
  return s.planner.information == "state" && (mask & tracking::kRadialVelocityBit) != 0;
}

std::uint8_t planning_mask(const Scenario& s, std::uint8_t mask) {
  if (plans_on_state(s, mask)) return mask;  // its position terms are dropped by kVelocityOnly
  const std::uint8_t geometric = mask & static_cast<std::uint8_t>(~tracking::kRadialVelocityBit);
  return geometric != 0 ? geometric : mask;
}

tracking::TrackerConfig tracker_config(const Scenario& s) {
  tracking::TrackerConfig c;
  c.filter = s.tracker.filter == "ukf" ? tracking::FilterKind::kUkf : tracking::FilterKind::kEkf;
  c.motion = tracking::MotionModelKind::kNearlyConstantVelocity;
  c.motion_noise = s.tracker.motion_noise_m2_per_s3;
  c.vertical_motion_noise = s.tracker.vertical_motion_noise_m2_per_s3;  // NaN: isotropic
  c.imm = s.tracker.model == "imm" || s.tracker.model == "imm_ct";
  if (s.tracker.model == "imm_ct") {
    c.imm_turn_rate_rad_per_s = s.tracker.turn_rate_deg_per_s * std::numbers::pi / 180.0;
    c.imm_turn_motion_noise = s.tracker.imm_turn_noise_m2_per_s3;
  }
  c.imm_manoeuvre_motion_noise = s.tracker.imm_manoeuvre_noise_m2_per_s3;
  c.imm_straight_sojourn_s = s.tracker.imm_straight_sojourn_s;
  c.imm_manoeuvre_sojourn_s = s.tracker.imm_manoeuvre_sojourn_s;
  // Targets of interest fly low between buildings: picks the mirror root of coplanar multilateration.
  c.init_altitude_hint_m = s.target.start_m.z();
  c.history_s = std::max(5.0, (s.network.hop_limit * s.network.slots_per_hop + 2) * s.time.slot_s);
  c.init_window_s = std::max(1.0, s.network.slots_per_hop * s.time.slot_s);
  c.init_speed_sigma_mps = s.tracker.init_speed_sigma_mps;
  c.init_vertical_speed_sigma_mps = kTargetVerticalSpeedSigma_mps;
  c.min_altitude_m = s.tracker.altitude_band_m[0];
  c.max_altitude_m = s.tracker.altitude_band_m[1];
  c.lost_after_s = s.tracker.lost_after_s;
  // No radar detects beyond noise.max_range_m: an initiation fix farther from one of its radars is false.
  c.init_max_range_m = s.noise.max_range_m;
  return c;
}

planning::PlannerConfig planner_config(const Scenario& s, std::uint8_t sensing_mask) {
  planning::PlannerConfig c;
  c.slot_s = s.time.slot_s;
  c.max_speed_mps = s.uavs.max_speed_mps;
  c.max_acceleration_mps2 = s.uavs.max_acceleration_mps2;
  c.min_altitude_m = s.uavs.min_altitude_m;
  c.max_altitude_m = s.uavs.max_altitude_m;
  c.min_separation_m = s.uavs.min_separation_m;
  c.target_safety_distance_m = s.uavs.safety_distance_m;
  // V of the planner's target reserve (L3): the scenario's target speed (the planner's 3 m/s default
  // is twice the article's 1.5 m/s and kept the UAVs needlessly far). The planner itself uses
  // max(V, |predicted velocity|), so a track's faster velocity estimate still counts.
  c.target_max_speed_mps = s.target.speed_mps;
  c.criterion = s.planner.criterion == "A" ? planning::Criterion::kA
                : s.planner.criterion == "E" ? planning::Criterion::kE
                                             : planning::Criterion::kD;
  // The criterion's block (Scenario::PlannerSettings::information). With Doppler the velocity error is
  // almost all horizontal, and the position marginal alone, blind to velocity, keeps the UAVs looking
  // down steeply (bearing: |sin elevation| ~0.9), where a radial velocity sees mostly the vertical
  // component the level target does not have. The 6x6 D criterion is log det M_p + log det J_vv: the
  // position marginal's plus the velocity information, so it trades them in the units of information
  // itself, no weight chosen. Only the Doppler's velocity Jacobian u^T is counted: its position part
  // rests on the velocity estimate (and with a 0.1 m/s sigma dominated the criterion, leading the UAVs
  // out of line of sight). This needs a Doppler error that grows with the range (noise.
  // radial_velocity_reference_range_m > 0): with a constant one the velocity information is the same at
  // any distance and the UAVs flew 110-150 m out to the altitude floor for a horizontal look, losing
  // line of sight (measured, README).
  c.block = plans_on_state(s, sensing_mask) ? planning::InformationBlock::kPositionVelocity
                                            : planning::InformationBlock::kPosition;
  c.radial_velocity = plans_on_state(s, sensing_mask) ? planning::RadialVelocityInformation::kVelocityOnly
                                                      : planning::RadialVelocityInformation::kFull;
  c.sphere_directions = s.planner.sphere_directions;
  c.ring_directions = s.planner.ring_directions;
  c.refine_max_evaluations = s.planner.refine_max_evaluations;
  return c;
}

}  // namespace

std::uint8_t sensing_mask(Sensing s, bool with_elevation) {
  const std::uint8_t bearing = with_elevation ? tracking::kBearingBits : tracking::kAzimuthBit;
  switch (s) {
    case Sensing::kRanging: return tracking::kRangeBit;
    case Sensing::kRangingDoppler: return tracking::kRangeBit | tracking::kRadialVelocityBit;
    case Sensing::kBearing: return bearing;
    case Sensing::kBearingDoppler: return bearing | tracking::kRadialVelocityBit;
    case Sensing::kFull: return tracking::kRangeBit | bearing | tracking::kRadialVelocityBit;
  }
  return 0;
}

RunResult simulate_run(const Scenario& s, const World& world, const NetworkUnderTest& config, std::uint64_t run_seed,
                       bool record_trace) {
  const auto wall_start = std::chrono::steady_clock::now();
  RunResult result;
  result.config = config;
  result.seed = run_seed;
  const double dt = s.time.slot_s;
  const int slots = s.time.slots;

  // Streams: the target path and the UAV starts depend on the run seed only (paired networks).
  std::mt19937_64 target_rng(mix_seed(run_seed, 1));
  std::mt19937_64 start_rng(mix_seed(run_seed, 2));
  const std::uint64_t noise_seed = mix_seed(run_seed, 10 + static_cast<std::uint64_t>(config.network));
  const std::vector<TargetSample> truth = target_random_walk(s.target, world, dt, slots, target_rng, s.source + ": target");
  const std::vector<Eigen::Vector3d> uav_starts = uav_start_positions(s, world, start_rng);
  // The cue (see TrackerSettings::cued_start): one draw per run, the same for every network.
  tracking::StateMatrix cue_P = tracking::StateMatrix::Zero();
  tracking::StateVector cue_x;
  {
    std::mt19937_64 cue_rng(mix_seed(run_seed, 3));
    std::normal_distribution<double> g(0.0, 1.0);
    const double sp = s.tracker.cue_position_sigma_m;
    const double sv = s.target.speed_mps / std::sqrt(2.0), svz = kTargetVerticalSpeedSigma_mps;
    cue_P.diagonal() << sp * sp, sp * sp, sp * sp, sv * sv, sv * sv, svz * svz;
    cue_x.head<3>() = truth.front().position_m;
    cue_x.tail<3>().setZero();
    for (int i = 0; i < tracking::kStateDim; ++i) {
      const double noise = std::sqrt(cue_P(i, i)) * g(cue_rng);
      cue_x(i) += i < 3 ? noise : 0.0;  // velocity: the zero-mean prior itself
    }
  }

  // The network's nodes.
  std::vector<Node> nodes;
  const tracking::TrackerConfig tcfg = tracker_config(s);
  auto add_node = [&](const Eigen::Vector3d& p, bool uav, Sensing sensing) {
    Node n;
    n.id = static_cast<int>(nodes.size());
    n.is_uav = uav;
    n.position_m = p;
    n.mask = sensing_mask(sensing, s.noise.bearing_includes_elevation);
    n.tracker = std::make_unique<tracking::Tracker>(tcfg);
    nodes.push_back(std::move(n));
  };
  if (config.network == NetworkKind::kDynamic)
    for (const Eigen::Vector3d& p : uav_starts) add_node(p, true, config.sensing);
  else if (config.network == NetworkKind::kFixed)
    for (const FixedRadar& f : s.fixed_radars) add_node(f.position_m, false, config.sensing);
  else
    add_node(s.single_radar.position_m, false, s.single_radar.sensing);
  const int n_nodes = static_cast<int>(nodes.size());
  for (Node& n : nodes) {
    if (s.tracker.cued_start) n.tracker->start_from_cue(cue_x, cue_P, 0.0);
    n.known_pose.assign(static_cast<std::size_t>(n_nodes), {});
    n.known_time_s.assign(static_cast<std::size_t>(n_nodes), -std::numeric_limits<double>::infinity());
  }

  network::NetworkConfig ncfg;
  ncfg.node_count = n_nodes;
  ncfg.radio_range_m = s.network.radio_range_m;
  ncfg.hop_limit = s.network.hop_limit;
  ncfg.slots_per_hop = s.network.slots_per_hop;
  ncfg.packet_loss_probability = s.network.packet_loss_probability;
  ncfg.seed = mix_seed(run_seed, 20 + static_cast<std::uint64_t>(config.network));
  if (config.network != NetworkKind::kSingle) {
    for (const NodeFailureSetting& f : s.network.failures) {
      if (f.node < n_nodes) {
        ncfg.failures.push_back({f.node, f.time_s});
        nodes[static_cast<std::size_t>(f.node)].failure_time_s = f.time_s;
      }
    }
  }
  network::InProcessNetwork net(ncfg);

  const std::unique_ptr<SensorModel> sensor = make_sensor_model(s, world, noise_seed);
  const planning::WaypointPlanner planner(planner_config(s, sensing_mask(config.sensing, s.noise.bearing_includes_elevation)),
                                          sensor->planning_noise(), &world);
  const double rcs = s.target.rcs_m2;
  std::vector<RadarMeasurement> own;

  std::vector<Eigen::Vector3d> positions(static_cast<std::size_t>(n_nodes));
  std::vector<planning::PlannedRadar> others;
  std::vector<Eigen::Vector3d> next_pos(static_cast<std::size_t>(n_nodes)), next_vel(static_cast<std::size_t>(n_nodes));

  double sum_e2_p = 0.0, sum_e2_v = 0.0, sum_nees = 0.0;
  std::int64_t samples = 0, node_slots = 0, tracked_node_slots = 0, nlos_slots = 0, scored_slots = 0;
  std::vector<double> gap_s(static_cast<std::size_t>(n_nodes), 0.0), lost_s(static_cast<std::size_t>(n_nodes), 0.0);
  double longest_gap = 0.0;
  if (record_trace) result.trace.reserve(static_cast<std::size_t>(slots));

  for (int k = 0; k < slots; ++k) {
    const double t = k * dt;
    const TargetSample& target = truth[static_cast<std::size_t>(k)];
    for (int i = 0; i < n_nodes; ++i) positions[static_cast<std::size_t>(i)] = nodes[static_cast<std::size_t>(i)].position_m;
    net.begin_slot(k, t, positions);

    SlotTrace trace;
    if (record_trace) {
      trace.truth = target;
      trace.node_position_m = positions;
      trace.estimate_position_m.assign(static_cast<std::size_t>(n_nodes), Eigen::Vector3d::Constant(kNaN));
      trace.estimate_velocity_mps.assign(static_cast<std::size_t>(n_nodes), Eigen::Vector3d::Constant(kNaN));
      trace.track_status.assign(static_cast<std::size_t>(n_nodes), 0);
      trace.line_of_sight.assign(static_cast<std::size_t>(n_nodes), false);
      trace.alive.assign(static_cast<std::size_t>(n_nodes), false);
    }
    const bool scored = t >= s.time.warmup_s;
    bool anyone_sees = false;
    tracking::StateVector x_true;
    x_true << target.position_m, target.velocity_mps;

    for (Node& n : nodes) {
      if (!n.alive(t)) continue;
      const std::size_t ni = static_cast<std::size_t>(n.id);
      // 1. Own measurement.
      network::RadarMessage msg;
      msg.measurement_time_s = t;
      msg.origin_pose.position_m = n.position_m;
      msg.origin_pose.velocity_mps = n.velocity_mps;
      SensorContext ctx;
      ctx.node_id = n.id;
      ctx.slot = k;
      ctx.time_s = t;
      ctx.pose = msg.origin_pose;
      ctx.components = n.mask;
      ctx.line_of_sight = world.line_of_sight(n.position_m, target.position_m);
      if (const tracking::TrackEstimate& prior = n.tracker->estimate();
          prior.status == TrackStatus::kTentative || prior.status == TrackStatus::kConfirmed)
        ctx.predicted_target_m =
            (n.tracker->filter().transition(t - prior.time_s) * prior.x).head<3>();
      own.clear();
      const bool seen = sensor->measure(ctx, target, own);
      for (const RadarMeasurement& z : own) {
        msg.add(z);
        n.tracker->add(z);
      }
      anyone_sees = anyone_sees || seen;
      // 2. Network: publish own, take in the neighbours'.
      net.publish(n.id, msg);
      for (const network::RadarMessage& m : net.receive(n.id)) {
        n.tracker->add(m.measurements());
        if (m.origin_id >= 0 && m.origin_id < n_nodes &&
            m.measurement_time_s > n.known_time_s[static_cast<std::size_t>(m.origin_id)]) {
          n.known_pose[static_cast<std::size_t>(m.origin_id)] = m.origin_pose;
          n.known_time_s[static_cast<std::size_t>(m.origin_id)] = m.measurement_time_s;
        }
      }
      // 3. Track.
      n.tracker->step(t);
      // What is scored is the node's reported estimate (tracking::Tracker::reported_estimate): its
      // confirmed track, or else its last confirmed track coasting (the article: in NLOS "radars rely
      // on neighbors' collected data or on past estimates"), also while a new tentative track is on
      // trial. A tentative track is not reported: a single false alarm with range and bearing starts
      // one (signal mode), and scoring it measured the false alarm, not the network (mean NEES ~1000).
      // Only a node that never had a confirmed track has no estimate to score (not the case with the
      // cued start).
      const tracking::TrackEstimate est = n.tracker->reported_estimate();
      const bool has_track = est.status == TrackStatus::kConfirmed;
      const bool has_estimate = est.status != TrackStatus::kNone;
      if (record_trace) {
        trace.alive[ni] = true;
        trace.line_of_sight[ni] = seen;
        trace.track_status[ni] = static_cast<int>(est.status);
        if (has_estimate) {
          trace.estimate_position_m[ni] = est.x.head<3>();
          trace.estimate_velocity_mps[ni] = est.x.tail<3>();
        }
      }
      if (scored) {
        ++node_slots;
        if (has_track) ++tracked_node_slots;
        if (has_estimate) {
          const tracking::StateVector e = est.x - x_true;
          sum_e2_p += e.head<3>().squaredNorm();
          sum_e2_v += e.tail<3>().squaredNorm();
          Eigen::LDLT<tracking::StateMatrix> ldlt(est.P);
          if (ldlt.info() == Eigen::Success) sum_nees += e.dot(ldlt.solve(e));
          ++samples;
        }
        if (has_track) {
          gap_s[ni] = 0.0;
        } else {
          lost_s[ni] += dt;
          gap_s[ni] += dt;
          longest_gap = std::max(longest_gap, gap_s[ni]);
        }
      }
    }
    if (scored) {
      ++scored_slots;
      if (!anyone_sees) ++nlos_slots;
    }
    if (record_trace) result.trace.push_back(std::move(trace));

    // 4. Plan and move (UAVs only), all from the state of this slot.
    if (config.network != NetworkKind::kDynamic) continue;
    for (Node& n : nodes) {
      const std::size_t ni = static_cast<std::size_t>(n.id);
      next_pos[ni] = n.position_m;
      next_vel[ni] = Eigen::Vector3d::Zero();
      if (!n.alive(t)) continue;  // a failed UAV stays where it failed (landed)
      planning::PlanningProblem problem;
      problem.self.state = {n.position_m, n.velocity_mps};
      // The planner never weighs the radial velocity's information about the position (its Jacobian
      // (v - v_s - rr u)/r rests on the velocity estimate, which a fresh or manoeuvring track does not
      // have, and with a 0.1 m/s sigma it dominated the position criterion and led the UAVs out of line
      // of sight: NLOS fraction 0.13 vs 0.035): planning_mask and planner_config drop it, keeping only
      // the Doppler's velocity information when planning on the whole state.
      problem.self.components = planning_mask(s, n.mask);
      others.clear();
      for (int j = 0; j < n_nodes; ++j) {
        const double age = t - n.known_time_s[static_cast<std::size_t>(j)];
        // Neighbours heard from in the last few slots; others are beyond radio range (no separation risk).
        if (j == n.id || !(age <= 3.0 * dt)) continue;
        const tracking::SensorState& pose = n.known_pose[static_cast<std::size_t>(j)];
        planning::RadarGeometry g;
        g.components = planning_mask(s, nodes[static_cast<std::size_t>(j)].mask);
        planning::PlannedRadar r;
        if (age <= s.network.slots_per_hop * dt + 1e-9) {
          // Fresh (one hop old, the newest a report can be): j's position now is exactly the reported
          // one plus its reported velocity times the age (it flew a straight segment at that velocity);
          // j plans this slot too, so the shared-plane rule applies (kSimultaneous). Its velocity now
          // is not known exactly, so the planes of the two UAVs may differ slightly: the recursive
          // promise of the planner needs exact poses and is not claimed here.
          g.state.position_m = pose.position_m + pose.velocity_mps * age;
          g.state.velocity_mps = pose.velocity_mps;
          r.geometry = g;
          r.separation_rule = planning::SeparationRule::kSimultaneous;
        } else {
          // Older report: keep d_sep from everywhere j can have got to (the planner's reachable set).
          g.state = pose;
          r = planning::predicted_radar(g, age, planner.config());
        }
        others.push_back(r);
      }
      problem.others = others;
      const tracking::TrackEstimate& est = n.tracker->estimate();
      // A lost track still guides the UAV: it coasts at the last known position with a growing
      // covariance (tracking::Tracker), so the UAV returns towards where the target was seen last.
      if (est.status != TrackStatus::kNone) {
        // (IMM: the process noise of the current mode probabilities, sum_j mu_j Q_j.)
        const tracking::ImmFilter& filter = n.tracker->filter();
        const double ahead = t + dt - est.time_s;
        const tracking::StateMatrix F = filter.transition(ahead);
        problem.target.state = F * est.x;
        problem.target.covariance = F * est.P * F.transpose() + filter.process_noise(ahead);
      } else {
        problem.target.state = tracking::StateVector::Constant(kNaN);  // unknown: least feasible motion
      }
      problem.target.rcs_m2 = rcs;
      const planning::PlanResult plan = planner.plan(problem);
      next_pos[ni] = plan.position_m;
      next_vel[ni] = plan.velocity_mps;
    }
    for (Node& n : nodes) {
      n.position_m = next_pos[static_cast<std::size_t>(n.id)];
      n.velocity_mps = next_vel[static_cast<std::size_t>(n.id)];
    }
  }

  for (const Node& n : nodes) {
    const tracking::TrackerCounters& c = n.tracker->counters();
    result.associated += c.associated;
    result.gate_rejected += c.false_alarms;
    result.filter_refused += c.filter_refused;
    result.initiations += c.initiations;
    result.losses += c.losses + c.tentative_dropped;
  }
  result.samples = samples;
  result.rmse_position_m = samples > 0 ? std::sqrt(sum_e2_p / samples) : kNaN;
  result.rmse_velocity_mps = samples > 0 ? std::sqrt(sum_e2_v / samples) : kNaN;
  result.mean_nees = samples > 0 ? sum_nees / samples : kNaN;
  result.coverage = node_slots > 0 ? static_cast<double>(tracked_node_slots) / node_slots : 0.0;
  result.nlos_fraction = scored_slots > 0 ? static_cast<double>(nlos_slots) / scored_slots : 0.0;
  double lost_sum = 0.0;
  for (double l : lost_s) lost_sum += l;
  result.track_lost_s = lost_sum / n_nodes;
  result.longest_gap_s = longest_gap;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  result.wall_time_per_slot_s = wall / slots;
  return result;
}

}  // namespace drn::sim
