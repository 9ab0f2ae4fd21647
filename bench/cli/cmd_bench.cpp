// otsimu bench: the paper benchmark and any other scenario, Monte Carlo, reports, regression check.
#include <iostream>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "bench/cli/cli_common.hpp"
#include "bench/cli/sweep_job.hpp"
#include "bench/io/json.hpp"
#include "bench/report/check_report.hpp"
#include "bench/report/regression_check.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/report/report.hpp"
#include "bench/eval/runner.hpp"

namespace otsimu::cli {

void add_bench(Cli& cmds) {
  CLI::App& c = cmds.add("bench", "Monte Carlo benchmark of the filters on scenarios (the main job)", run_bench);
  c.description("Simulates each scenario's ground truth once per variant, draws the sensor noise per Monte Carlo\n"
      "run, runs every filter named in the scenario on the same streams, and reports divergence\n"
      "rates, tip errors, visible-phase RMS and NEES/NIS beside the paper's values.\n"
      "Writes summary.json, runs.csv and plots/*.png into --out (all or nothing).");
  positionals(c, "SCENARIO", "scenario YAML files, or folders of them (e.g. scenarios/paper)", 1, kMany);
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  c.add_option("--runs", "Monte Carlo runs per variant (default: the scenario's `runs`)")->type_name("N")->check(integer(1, 1000000));
  c.add_option("--threads", "worker threads (results are identical for any count)")->type_name("K")->check(integer(1, 256))->default_str(std::to_string(std::max(1u, std::thread::hardware_concurrency())));
  c.add_option("--check", "compare with a baseline summary.json; exit 1 naming every worse figure")->type_name("BASELINE");
  c.add_option("--tolerance", "relative slack for --check (0.2 = 20 % worse allowed)")->type_name("F")->check(number(0, 100))->default_str("0.2");
  flag(c, "--no-plots", "skip the figures");
  add_figures_option(c);
  flag(c, "--consistency", "also plots/consistency_<scenario>_<i>_<filter>.png: the NEES and NIS time series, mean over runs, "
         "with their 95 % chi-square bands (written even with --no-plots)");
  flag(c, "--quiet", "no progress on stderr");
  c.add_option("--shard", "compute only shard I of N (0 <= I < N) of the (variant, run) pairs of tracking scenarios into "
           "DIR/part.otsimu; `otsimu merge` combines the parts into this command's outputs")->type_name("I/N");
  c.footer("examples:\n  otsimu bench scenarios/paper --out out/paper\n"
           "  otsimu bench scenarios/paper/table4.yaml --runs 500 --out out/t4 --check bench/baselines/paper.json");
}

int run_bench(const Args& args) {
  if (args.has("shard")) return run_bench_shard(args);
  const auto files = expand_scenarios(args.get_all("SCENARIO"));
  const bool quiet = args.flag("quiet");
  const plot::FigureFormat figures = figures_format(args);
  const int threads = static_cast<int>(args.get_int("threads"));
  const int runs_override = args.has("runs") ? static_cast<int>(args.get_int("runs")) : 0;
  // Load and validate every scenario before running any: a bad file costs nothing.
  std::vector<std::vector<bench::Scenario>> all;
  for (const auto& f : files) all.push_back(bench::load_scenario(f));
  std::optional<Json> baseline;
  if (args.has("check")) {
    baseline = load_json_file(args.get("check"));
    std::vector<std::string> names;
    for (const auto& variants : all) names.push_back(variants.front().name);
    bench::check_baseline_usable(*baseline, args.get("check"), names);
  }

  OutputDir out(args.get("out"));
  Json summary = Json::object();
  summary["command"] = "bench";
  summary["threads"] = threads;
  Json scenarios = Json::array();
  std::vector<bench::TrackingVariantResult> all_tracking;
  std::vector<std::filesystem::path> plots;
  double total_wall = 0;
  std::int64_t total_runs = 0;

  for (const auto& variants : all) {
    Json sj = Json::object();
    sj["name"] = variants.front().name;
    sj["file"] = variants.front().file.string();
    sj["description"] = variants.front().description;
    const bool calibration = variants.front().experiment == bench::Experiment::kCalibration;
    sj["experiment"] = calibration ? "calibration" : "tracking";
    Json vj = Json::array();
    std::vector<bench::TrackingVariantResult> tracking;
    std::optional<bench::VariantSetup> previous;
    for (const bench::Scenario& s : variants) {
      const int runs = runs_override > 0 ? runs_override : s.runs;
      Progress progress(s.name + " [" + s.label + "]", runs, quiet);
      bench::PrepareOptions prepare;
      prepare.threads = threads;
      previous = bench::prepare_variant(s, previous ? &*previous : nullptr, prepare);
      const bench::VariantSetup& setup = *previous;
      if (calibration) {
        bench::CalibrationVariantResult r;
        r.scenario = s;
        r.runs.resize(static_cast<std::size_t>(runs));
        const auto t0 = std::chrono::steady_clock::now();
        const bool complete = bench::parallel_runs(
            runs, threads,
            [&](int i) { r.runs[static_cast<std::size_t>(i)] = bench::estimate_calibration(s, setup, static_cast<std::uint64_t>(i)); },
            [&](int d, int n) { (void)n; progress.update(d); }, [] { return interrupted(); });
        if (!complete) throw Interrupted{};
        r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        progress.finish();
        total_wall += r.wall_s;
        total_runs += runs;
        std::cout << bench::calibration_table(r) << std::flush;
        vj.push_back(bench::calibration_json(r));
        if (!args.flag("no-plots")) {
          const auto path = out.file("plots/figure4_" + s.name + plot::figure_extension(figures));
          bench::plot_calibration(r, path, figures);
          plots.push_back(path);
        }
      } else {
        bench::MonteCarloOptions mo;
        mo.runs = runs;
        mo.threads = threads;
        mo.progress = [&](int d, int n) { (void)n; progress.update(d); };
        mo.stop = [] { return interrupted(); };
        bench::TrackingVariantResult v = bench::tracking_variant_result(s, setup, bench::run_monte_carlo(s, setup, mo));
        if (v.mc.interrupted) throw Interrupted{};
        progress.finish(fmt::format(" in {:.2f} s (physics {:.2f} s)", v.mc.wall_s, v.physics_s));
        total_wall += v.mc.wall_s + v.physics_s;
        total_runs += runs;
        vj.push_back(bench::tracking_variant_json(v));
        tracking.push_back(std::move(v));
      }
    }
    if (!tracking.empty()) {
      std::cout << bench::tracking_table(tracking) << std::flush;
      if (!args.flag("no-plots")) bench::plot_tracking(tracking, out.file("plots/.keep").parent_path(), &plots, figures);
      if (args.flag("consistency")) bench::plot_consistency(tracking, out.file("plots/.keep").parent_path(), &plots, figures);
      for (auto& t : tracking) {
        t.mc.traces.clear();  // runs.csv needs only the metrics
        all_tracking.push_back(std::move(t));
      }
    }
    sj["variants"] = vj;
    scenarios.push_back(sj);
  }
  summary["scenarios"] = scenarios;
  summary["runs"] = total_runs;
  summary["wall_s"] = total_wall;
  summary["runs_per_s"] = total_wall > 0 ? static_cast<double>(total_runs) / total_wall : 0.0;
  write_text_file(out.file("summary.json"), json_pretty(summary) + "\n");
  write_text_file(out.file("runs.csv"), bench::tracking_runs_csv(all_tracking));
  std::filesystem::remove(out.file("plots/.keep"));
  if (interrupted()) throw Interrupted{};  // a signal (also SIGPIPE, SIGHUP): the staged files are dropped
  out.commit();
  if (!quiet) std::cerr << "wrote " << out.committed_files().size() << " files to " << out.out().string() << "\n";
  warn_nan_figures(summary, "bench");

  if (baseline) {
    const bench::CheckReport check =
        bench::check_report(summary, *baseline, args.get_double("tolerance"), args.get("check"), quiet);
    std::cerr << check.text;
    if (!check.passed) return kExitCheckFailed;
  }
  return kExitOk;
}

}  // namespace otsimu::cli
