// otsimu characterise: the simulator's sensor models fitted to a recording, written as a scenario
// fragment (characterised.yaml) that a twin scenario includes.
#include <iostream>

#include "bench/cli/cli_common.hpp"
#include "bench/cli/recording_options.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/report/characterise_report.hpp"
#include "bench/studies/characterise.hpp"

namespace otsimu::cli {

void add_characterise(Cli& cmds) {
  CLI::App& c = cmds.add("characterise", "Fit the simulator's sensor models to a recording: a scenario fragment to include",
                         run_characterise);
  c.description(
      "Reads a recording as `otsimu replay` does (--hdf5, or --imu/--ots with --format and column mappings) and\n"
      "fits the simulator's parameters to it, each with its 1-sigma uncertainty:\n"
      "  over the start-up rest (--rest S|auto): IMU2's gyro and accelerometer noise densities and random walk\n"
      "    (overlapping Allan deviation, as `otsimu allan`), the gyro bias instability when the curve shows\n"
      "    its minimum, and the gyro bias;\n"
      "  over the visible motion (replay's motion calibration): the IMU-OTS clock offset, the mounting rotation\n"
      "    against --calibration's R_MI2, the gyro's scale and non-orthogonality, and the OTS orientation noise\n"
      "    with its growth with angular speed (the pose model's sigma (1 + c |w|));\n"
      "  over the visible motion (the gyro-OTS disagreement over 1 frame to 25 s): the OTS's time-correlated\n"
      "    error, the gyro's white noise in motion, a Gauss-Markov gyro bias when the rest allows it, and the\n"
      "    bias change since the rest;\n"
      "  from the stamps: the IMU and OTS rates and the fraction of OTS frames missing during movement.\n"
      "Writes characterised.yaml (imu2, ots, occlusion and calibration keys, `include:`-able, the sigma as a\n"
      "comment beside each), characterise.json and plots/characterise.png (--figures) into --out, all or\n"
      "nothing. A figure the recording cannot show is left out with a warning (the scenario's default stays);\n"
      "one beyond its key's range is an error (exit 2).");
  add_recording_options(c, false);
  c.add_option("--ots-rate", "thin the OTS stream to a tracker's rate first (as replay --ots-rate): ots.rate_hz and the "
                             "noise and drop-outs at that rate")->type_name("HZ")->check(number(1, 1000));
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  flag(c, "--no-plots", "skip the figure");
  add_figures_option(c);
  c.footer("examples:\n"
           "  otsimu characterise --hdf5 ../shared/data/broad/09_undisturbed_fast_rotation_with_breaks_B.hdf5 \\\n"
           "      --rest auto --ots-rate 20 --out out/char09\n"
           "  then, in a scenario:  include: out/char09/characterised.yaml");
}

int run_characterise(const Args& args) {
  const bench::RecordingFiles files = recording_files(args, "characterise", false);
  const std::string source = files.hdf5.empty() ? files.imu.string() + " + " + files.ots.string() : files.hdf5.string();
  bench::CharacteriseSettings set;
  bench::ReplayCalibration cal;
  if (args.has("calibration")) {
    cal = bench::load_replay_calibration(args.get("calibration"));
    set.q_MI2 = cal.fusion.q_MI2;
    set.calibration_source = args.get("calibration");
  }
  bool rest_given = false;
  set.rest_s = rest_seconds(args, rest_given);
  if (!rest_given && cal.rest_s) set.rest_s = cal.rest_s;
  if (args.has("ots-rate")) set.ots_rate_hz = args.get_double("ots-rate");

  const bench::Recording rec = bench::read_recording(files);
  report_skipped_rows(rec, "characterise");
  bench::Characterisation c;
  try {
    c = bench::characterise(rec, set, source);
  } catch (const std::invalid_argument& e) {
    throw UsageError("otsimu characterise: " + source + ": " + e.what());
  }
  const std::string yaml = bench::characterised_yaml(c);
  try {
    bench::check_fragment_loads(yaml);
  } catch (const std::exception& e) {
    throw UsageError("otsimu characterise: " + source + ": the fitted fragment does not load as a scenario: " + e.what());
  }

  if (interrupted()) throw Interrupted{};
  OutputDir out(args.get("out"));
  write_text_file(out.file("characterised.yaml"), yaml);
  write_text_file(out.file("characterise.json"), json_pretty(bench::characterise_json(c)) + "\n");
  if (!args.flag("no-plots")) {
    const plot::FigureFormat figures = figures_format(args);
    bench::plot_characterise(c, out.file("plots/characterise" + plot::figure_extension(figures)), figures);
  }
  if (interrupted()) throw Interrupted{};
  out.commit();

  std::cout << bench::characterise_table(c);
  for (const std::string& w : c.warnings) std::cerr << "otsimu characterise: warning: " << w << "\n";
  std::cerr << "wrote " << out.committed_files().size() << " files to " << out.out().string() << "\n";
  return kExitOk;
}

}  // namespace otsimu::cli
