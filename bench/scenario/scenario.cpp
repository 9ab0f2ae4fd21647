#include "bench/scenario/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <system_error>

#include "bench/scenario/yaml_strict.hpp"

namespace otsimu::bench {
namespace {

// What a run can do (README, "Limits and guarantees"): every time of the timeline within
// kMaxRunS, at most kMaxImuSamples per IMU over the whole run, an IMU rate the simulator can
// sample. A scenario beyond them is refused at load, before any physics runs.
constexpr double kMaxRunS = 1000.0;
constexpr double kMaxImuRateHz = 10000.0;
constexpr double kMaxImuSamples = 2e6;

Range run_time(double lo = 0.0, bool lo_exclusive = false) {
  Range r = Range::between(lo, kMaxRunS);
  r.min_exclusive = lo_exclusive;
  return r;
}

// A scenario name becomes file names (plots/figure4_<name>.png) and JSON strings: letters,
// digits, '_', '-', '.' and '+', not starting with '.', at most 64 bytes.
bool valid_name(const std::string& n) {
  if (n.empty() || n.size() > 64 || n.front() == '.' || n.front() == '-') return false;
  for (const char c : n) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '.' || c == '+';
    if (!ok) return false;
  }
  return true;
}

// A YamlReader that also writes every value it hands out (given or defaulted) into the
// scenario's `effective` JSON, so the report echoes exactly what ran.
class Rec {
 public:
  Rec(YamlReader r, Json* out) : r_(std::move(r)), out_(out) {}

  template <YamlValue T>
  T get(std::string_view key, const T& fallback, const Range& range = {}) const {
    T v = r_.get<T>(key, fallback, range);
    put(key, v);
    return v;
  }
  template <YamlValue T>
  T require(std::string_view key, const Range& range = {}) const {
    T v = r_.require<T>(key, range);
    put(key, v);
    return v;
  }
  // A Vec3 that may also be written as one number meaning all three axes.
  Vec3 vec3(std::string_view key, const Vec3& fallback, const Range& range = {}) const {
    Vec3 v = fallback;
    const ConfigNode* n = r_.raw(key);
    if (n && n->is_scalar()) {
      v = Vec3::Constant(number(key, *n, range));
    } else if (n && n->is_sequence() && n->items().size() == 3) {
      for (int i = 0; i < 3; ++i) v[i] = number(key, n->items()[static_cast<std::size_t>(i)], range);
    } else if (n && !n->is_null()) {
      r_.fail_at(key, "expected a number or a sequence of 3 numbers, got " + n->describe());
    }
    put(key, v);
    return v;
  }
  template <class E>
  E get_enum(std::string_view key, E fallback, EnumNames<E> names) const {
    const E v = r_.get_enum(key, fallback, names);
    for (const auto& [name, value] : names)
      if (value == v) (*out_)[key] = std::string(name);
    return v;
  }
  Rec child(std::string_view key) const {
    auto c = r_.maybe_child(key);
    Json& slot = (*out_)[key];
    if (!slot.is_object()) slot = Json::object();
    return Rec(c ? *c : YamlReader(ConfigNode(), r_.path_of(key)), &slot);
  }
  bool has(std::string_view key) const { return r_.has(key); }
  const YamlReader& reader() const { return r_; }
  Json& out() const { return *out_; }
  [[noreturn]] void fail_at(std::string_view key, const std::string& msg) const { r_.fail_at(key, msg); }

 private:
  double number(std::string_view key, const ConfigNode& n, const Range& range) const {
    const std::string& s = n.scalar();
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (!n.is_scalar() || n.quoted() || s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
      r_.fail_at(key, "expected a number, got " + n.describe());
    if (!range.contains(v)) r_.fail_at(key, "expected numbers " + range.describe() + ", got " + s);
    return v;
  }
  template <class T>
  void put(std::string_view key, const T& v) const {
    if constexpr (std::is_same_v<T, Vec3>) {
      (*out_)[key] = Json(std::vector<double>{v[0], v[1], v[2]});
    } else if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<int>>) {
      (*out_)[key] = Json(v);
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      Json a = Json::array();
      for (const auto& s : v) a.push_back(s);
      (*out_)[key] = a;
    } else if constexpr (std::is_same_v<T, std::vector<Vec3>>) {
      Json a = Json::array();
      for (const auto& x : v) a.push_back(Json(std::vector<double>{x[0], x[1], x[2]}));
      (*out_)[key] = a;
    } else {
      (*out_)[key] = v;
    }
  }

  YamlReader r_;
  Json* out_;
};

constexpr double kDegS = kRadPerDeg;  // deg/s -> rad/s

void read_triad(const Rec& r, sensors::TriadErrors& e, bool gyro) {
  // Edge units: the gyro in deg/s (as the paper and datasheets state it), the accelerometer in
  // m/s^2. Stored in SI.
  const double u = gyro ? kDegS : 1.0;
  const char* bias = gyro ? "turn_on_bias_deg_s" : "turn_on_bias_m_s2";
  const char* bias_sigma = gyro ? "turn_on_bias_sigma_deg_s" : "turn_on_bias_sigma_m_s2";
  const char* instab = gyro ? "bias_instability_deg_s" : "bias_instability_m_s2";
  const char* quant = gyro ? "quantisation_deg_s" : "quantisation_m_s2";
  const char* range = gyro ? "range_deg_s" : "range_m_s2";
  const char* step = gyro ? "bias_step_deg_s" : "bias_step_m_s2";
  const char* ramp = gyro ? "bias_ramp_deg_s2" : "bias_ramp_m_s3";
  e.turn_on_bias = r.vec3(bias, e.turn_on_bias / u) * u;
  e.turn_on_bias_sigma = r.vec3(bias_sigma, e.turn_on_bias_sigma / u, Range::at_least(0)) * u;
  e.bias_instability_sigma = r.vec3(instab, e.bias_instability_sigma / u, Range::at_least(0)) * u;
  e.bias_instability_tau_s = r.vec3("bias_instability_tau_s", e.bias_instability_tau_s, Range::positive());
  e.scale_factor = r.vec3("scale_factor", e.scale_factor, Range::between(-0.5, 0.5));
  e.scale_factor_sigma = r.vec3("scale_factor_sigma", e.scale_factor_sigma, Range::at_least(0));
  e.misalignment_sigma_rad =
      r.get<double>("misalignment_sigma_deg", e.misalignment_sigma_rad * kDegPerRad, Range::at_least(0)) *
      kRadPerDeg;
  e.quantisation = r.get<double>(quant, e.quantisation / u, Range::at_least(0)) * u;
  const double range_default = std::isfinite(e.range) ? e.range / u : 0.0;
  const double rng = r.get<double>(range, range_default, Range::at_least(0));
  e.range = rng > 0 ? rng * u : sensors::kNoLimit;
  e.bias_change.step = r.vec3(step, e.bias_change.step / u) * u;
  const double step_t = r.get<double>("bias_step_time_s", std::isfinite(e.bias_change.step_time_s)
                                                              ? e.bias_change.step_time_s : -1.0);
  e.bias_change.step_time_s = step_t >= 0 ? step_t : sensors::kNoLimit;
  e.bias_change.ramp_rate = r.vec3(ramp, e.bias_change.ramp_rate / u) * u;
  e.bias_change.ramp_start_s = r.get<double>("bias_ramp_start_s", e.bias_change.ramp_start_s, Range::at_least(0));
  const double ramp_end = r.get<double>("bias_ramp_end_s", std::isfinite(e.bias_change.ramp_end_s)
                                                              ? e.bias_change.ramp_end_s : -1.0);
  e.bias_change.ramp_end_s = ramp_end >= 0 ? ramp_end : sensors::kNoLimit;
}

void read_imu(const Rec& r, sensors::ImuParams& p) {
  // `kalibr: imu.yaml` (relative to the file that says it): the noise densities and rate of a
  // Kalibr IMU file become the defaults of the keys below, so explicit keys beside it win.
  if (r.has("kalibr")) {
    const std::string name = r.get<std::string>("kalibr", "");
    std::filesystem::path path(name);
    if (path.is_relative()) path = std::filesystem::path(r.reader().location_of("kalibr").file).parent_path() / path;
    // Without throwing: a name the file system refuses (too long, a loop) is this key's error.
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(path, ec);
    if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
      r.fail_at("kalibr", "cannot read " + path.string() + ": " + ec.message());
    if (!std::filesystem::is_regular_file(st)) r.fail_at("kalibr", "no such file: " + path.string());
    apply_kalibr_imu(load_kalibr_imu(path), p);
  }
  Range rate = Range::between(0, kMaxImuRateHz);
  rate.min_exclusive = true;
  p.rate_hz = r.get<double>("rate_hz", p.rate_hz, rate);
  p.gyroscope_noise_density = r.get<double>("gyroscope_noise_density", p.gyroscope_noise_density, Range::at_least(0));
  p.gyroscope_random_walk = r.get<double>("gyroscope_random_walk", p.gyroscope_random_walk, Range::at_least(0));
  p.accelerometer_noise_density =
      r.get<double>("accelerometer_noise_density", p.accelerometer_noise_density, Range::at_least(0));
  p.accelerometer_random_walk =
      r.get<double>("accelerometer_random_walk", p.accelerometer_random_walk, Range::at_least(0));
  p.average_over_interval = r.get<bool>("average_over_interval", p.average_over_interval);
  p.clock_offset_s = r.get<double>("clock_offset_ms", p.clock_offset_s * 1e3, Range::between(-1000, 1000)) * 1e-3;
  p.timestamp_jitter_s =
      r.get<double>("timestamp_jitter_ms", p.timestamp_jitter_s * 1e3, Range::between(0, 100)) * 1e-3;
  read_triad(r.child("gyro"), p.gyro, true);
  read_triad(r.child("accel"), p.accel, false);
}

OtsPlacement read_placement(const Rec& r, const OtsPlacement& fallback) {
  OtsPlacement p;
  p.position_m = r.get<Vec3>("position_m", fallback.position_m);
  p.look_at_m = r.get<Vec3>("look_at_m", fallback.look_at_m);
  if ((p.look_at_m - p.position_m).norm() < 0.05)
    r.fail_at("look_at_m", "must be at least 5 cm from position_m");
  return p;
}

// Windows of [start_s, end_s] within the run's [0, run_end_s]: one past the end hides nothing
// the metrics see.
std::vector<std::pair<double, double>> read_windows(const Rec& r, std::string_view key, double run_end_s) {
  std::vector<std::pair<double, double>> out;
  Json arr = Json::array();
  for (const YamlReader& w : r.reader().get_maps(key)) {
    const double a = w.require<double>("start_s", Range::at_least(0));
    const double b = w.require<double>("end_s", Range::at_least(0));
    if (b <= a) w.fail_at("end_s", "must be greater than start_s = " + std::to_string(a));
    if (b > run_end_s)
      w.fail_at("end_s", "is beyond the run's end at " + std::to_string(run_end_s) +
                             " s (motion.rest_s + occlusion.accumulate_s + occlusion.window_s)");
    out.emplace_back(a, b);
    Json o = Json::object();
    o["start_s"] = a;
    o["end_s"] = b;
    arr.push_back(o);
  }
  r.out()[key] = arr;
  return out;
}

void read_filters(const Rec& root, Scenario& s) {
  Json arr = Json::array();
  static const EnumNames<std::string_view> kNames = {};
  const auto* node = root.reader().raw("filters");
  if (!node || node->is_null()) {
    for (const char* n : {"paper", "eskf", "gyro"}) {
      FilterSpec f;
      f.name = n;
      s.filters.push_back(f);
    }
  } else if (!node->is_sequence()) {
    root.fail_at("filters", "expected a sequence of filter names or mappings, got " + node->describe());
  } else if (node->items().empty()) {
    // No filter: no figure at all (an empty runs.csv).
    root.fail_at("filters", "is empty: name at least one filter (paper, eskf, gyro), or leave the key out for all three");
  } else {
    for (std::size_t i = 0; i < node->items().size(); ++i) {
      const ConfigNode& item = node->items()[i];
      const std::string path = root.reader().path_of("filters") + "[" + std::to_string(i) + "]";
      FilterSpec f;
      arr.push_back(Json::object());
      Json* slot = &arr.back();
      if (item.is_scalar()) {
        f.name = item.scalar();
        (*slot)["name"] = f.name;
      } else if (item.is_map()) {
        YamlReader fr(item, path);
        Rec r(fr, slot);
        f.name = r.require<std::string>("name");
        f.gate_probability = r.get<double>("gate_probability", f.gate_probability, Range::between(0.5, 1.0 - 1e-12));
        if (fr.has("robust_probability"))
          f.robust_probability = r.get<double>("robust_probability", 0.0, Range::between(0.0, 1.0 - 1e-12));
        f.adaptive_ots_noise = r.get<bool>("adaptive_ots_noise", f.adaptive_ots_noise);
        f.tilt_correction = r.get<bool>("tilt_correction", f.tilt_correction);
        if (fr.has("estimate_gyro_scale")) f.estimate_gyro_scale = r.get<bool>("estimate_gyro_scale", true);
        f.estimate_gyro_misalignment = r.get<bool>("estimate_gyro_misalignment", f.estimate_gyro_misalignment);
        f.initial_gyro_misalignment_sigma_deg = r.get<double>(
            "initial_gyro_misalignment_sigma_deg", f.initial_gyro_misalignment_sigma_deg, Range::between(1e-6, 10.0));
        f.initial_gyro_bias_sigma_deg_s =
            r.get<double>("initial_gyro_bias_sigma_deg_s", f.initial_gyro_bias_sigma_deg_s, Range::positive());
        const Rec t = r.child("tuning");
        for (const NoiseTuningKey& k : noise_tuning_keys())
          f.tuning.*k.field = t.get<double>(k.name, f.tuning.*k.field, Range::positive());
        fr.finish();
      } else {
        throw ConfigError(item.location().file, item.location().line, item.location().column, path,
                          "expected a filter name or a mapping, got " + item.describe());
      }
      if (f.name != "paper" && f.name != "eskf" && f.name != "gyro")
        throw ConfigError(item.location().file, item.location().line, item.location().column, path,
                          "unknown filter '" + f.name + "'; known: paper, eskf, gyro");
      for (const auto& g : s.filters)
        if (g.name == f.name)
          throw ConfigError(item.location().file, item.location().line, item.location().column, path,
                            "filter '" + f.name + "' is listed twice");
      s.filters.push_back(f);
    }
  }
  (void)kNames;
  root.out()["filters"] = arr.size() ? arr : Json(std::vector<double>{});
  if (!arr.size()) {
    Json names = Json::array();
    for (const auto& f : s.filters) names.push_back(f.name);
    root.out()["filters"] = names;
  }
}

// `tuning: {<filter name>: {<NoiseTuning key>: value}}` at the top level (the fragment `otsimu
// tune` writes): the keys given replace the same keys of every listed filter of that name, so an
// `include: tuned.yaml` works whatever the file's `filters:` list is. A filter name that is valid
// but not listed is checked and then has nothing to apply to.
void read_top_level_tuning(const Rec& root, Scenario& s) {
  if (!root.has("tuning")) return;
  const Rec t = root.child("tuning");
  for (const std::string& name : t.reader().keys()) {
    if (name != "paper" && name != "eskf" && name != "gyro")
      t.fail_at(name, "unknown filter '" + name + "'; known: paper, eskf, gyro");
    const Rec f = t.child(name);
    for (const NoiseTuningKey& k : noise_tuning_keys()) {
      if (!f.has(k.name)) continue;
      const double v = f.require<double>(k.name, Range::positive());
      for (FilterSpec& spec : s.filters)
        if (spec.name == name) spec.tuning.*k.field = v;
    }
  }
}

// Reads one variant's fully merged tree into a Scenario.
Scenario read_scenario(const ConfigNode& tree, const std::filesystem::path& file) {
  Scenario s;
  s.file = file;
  YamlReader top(tree);
  Rec r(top, &s.effective);
  s.name = r.require<std::string>("name");
  if (!valid_name(s.name))
    top.fail_at("name", "must be 1 to 64 letters, digits, '_', '-', '.' or '+', not starting with '.' or '-' "
                        "(it names output files)");
  s.description = r.get<std::string>("description", "");
  s.experiment = r.get_enum<Experiment>("experiment", Experiment::kTracking,
                                        {{"tracking", Experiment::kTracking}, {"calibration", Experiment::kCalibration}});
  s.seed = r.get<std::uint64_t>("seed", 1);
  s.runs = r.get<int>("runs", 100, Range::between(1, 1e7));

  {
    const Rec p = r.child("physics");
    s.settle_s = p.get<double>("settle_s", 1.0, run_time());
  }
  {
    const Rec m = r.child("motion");
    s.rest_s = m.get<double>("rest_s", 5.0, run_time());
    s.motion.type = m.get_enum<MotionSpec::Type>("type", MotionSpec::Type::kSine,
                                                 {{"static", MotionSpec::Type::kStatic},
                                                  {"sine", MotionSpec::Type::kSine},
                                                  {"ramp", MotionSpec::Type::kRamp},
                                                  {"steps", MotionSpec::Type::kSteps}});
    using T = MotionSpec::Type;
    s.motion.moving_during_occlusion = m.get<bool>("moving_during_occlusion", true);
    if (s.motion.type == T::kSine) {
      s.motion.amplitude_deg = m.get<double>("amplitude_deg", 10.0, Range::between(0, 90));
      s.motion.period_s = m.get<double>("period_s", 5.0, Range::between(0.2, 1e4));
      s.motion.phase_deg = m.get<double>("phase_deg", 0.0);
    } else if (s.motion.type == T::kRamp) {
      s.motion.rate_deg_s = m.require<double>("rate_deg_s", Range::between(-90, 90));
    } else if (s.motion.type == T::kSteps) {
      Json arr = Json::array();
      for (const YamlReader& st : m.reader().require_maps("steps")) {
        const double t = st.require<double>("t_s", Range::at_least(0));
        const double a = st.require<double>("angle_deg", Range::between(-180, 180));
        if (!s.motion.steps.empty() && t <= s.motion.steps.back().first)
          st.fail_at("t_s", "step times must increase");
        s.motion.steps.emplace_back(t, a);
        Json o = Json::object();
        o["t_s"] = t;
        o["angle_deg"] = a;
        arr.push_back(o);
      }
      m.out()["steps"] = arr;
    }
  }
  {
    const Rec o = r.child("ots");
    auto& ots = s.ots;
    ots.model = o.get_enum<OtsSpec::Model>("model", OtsSpec::Model::kFiducial,
                                           {{"fiducial", OtsSpec::Model::kFiducial}, {"pose", OtsSpec::Model::kPose}});
    ots.rate_hz = o.get<double>("rate_hz", 20.0, Range::between(1, 1000));
    if (ots.model == OtsSpec::Model::kFiducial) {
      ots.fle_lateral_mm = o.get<double>("fle_lateral_mm", ots.fle_lateral_mm, Range::at_least(-1));
      ots.fle_axial_mm = o.get<double>("fle_axial_mm", ots.fle_axial_mm, Range::at_least(-1));
    } else {
      ots.orientation_noise_deg = o.get<double>("orientation_noise_deg", 0.12, Range::at_least(0));
      ots.position_noise_mm = o.get<double>("position_noise_mm", 0.25, Range::at_least(0));
    }
    ots.latency_ms = o.get<double>("latency_ms", 0.0, Range::between(0, 1000));
    ots.jitter_ms = o.get<double>("jitter_ms", 0.0, Range::between(0, 100));
    ots.motion_noise_per_deg_s =
        o.get<double>("motion_noise_per_deg_s", ots.motion_noise_per_deg_s, Range::between(0, 10));
    ots.outlier_probability = o.get<double>("outlier_probability", ots.outlier_probability, Range::between(0, 1));
    ots.three_sphere_probability =
        o.get<double>("three_sphere_probability", ots.three_sphere_probability, Range::between(0, 1));
    ots.enforce_volume = o.get<bool>("enforce_volume", true);
    ots.placement = read_placement(o.child("placement"), OtsPlacement{});
    if (o.has("calibration_placement"))
      ots.calibration_placement = read_placement(o.child("calibration_placement"), ots.placement);
  }
  {
    const Rec imu = r.child("imu");
    sensors::ImuParams base;
    read_imu(imu, base);
    s.imu1 = base;
    s.imu2 = base;
    // Per-IMU keys override the shared ones; re-reading the shared mapping is not needed because
    // read_imu starts from the values already in s.imu1 / s.imu2.
    if (r.has("imu1")) read_imu(r.child("imu1"), s.imu1);
    if (r.has("imu2")) read_imu(r.child("imu2"), s.imu2);
    try {
      s.imu1.validate();
      s.imu2.validate();
    } catch (const std::invalid_argument& e) {
      r.fail_at("imu", e.what());
    }
    for (const auto* p : {&s.imu1, &s.imu2}) {
      if (p->rate_hz > kMaxImuRateHz)
        r.fail_at(p == &s.imu1 && r.has("imu1") ? "imu1" : p == &s.imu2 && r.has("imu2") ? "imu2" : "imu",
                  "rate_hz = " + std::to_string(p->rate_hz) + " is above the simulator's " +
                      std::to_string(static_cast<int>(kMaxImuRateHz)) + " Hz");
    }
  }
  if (s.experiment == Experiment::kTracking) {
    const Rec o = r.child("occlusion");
    // No visible motion before the window leaves the filters nothing to accumulate: NaN figures.
    s.occlusion.accumulate_s = o.get<double>("accumulate_s", 10.0, run_time(0.0, true));
    s.occlusion.window_s = o.get<double>("window_s", 10.0, run_time(0.1, true));
    if (s.duration_s() > kMaxRunS)
      o.fail_at("window_s", "the run (rest_s + accumulate_s + window_s = " + std::to_string(s.duration_s()) +
                                " s) is longer than the " + std::to_string(static_cast<int>(kMaxRunS)) + " s limit");
    s.occlusion.extra_windows_s = read_windows(o, "windows", s.duration_s());
    const double samples = (s.settle_s + s.duration_s()) * std::max(s.imu1.rate_hz, s.imu2.rate_hz);
    if (samples > kMaxImuSamples)
      o.fail_at("window_s", "the run of " + std::to_string(s.settle_s + s.duration_s()) + " s at the IMU rate gives " +
                                std::to_string(static_cast<long long>(samples)) + " samples per IMU, above the limit of " +
                                std::to_string(static_cast<long long>(kMaxImuSamples)));
    s.occlusion.dropout_probability = o.get<double>("dropout_probability", 0.0, Range::between(0, 1));
    s.occlusion.line_of_sight = o.get<bool>("line_of_sight", false);
    s.occlusion.schedule_window = o.get<bool>("schedule_window", true);
  }
  if (r.has("hand")) {
    const Rec h = r.child("hand");
    Json arr = Json::array();
    for (const YamlReader& p : h.reader().require_maps("path")) {
      const double t = p.require<double>("t_s", Range::at_least(0));
      const Vec3 x = p.require<Vec3>("position_m");
      if (!s.hand.path.empty() && t <= s.hand.path.back().first)
        p.fail_at("t_s", "times must increase along the path");
      s.hand.path.emplace_back(t, x);
      Json o = Json::object();
      o["t_s"] = t;
      o["position_m"] = Json(std::vector<double>{x[0], x[1], x[2]});
      arr.push_back(o);
    }
    h.out()["path"] = arr;
  }
  {
    const Rec c = r.child("calibration");
    auto& cal = s.calibration;
    cal.source = c.get_enum<CalibrationSpec::Source>("source", CalibrationSpec::Source::kEstimated,
                                                     {{"estimated", CalibrationSpec::Source::kEstimated},
                                                      {"truth", CalibrationSpec::Source::kTruth}});
    cal.model = c.get_enum<CalibrationSpec::AccelModel>("model", CalibrationSpec::AccelModel::kSphere,
                                                        {{"sphere", CalibrationSpec::AccelModel::kSphere},
                                                         {"ellipsoid", CalibrationSpec::AccelModel::kEllipsoid}});
    cal.poses = c.get<int>("poses", 60, Range::between(1, 10000));
    cal.settle_s = c.get<double>("settle_s", 1.0, Range::between(0.1, 60));
    cal.record_s = c.get<double>("record_s", 2.0, Range::between(0.1, 60));
    cal.mounting_error_deg = c.get<Vec3>("mounting_error_deg", Vec3::Zero());
    if (!(cal.mounting_error_deg.norm() <= 45.0)) c.fail_at("mounting_error_deg", "must be a rotation of at most 45 deg");
    // The static pose sequence is simulated at the IMU rate like the tracking run: the same limit.
    const double sequence_s = cal.poses * (cal.settle_s + cal.record_s);
    const bool simulated = s.experiment == Experiment::kCalibration || cal.source == CalibrationSpec::Source::kEstimated;
    if (simulated && sequence_s > kMaxRunS)
      c.fail_at("poses", "the pose sequence (poses x (settle_s + record_s) = " + std::to_string(sequence_s) +
                             " s) is longer than the " + std::to_string(static_cast<int>(kMaxRunS)) + " s limit");
  }
  if (s.experiment == Experiment::kTracking) read_filters(r, s);
  read_top_level_tuning(r, s);
  {
    const Rec m = r.child("metrics");
    s.instrument_length_mm = m.get<double>("instrument_length_mm", 300.0, Range::positive());
  }
  if (r.has("paper")) {
    const Rec p = r.child("paper");
    PaperFigure f;
    f.table = p.require<std::string>("table");
    f.what = p.get<std::string>("what", "");
    f.values = p.require<std::vector<double>>("values");
    s.paper = f;
  }
  top.finish();
  return s;
}

// The swept values of a variant: every leaf of its overlay as "dotted.path": value.
void collect_leaves(const ConfigNode& n, const std::string& prefix, Json& out) {
  if (n.is_map()) {
    for (const auto& m : n.members()) collect_leaves(m.value, prefix.empty() ? m.key : prefix + "." + m.key, out);
    return;
  }
  if (n.is_scalar()) {
    char* end = nullptr;
    const double v = std::strtod(n.scalar().c_str(), &end);
    if (!n.quoted() && !n.scalar().empty() && end == n.scalar().c_str() + n.scalar().size() && std::isfinite(v))
      out[prefix] = v;
    else
      out[prefix] = n.scalar();
    return;
  }
  out[prefix] = n.describe();
}

Json leaf_values(const ConfigNode& overlay) {
  Json j = Json::object();
  collect_leaves(overlay, "", j);
  return j;
}

}  // namespace

std::span<const NoiseTuningKey> noise_tuning_keys() {
  static constexpr NoiseTuningKey kKeys[] = {
      {"gyro_noise_scale", &NoiseTuning::gyro_noise_scale},
      {"gyro_bias_rw_scale", &NoiseTuning::gyro_bias_rw_scale},
      {"gyro_scale_rw_scale", &NoiseTuning::gyro_scale_rw_scale},
      {"accel_noise_scale", &NoiseTuning::accel_noise_scale},
      {"accel_bias_rw_scale", &NoiseTuning::accel_bias_rw_scale},
      {"ots_orientation_scale", &NoiseTuning::ots_orientation_scale},
      {"ots_position_scale", &NoiseTuning::ots_position_scale},
  };
  return kKeys;
}

KalibrImu load_kalibr_imu(const std::filesystem::path& file) {
  const YamlReader r = YamlReader::from_file(file);
  KalibrImu k;
  // A pair is whole or absent: the key that is there makes the other one required.
  auto pair = [&](const char* density, const char* walk, std::optional<double>& d, std::optional<double>& w) {
    d = r.maybe<double>(density, Range::at_least(0));
    w = r.maybe<double>(walk, Range::at_least(0));
    if (d && !w) w = r.require<double>(walk, Range::at_least(0));
    if (w && !d) d = r.require<double>(density, Range::at_least(0));
  };
  pair("accelerometer_noise_density", "accelerometer_random_walk", k.accelerometer_noise_density,
       k.accelerometer_random_walk);
  pair("gyroscope_noise_density", "gyroscope_random_walk", k.gyroscope_noise_density, k.gyroscope_random_walk);
  if (!k.accelerometer_noise_density && !k.gyroscope_noise_density)
    (void)r.require<double>("gyroscope_noise_density", Range::at_least(0));  // names the file and the key
  k.update_rate = r.maybe<double>("update_rate", Range::positive());
  k.rostopic = r.get<std::string>("rostopic", "");
  r.finish();
  return k;
}

void apply_kalibr_imu(const KalibrImu& k, sensors::ImuParams& p) {
  if (k.accelerometer_noise_density) p.accelerometer_noise_density = *k.accelerometer_noise_density;
  if (k.accelerometer_random_walk) p.accelerometer_random_walk = *k.accelerometer_random_walk;
  if (k.gyroscope_noise_density) p.gyroscope_noise_density = *k.gyroscope_noise_density;
  if (k.gyroscope_random_walk) p.gyroscope_random_walk = *k.gyroscope_random_walk;
  if (k.update_rate) p.rate_hz = *k.update_rate;
}

std::optional<double> Scenario::paper_value() const {
  if (!paper || variant_index >= paper->values.size()) return std::nullopt;
  return paper->values[variant_index];
}

GridArg parse_grid_arg(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 >= text.size())
    throw std::invalid_argument("--grid expects KEY=V1,V2,... (e.g. occlusion.accumulate_s=5,10,20), got '" + text + "'");
  GridArg g;
  g.key = text.substr(0, eq);
  std::size_t start = eq + 1;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string v = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (v.empty()) throw std::invalid_argument("--grid " + g.key + ": empty value in '" + text + "'");
    g.values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return g;
}

namespace {

struct GridAxis {
  std::string key;
  SourceLocation key_location;
  std::vector<ConfigNode> values;
};

// The file's `grid:` axes, then the command line's (replacing a file axis of the same key).
std::vector<GridAxis> grid_axes(const ConfigNode* grid_node, const std::vector<GridArg>& args) {
  std::vector<GridAxis> axes;
  if (grid_node) {
    if (!grid_node->is_map() || grid_node->members().empty())
      throw ConfigError(grid_node->location().file, grid_node->location().line, grid_node->location().column, "grid",
                        "expected a mapping of dotted keys to sequences of values, got " + grid_node->describe());
    for (const auto& m : grid_node->members()) {
      if (!m.value.is_sequence() || m.value.items().empty())
        throw ConfigError(m.value.location().file, m.value.location().line, m.value.location().column, "grid." + m.key,
                          "expected a non-empty sequence of values, got " + m.value.describe());
      axes.push_back({m.key, m.key_location, m.value.items()});
    }
  }
  for (const GridArg& a : args) {
    GridAxis axis;
    axis.key = a.key;
    axis.key_location = {"--grid " + a.key, 1, 1};
    for (const std::string& v : a.values) {
      ConfigNode n = parse_yaml_string(v, "--grid " + a.key + "=" + v);
      if (!n.is_scalar())
        throw ConfigError("--grid " + a.key, 1, 1, a.key, "expected plain values, got " + n.describe());
      axis.values.push_back(std::move(n));
    }
    auto same = std::find_if(axes.begin(), axes.end(), [&](const GridAxis& x) { return x.key == a.key; });
    if (same != axes.end()) {
      *same = std::move(axis);
    } else {
      axes.push_back(std::move(axis));
    }
  }
  for (std::size_t i = 0; i < axes.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (axes[i].key == axes[j].key)
        throw ConfigError(axes[i].key_location.file, axes[i].key_location.line, axes[i].key_location.column, axes[i].key,
                          "given twice in the grid");
  return axes;
}

std::string value_text(const ConfigNode& n) { return n.is_scalar() ? n.scalar() : n.describe(); }

}  // namespace

std::vector<Scenario> load_scenario(const std::filesystem::path& file, const std::vector<GridArg>& grid) {
  const ConfigNode tree = load_yaml_file(file);
  if (!tree.is_map())
    throw ConfigError(file.string(), tree.location().line, tree.location().column, "",
                      "a scenario must be a mapping, got " + tree.describe());
  // Split off `variants:`; each variant is a mapping with a `label` whose other keys are merged
  // over the base (the variant's keys win), exactly as an include is merged.
  std::vector<ConfigNode> variant_nodes;
  const ConfigNode::Member* vm = tree.find("variants");
  const std::vector<GridAxis> axes = grid_axes(tree.find("grid") ? &tree.find("grid")->value : nullptr, grid);
  const ConfigNode base = tree.without("variants").without("grid");
  if (vm) {
    if (!vm->value.is_sequence() || vm->value.items().empty())
      throw ConfigError(vm->value.location().file, vm->value.location().line, vm->value.location().column,
                        "variants", "expected a non-empty sequence of mappings, got " + vm->value.describe());
    variant_nodes = vm->value.items();
  }
  std::vector<Scenario> out;
  if (!axes.empty()) {
    // Every file variant (or the file itself) crossed with every grid point.
    std::vector<std::pair<std::string, ConfigNode>> bases;  // (label, overlay)
    if (variant_nodes.empty()) bases.emplace_back("", ConfigNode());
    for (std::size_t i = 0; i < variant_nodes.size(); ++i) {
      const ConfigNode& v = variant_nodes[i];
      const ConfigNode::Member* label = v.is_map() ? v.find("label") : nullptr;
      if (!label || !label->value.is_scalar())
        throw ConfigError(v.location().file, v.location().line, v.location().column, "variants[" + std::to_string(i) + "]",
                          "every variant needs a `label:` string");
      bases.emplace_back(label->value.scalar(), v.without("label"));
    }
    std::size_t points = 1;
    for (const GridAxis& a : axes) points *= a.values.size();
    for (const auto& [base_label, base_overlay] : bases) {
      for (std::size_t p = 0; p < points; ++p) {
        std::size_t rest = p;
        std::vector<std::size_t> pick(axes.size());
        for (std::size_t k = axes.size(); k-- > 0;) {
          pick[k] = rest % axes[k].values.size();
          rest /= axes[k].values.size();
        }
        ConfigNode point;  // the grid's keys in axis order; they win over the variant's
        std::string label = base_label;
        for (std::size_t k = 0; k < axes.size(); ++k) {
          const ConfigNode& value = axes[k].values[pick[k]];
          ConfigNode nested = nest_config(axes[k].key, value, axes[k].key_location);
          point = k == 0 ? std::move(nested) : merge_config(std::move(point), std::move(nested));
          label += (label.empty() ? "" : " ") + axes[k].key + "=" + value_text(value);
        }
        const ConfigNode overlay = merge_config(point, base_overlay);
        Scenario s = read_scenario(merge_config(overlay, base), file);
        s.variant_index = out.size();
        s.variant_count = bases.size() * points;
        s.label = label;
        s.swept = leaf_values(overlay);
        s.paper.reset();
        out.push_back(std::move(s));
      }
    }
    return out;
  }
  if (variant_nodes.empty()) {
    Scenario s = read_scenario(base, file);
    s.label = s.name;
    out.push_back(std::move(s));
    return out;
  }
  for (std::size_t i = 0; i < variant_nodes.size(); ++i) {
    const ConfigNode& v = variant_nodes[i];
    const std::string path = "variants[" + std::to_string(i) + "]";
    if (!v.is_map())
      throw ConfigError(v.location().file, v.location().line, v.location().column, path,
                        "expected a mapping with a label, got " + v.describe());
    const ConfigNode::Member* label = v.find("label");
    if (!label || !label->value.is_scalar())
      throw ConfigError(v.location().file, v.location().line, v.location().column, path,
                        "every variant needs a `label:` string");
    const ConfigNode overlay = v.without("label");
    Scenario s = read_scenario(merge_config(overlay, base), file);
    s.variant_index = i;
    s.variant_count = variant_nodes.size();
    s.label = label->value.scalar();
    s.swept = leaf_values(overlay);
    if (s.paper && s.paper->values.size() != variant_nodes.size())
      throw ConfigError(file.string(), 0, 0, "paper.values",
                        "has " + std::to_string(s.paper->values.size()) + " values for " +
                            std::to_string(variant_nodes.size()) + " variants");
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace otsimu::bench
