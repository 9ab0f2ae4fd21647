// `otsimu replay`'s command line -> a recording and its replay settings (replay_setup.hpp).
#include "bench/cli/replay_setup.hpp"

#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>

#include <fmt/format.h>

#include "bench/cli/cli_common.hpp"
#include "bench/cli/recording_options.hpp"
#include "bench/io/hdf5_recording.hpp"
#include "bench/studies/real_rig.hpp"
#include "fusion/calibration/static_detection.hpp"
#include "fusion/filters/filters.hpp"

namespace otsimu::cli {
namespace {


bool parse_number(std::string_view s, double& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return !s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
}

// "START:END" in seconds, START < END.
std::optional<std::pair<double, double>> parse_window(std::string_view text) {
  const std::size_t c = text.find(':');
  double a = 0, b = 0;
  if (c == std::string_view::npos || !parse_number(text.substr(0, c), a) || !parse_number(text.substr(c + 1), b) ||
      !(a >= 0) || !(b > a))
    return std::nullopt;
  return std::make_pair(a, b);
}

std::string window_problem(std::string_view v) {
  return parse_window(v) ? "" : "expects START:END in seconds from the recording's start, 0 <= START < END";
}

std::string filter_problem(std::string_view v) {
  std::size_t start = 0;
  while (start <= v.size()) {
    const std::size_t end = std::min(v.find(',', start), v.size());
    const std::string_view name = v.substr(start, end - start);
    if (std::find(kFilterNames.begin(), kFilterNames.end(), name) == kFilterNames.end())
      return "expects filter names from {paper, eskf, gyro}, separated by commas";
    start = end + 1;
  }
  return "";
}

std::vector<std::string> split_names(const std::string& v) {
  std::vector<std::string> out;
  std::stringstream ss(v);
  for (std::string x; std::getline(ss, x, ',');) out.push_back(x);
  return out;
}

// "N:L:V": N windows of L s, each after V s visible.
std::optional<bench::WindowPlacement> parse_placement(std::string_view text) {
  bench::WindowPlacement p;
  const std::size_t a = text.find(':'), b = a == std::string_view::npos ? a : text.find(':', a + 1);
  double n = 0;
  if (b == std::string_view::npos || !parse_number(text.substr(0, a), n) || !parse_number(text.substr(a + 1, b - a - 1), p.length_s) ||
      !parse_number(text.substr(b + 1), p.min_visible_s) || !(n >= 1) || n != std::floor(n) || n > 1000 ||
      !(p.length_s > 0) || !(p.min_visible_s >= 0))
    return std::nullopt;
  p.count = static_cast<int>(n);
  return p;
}

// "X" (all three axes) or "X,Y,Z".
std::optional<Vec3> parse_vec3(std::string_view text) {
  std::vector<double> v;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    double x = 0;
    if (!parse_number(text.substr(start, end - start), x)) return std::nullopt;
    v.push_back(x);
    start = end + 1;
  }
  if (v.size() == 1) return Vec3::Constant(v[0]);
  if (v.size() == 3) return Vec3(v[0], v[1], v[2]);
  return std::nullopt;
}

// The motion calibration's settings and the filters' OTS noise, from the first source that has it;
// returns that source.
std::string ots_noise_settings(const Args& args, const std::string& cmd, bool sensors_given, const bench::ReplayCalibration& cal,
                               const bench::Recording& rec, TimeNs rest_end, bench::ReplaySettings& set) {
  std::string ots_noise_source;
  const bool motion = args.get("motion-calibration") == "on";
  set.motion_calibration = motion;
  if (!motion)
    for (const char* key : {"time-offset", "gyro-map", "ots-noise-floor-deg"})
      if (args.has(key))
        throw UsageError((cmd + ": --") + key + " is part of the motion calibration, which --motion-calibration off turns off");
  if (args.has("time-offset")) set.motion.given_offset_s = args.get_double("time-offset") * 1e-3;
  set.motion.gyro_map = args.get("gyro-map") == "on";
  set.motion.ots_noise_floor_rad = args.get_double("ots-noise-floor-deg") * kRadPerDeg;
  if (args.has("ots-noise-deg") || cal.ots_orientation_sigma_deg) {
    const double sigma = (args.has("ots-noise-deg") ? args.get_double("ots-noise-deg") : *cal.ots_orientation_sigma_deg) * kRadPerDeg;
    set.ots_cov_theta_O = Mat3::Identity() * sigma * sigma;
    ots_noise_source = args.has("ots-noise-deg") ? "--ots-noise-deg" : "calibration file";
    set.motion.ots_noise = false;
  } else if (sensors_given && set.sensors.ots.model == bench::OtsSpec::Model::kPose) {
    // The sensors' OTS model as the filters take it: the white noise and its growth with speed,
    // sigma0 (1 + c |w|) = sigma0 + sigma0 c |w| (derive_filter_config adds the correlated error's
    // variance, ots.correlated_noise_deg, to the white).
    const bench::OtsSpec& o = set.sensors.ots;
    const double white = o.orientation_noise_deg * kRadPerDeg;
    set.ots_cov_theta_O = Mat3::Identity() * white * white;
    set.ots_sigma_per_rad_s = white * o.motion_noise_per_deg_s * kDegPerRad;
    ots_noise_source = "--sensors (pose model)";
    set.motion.ots_noise = false;
  } else if (motion) {
    ots_noise_source = "estimated from the visible motion";
  } else if (const auto cov = bench::ots_orientation_cov_at_rest(rec.stream, rec.t0_ns, rest_end)) {
    set.ots_cov_theta_O = *cov;
    ots_noise_source = "estimated over the start-up rest (too small in motion on a real rig)";
  } else {
    ots_noise_source = "default 0.12 deg (too few frames in the rest to estimate it)";
    std::cerr << cmd << ": warning: OTS noise: " << ots_noise_source << "\n";
  }
  return ots_noise_source;
}

// The calibration files (into `cal`), the sensors, the filters and the OTS rate of the command line.
bench::ReplaySettings replay_settings(const Args& args, const std::string& cmd, const bench::Scenario* sensors,
                                      bench::ReplayCalibration& cal) {
  if (args.has("calibration")) cal = bench::load_replay_calibration(args.get("calibration"));
  if (args.has("tip")) {
    cal.fusion.p_MT_M = bench::load_pivot_tip(args.get("tip"));
    cal.tip_given = true;
  }
  bench::ReplaySettings set;
  if (sensors)
    set.sensors = *sensors;
  else if (args.has("sensors"))
    set.sensors = bench::load_scenario(args.get("sensors")).front();
  if (args.has("imu-params")) {
    const bench::KalibrImu k = bench::load_kalibr_imu(args.get("imu-params"));
    bench::apply_kalibr_imu(k, set.sensors.imu1);
    bench::apply_kalibr_imu(k, set.sensors.imu2);
    if (k.gyroscope_random_walk && *k.gyroscope_random_walk == 0)
      std::cerr << cmd << ": warning: " << args.get("imu-params")
                << ": gyroscope_random_walk is 0: the filters will take the gyro bias as constant and stop learning it "
                   "(an Allan deviation over too short a record reads 0; use a longer still recording or a datasheet value)\n";
  }
  std::vector<bench::FilterSpec> specs;
  for (const std::string& name : split_names(args.get("filter"))) {
    bench::FilterSpec spec;
    spec.name = name;
    for (const bench::FilterSpec& f : set.sensors.filters)
      if (f.name == name) spec = f;  // the scenario's tuning for it
    specs.push_back(spec);
  }
  set.sensors.filters = specs;
  set.calibration = cal.fusion;
  set.tip_dir_M = cal.fusion.p_MT_M;
  set.instrument_length_m = cal.instrument_length_mm ? *cal.instrument_length_mm * 1e-3
                            : cal.tip_given          ? cal.fusion.p_MT_M.norm()
                                                     : set.sensors.instrument_length_mm * 1e-3;
  if (args.has("ots-rate")) set.ots_rate_hz = args.get_double("ots-rate");
  return set;
}



bench::FaultInjection fault_injection(const Args& args, TimeNs default_from_ns, TimeNs t0_ns) {
  bench::FaultInjection f;
  if (args.has("inject-bias-step")) f.bias_step_rad_s = *parse_vec3(args.get("inject-bias-step")) * kRadPerDeg;
  if (args.has("inject-bias-ramp")) f.bias_ramp_rad_s2 = *parse_vec3(args.get("inject-bias-ramp")) * kRadPerDeg;
  if (args.has("inject-dropouts")) f.dropout_probability = args.get_double("inject-dropouts");
  f.at_ns = args.has("inject-from") ? t0_ns + s_to_ns(args.get_double("inject-from")) : default_from_ns;
  f.seed = static_cast<std::uint64_t>(args.get_int("seed"));
  return f;
}

}  // namespace

void add_replay_options(CLI::App& c, bool sensors_option) {
  add_recording_options(c, /*with_truth=*/true);
  c.add_option("--tip", "pivot.yaml of `otsimu pivot` (tip offset for the tip error)")->type_name("FILE");
  if (sensors_option) c.add_option("--sensors", "a scenario describing the sensors and filter tuning (imu, ots, filters)")->type_name("SCENARIO");
  c.add_option("--imu-params", "Kalibr imu.yaml with the IMU noise densities (e.g. from `otsimu allan`)")->type_name("FILE");
  c.add_option("--ots-noise-deg", "the filters' OTS orientation noise, 1 sigma per axis [deg]")->type_name("SIGMA")->check(number(0, 90, true));
  c.add_option("--filter", "filters to run")->type_name("NAME[,NAME]")->required()->check(check(filter_problem));
  repeated(c.add_option("--occlude", "occlusion window [s]; repeat for more")->type_name("START:END"))->check(check(window_problem));
  c.add_option("--windows", "instead of --occlude: N windows of L s during movement, each after at least V s visible")->type_name("N:L:V")->check(check([](std::string_view v) { return parse_placement(v) ? "" : "expects N:L:V (N >= 1 windows, L > 0 s, V >= 0 s)"; }));
  c.add_option("--ots-rate", "thin the OTS stream to a tracker's rate; the full-rate frames left out become the reference")->type_name("HZ")->check(number(0, 1e5, true));
  c.add_option("--motion-calibration", "estimate the IMU-OTS time offset, R_MI2 and the gyro's scale / non-orthogonality and the OTS noise from the "
           "visible motion, and apply them")->type_name("on|off")->check(choices({"on", "off"}))->default_str("on");
  c.add_option("--gyro-map", "with the motion calibration: estimate and apply R_MI2 and the gyro's scale / non-orthogonality")->type_name("on|off")->check(choices({"on", "off"}))->default_str("on");
  c.add_option("--time-offset", "the IMU-OTS time offset instead of its estimate [ms] (IMU stamp = OTS stamp + offset)")->type_name("MS")->check(number());
  c.add_option("--ots-noise-floor-deg", "the OTS noise estimated from motion is never below this [deg]")->type_name("SIGMA")->check(number(0, 90, true))->default_str("0.01");
  c.add_option("--inject-bias-step", "fault: add this gyro bias (per axis, or one value for all) from --inject-from on")->type_name("DEG_S[,Y,Z]")->check(check([](std::string_view v) { return parse_vec3(v) ? "" : "expects X or X,Y,Z in deg/s"; }));
  c.add_option("--inject-bias-ramp", "fault: add a gyro bias growing at this rate from --inject-from on")->type_name("DEG_S2[,Y,Z]")->check(check([](std::string_view v) { return parse_vec3(v) ? "" : "expects X or X,Y,Z in deg/s^2"; }));
  c.add_option("--inject-dropouts", "fault: hide each visible OTS frame after --inject-from with probability P")->type_name("P")->check(number(0, 1));
  c.add_option("--inject-from", "when the faults start [s from the recording's start] (default: the end of the rest)")->type_name("S")->check(number(0));
  c.add_option("--seed", "seed of the injected drop-outs")->type_name("N")->check(integer(0))->default_str("1");
}

ReplayJob prepare_replay(const Args& args, const std::string& cmd, const bench::Scenario* sensors,
                         const bench::RecordingFiles* default_files) {
  // Everything that can be wrong with the inputs is found before --out is touched.
  if (args.has("occlude") == args.has("windows"))
    throw UsageError(cmd + ": give the occlusion as --occlude START:END (repeatable) or as --windows N:L:V, one of them");
  std::vector<std::pair<double, double>> windows;
  for (const std::string& w : args.get_all("occlude")) windows.push_back(*parse_window(w));
  ReplayJob job;
  const bool files_given = args.has("hdf5") || args.has("imu") || args.has("ots");
  job.files = default_files && !files_given ? *default_files : recording_files(args, cmd, /*with_truth=*/true);
  if (default_files && !files_given) job.files.read.max_bad_fraction = args.get_double("max-bad-fraction");
  const bench::RecordingFiles& files = job.files;

  bench::ReplayCalibration& cal = job.calibration;
  job.settings = replay_settings(args, cmd, sensors, cal);
  bench::ReplaySettings& set = job.settings;

  job.recording = bench::read_recording(files);
  const bench::Recording& rec = job.recording;
  report_skipped_rows(rec, cmd);

  // The start-up rest: given, from the calibration file, found in the data, or 5 s.
  std::string rest_source;
  if (args.has("rest") && args.get("rest") == "auto") {
    const bench::RestDetection r = bench::detect_startup_rest(rec.stream);
    set.rest_s = ns_to_s(r.end_ns - rec.t0_ns);
    rest_source = "found in the data (gyro and accelerometer still)";
  } else if (args.has("rest")) {
    set.rest_s = std::stod(args.get("rest"));
    rest_source = "--rest";
  } else {
    set.rest_s = cal.rest_s.value_or(5.0);
    rest_source = cal.rest_s ? "calibration file" : "default";
  }
  const TimeNs rest_end = rec.t0_ns + s_to_ns(set.rest_s);
  bench::check_rest_units(rec.stream, rec.t0_ns, rest_end, files.hdf5.empty() ? files.imu.string() : files.hdf5.string());

  // Windows placed during movement: the recording's movement column, else the gyro.
  std::string movement_source;
  if (args.has("windows")) {
    std::vector<Vec3> rest_rates;
    for (const ImuSample& x : rec.stream.imu)
      if (x.imu == ImuId::I2 && x.t_ns <= rest_end) rest_rates.push_back(x.gyro_rad_s);
    const Vec3 bias = rest_rates.size() >= 2 ? calib::gyro_bias_at_rest(rest_rates).bias : Vec3::Zero();
    const std::vector<bench::Span> movement =
        rec.movement.empty() ? bench::movement_from_gyro(rec.stream, bias) : rec.movement;
    movement_source = rec.movement.empty() ? "gyro rate above 0.1 rad/s" : "the recording's movement column";
    const TimeNs end = std::min(rec.stream.imu.back().t_ns, rec.stream.ots.back().t_ns);
    for (const auto& [a, b] : bench::place_windows(movement, rest_end, end, *parse_placement(args.get("windows"))))
      windows.emplace_back(ns_to_s(a - rec.t0_ns), ns_to_s(b - rec.t0_ns));
  }
  set.occlude_s = windows;

  std::string ots_noise_source = ots_noise_settings(args, cmd, sensors || args.has("sensors"), cal, rec, rest_end, set);
  if (!args.has("calibration"))
    std::cerr << cmd << ": warning: no --calibration: R_MI2 = R_OI1 = identity"
              << (set.motion_calibration ? " before the motion calibration" : "") << ", accelerometer biases 0"
              << (cal.tip_given ? "" : ", tip along +z of the marker") << ", rest " << set.rest_s << " s\n";
  else if (!cal.defaulted.empty()) {
    std::cerr << cmd << ": warning: " << cal.source << " does not give";
    for (const std::string& k : cal.defaulted) std::cerr << " " << k;
    std::cerr << " (identity / zero used)\n";
  }
  if (!sensors && !args.has("sensors") && !args.has("imu-params"))
    std::cerr << cmd << ": warning: no --sensors or --imu-params: the filters assume the project's default IMU "
                 "(EBIMU-class) noise\n";
  set.faults = fault_injection(args, rest_end, rec.t0_ns);
  if (set.faults.at_ns < rest_end)
    throw UsageError(fmt::format("{}: --inject-from {:.3f} s lies inside the start-up rest (it ends at {:.3f}",
                                 cmd, args.get_double("inject-from"), set.rest_s) +
                     " s): the fault would enter the bias measured there");

  job.sources.file = files.hdf5.empty() ? files.ots.string() : files.hdf5.string();
  job.sources.ots_noise = ots_noise_source;
  job.sources.rest = rest_source;
  job.sources.movement = movement_source;
  return job;
}

bench::ReplayResult run_replay_job(const ReplayJob& job, const std::string& cmd) {
  try {
    return bench::replay(job.recording, job.settings);
  } catch (const std::invalid_argument& e) {
    throw UsageError(cmd + ": " + e.what());
  }
}

}  // namespace otsimu::cli
