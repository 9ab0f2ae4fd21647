// otsimu simulate: one scenario variant's sample streams and truth as CSV.
#include <future>
#include <iostream>
#include <optional>
#include <thread>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/studies/replay.hpp"
#include "bench/eval/runner.hpp"
#include "sim/sensors/stream.hpp"

namespace otsimu::cli {

namespace {

// The keys of scenarios/README.md "Replay calibration". The start-up-rest gyro bias is not among
// them: replay measures it over rest_s, as the bench does.
std::string replay_calibration_yaml(const bench::Scenario& s, std::uint64_t run, const FusionCalibration& c) {
  bench::ReplayCalibrationFile f = bench::replay_calibration_file(c);
  f.rest_s = s.rest_s;
  f.q_OI1_fully_observable = c.q_OI1_known;
  f.instrument_length_mm = s.instrument_length_mm;
  return "# The calibration otsimu bench gives the filters in run " + std::to_string(run) + " of " +
         s.file.string() + " [" + s.label + "]\n# (" +
         (s.calibration.source == bench::CalibrationSpec::Source::kEstimated ? "estimated from the run's static poses"
                                                                            : "from the truth") +
         "), for `otsimu replay --calibration`.\n" + bench::replay_calibration_yaml(f);
}

}  // namespace

void add_simulate(Cli& cmds) {
  CLI::App& c = cmds.add("simulate", "Write one run's IMU, OTS and truth streams as CSV", run_simulate);
  c.description("Simulates a scenario variant in MuJoCo and the sensor models for one Monte Carlo run (the same\n"
      "streams `otsimu bench` draws for that run) and writes imu.csv (both IMUs), ots.csv (every frame,\n"
      "with a visibility column and the reason a frame was hidden) and truth.csv (1 kHz), SI units, and\n"
      "calibration.yaml: the calibration the bench gives the filters for that run (from the truth, or\n"
      "estimated from the run's static poses), in the form `otsimu replay --calibration` reads.");
  positionals(c, "SCENARIO", "scenario YAML file", 1, 1);
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  c.add_option("--variant", "variant index (0-based, in file order)")->type_name("K")->check(integer(0))->default_str("0");
  c.add_option("--run", "Monte Carlo run index (selects the noise draw)")->type_name("K")->check(integer(0))->default_str("0");
}

int run_simulate(const Args& args) {
  const bench::Scenario s = selected_variant(args, "simulate");
  OutputDir out(args.get("out"));
  const auto run = static_cast<std::uint64_t>(args.get_int("run"));
  // On two cores the calibration sequence (simulated only when the bench would estimate from it)
  // and this run's readings of it run beside the tracking physics, and truth.csv is written as
  // the truth is recorded. The files are those of one thread.
  const bool estimated = s.calibration.source == bench::CalibrationSpec::Source::kEstimated;
  const bool two_threads = std::thread::hardware_concurrency() >= 2;
  const bool stream_truth = two_threads && s.motion.type != bench::MotionSpec::Type::kRecorded;
  TruthProgress progress;
  std::optional<bench::VariantSetup> setup;
  std::future<void> truth_csv;  // declared after `setup`: on every path joined before it is freed
  if (stream_truth) {
    truth_csv = std::async(std::launch::async,
                           [&progress, path = out.file("truth.csv")] { sensors::write_truth_csv(path, progress); });
  }
  bench::PrepareOptions prepare;
  prepare.with_calibration = estimated;
  prepare.threads = two_threads ? 2 : 1;
  prepare.calibration_run = run;
  prepare.truth_progress = stream_truth ? &progress : nullptr;
  setup = bench::prepare_variant(s, nullptr, prepare);
  const bench::PreparedRun pr = bench::prepare_run(s, *setup, run);  // the bench's streams and calibration
  const sensors::SensorRun& sr = pr.sensors;
  sensors::write_imu_csv(out.file("imu.csv"), sr.stream.imu);
  sensors::write_ots_csv(out.file("ots.csv"), sr.stream.ots, sr.stream.ots_reason);
  if (stream_truth) {
    truth_csv.get();
  } else {
    sensors::write_truth_csv(out.file("truth.csv"), setup->tracking.samples);
  }
  write_text_file(out.file("calibration.yaml"), replay_calibration_yaml(s, run, pr.filter_calibration));
  if (interrupted()) throw Interrupted{};
  out.commit();
  std::size_t visible = 0;
  for (const OtsSample& o : sr.stream.ots) visible += o.visible ? 1 : 0;
  std::cout << s.name << " [" << s.label << "] run " << run << ": " << sr.stream.imu.size() << " IMU samples, "
            << sr.stream.ots.size() << " OTS frames (" << visible << " visible), " << setup->tracking.samples.size()
            << " truth samples over " << s.duration_s() << " s -> " << out.out().string() << "\n";
  return kExitOk;
}

}  // namespace otsimu::cli
