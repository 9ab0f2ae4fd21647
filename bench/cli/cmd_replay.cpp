// otsimu replay: a user's recording through the filters, occlusion injected by time windows,
// the same summary.json / runs.csv / plots as `otsimu bench`.
#include <iostream>

#include "bench/cli/cli_common.hpp"
#include "bench/cli/replay_setup.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/studies/replay.hpp"
#include "bench/report/replay_report.hpp"
#include "bench/report/report.hpp"

namespace otsimu::cli {

void add_replay(Cli& cmds) {
  CLI::App& c = cmds.add("replay", "Run the filters on a recording, with occlusion injected by time windows", run_replay);
  c.description("Reads an IMU file and an OTS file (as `otsimu simulate` writes them, a generic CSV described by\n"
      "--imu-columns / --ots-columns, or 4x4 pose lines), or one HDF5 file (--hdf5, BROAD's layout by\n"
      "default), withholds the OTS frames inside each --occlude or --windows window from the filters and\n"
      "scores them over it: against --truth when given, else against the withheld frames themselves\n"
      "(slerp between neighbouring frames; with --ots-rate, against the full-rate frames the filters were\n"
      "not given). Before the filters run, the IMU-OTS time offset, R_MI2, the gyro's scale and\n"
      "non-orthogonality and the OTS and gyro noise in motion are estimated from the visible frames and\n"
      "applied (--motion-calibration off: the recording as it is); a health block per filter follows the\n"
      "table. Bad rows (NaN, non-unit rotation,\n"
      "time going backwards, duplicate stamps, wrong field count) are skipped and counted; a file where\n"
      "they exceed --max-bad-fraction is rejected naming its first bad lines.\n"
      "Writes summary.json, runs.csv and plots/*.png into --out (all or nothing), as `otsimu bench`.\n"
      "Times are seconds from the recording's first sample. The filters start after the start-up rest\n"
      "(--rest, or rest_s of --calibration, else 5 s), whose mean IMU2 rate is the initial gyro bias.");
  add_replay_options(c);
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  flag(c, "--no-plots", "skip the figures");
  add_figures_option(c);
  c.footer("examples:\n"
           "  otsimu replay --hdf5 ../shared/data/broad/09_undisturbed_fast_rotation_with_breaks_B.hdf5 \\\n"
           "      --ots-rate 20 --rest auto --windows 5:5:10 --filter eskf,paper,gyro --out out/broad09\n"
           "  otsimu simulate scenarios/paper/table4.yaml --out rec\n"
           "  otsimu replay --imu rec/imu.csv --ots rec/ots.csv --truth rec/truth.csv --rest 5 \\\n"
           "      --sensors scenarios/paper/table4.yaml --filter paper,eskf,gyro --occlude 15:25 --out out/replay\n"
           "  otsimu replay --imu imu.csv --imu-columns 'time=t:s,gyro=gx,gy,gz:deg/s,accel=ax,ay,az:g0' \\\n"
           "      --ots poses.txt --format poses --calibration cal.yaml --filter eskf --occlude 30:40 --out out/r");
}

int run_replay(const Args& args) {
  const std::string cmd = "otsimu replay";
  // Everything that can be wrong with the inputs is found before --out is touched.
  const ReplayJob job = prepare_replay(args, cmd);
  const bench::Recording& rec = job.recording;
  const bench::ReplaySettings& set = job.settings;
  bench::ReplaySources sources = job.sources;
  std::string ots_noise_source = sources.ots_noise;
  const bench::ReplayResult result = run_replay_job(job, cmd);
  if (result.motion && set.motion.ots_noise) {
    if (result.motion->ots_sigma_rad > 0) {
      ots_noise_source += " (" + result.motion->ots_noise_note + ")";
    } else {
      ots_noise_source = "default 0.12 deg (the motion estimate: " + result.motion->ots_noise_note + ")";
      std::cerr << cmd << ": warning: OTS noise: " << ots_noise_source << "\n";
    }
  }

  if (interrupted()) throw Interrupted{};  // Ctrl-C during the work: nothing written
  OutputDir out(args.get("out"));
  sources.ots_noise = ots_noise_source;
  const Json summary = bench::replay_summary_json(rec, set, result, job.calibration, sources);
  write_text_file(out.file("summary.json"), json_pretty(summary) + "\n");
  std::vector<bench::TrackingVariantResult> all{result.variant};
  write_text_file(out.file("runs.csv"), bench::tracking_runs_csv(all));
  if (!args.flag("no-plots")) {
    std::vector<std::filesystem::path> plots;
    bench::plot_tracking(all, out.file("plots/.keep").parent_path(), &plots, figures_format(args));
    std::filesystem::remove(out.file("plots/.keep"));
  }
  if (interrupted()) throw Interrupted{};  // the staged files are dropped
  out.commit();

  if (result.motion) std::cout << bench::motion_calibration_text(*result.motion);
  std::cout << bench::tracking_table(all);
  std::cout << bench::replay_text(rec, set, result, sources);
  std::cerr << "wrote " << out.committed_files().size() << " files to " << out.out().string() << "\n";
  warn_nan_figures(summary, "replay");
  return kExitOk;
}

}  // namespace otsimu::cli
