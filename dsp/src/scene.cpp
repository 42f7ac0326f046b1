// Scene JSON reader (format: scenes/README.md) and the rigid translating target.
#include "drn/dsp/scene.hpp"

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <sstream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "drn/data/errors.hpp"

namespace drn {

RigidTarget::RigidTarget(Trajectory trajectory, std::vector<ScattererOffset> scatterers)
    : trajectory_(std::move(trajectory)), scatterers_(std::move(scatterers)) {
  if (scatterers_.empty()) throw InputError("a rigid target needs at least one scatterer");
  for (const auto& s : scatterers_) {
    if (!std::isfinite(s.rcs_m2) || s.rcs_m2 < 0.0) {
      throw InputError("scatterer RCS " + std::to_string(s.rcs_m2) + " m^2 is not a finite value >= 0");
    }
  }
}

void RigidTarget::scatterers_at(double t_s, std::span<ScattererState> out) const {
  const Eigen::Vector3d reference = trajectory_.position_at(t_s);
  for (std::size_t i = 0; i < scatterers_.size(); ++i) {
    out[i].position_m = reference + scatterers_[i].offset_m;
    out[i].rcs_m2 = scatterers_[i].rcs_m2;
    out[i].phase_rad = scatterers_[i].phase_rad;
  }
}

RadarHardware HardwareOverrides::apply(RadarHardware h) const {
  if (tx_power_dbm) h.tx_power_dbm = *tx_power_dbm;
  if (tx_antenna_gain_dbi) h.tx_antenna_gain_dbi = *tx_antenna_gain_dbi;
  if (rx_antenna_gain_dbi) h.rx_antenna_gain_dbi = *rx_antenna_gain_dbi;
  if (noise_figure_db) h.noise_figure_db = *noise_figure_db;
  if (system_loss_db) h.system_loss_db = *system_loss_db;
  if (adc_full_scale_dbm) h.adc_full_scale_dbm = *adc_full_scale_dbm;
  if (phase_noise_dbc_per_hz) h.phase_noise_dbc_per_hz = *phase_noise_dbc_per_hz;
  if (adc_bits) h.adc_bits = *adc_bits;
  return h;
}

namespace {

using nlohmann::json;
constexpr double kDegToRad = std::numbers::pi / 180.0;

/// Reads values out of the scene document; every error names the file, the key path and the value.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const json& value, const std::string& expected) const {
    std::string shown = value.dump();
    if (shown.size() > 80) shown = shown.substr(0, 77) + "...";
    throw InputError(source_ + ": key '" + key + "': value " + shown + " is not valid; expected " + expected);
  }

  /// Rejects keys of `object` not in `allowed` (typos must not be ignored silently).
  void only_keys(const json& object, const std::string& path, std::initializer_list<const char*> allowed) const {
    for (auto it = object.begin(); it != object.end(); ++it) {
      bool known = false;
      for (const char* a : allowed) known = known || it.key() == a;
      if (!known) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        throw InputError(source_ + ": unknown key '" + join(path, it.key()) + "'; expected one of: " + list);
      }
    }
  }

  const json& object(const json& parent, const std::string& path, const char* key) const {
    const json& v = parent.at(key);
    if (!v.is_object()) fail(join(path, key), v, "an object");
    return v;
  }

  double number(const json& v, const std::string& key, const std::string& expected = "a finite number") const {
    if (!v.is_number()) fail(key, v, expected);
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(key, v, expected);
    return d;
  }

  double number_in(const json& v, const std::string& key, double lo, double hi, const std::string& what) const {
    const double d = number(v, key, what);
    if (d < lo || d > hi) fail(key, v, what);
    return d;
  }

  bool boolean(const json& v, const std::string& key) const {
    if (!v.is_boolean()) fail(key, v, "true or false");
    return v.get<bool>();
  }

  std::string string(const json& v, const std::string& key) const {
    if (!v.is_string()) fail(key, v, "a string");
    return v.get<std::string>();
  }

  Eigen::Vector3d vec3(const json& v, const std::string& key) const {
    const char* expected = "an array of 3 finite numbers [h, v, b] (or [x, y, z] in the world frame)";
    if (!v.is_array() || v.size() != 3) fail(key, v, expected);
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) out[i] = number(v[i], key, expected);
    return out;
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

SynthesisOptions read_options(const Reader& r, const json& j) {
  r.only_keys(j, "options", {"noise", "quantization", "phase_noise", "range_migration"});
  SynthesisOptions o;
  if (j.contains("noise")) o.noise = r.boolean(j["noise"], "options.noise");
  if (j.contains("quantization")) o.quantization = r.boolean(j["quantization"], "options.quantization");
  if (j.contains("phase_noise")) o.phase_noise = r.boolean(j["phase_noise"], "options.phase_noise");
  if (j.contains("range_migration")) o.range_migration = r.boolean(j["range_migration"], "options.range_migration");
  return o;
}

HardwareOverrides read_hardware(const Reader& r, const json& j) {
  r.only_keys(j, "hardware", {"tx_power_dbm", "tx_antenna_gain_dbi", "rx_antenna_gain_dbi", "noise_figure_db",
                              "system_loss_db", "adc_full_scale_dbm", "phase_noise_dbc_per_hz", "adc_bits"});
  HardwareOverrides h;
  auto db = [&](const char* key, std::optional<double>& field, double lo, double hi) {
    if (!j.contains(key)) return;
    field = r.number_in(j[key], std::string("hardware.") + key, lo, hi,
                        "a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  };
  db("tx_power_dbm", h.tx_power_dbm, -60.0, 60.0);
  db("tx_antenna_gain_dbi", h.tx_antenna_gain_dbi, -30.0, 60.0);
  db("rx_antenna_gain_dbi", h.rx_antenna_gain_dbi, -30.0, 60.0);
  db("noise_figure_db", h.noise_figure_db, 0.0, 60.0);
  db("system_loss_db", h.system_loss_db, 0.0, 100.0);
  db("adc_full_scale_dbm", h.adc_full_scale_dbm, -100.0, 60.0);
  db("phase_noise_dbc_per_hz", h.phase_noise_dbc_per_hz, -200.0, -20.0);
  if (j.contains("adc_bits")) {
    const json& v = j["adc_bits"];
    if (!v.is_number_integer() || v.get<int>() < 2 || v.get<int>() > 16) {
      r.fail("hardware.adc_bits", v, "an integer in [2, 16] (words are int16)");
    }
    h.adc_bits = v.get<int>();
  }
  return h;
}

RadarPose read_pose(const Reader& r, const json& j) {
  r.only_keys(j, "radar_pose", {"position_m", "velocity_mps", "boresight", "up"});
  RadarPose pose;
  if (j.contains("position_m")) pose.position_m = r.vec3(j["position_m"], "radar_pose.position_m");
  if (j.contains("velocity_mps")) pose.velocity_mps = r.vec3(j["velocity_mps"], "radar_pose.velocity_mps");
  if (!j.contains("boresight")) r.fail("radar_pose.boresight", json(nullptr), "the boresight direction (3 numbers, world ENU)");
  if (!j.contains("up")) r.fail("radar_pose.up", json(nullptr), "the array's up direction (3 numbers, world ENU)");
  const Eigen::Vector3d b_raw = r.vec3(j["boresight"], "radar_pose.boresight");
  const Eigen::Vector3d up_raw = r.vec3(j["up"], "radar_pose.up");
  if (b_raw.norm() < 1e-9) r.fail("radar_pose.boresight", j["boresight"], "a non-zero direction");
  const Eigen::Vector3d b = b_raw.normalized();
  // v is the part of `up` orthogonal to the boresight; h completes the right-handed (h, v, b).
  const Eigen::Vector3d v_raw = up_raw - up_raw.dot(b) * b;
  if (v_raw.norm() < 1e-6 * std::max(1.0, up_raw.norm())) {
    r.fail("radar_pose.up", j["up"], "a direction not parallel to the boresight");
  }
  const Eigen::Vector3d v = v_raw.normalized();
  const Eigen::Vector3d h = v.cross(b);
  pose.world_from_array.col(0) = h;
  pose.world_from_array.col(1) = v;
  pose.world_from_array.col(2) = b;
  return pose;
}

Target read_target(const Reader& r, const json& j, std::size_t index, const std::optional<RadarPose>& pose) {
  const std::string path = "targets[" + std::to_string(index) + "]";
  if (!j.is_object()) r.fail(path, j, "an object describing a target");
  r.only_keys(j, path, {"name", "position_m", "range_m", "azimuth_deg", "elevation_deg", "velocity_mps",
                        "radial_velocity_mps", "acceleration_mps2", "rcs_m2", "scatterers", "swerling"});
  auto key = [&](const char* k) { return path + "." + k; };
  Target t;
  t.name = j.contains("name") ? r.string(j["name"], key("name")) : "target" + std::to_string(index);

  // Position: Cartesian in the scene frame, or polar relative to the radar at t = 0.
  const bool cartesian = j.contains("position_m");
  const bool polar = j.contains("range_m");
  if (cartesian == polar) {
    r.fail(path, j, "exactly one of 'position_m' (scene frame) or 'range_m' (+ 'azimuth_deg', 'elevation_deg')");
  }
  if (cartesian && (j.contains("azimuth_deg") || j.contains("elevation_deg"))) {
    r.fail(key("position_m"), j["position_m"], "no 'azimuth_deg'/'elevation_deg' beside 'position_m'");
  }
  Trajectory traj;
  Eigen::Vector3d u_array(0, 0, 1);  // direction of the polar form, array frame
  if (cartesian) {
    traj.position_m = r.vec3(j["position_m"], key("position_m"));
    const Eigen::Vector3d relative = pose ? pose->to_array(traj.position_m, 0.0) : traj.position_m;
    if (relative.norm() < 1e-3) {
      r.fail(key("position_m"), j["position_m"], "a position at least 1 mm away from the radar");
    }
  } else {
    const double range = r.number_in(j["range_m"], key("range_m"), 1e-3, 1e6, "a range in [0.001, 1e6] m");
    const double az = j.contains("azimuth_deg")
        ? r.number_in(j["azimuth_deg"], key("azimuth_deg"), -180.0, 180.0, "an azimuth in [-180, 180] degrees") : 0.0;
    const double el = j.contains("elevation_deg")
        ? r.number_in(j["elevation_deg"], key("elevation_deg"), -90.0, 90.0, "an elevation in [-90, 90] degrees") : 0.0;
    u_array = Eigen::Vector3d(std::sin(az * kDegToRad) * std::cos(el * kDegToRad), std::sin(el * kDegToRad),
                              std::cos(az * kDegToRad) * std::cos(el * kDegToRad));
    const Eigen::Vector3d p_array = range * u_array;
    traj.position_m = pose ? Eigen::Vector3d(pose->position_m + pose->world_from_array * p_array) : p_array;
  }

  // Velocity: a vector in the scene frame, or radial (along the line of sight, relative to the radar).
  if (j.contains("velocity_mps") && j.contains("radial_velocity_mps")) {
    r.fail(key("radial_velocity_mps"), j["radial_velocity_mps"], "either 'velocity_mps' or 'radial_velocity_mps', not both");
  }
  if (j.contains("velocity_mps")) traj.velocity_mps = r.vec3(j["velocity_mps"], key("velocity_mps"));
  if (j.contains("radial_velocity_mps")) {
    const double vr = r.number(j["radial_velocity_mps"], key("radial_velocity_mps"));
    Eigen::Vector3d u = u_array;
    if (cartesian) {
      const Eigen::Vector3d relative = pose ? pose->to_array(traj.position_m, 0.0) : traj.position_m;
      u = relative.normalized();
    }
    traj.velocity_mps = pose ? Eigen::Vector3d(pose->world_from_array * (vr * u) + pose->velocity_mps)
                             : Eigen::Vector3d(vr * u);
  }
  if (j.contains("acceleration_mps2")) traj.acceleration_mps2 = r.vec3(j["acceleration_mps2"], key("acceleration_mps2"));

  // Scatterers: one at the reference point with the target's RCS, or an explicit list.
  std::vector<ScattererOffset> scatterers;
  if (j.contains("rcs_m2") == j.contains("scatterers")) {
    r.fail(path, j, "exactly one of 'rcs_m2' (a point target) or 'scatterers' (an extended target)");
  }
  const char* rcs_expected = "an RCS in [0, 1e6] m^2";
  if (j.contains("rcs_m2")) {
    scatterers.push_back({Eigen::Vector3d::Zero(), r.number_in(j["rcs_m2"], key("rcs_m2"), 0.0, 1e6, rcs_expected), 0.0});
  } else {
    const json& list = j["scatterers"];
    if (!list.is_array() || list.empty()) r.fail(key("scatterers"), list, "a non-empty array of scatterers");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string sp = path + ".scatterers[" + std::to_string(i) + "]";
      const json& s = list[i];
      if (!s.is_object()) r.fail(sp, s, "an object {\"offset_m\": [...], \"rcs_m2\": x, \"phase_deg\": x}");
      r.only_keys(s, sp, {"offset_m", "rcs_m2", "phase_deg"});
      ScattererOffset so;
      if (s.contains("offset_m")) so.offset_m = r.vec3(s["offset_m"], sp + ".offset_m");
      if (!s.contains("rcs_m2")) r.fail(sp + ".rcs_m2", json(nullptr), rcs_expected);
      so.rcs_m2 = r.number_in(s["rcs_m2"], sp + ".rcs_m2", 0.0, 1e6, rcs_expected);
      if (s.contains("phase_deg")) so.phase_rad = r.number(s["phase_deg"], sp + ".phase_deg") * kDegToRad;
      scatterers.push_back(so);
    }
  }
  if (j.contains("swerling")) {
    const json& v = j["swerling"];
    if (!v.is_number_integer() || (v.get<int>() != 0 && v.get<int>() != 1)) r.fail(key("swerling"), v, "0 or 1");
    t.swerling = v.get<int>() == 1 ? SwerlingCase::k1 : SwerlingCase::k0;
  }
  t.source = std::make_shared<RigidTarget>(traj, std::move(scatterers));
  return t;
}

}  // namespace

Scene parse_scene(const std::string& json_text, const std::string& source_name) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    throw InputError(source_name + ": not valid JSON (byte " + std::to_string(e.byte) + "): " + e.what());
  }
  const Reader r(source_name);
  if (!doc.is_object()) r.fail("(document)", doc, "a JSON object with a 'targets' array");
  r.only_keys(doc, "", {"description", "options", "hardware", "radar_pose", "targets"});
  Scene scene;
  scene.source = source_name;
  if (doc.contains("description")) scene.description = r.string(doc["description"], "description");
  if (doc.contains("options")) scene.options = read_options(r, r.object(doc, "", "options"));
  if (doc.contains("hardware")) scene.hardware = read_hardware(r, r.object(doc, "", "hardware"));
  if (doc.contains("radar_pose")) scene.radar_pose = read_pose(r, r.object(doc, "", "radar_pose"));
  if (!doc.contains("targets")) r.fail("targets", json(nullptr), "an array of targets (may be empty)");
  const json& targets = doc["targets"];
  if (!targets.is_array()) r.fail("targets", targets, "an array of targets (may be empty)");
  for (std::size_t i = 0; i < targets.size(); ++i) {
    scene.targets.push_back(read_target(r, targets[i], i, scene.radar_pose));
  }
  return scene;
}

Scene load_scene(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("scene file '" + path.string() + "' cannot be opened");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scene(text.str(), path.string());
}

}  // namespace drn
