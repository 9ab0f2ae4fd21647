// otsimu calibrate: Eq. (1) and Eq. (2) on a simulated calibration sequence, or Eq. (1) and the
// gyro bias at rest on a user's recording.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/io/recording_io.hpp"
#include "bench/report/report.hpp"
#include "bench/eval/runner.hpp"
#include "fusion/calibration/accel_fit.hpp"
#include "fusion/calibration/static_detection.hpp"

namespace otsimu::cli {
namespace {

Json vec_json(const Vec3& v) { return Json(std::vector<double>{v.x(), v.y(), v.z()}); }
Json quat_json(const Quat& q) { return Json(std::vector<double>{q.w(), q.x(), q.y(), q.z()}); }

int calibrate_recording(const Args& args) {
  const std::string accel_file = args.get("accel");
  const recording::ImuTextSeries acc = recording::read_imu_text(accel_file);
  std::optional<recording::ImuTextSeries> gyr;
  if (args.has("gyro")) gyr = recording::read_imu_text(args.get("gyro"));
  calib::RawImuStream raw;
  raw.t_ns = acc.t_ns;
  raw.accel = acc.values;
  if (gyr) {
    if (gyr->t_ns != acc.t_ns)
      throw std::invalid_argument("otsimu calibrate: " + args.get("gyro") + " and " + accel_file +
                                  " must have the same instants (" + std::to_string(gyr->t_ns.size()) + " vs " +
                                  std::to_string(acc.t_ns.size()) + " rows)");
    raw.gyro = gyr->values;
  }
  calib::StaticDetectorOptions dopt;
  dopt.init_rest_s = args.get_double("rest");
  dopt.threshold_multiplier = args.get_double("threshold");
  OutputDir out(args.get("out"));
  const calib::StaticDetection det = calib::detect_static_intervals(raw, dopt);
  std::vector<Vec3> means;
  for (const auto& iv : det.intervals) means.push_back(iv.mean_accel);

  calib::SphereFitOptions so;
  so.free_radius = !args.has("gravity");
  if (args.has("gravity")) so.radius = args.get_double("gravity");
  const calib::SphereFit sphere = calib::fit_sphere(means, so);
  Json j = Json::object();
  j["accel_file"] = accel_file;
  j["units"] = "as in the file";
  j["static_intervals"] = det.intervals.size();
  j["detector"] = Json::object();
  j["detector"]["init_rest_s"] = dopt.init_rest_s;
  j["detector"]["window_samples"] = dopt.window_samples;
  j["detector"]["threshold_multiplier"] = dopt.threshold_multiplier;
  Json sj = Json::object();
  sj["bias"] = vec_json(sphere.bias);
  sj["bias_sigma"] = vec_json(sphere.cov_bias.diagonal().cwiseSqrt());
  sj["radius"] = sphere.radius;
  sj["rms_before"] = sphere.rms_before;
  sj["rms_after"] = sphere.rms_after;
  j["sphere"] = sj;
  std::ostringstream os;
  os << accel_file << ": " << det.intervals.size() << " static intervals (rest " << dopt.init_rest_s
     << " s, threshold x" << dopt.threshold_multiplier << ")\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "  sphere (Eq. 1)  bias %.2f %.2f %.2f  radius %.2f  RMS |a|-r %.3f -> %.3f\n",
                sphere.bias.x(), sphere.bias.y(), sphere.bias.z(), sphere.radius, sphere.rms_before, sphere.rms_after);
  os << buf;
  if (args.get("model") == "ellipsoid") {
    calib::EllipsoidFitOptions eo;
    if (args.has("gravity")) eo.gravity = args.get_double("gravity");
    else eo.gravity = sphere.radius;  // scale then stays in the file's units
    const calib::EllipsoidFit e = calib::fit_ellipsoid(means, eo);
    Json ej = Json::object();
    ej["bias"] = vec_json(e.bias);
    ej["bias_sigma"] = vec_json(e.cov_bias.diagonal().cwiseSqrt());
    ej["scale"] = vec_json(e.scale);
    ej["misalignment_rad"] = vec_json(e.misalignment);
    ej["rms_after"] = e.rms_after;
    j["ellipsoid"] = ej;
    j["sphere_minus_ellipsoid_bias"] = vec_json(sphere.bias - e.bias);
    std::snprintf(buf, sizeof buf, "  ellipsoid      bias %.2f %.2f %.2f  RMS after %.3f  (sphere - ellipsoid: %.1f %.1f %.1f)\n",
                  e.bias.x(), e.bias.y(), e.bias.z(), e.rms_after, sphere.bias.x() - e.bias.x(),
                  sphere.bias.y() - e.bias.y(), sphere.bias.z() - e.bias.z());
    os << buf;
  }
  if (gyr) {
    std::vector<Vec3> rest(raw.gyro.begin(), raw.gyro.begin() + static_cast<std::ptrdiff_t>(det.init_samples));
    const calib::GyroBias gb = calib::gyro_bias_at_rest(rest);
    j["gyro_bias"] = vec_json(gb.bias);
    j["gyro_bias_std_error"] = vec_json(gb.std_error);
    std::snprintf(buf, sizeof buf, "  gyro bias at rest %.2f %.2f %.2f (+- %.2f %.2f %.2f)\n", gb.bias.x(), gb.bias.y(),
                  gb.bias.z(), gb.std_error.x(), gb.std_error.y(), gb.std_error.z());
    os << buf;
  }
  write_text_file(out.file("calibration.json"), json_pretty(j) + "\n");
  if (interrupted()) throw Interrupted{};  // a signal (also SIGPIPE, SIGHUP): the staged files are dropped
  out.commit();
  std::cout << os.str();
  return kExitOk;
}

int calibrate_scenario(const Args& args) {
  const auto variants = bench::load_scenario(args.get("SCENARIO"));
  const bench::Scenario& s = variants.front();
  OutputDir out(args.get("out"));
  const bench::VariantSetup setup = bench::prepare_variant(s);
  const auto run = static_cast<std::uint64_t>(args.get_int("run"));
  bench::CalibrationVariantResult r;
  r.scenario = s;
  r.runs.push_back(bench::estimate_calibration(s, setup, run));
  const bench::CalibrationOutcome& c = r.runs.front();
  Json j = bench::calibration_json(r);
  Json est = Json::object();
  est["accel_bias_I1_m_s2"] = vec_json(c.fusion.accel_bias_I1);
  est["accel_bias_I2_m_s2"] = vec_json(c.fusion.accel_bias_I2);
  est["accel_bias_error_I1_m_s2"] = vec_json(c.accel_bias_error_I1);
  est["accel_bias_error_I2_m_s2"] = vec_json(c.accel_bias_error_I2);
  est["model"] = s.calibration.model == bench::CalibrationSpec::AccelModel::kEllipsoid ? "ellipsoid" : "sphere";
  est["q_MI2_wxyz"] = quat_json(c.fusion.q_MI2);
  est["q_MI2_error_deg"] = c.q_MI2_error_deg;
  est["q_OI1_wxyz"] = quat_json(c.fusion.q_OI1);
  est["q_OI1_error_deg"] = c.q_OI1_error_deg;
  est["q_OI1_fully_observable"] = c.fusion.q_OI1_known;
  if (c.alignment) {
    est["gravity_dir_O"] = vec_json(c.alignment->gravity_dir_O);
    est["cov_MI2_rad2_diag"] = vec_json(c.alignment->cov_MI2.diagonal());
    est["residual_mean_g0"] = vec_json(c.alignment->residual_mean_g0);
    est["residual_rms_g0"] = vec_json(c.alignment->residual_rms_g0);
  }
  j["estimate"] = est;
  j["run"] = run;
  write_text_file(out.file("calibration.json"), json_pretty(j) + "\n");
  bench::plot_calibration(r, out.file("figure4.png"));
  if (interrupted()) throw Interrupted{};  // a signal (also SIGPIPE, SIGHUP): the staged files are dropped
  out.commit();
  std::cout << bench::calibration_table(r);
  return kExitOk;
}

}  // namespace

void add_calibrate(CommandSet& cmds) {
  Command& c = cmds.add("calibrate", "Accelerometer DC bias (Eq. 1) and axis alignment (Eq. 2)");
  c.description(
      "With a SCENARIO: simulates its calibration sequence (static poses of the tilt cradle) and writes\n"
      "calibration.json (biases, fitted model, R_MI2 and R_OI1 with their errors against the truth,\n"
      "Table 2 and Table 3 figures) and figure4.png.\n"
      "With --accel FILE (text columns `t x y z`, any consistent units): finds the static intervals,\n"
      "fits Eq. (1) and reports the biases in the file's units (and the gyro bias at rest with --gyro).");
  c.positional("SCENARIO", "scenario YAML file (omit with --accel)").optional();
  c.option("out", "DIR", "output folder").required().short_name('o');
  c.option("run", "K", "Monte Carlo run index of the simulated noise").integer(0).default_value("0");
  c.option("accel", "FILE", "accelerometer recording `t x y z`");
  c.option("gyro", "FILE", "gyroscope recording at the same instants");
  c.option("gravity", "G", "|g| in the file's units (default: fitted as the sphere radius)").number(0);
  c.option("model", "NAME", "accelerometer model").choices({"sphere", "ellipsoid"}).default_value("sphere");
  c.option("rest", "S", "initial rest at the start of the recording [s]").number(1).default_value("50");
  c.option("threshold", "K", "static detector threshold, times the initial-rest variance").number(1).default_value("6");
  c.epilog("examples:\n  otsimu calibrate scenarios/paper/table3.yaml --out out/cal\n"
           "  otsimu calibrate --accel ../shared/data/xsens-multipose/xsens_acc.txt \\\n"
           "      --gyro ../shared/data/xsens-multipose/xsens_gyro.txt --model ellipsoid --out out/xsens");
}

int run_calibrate(const Args& args) {
  const bool recording = args.has("accel");
  if (recording == args.has("SCENARIO"))
    throw UsageError("otsimu calibrate: give either a SCENARIO or --accel FILE, not " +
                     std::string(recording ? "both" : "neither"));
  return recording ? calibrate_recording(args) : calibrate_scenario(args);
}

}  // namespace otsimu::cli
