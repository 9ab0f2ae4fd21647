// otsimu calibrate: Eq. (1) and Eq. (2) on a simulated calibration sequence, or Eq. (1) and the
// gyro bias at rest on a user's recording.
#include <iostream>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/io/recording_io.hpp"
#include "bench/report/calibrate_report.hpp"
#include "bench/report/report.hpp"
#include "bench/eval/runner.hpp"
#include "fusion/calibration/accel_fit.hpp"
#include "fusion/calibration/static_detection.hpp"

namespace otsimu::cli {
namespace {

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
  bench::RecordingCalibration c;
  c.accel_file = accel_file;
  c.detector = dopt;
  c.static_intervals = det.intervals.size();
  c.sphere = calib::fit_sphere(means, so);
  if (args.get("model") == "ellipsoid") {
    calib::EllipsoidFitOptions eo;
    if (args.has("gravity")) eo.gravity = args.get_double("gravity");
    else eo.gravity = c.sphere.radius;  // scale then stays in the file's units
    c.ellipsoid = calib::fit_ellipsoid(means, eo);
  }
  if (gyr) {
    std::vector<Vec3> rest(raw.gyro.begin(), raw.gyro.begin() + static_cast<std::ptrdiff_t>(det.init_samples));
    c.gyro_bias = calib::gyro_bias_at_rest(rest);
  }
  write_text_file(out.file("calibration.json"), json_pretty(bench::recording_calibration_json(c)) + "\n");
  if (interrupted()) throw Interrupted{};  // a signal (also SIGPIPE, SIGHUP): the staged files are dropped
  out.commit();
  std::cout << bench::recording_calibration_text(c);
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
  write_text_file(out.file("calibration.json"), json_pretty(bench::scenario_calibration_json(r, run)) + "\n");
  const plot::FigureFormat figures = figures_format(args);
  bench::plot_calibration(r, out.file("figure4" + plot::figure_extension(figures)), figures);
  if (interrupted()) throw Interrupted{};  // a signal (also SIGPIPE, SIGHUP): the staged files are dropped
  out.commit();
  std::cout << bench::calibration_table(r);
  return kExitOk;
}

}  // namespace

void add_calibrate(Cli& cmds) {
  CLI::App& c = cmds.add("calibrate", "Accelerometer DC bias (Eq. 1) and axis alignment (Eq. 2)", run_calibrate);
  c.description("With a SCENARIO: simulates its calibration sequence (static poses of the tilt cradle) and writes\n"
      "calibration.json (biases, fitted model, R_MI2 and R_OI1 with their errors against the truth,\n"
      "Table 2 and Table 3 figures) and figure4.png (--figures).\n"
      "With --accel FILE (text columns `t x y z`, any consistent units): finds the static intervals,\n"
      "fits Eq. (1) and reports the biases in the file's units (and the gyro bias at rest with --gyro).");
  positionals(c, "SCENARIO", "scenario YAML file (omit with --accel)", 0, 1);
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  add_figures_option(c);
  c.add_option("--run", "Monte Carlo run index of the simulated noise")->type_name("K")->check(integer(0))->default_str("0");
  c.add_option("--accel", "accelerometer recording `t x y z`")->type_name("FILE");
  c.add_option("--gyro", "gyroscope recording at the same instants")->type_name("FILE");
  c.add_option("--gravity", "|g| in the file's units (default: fitted as the sphere radius)")->type_name("G")->check(number(0));
  c.add_option("--model", "accelerometer model")->type_name("NAME")->check(choices({"sphere", "ellipsoid"}))->default_str("sphere");
  c.add_option("--rest", "initial rest at the start of the recording [s]")->type_name("S")->check(number(1))->default_str("50");
  c.add_option("--threshold", "static detector threshold, times the initial-rest variance")->type_name("K")->check(number(1))->default_str("6");
  c.footer("examples:\n  otsimu calibrate scenarios/paper/table3.yaml --out out/cal\n"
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
