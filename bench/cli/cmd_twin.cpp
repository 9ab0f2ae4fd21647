// otsimu twin: a real recording against its simulated twin (bench/studies/twin.hpp).
#include <iostream>
#include <optional>
#include <thread>

#include "bench/cli/cli_common.hpp"
#include "bench/cli/replay_setup.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/report/replay_report.hpp"
#include "bench/report/report.hpp"
#include "bench/report/twin_report.hpp"
#include "bench/studies/twin.hpp"

namespace otsimu::cli {

void add_twin(Cli& cmds) {
  CLI::App& c = cmds.add("twin", "Set a real recording against its simulated twin's Monte Carlo", run_twin);
  c.description("Replays the real recording (the same options as `otsimu replay`; by default the HDF5 file the first\n"
      "scenario's motion is recorded from), then simulates each variant of each\n"
      "SCENARIO — the recording's own motion (motion.type: recorded) with the sensor models fitted to it\n"
      "(`otsimu characterise`) — --runs times and replays every draw with the real replay's rest, windows,\n"
      "OTS thinning, motion calibration and filters. The first SCENARIO's first variant is also the sensors and filter\n"
      "tuning both replays use (as --sensors would be). Reports, per variant and filter, the real mean\n"
      "end-of-window error against the twin's 5 %/median/95 % band, and each fusion filter's ratio to gyro-only.\n"
      "Writes summary.json, runs.csv (the real replay's) and plots/ into --out (all or nothing).");
  positionals(c, "SCENARIO", "the twin's scenario files (motion.type: recorded); each variant of each is drawn", 1, kMany);
  add_replay_options(c, /*sensors_option=*/false);
  c.add_option("--runs", "twin draws per variant (default: the scenario's `runs`)")->type_name("N")->check(integer(1, 100000));
  c.add_option("--threads", "worker threads (results are identical for any count)")->type_name("K")->check(integer(1, 256))->default_str(std::to_string(std::max(1u, std::thread::hardware_concurrency())));
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  flag(c, "--no-plots", "skip the figures");
  flag(c, "--quiet", "no progress on stderr");
  add_figures_option(c);
  c.footer("example:\n"
           "  otsimu twin scenarios/real/broad03.yaml scenarios/real/broad03_paper_sensors.yaml \\\n"
           "      --ots-rate 20 --rest auto --windows 5:5:10 --filter eskf,gyro --runs 50 --out out/twin03");
}

int run_twin(const Args& args) {
  const std::string cmd = "otsimu twin";
  std::vector<bench::Scenario> variants;
  for (const std::string& file : args.get_all("SCENARIO"))
    for (bench::Scenario& s : bench::load_scenario(file)) variants.push_back(std::move(s));
  // The real recording: as given, else the HDF5 file the first scenario's motion comes from.
  std::optional<bench::RecordingFiles> motion_source;
  if (const bench::MotionSpec& m = variants.front().motion; !m.hdf5.empty()) {
    motion_source.emplace();
    motion_source->hdf5 = m.recorded_path;
    motion_source->hdf5_layout = m.hdf5_layout;
  }
  // Everything that can be wrong with the inputs is found before --out is touched.
  const ReplayJob job = prepare_replay(args, cmd, &variants.front(), motion_source ? &*motion_source : nullptr);
  const bench::ReplayResult real = run_replay_job(job, cmd);

  std::vector<bench::TwinVariantResult> results;
  for (const bench::Scenario& s : variants) {
    bench::TwinOptions o;
    o.runs = args.has("runs") ? static_cast<int>(args.get_int("runs")) : 0;
    o.threads = static_cast<int>(args.get_int("threads"));
    Progress progress(s.name + " [" + s.label + "]", o.runs > 0 ? o.runs : s.runs, args.flag("quiet"), "draws");
    o.progress = [&](int done, int) { progress.update(done); };
    o.stop = [] { return interrupted(); };
    results.push_back(bench::run_twin(s, job.recording, job.settings, real, o));
    progress.finish();
    if (results.back().interrupted || interrupted()) throw Interrupted{};
  }

  OutputDir out(args.get("out"));
  Json summary = Json::object();
  summary["command"] = "twin";
  summary["scenarios"] = args.get_all("SCENARIO");
  summary["real"] = bench::replay_summary_json(job.recording, job.settings, real, job.calibration, job.sources);
  Json twins = Json::array();
  for (const bench::TwinVariantResult& r : results) twins.push_back(bench::twin_variant_json(r));
  summary["twin"] = std::move(twins);
  write_text_file(out.file("summary.json"), json_pretty(summary) + "\n");
  const std::vector<bench::TrackingVariantResult> all{real.variant};
  write_text_file(out.file("runs.csv"), bench::tracking_runs_csv(all));
  const plot::FigureFormat figures = figures_format(args);
  if (!args.flag("no-plots")) bench::plot_twin(results, out.file("plots/twin" + plot::figure_extension(figures)), figures);
  if (interrupted()) throw Interrupted{};
  out.commit();

  std::cout << bench::tracking_table(all);
  std::cout << bench::twin_table(results);
  std::cerr << "wrote " << out.committed_files().size() << " files to " << out.out().string() << "\n";
  return kExitOk;
}

}  // namespace otsimu::cli
