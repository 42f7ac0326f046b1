#include "drn/sim/scenario.hpp"

#include "drn/sim/world.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <numbers>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "drn/data/errors.hpp"

namespace drn::sim {

using nlohmann::json;

const char* to_string(Sensing s) {
  switch (s) {
    case Sensing::kRanging: return "ranging";
    case Sensing::kRangingDoppler: return "ranging_doppler";
    case Sensing::kBearing: return "bearing";
    case Sensing::kBearingDoppler: return "bearing_doppler";
    case Sensing::kFull: return "full";
  }
  return "?";
}

Sensing parse_sensing(const std::string& name, const std::string& where) {
  for (Sensing s : {Sensing::kRanging, Sensing::kRangingDoppler, Sensing::kBearing, Sensing::kBearingDoppler,
                    Sensing::kFull})
    if (name == to_string(s)) return s;
  throw InputError(where + ": sensing '" + name +
                   "' is not one of ranging, ranging_doppler, bearing, bearing_doppler, full");
}

const char* to_string(Fidelity f) {
  switch (f) {
    case Fidelity::kMeasurement: return "measurement";
    case Fidelity::kSignal: return "signal";
  }
  return "?";
}

Fidelity parse_fidelity(const std::string& name, const std::string& where) {
  for (Fidelity f : {Fidelity::kMeasurement, Fidelity::kSignal})
    if (name == to_string(f)) return f;
  throw InputError(where + ": mode '" + name + "' is not one of measurement, signal");
}

const char* to_string(NetworkKind k) {
  switch (k) {
    case NetworkKind::kFixed: return "fixed";
    case NetworkKind::kDynamic: return "dynamic";
    case NetworkKind::kSingle: return "single";
  }
  return "?";
}

NetworkKind parse_network_kind(const std::string& name, const std::string& where) {
  for (NetworkKind k : {NetworkKind::kFixed, NetworkKind::kDynamic, NetworkKind::kSingle})
    if (name == to_string(k)) return k;
  throw InputError(where + ": network '" + name + "' is not one of fixed, dynamic, single");
}

std::vector<Building> default_city() {
  // Heights per block, rows north = -60, 0, 60 (index j), columns east = -60, 0, 60 (index i); the
  // centre block is an open square (height 0 = no building). Blocks 24 m x 24 m, streets 36 m.
  const double heights[3][3] = {{16.0, 24.0, 14.0}, {22.0, 0.0, 26.0}, {18.0, 28.0, 20.0}};
  std::vector<Building> city;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      if (heights[j][i] <= 0.0) continue;
      const double ce = -60.0 + 60.0 * i, cn = -60.0 + 60.0 * j;
      city.push_back({Eigen::Vector3d(ce - 12.0, cn - 12.0, 0.0), Eigen::Vector3d(ce + 12.0, cn + 12.0, heights[j][i])});
    }
  }
  return city;
}

std::vector<FixedRadar> default_fixed_radars() {
  // A hexagon of radius 45 m around the centre, every 60 deg from east, on 25 m masts in the streets
  // (3 m off the nearest wall): at most 90 m apart, so all six hear each other on the 100 m radio.
  std::vector<FixedRadar> radars;
  for (int k = 0; k < 6; ++k) {
    const double a = k * std::numbers::pi / 3.0;
    radars.push_back({Eigen::Vector3d(std::round(450.0 * std::cos(a)) / 10.0, std::round(450.0 * std::sin(a)) / 10.0, 25.0)});
  }
  return radars;
}

namespace {

// Reads one JSON object, remembering which keys it used, so that unknown keys are reported.
class ObjectReader {
 public:
  ObjectReader(const json& j, std::string path, const std::string& source) : j_(j), path_(std::move(path)), source_(source) {
    if (!j_.is_object()) fail(path_, j_, "an object");
  }
  ~ObjectReader() = default;

  [[noreturn]] void fail(const std::string& key, const json& value, const std::string& expected) const {
    throw InputError(source_ + ": key '" + key + "' has value " + value.dump() + ", expected " + expected);
  }
  std::string key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  const json* find(const std::string& key) {
    used_.insert(key);
    auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  void number(const std::string& key, double& v) {
    if (const json* x = find(key)) {
      if (!x->is_number() || !std::isfinite(x->get<double>())) fail(key_path(key), *x, "a finite number");
      v = x->get<double>();
    }
  }
  void integer(const std::string& key, int& v) {
    if (const json* x = find(key)) {
      if (!x->is_number_integer()) fail(key_path(key), *x, "an integer");
      // get<int>() of a wider JSON integer wraps (2^32 + 6 would read as 6): refuse what int cannot hold.
      const bool fits = x->is_number_unsigned() ? x->get<std::uint64_t>() <= static_cast<std::uint64_t>(INT_MAX)
                                                : x->get<std::int64_t>() >= INT_MIN && x->get<std::int64_t>() <= INT_MAX;
      if (!fits) fail(key_path(key), *x, "an integer in [" + std::to_string(INT_MIN) + ", " + std::to_string(INT_MAX) + "]");
      v = x->get<int>();
    }
  }
  void boolean(const std::string& key, bool& v) {
    if (const json* x = find(key)) {
      if (!x->is_boolean()) fail(key_path(key), *x, "true or false");
      v = x->get<bool>();
    }
  }
  void string(const std::string& key, std::string& v) {
    if (const json* x = find(key)) {
      if (!x->is_string()) fail(key_path(key), *x, "a string");
      v = x->get<std::string>();
    }
  }
  static Eigen::Vector3d vec3(const json& x, const std::string& kp, const ObjectReader& r) {
    if (!x.is_array() || x.size() != 3) r.fail(kp, x, "[x, y, z] (3 numbers)");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      if (!x[i].is_number() || !std::isfinite(x[i].get<double>())) r.fail(kp, x, "[x, y, z] (3 finite numbers)");
      v[i] = x[i].get<double>();
    }
    return v;
  }
  void vector3(const std::string& key, Eigen::Vector3d& v) {
    if (const json* x = find(key)) v = vec3(*x, key_path(key), *this);
  }
  void pair(const std::string& key, std::array<double, 2>& v) {
    if (const json* x = find(key)) {
      if (!x->is_array() || x->size() != 2 || !(*x)[0].is_number() || !(*x)[1].is_number())
        fail(key_path(key), *x, "[east, north] (2 numbers)");
      if (!std::isfinite((*x)[0].get<double>()) || !std::isfinite((*x)[1].get<double>()))
        fail(key_path(key), *x, "2 finite numbers");
      v = {(*x)[0].get<double>(), (*x)[1].get<double>()};
    }
  }
  /// Call when done: unknown keys are errors (a typo must not be silently ignored).
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!used_.count(it.key()))
        throw InputError(source_ + ": unknown key '" + key_path(it.key()) + "'");
  }
  const std::string& path() const { return path_; }
  const std::string& source() const { return source_; }

 private:
  const json& j_;
  std::string path_;
  const std::string& source_;
  std::set<std::string> used_;
};

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

// Index of the building whose interior holds p, or -1. Interior only, as World::line_of_sight blocks:
// a radar on a roof or against a wall still sees out.
int building_containing(const std::vector<Building>& buildings, const Eigen::Vector3d& p) {
  for (std::size_t i = 0; i < buildings.size(); ++i)
    if ((p.array() > buildings[i].min_m.array()).all() && (p.array() < buildings[i].max_m.array()).all())
      return static_cast<int>(i);
  return -1;
}

// Bounds on what allocates or loops, each with its reason (see validate()).
// time.slots: one trace record per slot is kept for a whole run (about 5 kB with 64 nodes, so 0.5 GB
// at the bound), and 1e5 slots of the default 1 s are 28 h, beyond any UAV's endurance.
constexpr int kMaxSlots = 100000;
// planner directions: N candidates on the sphere are sqrt(4 pi / N) rad apart: 2 deg at 1e4, finer
// than one slot's move resolves; each one is scored per UAV per slot.
constexpr int kMaxPlannerDirections = 10000;
// Speeds: nothing in these scenes moves faster than sound (343 m/s); small UAVs fly below 50 m/s.
constexpr double kMaxSpeedMps = 343.0;
// time.slot_s: a slot is one radar frame per node and one waypoint per UAV. Below 1 ms no FMCW frame
// here fits in it (the built-in signal radar's chirp train lasts 32 ms), and the target's steering
// marches its look-ahead in steps of speed_mps * slot_s (20 m at 1.5 m/s: 1.3e7 steps per candidate
// turn at 1 us: 0.9 s per slot, measured, against 2-5 ms at 1 ms and at 1 s). Above a minute the one-slot plans and the
// tracker's motion model no longer describe a drone that turns within seconds: at 60 s the default
// dynamic network (hovering target, lost_after_s raised to match) already tracks nothing (coverage 0),
// and at 1e300 s every RMSE is NaN with exit code 0; a moving target is refused earlier by its turning
// circle (slot 60 s: radius 45 m at the default speed and turn rate).
constexpr double kMinSlotS = 1e-3, kMaxSlotS = 60.0;
// target.bounds_*: the target's area within +-100 km of the origin on both axes, the bound of
// noise.max_range_m (no radar here reaches farther). The scene plot draws a 50 m grid over the area:
// at +-1e6 m 40000 lines (4.7 s for one plot), at +-1e300 m the grid step 50 m is below the
// coordinates' resolution and the drawing loop never ends.
constexpr double kMaxAreaCoordinateM = 1e5;
// planner.refine_max_evaluations: each trial of the pattern search is one criterion evaluation per
// UAV per slot, the cost of one candidate direction: bounded as the directions are.
constexpr int kMaxRefineEvaluations = kMaxPlannerDirections;

void require(bool ok, const std::string& source, const std::string& key, double value, const char* expected) {
  if (!ok) {
    std::ostringstream os;
    os << source << ": key '" << key << "' has value " << value << ", expected " << expected;
    throw InputError(os.str());
  }
}

// Counts print exactly (the double overload's 6 digits would show 2147483647 as 2.14748e+09).
void require(bool ok, const std::string& source, const std::string& key, int value, const char* expected) {
  if (!ok) throw InputError(source + ": key '" + key + "' has value " + std::to_string(value) + ", expected " + expected);
}

}  // namespace

Scenario scenario_from_json(const json& j, const std::string& source) {
  Scenario s;
  s.source = source;
  ObjectReader root(j, "", source);
  root.string("description", s.description);
  std::string sensing = to_string(s.sensing);
  root.string("sensing", sensing);
  s.sensing = parse_sensing(sensing, source + ": key 'sensing'");
  std::string mode = to_string(s.fidelity);
  root.string("mode", mode);
  s.fidelity = parse_fidelity(mode, source + ": key 'mode'");

  if (const json* x = root.find("time")) {
    ObjectReader r(*x, "time", source);
    r.number("slot_s", s.time.slot_s);
    r.integer("slots", s.time.slots);
    r.number("warmup_s", s.time.warmup_s);
    r.finish();
  }
  if (const json* x = root.find("buildings")) {
    if (!x->is_array()) root.fail("buildings", *x, "an array of {min_m, max_m}");
    s.buildings.clear();
    for (std::size_t i = 0; i < x->size(); ++i) {
      ObjectReader r((*x)[i], "buildings[" + std::to_string(i) + "]", source);
      Building b;
      // A corner left out would silently keep the default corner: both are required.
      for (const char* corner : {"min_m", "max_m"})
        if ((*x)[i].find(corner) == (*x)[i].end())
          r.fail(r.key_path(corner), (*x)[i], "a building with both min_m and max_m ([x, y, z] each)");
      r.vector3("min_m", b.min_m);
      r.vector3("max_m", b.max_m);
      r.finish();
      s.buildings.push_back(b);
    }
  }
  if (const json* x = root.find("target")) {
    ObjectReader r(*x, "target", source);
    r.vector3("start_m", s.target.start_m);
    r.number("speed_mps", s.target.speed_mps);
    r.number("heading_noise_rad_per_sqrt_s", s.target.heading_noise_rad_per_sqrt_s);
    r.number("max_turn_rate_deg_per_s", s.target.max_turn_rate_deg_per_s);
    r.number("look_ahead_m", s.target.look_ahead_m);
    using SampleVelocity = TargetSettings::SampleVelocity;
    std::string sample_velocity = s.target.sample_velocity == SampleVelocity::kNextStep ? "next_step" : "tangent";
    r.string("sample_velocity", sample_velocity);
    if (sample_velocity == "tangent")
      s.target.sample_velocity = SampleVelocity::kTangent;
    else if (sample_velocity == "next_step")
      s.target.sample_velocity = SampleVelocity::kNextStep;
    else
      throw InputError(source + ": key 'target.sample_velocity' has value \"" + sample_velocity +
                       "\", expected \"tangent\" or \"next_step\"");
    r.number("rcs_m2", s.target.rcs_m2);
    r.pair("bounds_min_m", s.target.bounds_min_m);
    r.pair("bounds_max_m", s.target.bounds_max_m);
    r.number("building_clearance_m", s.target.building_clearance_m);
    r.finish();
  }
  if (const json* x = root.find("signal")) {
    ObjectReader r(*x, "signal", source);
    r.string("radar", s.signal.radar);
    r.number("fov_azimuth_deg", s.signal.fov_azimuth_deg);
    r.number("fov_elevation_deg", s.signal.fov_elevation_deg);
    r.number("cfar_pfa", s.signal.cfar_pfa);
    r.integer("max_detections", s.signal.max_detections);
    r.finish();
  }
  if (const json* x = root.find("noise")) {
    ObjectReader r(*x, "noise", source);
    r.number("range_sigma_ref_m", s.noise.range_sigma_ref_m);
    r.number("reference_range_m", s.noise.reference_range_m);
    r.number("reference_rcs_m2", s.noise.reference_rcs_m2);
    r.number("bearing_sigma_deg", s.noise.bearing_sigma_deg);
    r.number("radial_velocity_sigma_mps", s.noise.radial_velocity_sigma_mps);
    r.number("radial_velocity_reference_range_m", s.noise.radial_velocity_reference_range_m);
    r.number("radial_velocity_reference_rcs_m2", s.noise.radial_velocity_reference_rcs_m2);
    r.boolean("bearing_includes_elevation", s.noise.bearing_includes_elevation);
    r.number("max_range_m", s.noise.max_range_m);
    r.finish();
  }
  if (const json* x = root.find("uavs")) {
    ObjectReader r(*x, "uavs", source);
    r.integer("count", s.uavs.count);
    r.vector3("start_centre_m", s.uavs.start_centre_m);
    r.number("start_radius_m", s.uavs.start_radius_m);
    r.number("max_speed_mps", s.uavs.max_speed_mps);
    r.number("max_acceleration_mps2", s.uavs.max_acceleration_mps2);
    r.number("min_altitude_m", s.uavs.min_altitude_m);
    r.number("max_altitude_m", s.uavs.max_altitude_m);
    r.number("min_separation_m", s.uavs.min_separation_m);
    r.number("safety_distance_m", s.uavs.safety_distance_m);
    r.number("building_clearance_m", s.uavs.building_clearance_m);
    r.finish();
  }
  if (const json* x = root.find("fixed_radars")) {
    if (!x->is_array()) root.fail("fixed_radars", *x, "an array of {position_m}");
    s.fixed_radars.clear();
    for (std::size_t i = 0; i < x->size(); ++i) {
      ObjectReader r((*x)[i], "fixed_radars[" + std::to_string(i) + "]", source);
      FixedRadar f;
      r.vector3("position_m", f.position_m);
      r.finish();
      s.fixed_radars.push_back(f);
    }
  }
  if (const json* x = root.find("single_radar")) {
    ObjectReader r(*x, "single_radar", source);
    r.vector3("position_m", s.single_radar.position_m);
    std::string name = to_string(s.single_radar.sensing);
    r.string("sensing", name);
    s.single_radar.sensing = parse_sensing(name, source + ": key 'single_radar.sensing'");
    r.finish();
  }
  if (const json* x = root.find("network")) {
    ObjectReader r(*x, "network", source);
    r.number("radio_range_m", s.network.radio_range_m);
    r.integer("hop_limit", s.network.hop_limit);
    r.integer("slots_per_hop", s.network.slots_per_hop);
    r.number("packet_loss_probability", s.network.packet_loss_probability);
    if (const json* f = r.find("failures")) {
      if (!f->is_array()) r.fail("network.failures", *f, "an array of {node, time_s}");
      for (std::size_t i = 0; i < f->size(); ++i) {
        ObjectReader fr((*f)[i], "network.failures[" + std::to_string(i) + "]", source);
        NodeFailureSetting nf;
        fr.integer("node", nf.node);
        fr.number("time_s", nf.time_s);
        fr.finish();
        s.network.failures.push_back(nf);
      }
    }
    r.finish();
  }
  if (const json* x = root.find("tracker")) {
    ObjectReader r(*x, "tracker", source);
    r.string("filter", s.tracker.filter);
    r.number("motion_noise_m2_per_s3", s.tracker.motion_noise_m2_per_s3);
    r.number("vertical_motion_noise_m2_per_s3", s.tracker.vertical_motion_noise_m2_per_s3);
    r.string("model", s.tracker.model);
    r.number("imm_manoeuvre_noise_m2_per_s3", s.tracker.imm_manoeuvre_noise_m2_per_s3);
    r.number("imm_straight_sojourn_s", s.tracker.imm_straight_sojourn_s);
    r.number("imm_manoeuvre_sojourn_s", s.tracker.imm_manoeuvre_sojourn_s);
    r.number("turn_rate_deg_per_s", s.tracker.turn_rate_deg_per_s);
    r.number("imm_turn_noise_m2_per_s3", s.tracker.imm_turn_noise_m2_per_s3);
    r.boolean("cued_start", s.tracker.cued_start);
    r.number("cue_position_sigma_m", s.tracker.cue_position_sigma_m);
    r.number("init_speed_sigma_mps", s.tracker.init_speed_sigma_mps);
    r.pair("altitude_band_m", s.tracker.altitude_band_m);
    r.number("lost_after_s", s.tracker.lost_after_s);
    r.finish();
  }
  if (const json* x = root.find("planner")) {
    ObjectReader r(*x, "planner", source);
    r.string("criterion", s.planner.criterion);
    r.integer("sphere_directions", s.planner.sphere_directions);
    r.integer("ring_directions", s.planner.ring_directions);
    r.integer("refine_max_evaluations", s.planner.refine_max_evaluations);
    r.string("information", s.planner.information);
    r.finish();
  }
  root.finish();
  validate(s, source);
  return s;
}

Scenario load_scenario(const std::string& path) {
  // An ifstream opens a directory, and reading it throws std::ios_base::failure: refuse it by name.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path + ": is a directory; expected a scenario file (JSON)");
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the scenario file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(path + ": not valid JSON (" + e.what() + ")");
  }
  return scenario_from_json(j, path);
}

void validate(const Scenario& s, const std::string& src) {
  require(s.time.slot_s >= kMinSlotS && s.time.slot_s <= kMaxSlotS, src, "time.slot_s", s.time.slot_s,
          "in [0.001, 60] s (a slot holds one radar frame and one waypoint: no FMCW frame here is shorter than "
          "1 ms, and over a minute a one-slot plan no longer follows a drone that turns within seconds)");
  require(s.time.slots >= 2 && s.time.slots <= kMaxSlots, src, "time.slots", s.time.slots,
          "in 2..100000 (one trace record per slot; 1e5 slots of 1 s are 28 h, beyond any UAV endurance)");
  require(s.time.warmup_s >= 0.0 && s.time.warmup_s < s.time.slot_s * s.time.slots, src, "time.warmup_s",
          s.time.warmup_s, "in [0, slot_s * slots)");
  for (std::size_t i = 0; i < s.buildings.size(); ++i)
    for (int a = 0; a < 3; ++a)
      require(s.buildings[i].min_m[a] < s.buildings[i].max_m[a], src,
              "buildings[" + std::to_string(i) + "].min_m", s.buildings[i].min_m[a],
              "< max_m on every axis (a building of zero extent blocks nothing)");
  require(s.target.speed_mps >= 0.0, src, "target.speed_mps", s.target.speed_mps, ">= 0");
  require(s.target.heading_noise_rad_per_sqrt_s >= 0.0, src, "target.heading_noise_rad_per_sqrt_s",
          s.target.heading_noise_rad_per_sqrt_s, ">= 0");
  require(s.target.max_turn_rate_deg_per_s > 0.0, src, "target.max_turn_rate_deg_per_s",
          s.target.max_turn_rate_deg_per_s, "> 0");
  require(s.target.rcs_m2 > 0.0 && s.target.rcs_m2 <= 1e4, src, "target.rcs_m2", s.target.rcs_m2,
          "in (0, 1e4] (1e4 m^2 is a large ship; a flying target is far below)");
  for (int a = 0; a < 2; ++a) {
    for (const auto& [key, bound] : {std::pair<const char*, double>{"target.bounds_min_m", s.target.bounds_min_m[a]},
                                     std::pair<const char*, double>{"target.bounds_max_m", s.target.bounds_max_m[a]}})
      require(std::abs(bound) <= kMaxAreaCoordinateM, src, key, bound,
              "within [-1e5, 1e5] m on both axes (100 km, the bound of noise.max_range_m: no radar here reaches "
              "farther; the scene plot's 50 m grid over a larger area takes seconds, or never ends)");
    require(s.target.bounds_min_m[a] < s.target.bounds_max_m[a], src, "target.bounds_min_m", s.target.bounds_min_m[a],
            "< bounds_max_m");
    require(s.target.start_m[a] >= s.target.bounds_min_m[a] && s.target.start_m[a] <= s.target.bounds_max_m[a], src,
            "target.start_m", s.target.start_m[a], "inside target.bounds_min_m .. bounds_max_m");
  }
  // The avoidance search marches the look-ahead through the area: beyond the bounds' diagonal it sees
  // nothing more, and a huge value makes the search run for ever.
  const double bounds_diagonal_m = std::hypot(s.target.bounds_max_m[0] - s.target.bounds_min_m[0],
                                              s.target.bounds_max_m[1] - s.target.bounds_min_m[1]);
  {
    std::ostringstream expected;
    expected << "in [0, " << bounds_diagonal_m << "] (the diagonal of target.bounds_min_m .. bounds_max_m)";
    require(s.target.look_ahead_m >= 0.0 && s.target.look_ahead_m <= bounds_diagonal_m, src, "target.look_ahead_m",
            s.target.look_ahead_m, expected.str().c_str());
  }
  require(s.target.building_clearance_m >= 0.0, src, "target.building_clearance_m", s.target.building_clearance_m, ">= 0");
  // The steering needs room for its turning circle at the start (world.hpp); said here, at load time.
  check_target_start(s.target, s.buildings, s.time.slot_s, src + ": target");
  // Range limits of 1 m .. 100 km: below 1 m the target is inside the radar's blind zone (closer than
  // the range resolution of any sensor here), above 100 km beyond a short-range radar's horizon.
  require(s.noise.max_range_m >= 1.0 && s.noise.max_range_m <= 1e5, src, "noise.max_range_m", s.noise.max_range_m,
          "in [1, 1e5] m (below 1 m the radar's blind zone, above 100 km beyond its horizon)");
  require(s.noise.range_sigma_ref_m > 0.0 && s.noise.range_sigma_ref_m <= s.noise.max_range_m, src,
          "noise.range_sigma_ref_m", s.noise.range_sigma_ref_m,
          "in (0, noise.max_range_m] (an error larger than the radar's reach carries no information)");
  require(s.noise.reference_range_m > 0.0, src, "noise.reference_range_m", s.noise.reference_range_m, "> 0");
  require(s.noise.reference_rcs_m2 > 0.0, src, "noise.reference_rcs_m2", s.noise.reference_rcs_m2, "> 0");
  require(s.noise.bearing_sigma_deg > 0.0 && s.noise.bearing_sigma_deg < 90.0, src, "noise.bearing_sigma_deg",
          s.noise.bearing_sigma_deg, "in (0, 90)");
  require(s.noise.radial_velocity_sigma_mps > 0.0 && s.noise.radial_velocity_sigma_mps <= kMaxSpeedMps, src,
          "noise.radial_velocity_sigma_mps", s.noise.radial_velocity_sigma_mps,
          "in (0, 343] m/s (nothing here moves faster than sound, so a larger error carries no information)");
  require(s.noise.radial_velocity_reference_range_m >= 0.0, src, "noise.radial_velocity_reference_range_m",
          s.noise.radial_velocity_reference_range_m, ">= 0 (0: a constant Doppler error)");
  require(s.noise.radial_velocity_reference_rcs_m2 > 0.0, src, "noise.radial_velocity_reference_rcs_m2",
          s.noise.radial_velocity_reference_rcs_m2, "> 0");
  // The radar file is read only in signal mode, but a bad path is refused in every mode (otherwise a
  // measurement-mode file would hide it until someone switches the mode). Relative paths are taken from
  // the working directory, as signal_radar_config() opens them.
  if (!s.signal.radar.empty()) {
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(s.signal.radar, ec);
    const char* problem = !std::filesystem::exists(st)      ? "it does not exist"
                          : std::filesystem::is_directory(st) ? "it is a directory"
                          : !std::filesystem::is_regular_file(st) ? "it is not a regular file"
                                                                  : nullptr;
    if (problem)
      throw InputError(src + ": key 'signal.radar' has value \"" + s.signal.radar +
                       "\", expected a radar configuration file or \"\" for the built-in radar (" + problem + ")");
  }
  require(s.signal.fov_azimuth_deg > 0.0 && s.signal.fov_azimuth_deg <= 90.0, src, "signal.fov_azimuth_deg",
          s.signal.fov_azimuth_deg, "in (0, 90]");
  require(s.signal.fov_elevation_deg > 0.0 && s.signal.fov_elevation_deg <= 90.0, src, "signal.fov_elevation_deg",
          s.signal.fov_elevation_deg, "in (0, 90]");
  require(s.signal.cfar_pfa > 0.0 && s.signal.cfar_pfa < 0.1, src, "signal.cfar_pfa", s.signal.cfar_pfa, "in (0, 0.1)");
  require(s.signal.max_detections >= 1 && s.signal.max_detections <= 256, src, "signal.max_detections",
          s.signal.max_detections, "in 1..256");
  require(s.uavs.count >= 1 && s.uavs.count <= 64, src, "uavs.count", s.uavs.count, "in 1..64");
  require(s.uavs.start_radius_m >= 0.0, src, "uavs.start_radius_m", s.uavs.start_radius_m, ">= 0");
  require(s.uavs.max_speed_mps > 0.0 && s.uavs.max_speed_mps <= kMaxSpeedMps, src, "uavs.max_speed_mps",
          s.uavs.max_speed_mps, "in (0, 343] m/s (the speed of sound; small UAVs fly below 50 m/s)");
  require(s.uavs.max_acceleration_mps2 > 0.0, src, "uavs.max_acceleration_mps2", s.uavs.max_acceleration_mps2, "> 0");
  require(s.uavs.min_altitude_m >= 0.0, src, "uavs.min_altitude_m", s.uavs.min_altitude_m,
          ">= 0 (the ground is at z = 0)");
  require(s.uavs.min_altitude_m < s.uavs.max_altitude_m, src, "uavs.min_altitude_m", s.uavs.min_altitude_m,
          "< uavs.max_altitude_m");
  require(s.uavs.min_separation_m >= 0.0, src, "uavs.min_separation_m", s.uavs.min_separation_m, ">= 0");
  require(s.uavs.safety_distance_m >= 0.0, src, "uavs.safety_distance_m", s.uavs.safety_distance_m, ">= 0");
  require(s.uavs.building_clearance_m >= 0.0, src, "uavs.building_clearance_m", s.uavs.building_clearance_m, ">= 0");
  // The UAV starts are drawn at run time (uav_start_positions in simulation.cpp, 10000 tries per UAV),
  // whose failure cannot name the file: the start sets that certainly or almost surely fail are refused
  // here. (1) The fraction f of the start ball inside the altitude band: a try lands in the ball with
  // probability pi/6 = 0.52 and then in the band with f, so a UAV fails with (1 - 0.52 f)^10000 ~
  // exp(-5236 f), 0.5 % at f = 1e-3: below that, placement is a lottery.
  {
    const UavSettings& u = s.uavs;
    const double r = u.start_radius_m;
    double band_fraction = 0.0;
    if (r == 0.0) {
      band_fraction = u.start_centre_m.z() >= u.min_altitude_m && u.start_centre_m.z() <= u.max_altitude_m ? 1.0 : 0.0;
    } else {
      // Volume of the ball below height t above its centre (a cap of height h = r + t), over the ball's.
      const auto below = [r](double t) {
        const double h = std::clamp(t, -r, r) + r;
        return h * h * (3.0 * r - h) / (4.0 * r * r * r);
      };
      band_fraction = below(u.max_altitude_m - u.start_centre_m.z()) - below(u.min_altitude_m - u.start_centre_m.z());
    }
    if (!(band_fraction >= 1e-3)) {
      std::ostringstream os;
      os << src << ": key 'uavs.start_radius_m' has value " << r << " with uavs.start_centre_m " << vec(u.start_centre_m).dump()
         << ", expected a start sphere with at least 1e-3 of its volume inside uavs.min_altitude_m .. max_altitude_m ("
         << u.min_altitude_m << " .. " << u.max_altitude_m << " m; it has " << band_fraction
         << "), or the UAVs cannot be placed";
      throw InputError(os.str());
    }
    // (2) Two UAVs in a ball of radius r are at most 2 r apart.
    if (u.count >= 2 && u.min_separation_m > 2.0 * r) {
      std::ostringstream os;
      os << src << ": key 'uavs.min_separation_m' has value " << u.min_separation_m << ", expected <= 2 * uavs.start_radius_m ("
         << 2.0 * r << " m) for " << u.count << " UAVs: two points of the start sphere are at most that far apart";
      throw InputError(os.str());
    }
    // (3) A start ball wholly inside one building's box grown by the clearance (as World::blocked_point) is all blocked.
    for (std::size_t i = 0; i < s.buildings.size(); ++i) {
      const Building& b = s.buildings[i];
      const Eigen::Vector3d c = u.start_centre_m;
      if ((c.array() - r >= b.min_m.array() - u.building_clearance_m).all() &&
          (c.array() + r <= b.max_m.array() + u.building_clearance_m).all()) {
        std::ostringstream os;
        os << src << ": key 'uavs.building_clearance_m' has value " << u.building_clearance_m
           << ", expected a clearance that leaves part of the start sphere free: within it the whole sphere (uavs.start_centre_m, "
              "start_radius_m) is too close to buildings[" << i << "]";
        throw InputError(os.str());
      }
    }
  }
  require(!s.fixed_radars.empty() && s.fixed_radars.size() <= 64, src, "fixed_radars (count)",
          static_cast<double>(s.fixed_radars.size()), "1..64 radars");
  // A radar inside a building is always out of sight of the target (line of sight stops at walls).
  const auto require_outside = [&](const std::string& key, const Eigen::Vector3d& p) {
    const int b = building_containing(s.buildings, p);
    if (b >= 0)
      throw InputError(src + ": key '" + key + "' has value " + vec(p).dump() + ", expected a point outside every building (it is inside buildings[" +
                       std::to_string(b) + "], where the radar sees nothing)");
  };
  for (std::size_t i = 0; i < s.fixed_radars.size(); ++i)
    require_outside("fixed_radars[" + std::to_string(i) + "].position_m", s.fixed_radars[i].position_m);
  require_outside("single_radar.position_m", s.single_radar.position_m);
  require(s.network.radio_range_m >= 1.0, src, "network.radio_range_m", s.network.radio_range_m,
          ">= 1 m (below 1 m, closer than two airframes can fly, no link ever forms)");
  // The nodes of the largest network this scenario builds (the dynamic one has uavs.count, the fixed
  // one fixed_radars.size()); a shortest path visits each node once, so more hops change nothing.
  const int max_nodes = std::max(s.uavs.count, static_cast<int>(s.fixed_radars.size()));
  require(s.network.hop_limit >= 1 && s.network.hop_limit <= max_nodes, src, "network.hop_limit", s.network.hop_limit,
          ("in 1.." + std::to_string(max_nodes) + " (the number of nodes: a path never has more hops)").c_str());
  require(s.network.slots_per_hop >= 1 && s.network.slots_per_hop <= s.time.slots, src, "network.slots_per_hop",
          s.network.slots_per_hop, "in 1..time.slots (a message slower than the run never arrives)");
  require(s.network.packet_loss_probability >= 0.0 && s.network.packet_loss_probability <= 1.0, src,
          "network.packet_loss_probability", s.network.packet_loss_probability, "in [0, 1]");
  for (std::size_t i = 0; i < s.network.failures.size(); ++i) {
    const std::string k = "network.failures[" + std::to_string(i) + "]";
    require(s.network.failures[i].node >= 0 && s.network.failures[i].node < max_nodes, src, k + ".node",
            s.network.failures[i].node,
            ("in 0.." + std::to_string(max_nodes - 1) + " (a node of the network; max of uavs.count and fixed_radars)").c_str());
    require(s.network.failures[i].time_s >= 0.0 && s.network.failures[i].time_s < s.time.slot_s * s.time.slots, src,
            k + ".time_s", s.network.failures[i].time_s, "in [0, slot_s * slots) (within the run)");
  }
  if (s.tracker.filter != "ekf" && s.tracker.filter != "ukf")
    throw InputError(src + ": key 'tracker.filter' has value \"" + s.tracker.filter + "\", expected \"ekf\" or \"ukf\"");
  require(s.tracker.motion_noise_m2_per_s3 > 0.0 && s.tracker.motion_noise_m2_per_s3 <= 1e4, src,
          "tracker.motion_noise_m2_per_s3", s.tracker.motion_noise_m2_per_s3,
          "in (0, 1e4] (sqrt(1e4 m^2/s^3 * 1 s) = 100 m/s per second, 10 g, beyond any tracked target)");
  if (!std::isnan(s.tracker.vertical_motion_noise_m2_per_s3))
    require(s.tracker.vertical_motion_noise_m2_per_s3 >= 0.0, src, "tracker.vertical_motion_noise_m2_per_s3",
            s.tracker.vertical_motion_noise_m2_per_s3, ">= 0 (or absent: the same as motion_noise_m2_per_s3)");
  if (s.tracker.model != "ncv" && s.tracker.model != "imm" && s.tracker.model != "imm_ct")
    throw InputError(src + ": key 'tracker.model' has value \"" + s.tracker.model +
                     "\", expected \"ncv\", \"imm\" or \"imm_ct\"");
  require(s.tracker.turn_rate_deg_per_s > 0.0 && s.tracker.turn_rate_deg_per_s <= 180.0, src,
          "tracker.turn_rate_deg_per_s", s.tracker.turn_rate_deg_per_s, "in (0, 180]");
  require(s.tracker.imm_turn_noise_m2_per_s3 >= 0.0 && std::isfinite(s.tracker.imm_turn_noise_m2_per_s3), src,
          "tracker.imm_turn_noise_m2_per_s3", s.tracker.imm_turn_noise_m2_per_s3, "finite and >= 0");
  require(s.tracker.imm_manoeuvre_noise_m2_per_s3 > 0.0, src, "tracker.imm_manoeuvre_noise_m2_per_s3",
          s.tracker.imm_manoeuvre_noise_m2_per_s3, "> 0");
  require(s.tracker.imm_straight_sojourn_s > 0.0, src, "tracker.imm_straight_sojourn_s", s.tracker.imm_straight_sojourn_s, "> 0");
  require(s.tracker.imm_manoeuvre_sojourn_s > 0.0, src, "tracker.imm_manoeuvre_sojourn_s",
          s.tracker.imm_manoeuvre_sojourn_s, "> 0");
  require(s.tracker.cue_position_sigma_m > 0.0, src, "tracker.cue_position_sigma_m", s.tracker.cue_position_sigma_m, "> 0");
  require(s.tracker.altitude_band_m[0] < s.tracker.altitude_band_m[1], src, "tracker.altitude_band_m",
          s.tracker.altitude_band_m[0], "[low, high] with low < high");
  require(s.tracker.altitude_band_m[0] >= -1000.0 && s.tracker.altitude_band_m[1] <= 10000.0, src,
          "tracker.altitude_band_m", s.tracker.altitude_band_m[0] < -1000.0 ? s.tracker.altitude_band_m[0] : s.tracker.altitude_band_m[1],
          "within [-1000, 10000] m (below any land, above any drone's ceiling)");
  require(s.tracker.lost_after_s >= s.time.slot_s, src, "tracker.lost_after_s", s.tracker.lost_after_s,
          ">= time.slot_s (a track cannot miss an update in less than one slot)");
  require(s.tracker.init_speed_sigma_mps > 0.0, src, "tracker.init_speed_sigma_mps", s.tracker.init_speed_sigma_mps, "> 0");
  if (s.planner.criterion != "D" && s.planner.criterion != "A" && s.planner.criterion != "E")
    throw InputError(src + ": key 'planner.criterion' has value \"" + s.planner.criterion + "\", expected \"D\", \"A\" or \"E\"");
  if (s.planner.information != "state" && s.planner.information != "position")
    throw InputError(src + ": key 'planner.information' has value \"" + s.planner.information +
                     "\", expected \"state\" or \"position\"");
  require(s.planner.sphere_directions >= 0 && s.planner.sphere_directions <= kMaxPlannerDirections, src,
          "planner.sphere_directions", s.planner.sphere_directions,
          "in 0..10000 (1e4 directions are 2 deg apart, finer than a slot's move resolves)");
  require(s.planner.ring_directions >= 0 && s.planner.ring_directions <= kMaxPlannerDirections, src,
          "planner.ring_directions", s.planner.ring_directions, "in 0..10000 (as sphere_directions)");
  require(s.planner.sphere_directions + s.planner.ring_directions >= 1, src, "planner.sphere_directions",
          s.planner.sphere_directions, "sphere_directions + ring_directions >= 1 (the planner needs a candidate direction)");
  require(s.planner.refine_max_evaluations >= 0 && s.planner.refine_max_evaluations <= kMaxRefineEvaluations, src,
          "planner.refine_max_evaluations", s.planner.refine_max_evaluations,
          "in 0..10000 (each trial is one criterion evaluation per UAV per slot, as a candidate direction: bounded "
          "as sphere_directions)");
}

json to_json(const Scenario& s) {
  json j;
  j["description"] = s.description;
  j["sensing"] = to_string(s.sensing);
  j["mode"] = to_string(s.fidelity);
  j["time"] = {{"slot_s", s.time.slot_s}, {"slots", s.time.slots}, {"warmup_s", s.time.warmup_s}};
  json b = json::array();
  for (const Building& x : s.buildings) b.push_back({{"min_m", vec(x.min_m)}, {"max_m", vec(x.max_m)}});
  j["buildings"] = b;
  j["target"] = {{"start_m", vec(s.target.start_m)},
                 {"speed_mps", s.target.speed_mps},
                 {"heading_noise_rad_per_sqrt_s", s.target.heading_noise_rad_per_sqrt_s},
                 {"max_turn_rate_deg_per_s", s.target.max_turn_rate_deg_per_s},
                 {"look_ahead_m", s.target.look_ahead_m},
                 {"sample_velocity",
                  s.target.sample_velocity == TargetSettings::SampleVelocity::kNextStep ? "next_step" : "tangent"},
                 {"rcs_m2", s.target.rcs_m2},
                 {"bounds_min_m", s.target.bounds_min_m},
                 {"bounds_max_m", s.target.bounds_max_m},
                 {"building_clearance_m", s.target.building_clearance_m}};
  j["noise"] = {{"range_sigma_ref_m", s.noise.range_sigma_ref_m},
                {"reference_range_m", s.noise.reference_range_m},
                {"reference_rcs_m2", s.noise.reference_rcs_m2},
                {"bearing_sigma_deg", s.noise.bearing_sigma_deg},
                {"radial_velocity_sigma_mps", s.noise.radial_velocity_sigma_mps},
                {"radial_velocity_reference_range_m", s.noise.radial_velocity_reference_range_m},
                {"radial_velocity_reference_rcs_m2", s.noise.radial_velocity_reference_rcs_m2},
                {"bearing_includes_elevation", s.noise.bearing_includes_elevation},
                {"max_range_m", s.noise.max_range_m}};
  j["uavs"] = {{"count", s.uavs.count},
               {"start_centre_m", vec(s.uavs.start_centre_m)},
               {"start_radius_m", s.uavs.start_radius_m},
               {"max_speed_mps", s.uavs.max_speed_mps},
               {"max_acceleration_mps2", s.uavs.max_acceleration_mps2},
               {"min_altitude_m", s.uavs.min_altitude_m},
               {"max_altitude_m", s.uavs.max_altitude_m},
               {"min_separation_m", s.uavs.min_separation_m},
               {"safety_distance_m", s.uavs.safety_distance_m},
               {"building_clearance_m", s.uavs.building_clearance_m}};
  json f = json::array();
  for (const FixedRadar& x : s.fixed_radars) f.push_back({{"position_m", vec(x.position_m)}});
  j["fixed_radars"] = f;
  j["single_radar"] = {{"position_m", vec(s.single_radar.position_m)}, {"sensing", to_string(s.single_radar.sensing)}};
  json fails = json::array();
  for (const NodeFailureSetting& x : s.network.failures) fails.push_back({{"node", x.node}, {"time_s", x.time_s}});
  j["network"] = {{"radio_range_m", s.network.radio_range_m},
                  {"hop_limit", s.network.hop_limit},
                  {"slots_per_hop", s.network.slots_per_hop},
                  {"packet_loss_probability", s.network.packet_loss_probability},
                  {"failures", fails}};
  j["tracker"] = {{"filter", s.tracker.filter},
                  {"motion_noise_m2_per_s3", s.tracker.motion_noise_m2_per_s3},
                  {"cued_start", s.tracker.cued_start},
                  {"cue_position_sigma_m", s.tracker.cue_position_sigma_m},
                  {"init_speed_sigma_mps", s.tracker.init_speed_sigma_mps},
                  {"altitude_band_m", s.tracker.altitude_band_m},
                  {"lost_after_s", s.tracker.lost_after_s},
                  {"model", s.tracker.model},
                  {"imm_manoeuvre_noise_m2_per_s3", s.tracker.imm_manoeuvre_noise_m2_per_s3},
                  {"imm_straight_sojourn_s", s.tracker.imm_straight_sojourn_s},
                  {"imm_manoeuvre_sojourn_s", s.tracker.imm_manoeuvre_sojourn_s},
                  {"turn_rate_deg_per_s", s.tracker.turn_rate_deg_per_s},
                  {"imm_turn_noise_m2_per_s3", s.tracker.imm_turn_noise_m2_per_s3}};
  if (!std::isnan(s.tracker.vertical_motion_noise_m2_per_s3))  // absent: the same as motion_noise_m2_per_s3
    j["tracker"]["vertical_motion_noise_m2_per_s3"] = s.tracker.vertical_motion_noise_m2_per_s3;
  j["planner"] = {{"criterion", s.planner.criterion},
                  {"sphere_directions", s.planner.sphere_directions},
                  {"ring_directions", s.planner.ring_directions},
                  {"refine_max_evaluations", s.planner.refine_max_evaluations},
                  {"information", s.planner.information}};
  j["signal"] = {{"radar", s.signal.radar},
                 {"fov_azimuth_deg", s.signal.fov_azimuth_deg},
                 {"fov_elevation_deg", s.signal.fov_elevation_deg},
                 {"cfar_pfa", s.signal.cfar_pfa},
                 {"max_detections", s.signal.max_detections}};
  return j;
}

}  // namespace drn::sim
