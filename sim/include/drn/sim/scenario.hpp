#pragma once
// A simulation scenario: the city, the target, the radars (UAVs, fixed radars, one terrestrial radar),
// the noise, network, tracker and planner settings. This struct is THE one place where every parameter
// of the simulation, stated in the article or chosen by us, has its default value; scenarios/default.json
// writes the same values out (a test checks that the two agree), so a scenario file shows them all.
//
// World frame: East-North-Up (m), as everywhere in drn. Times in seconds, angles in degrees in the file.
//
// Parameters stated by the article (Guerra, Dardari, Djuric, "Dynamic radar networks of UAVs"):
//   6 UAVs, 6 fixed radars, UAVs start uniformly inside a sphere of radius 30 m centred at 50 m height,
//   target random walk at 1.5 m/s, RCS 0.1 m^2, sigma_r = sigma_0r d^2 / sqrt(RCS) with sigma_0r = 1 mm,
//   bearing error 10 deg, communication range 100 m, single hop, safety distance 50 m, D-optimal control,
//   EKF tracking, no measurement in NLOS.
// Parameters we chose (not stated; each is commented where it is defined below; README lists why):
//   slot 1 s, 200 slots, 10 s warm-up excluded from the RMSE, the district (3 x 3 grid of 24 m blocks,
//   streets 36 m, heights 14..28 m, open centre square), target at 10 m altitude inside +-70 m with a
//   heading random walk of 0.03 rad/sqrt(s), turning at <= 8 deg/s round walls seen 20 m ahead, Doppler
//   error 0.1 m/s, bearing = azimuth AND elevation (each 10 deg), maximum detection range 300 m, UAV
//   speed <= 5 m/s, acceleration <= 2 m/s^2, altitude 35..60 m, separation 5 m, building clearance 3 m,
//   fixed radars on a 45 m hexagon of 25 m masts, the terrestrial radar on a 6 m mast 60 m south of the
//   district, fixed radars sharing over the same 100 m single-hop radio, tracker IMM (NCV straight q 0.002 and coordinated turns at +-8 deg/s q 0.01 m^2/s^3, vertical 0.001),
//   target altitude band 0..35 m, a confirmed track lost after 15 s without update.
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

namespace drn::sim {

/// What a radar measures.
enum class Sensing {
  kRanging,         ///< range only
  kRangingDoppler,  ///< range + radial velocity
  kBearing,         ///< azimuth (+ elevation, see NoiseSettings::bearing_includes_elevation)
  kBearingDoppler,  ///< bearing + radial velocity
  kFull,            ///< range + bearing + radial velocity
};
const char* to_string(Sensing s);
/// Parses "ranging", "ranging_doppler", "bearing", "bearing_doppler", "full"; throws drn::InputError.
Sensing parse_sensing(const std::string& name, const std::string& where);

/// Which radars form the network under test.
enum class NetworkKind {
  kFixed,    ///< the fixed radars (same sensing as the UAVs)
  kDynamic,  ///< the UAV radars, D-optimal navigation
  kSingle,   ///< the single terrestrial radar (its own sensing, full by default)
};
const char* to_string(NetworkKind k);
NetworkKind parse_network_kind(const std::string& name, const std::string& where);

/// How the radars' measurements are made (see sensor_model.hpp).
enum class Fidelity {
  kMeasurement,  ///< the article's noise laws
  kSignal,       ///< synthesized ADC frames through the DSP chain
};
const char* to_string(Fidelity f);
/// Parses "measurement" or "signal"; throws drn::InputError naming `where`.
Fidelity parse_fidelity(const std::string& name, const std::string& where);

/// A building: closed axis-aligned box (m, ENU). Ground is z = 0.
struct Building {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
};

/// The default district: a 3 x 3 grid of 24 m x 24 m blocks centred at -60, 0, 60 m (east and north),
/// streets 36 m wide, heights 14..28 m, the centre block an open square (chosen: NLOS stretches exist
/// for a target at 10 m, but are not the usual state).
std::vector<Building> default_city();

struct TimeSettings {
  double slot_s = 1.0;     ///< time between measurements / waypoints (s). Chosen: the UAVs move <= 5 m per slot.
  int slots = 200;         ///< slots per run (the article marks every 100 slots; 200 s is 300 m of target path)
  double warmup_s = 10.0;  ///< the first seconds (track initiation) are excluded from the RMSE (s)
};

struct TargetSettings {
  Eigen::Vector3d start_m{-30.0, -30.0, 10.0};  ///< a street crossing of the default city, 10 m up (chosen)
  double speed_mps = 1.5;                        ///< article
  double heading_noise_rad_per_sqrt_s = 0.03;    ///< heading random walk density (chosen: a smooth path, heading
                                                 ///< sigma 0.42 rad over 200 s; the article's 0.13-0.34 m/s
                                                 ///< velocity RMSE needs a nearly unaccelerated target)
  /// Steering (chosen; see target_random_walk): the target looks look_ahead_m along its heading and, if
  /// that stretch is not free (a wall, the bounds), turns towards the nearest free heading, softly, at
  /// no more than max_turn_rate_deg_per_s in total (wander included), and only into states from which a
  /// full turn at that rate is free, so it never turns at once.
  double max_turn_rate_deg_per_s = 8.0;  ///< turn radius 10.7 m at 1.5 m/s: a U-turn fits a 36 m street
  double look_ahead_m = 20.0;            ///< about twice the turn radius
  /// The velocity a sample carries (the truth that is scored and that the Doppler sees), key
  /// "sample_velocity": "tangent" (default): the velocity at the sample's time, along the tangent of the
  /// smooth path through the samples (bisecting the headings of the steps before and after);
  /// "next_step": the mean velocity of the step flown after the sample (the previous convention, which
  /// holds the turn made after t_k, unknowable at t_k).
  enum class SampleVelocity { kTangent, kNextStep };
  SampleVelocity sample_velocity = SampleVelocity::kTangent;
  double rcs_m2 = 0.1;                           ///< article
  std::array<double, 2> bounds_min_m{-70.0, -70.0};  ///< the target stays in this east/north rectangle (the
  std::array<double, 2> bounds_max_m{70.0, 70.0};    ///< district the fixed radars guard)
  double building_clearance_m = 3.0;             ///< the target keeps this far from walls (m)
};

struct NoiseSettings {
  double range_sigma_ref_m = 0.001;   ///< sigma_0r at 1 m and 1 m^2 (article)
  double reference_range_m = 1.0;
  double reference_rcs_m2 = 1.0;
  double bearing_sigma_deg = 10.0;    ///< article; the same for azimuth and elevation
  double radial_velocity_sigma_mps = 0.1;  ///< chosen: about the velocity-bin width of the AWR1843 drone config / sqrt(12) plus margin
  /// Doppler error law (chosen; planning::ArticleNoiseParameters): > 0: radial_velocity_sigma_mps holds
  /// at this range for radial_velocity_reference_rcs_m2 and the error grows as d^2 / sqrt(RCS), like the
  /// range error (a frequency estimate's CRLB ~ 1/sqrt(SNR), SNR ~ RCS / d^4; the signal chain's law);
  /// 0: constant at any range. 50 m = the UAVs' safety distance, 0.1 m^2 = the target's RCS.
  double radial_velocity_reference_range_m = 50.0;
  double radial_velocity_reference_rcs_m2 = 0.1;
  bool bearing_includes_elevation = true;  ///< chosen: a MIMO radar with a 2-D virtual array measures both
  double max_range_m = 300.0;         ///< chosen: no detection beyond (the drone config's unambiguous range is 150 m x2)
};

struct UavSettings {
  int count = 6;                                  ///< article
  Eigen::Vector3d start_centre_m{15.0, -30.0, 50.0};  ///< centre of the start sphere, 50 m up (article height, chosen place)
  double start_radius_m = 30.0;                   ///< article
  double max_speed_mps = 5.0;                     ///< chosen (a small multicopter cruising)
  double max_acceleration_mps2 = 2.0;             ///< chosen
  double min_altitude_m = 35.0;                   ///< chosen: above every roof (28 m) + clearance, low enough that ranges
                                                  ///< from 50 m carry horizontal information; see below
  double max_altitude_m = 60.0;                   ///< chosen: the top of the article's start sphere region. With a
                                                  ///< 50 m safety distance a UAV can never hover straight above a
                                                  ///< low target, where world-frame azimuth is singular
  double min_separation_m = 5.0;                  ///< chosen
  double safety_distance_m = 50.0;                ///< article (Fig. 4)
  double building_clearance_m = 3.0;              ///< chosen
};

struct FixedRadar {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};
/// Default placement (chosen): a hexagon of radius 45 m on 25 m masts in the streets, all within the
/// 100 m radio range of each other (a single-hop network that fuses all six).
std::vector<FixedRadar> default_fixed_radars();

struct SingleRadarSettings {
  Eigen::Vector3d position_m{-30.0, -130.0, 6.0};  ///< chosen: a 6 m mast 60 m south of the district, looking up a street
  Sensing sensing = Sensing::kFull;               ///< article
};

struct NodeFailureSetting {
  int node = 0;         ///< index within the network under test
  double time_s = 0.0;  ///< dead from this time on
};

struct NetworkSettings {
  double radio_range_m = 100.0;  ///< article
  int hop_limit = 1;             ///< article: single hop
  int slots_per_hop = 1;         ///< one slot of delay per hop (chosen)
  double packet_loss_probability = 0.0;
  std::vector<NodeFailureSetting> failures;  ///< applied to the UAV and fixed networks
};

struct TrackerSettings {
  std::string filter = "ekf";          ///< "ekf" (article) or "ukf"
  /// Motion model (chosen): the two-mode IMM (tracking/imm.hpp), because the target flies straight
  /// stretches and turns (measured on the default scenario's paths, 20 runs: a heading change above
  /// 3 deg in 33.5 % of the slots, turn episodes of 4.1 slots and straight ones of 8.1 on average),
  /// and one NCV model either lags in the turns (low q) or is noisy on the straights (high q).
  /// "ncv": one nearly-constant-velocity model with motion_noise_m2_per_s3 (the default until
  /// session 5 was "ncv" with 0.02, isotropic). "imm": two NCV modes (straight, manoeuvre with
  /// imm_manoeuvre_noise_m2_per_s3). "imm_ct" (the default since session 6): the fixed-turn-rate IMM
  /// below, because the target flies its dead-end U-turns at its turn limit for ~22 s, through which
  /// an NCV manoeuvre mode lags (Table 1, 20 runs, seeds 1 and 1001: the velocity RMSE of the rows
  /// without Doppler fell by 10-21 %, every ordering kept).
  std::string model = "imm_ct";
  /// Horizontal acceleration PSD of the NCV model, or of the IMM's straight-flight mode: the heading
  /// noise alone (target.heading_noise_rad_per_sqrt_s = 0.03 at 1.5 m/s) diffuses the velocity
  /// across the track at v^2 sigma^2 = 0.002 m^2/s^3.
  double motion_noise_m2_per_s3 = 0.002;
  /// The IMM's manoeuvre mode: a turn at the 8 deg/s rate limit (a = 0.21 m/s^2) over a typical turn
  /// episode of T ~ 4 s changes the velocity by a T ~ 0.84 m/s, i.e. |dv|^2 / T ~ 0.18 m^2/s^3 over
  /// the two horizontal axes, ~0.1 per axis.
  double imm_manoeuvre_noise_m2_per_s3 = 0.1;
  /// Mean sojourn times of the two modes (s): the measured episode lengths above (the chain's
  /// stationary manoeuvre probability 4 / 12 = 0.33 is the measured turning share).
  double imm_straight_sojourn_s = 8.0;
  double imm_manoeuvre_sojourn_s = 4.0;
  /// "imm_ct": the fixed-turn-rate IMM, modes {NCV straight (motion_noise_m2_per_s3), coordinated turn
  /// at +turn_rate_deg_per_s, at -turn_rate_deg_per_s} (tracking/motion_models.hpp), the straight mode
  /// with imm_straight_sojourn_s and each turn with imm_manoeuvre_sojourn_s, a mode left towards the
  /// other two equally. turn_rate_deg_per_s: the target's stated turn limit (target.max_turn_rate_deg_per_s,
  /// 8 deg/s), a common tracker design assumption (the simulated target flies its long U-turns at it).
  /// imm_turn_noise_m2_per_s3: the turn modes' acceleration PSD, covering turns below the limit (chosen).
  double turn_rate_deg_per_s = 8.0;
  double imm_turn_noise_m2_per_s3 = 0.01;
  /// Vertical acceleration PSD (m^2/s^3) of every mode: the drones of interest hold their altitude
  /// (the simulated target flies level), so the vertical velocity is a slow random walk of about
  /// 0.1 m/s over 10 s (sqrt(q_z) = 0.03 m/s per sqrt(s)), not the horizontal turns' noise. It
  /// mattered: with the isotropic q = 0.02 the vertical velocity error was 0.2-0.4 m/s of the 1.0-1.2
  /// m/s of range-only and bearing-only tracking (20 runs). NaN (absent in the JSON): the same as the
  /// horizontal PSD.
  double vertical_motion_noise_m2_per_s3 = 0.001;
  /// Cued start (article: "prior information ... at time instant 0, for instance at the output of the
  /// detection process"): every node starts at t = 0 with a track drawn around the true initial state,
  /// position sigma cue_position_sigma_m per axis, velocity zero-mean with sigma speed/sqrt(2) per
  /// horizontal axis (E|v|^2 = speed^2) and 0.3 m/s vertically. One draw per run, shared by the nodes
  /// and the networks (paired). false: every track starts from detections.
  bool cued_start = true;
  double cue_position_sigma_m = 10.0;  ///< chosen: a coarse detection-stage fix
  /// Prior sigma of each horizontal velocity component at an initiation from detections (vertically
  /// the cue's 0.3 m/s: an altitude-holding target, see kTargetVerticalSpeedSigma_mps in simulation.cpp).
  double init_speed_sigma_mps = 5.0;
  /// Altitude band the tracker assumes for the target (m), enforced as an inequality constraint (see
  /// tracking::TrackerConfig::max_altitude_m). Chosen: the drones of interest hide in the streets,
  /// between the ground and the UAVs' flight layer (uavs.min_altitude_m); this removes the mirror
  /// image of range-only tracking from one flight layer.
  std::array<double, 2> altitude_band_m{0.0, 35.0};
  /// A confirmed track without an associated measurement for this long is declared lost (then it
  /// coasts at its last position, see tracking::Tracker). Before that it coasts on its velocity.
  double lost_after_s = 15.0;
};

struct PlannerSettings {
  std::string criterion = "D";     ///< article: D-optimal
  int sphere_directions = 24;      ///< candidates (see drn::planning::PlannerConfig); fewer than the
  int ring_directions = 12;        ///< planner's defaults to fit the Monte Carlo time budget
  int refine_max_evaluations = 40;
  /// What the UAVs' criterion looks at. "state": with Doppler sensing, the whole 6x6 information of
  /// position and velocity, the Doppler counted by its information about the velocity
  /// (planning::RadialVelocityInformation::kVelocityOnly); without Doppler the position marginal (the
  /// 6x6 log det is then the position marginal's plus a constant: the same choice). "position": the
  /// position marginal of the geometric components in every row (the criterion before this key).
  std::string information = "state";
};

/// Signal-fidelity mode (mode "signal", sim/include/drn/sim/signal_sensor.hpp): the radar every platform
/// carries, its field of view and its detector. Ignored in measurement mode.
struct SignalSettings {
  std::string radar;              ///< radar file (.cfg or .json, path as given, i.e. relative to the working
                                  ///< directory); empty: the built-in profile = configs/awr1843_drone_signal.json
  double fov_azimuth_deg = 60.0;  ///< half-angle around the boresight (TI AWR1843BOOST: +-60 deg in azimuth)
  double fov_elevation_deg = 20.0;  ///< half-angle (the board's patches are narrower in elevation)
  double cfar_pfa = 1e-6;         ///< false-alarm probability per range-Doppler cell (CA-CFAR): 0.04 per frame
  int max_detections = 8;         ///< strongest peaks a radar reports per frame (false alarms included)
};

struct Scenario {
  /// What the scenario was read from (the file name, set by load_scenario / scenario_from_json), named
  /// by the errors found at run time (a UAV start set that cannot be placed). Not a scenario key.
  std::string source = "the built-in default scenario";
  std::string description = "Default scenario: an open district of 8 blocks and a square, a drone at 10 m in the streets, 6 UAV radars, 6 fixed radars, 1 terrestrial radar";
  Sensing sensing = Sensing::kRanging;  ///< of the UAVs and the fixed radars
  Fidelity fidelity = Fidelity::kMeasurement;  ///< key "mode"; `--mode` overrides it
  TimeSettings time;
  std::vector<Building> buildings = default_city();
  TargetSettings target;
  NoiseSettings noise;
  UavSettings uavs;
  std::vector<FixedRadar> fixed_radars = default_fixed_radars();
  SingleRadarSettings single_radar;
  NetworkSettings network;
  TrackerSettings tracker;
  PlannerSettings planner;
  SignalSettings signal;
};

/// Reads a scenario file. Missing keys keep their defaults; unknown keys, wrong types and invalid values
/// throw drn::InputError naming the file, the key path and the value.
Scenario load_scenario(const std::string& path);
/// Same, from parsed JSON; `source` names it in errors.
Scenario scenario_from_json(const nlohmann::json& j, const std::string& source);
/// Every parameter, as a scenario file holds it.
nlohmann::json to_json(const Scenario& s);
/// Throws drn::InputError (naming `source` and the field) if a value is out of its range.
void validate(const Scenario& s, const std::string& source);

}  // namespace drn::sim
