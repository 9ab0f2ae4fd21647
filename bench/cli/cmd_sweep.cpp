// otsimu sweep: a parameter grid over scenarios; and the shard machinery `bench --shard` and
// `merge` share (sweep_job.hpp).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <thread>

#include "bench/cli/cli_common.hpp"
#include "bench/cli/sweep_job.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/eval/runner.hpp"
#include "bench/studies/sweep.hpp"

namespace otsimu::cli {

Job load_job(std::string command, const std::vector<std::string>& files, std::vector<bench::GridArg> grid,
             int runs_override, const std::vector<std::string>& load_from) {
  Job job;
  job.command = std::move(command);
  job.files = files;
  job.grid = std::move(grid);
  job.runs_override = runs_override;
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::vector<bench::Scenario> variants =
        bench::load_scenario(i < load_from.size() ? load_from[i] : files[i], job.grid);
    for (bench::Scenario& s : variants) {
      if (s.experiment == bench::Experiment::kCalibration)
        throw UsageError("otsimu " + job.command + ": " + files[i] +
                         " is a calibration experiment; sweeps and shards take tracking scenarios only "
                         "(run it with `otsimu bench` without --shard)");
      s.file = files[i];
    }
    job.groups.push_back(std::move(variants));
  }
  for (std::size_t g = 0; g < job.groups.size(); ++g)
    for (const bench::Scenario& s : job.groups[g]) {
      job.flat.push_back(&s);
      job.runs.push_back(runs_override > 0 ? runs_override : s.runs);
      job.group_of.push_back(g);
    }
  return job;
}

Json job_header(const Job& job, bench::ShardSpec shard, int threads) {
  Json h = Json::object();
  h["format"] = "otsimu-part";
  h["program"] = bench::program_identity();
  h["command"] = job.command;
  Json files = Json::array(), abs = Json::array();
  for (const std::string& f : job.files) {
    files.push_back(f);
    abs.push_back(std::filesystem::absolute(f).lexically_normal().string());
  }
  h["files"] = files;
  h["files_absolute"] = abs;
  Json grid = Json::array();
  for (const bench::GridArg& g : job.grid) {
    Json a = Json::object();
    a["key"] = g.key;
    Json vals = Json::array();
    for (const auto& v : g.values) vals.push_back(v);
    a["values"] = vals;
    grid.push_back(a);
  }
  h["grid"] = grid;
  h["runs_override"] = job.runs_override;
  h["fingerprint"] = bench::job_fingerprint(job.flat, job.runs);
  Json seeds = Json::array(), labels = Json::array();
  for (const bench::Scenario* s : job.flat) {
    seeds.push_back(s->seed);
    labels.push_back(s->name + " / " + s->label);
  }
  h["seeds"] = seeds;
  h["labels"] = labels;
  Json sh = Json::object();
  sh["index"] = shard.index;
  sh["count"] = shard.count;
  h["shard"] = sh;
  h["threads"] = threads;
  return h;
}

std::vector<bench::PartVariant> compute_shard(const Job& job, bench::ShardSpec shard, int threads, bool quiet) {
  const auto ranges = bench::shard_ranges(job.flat, job.runs, shard);
  std::vector<bench::PartVariant> out;
  std::optional<bench::VariantSetup> previous;
  for (std::size_t v = 0; v < job.flat.size(); ++v) {
    if (ranges[v].empty()) continue;
    const bench::Scenario& s = *job.flat[v];
    const int runs = static_cast<int>(ranges[v].end - ranges[v].first);
    Progress progress(s.name + " [" + s.label + "]", runs, quiet);
    bench::PrepareOptions prepare;
    prepare.threads = threads;
    previous = bench::prepare_variant(s, previous ? &*previous : nullptr, prepare);
    const bench::VariantSetup& setup = *previous;
    bench::MonteCarloOptions mo;
    mo.runs = runs;
    mo.threads = threads;
    mo.first_run = static_cast<std::uint64_t>(ranges[v].first);
    mo.progress = [&](int d, int n) { (void)n; progress.update(d); };
    mo.stop = [] { return interrupted(); };
    bench::PartVariant pv;
    pv.variant = v;
    bench::TrackingVariantResult& r = pv.result;
    r = bench::tracking_variant_result(s, setup, bench::run_monte_carlo(s, setup, mo));
    if (r.mc.interrupted) throw Interrupted{};
    char tail[96];
    std::snprintf(tail, sizeof tail, " in %.2f s (physics %.2f s)", r.mc.wall_s, r.physics_s);
    progress.finish(tail);
    out.push_back(std::move(pv));
  }
  return out;
}

void write_job_outputs(const Job& job, std::vector<bench::TrackingVariantResult> results,
                       const std::filesystem::path& out_dir, const OutputOptions& o) {
  // The same summary, table, runs.csv and plots as `otsimu bench` (cmd_bench.cpp) for tracking
  // scenarios, in the same order.
  OutputDir out(out_dir);
  Json summary = Json::object();
  summary["command"] = job.command;
  summary["threads"] = o.threads;
  Json scenarios = Json::array();
  std::vector<bench::TrackingVariantResult> all_tracking;
  std::vector<std::filesystem::path> plots;
  double total_wall = 0;
  std::int64_t total_runs = 0;
  std::size_t flat = 0;
  for (std::size_t g = 0; g < job.groups.size(); ++g) {
    const auto& variants = job.groups[g];
    Json sj = Json::object();
    sj["name"] = variants.front().name;
    sj["file"] = variants.front().file.string();
    sj["description"] = variants.front().description;
    sj["experiment"] = "tracking";
    Json vj = Json::array();
    std::vector<bench::TrackingVariantResult> tracking;
    for (std::size_t i = 0; i < variants.size(); ++i, ++flat) {
      bench::TrackingVariantResult v = std::move(results[flat]);
      v.scenario = variants[i];
      total_wall += v.mc.wall_s + v.physics_s;
      total_runs += static_cast<std::int64_t>(v.mc.runs.size());
      vj.push_back(bench::tracking_variant_json(v));
      tracking.push_back(std::move(v));
    }
    std::cout << bench::tracking_table(tracking) << std::flush;
    const bool sweep = job.command == "sweep";
    if (sweep) std::cout << bench::sweep_table(tracking) << std::flush;
    const auto plot_dir = out.file("plots/.keep").parent_path();
    if (o.plots) bench::plot_tracking(tracking, plot_dir, &plots, o.figures);
    if (o.consistency) bench::plot_consistency(tracking, plot_dir, &plots, o.figures);
    if (sweep && o.plots) bench::plot_sweep(tracking, plot_dir, &plots, o.figures);
    for (auto& t : tracking) {
      t.mc.traces.clear();
      all_tracking.push_back(std::move(t));
    }
    sj["variants"] = vj;
    if (sweep) sj["sweep"] = bench::sweep_json(std::vector<bench::TrackingVariantResult>(
                   all_tracking.end() - static_cast<std::ptrdiff_t>(variants.size()), all_tracking.end()));
    scenarios.push_back(sj);
  }
  summary["scenarios"] = scenarios;
  summary["runs"] = total_runs;
  summary["wall_s"] = total_wall;
  summary["runs_per_s"] = total_wall > 0 ? static_cast<double>(total_runs) / total_wall : 0.0;
  write_text_file(out.file("summary.json"), json_pretty(summary) + "\n");
  write_text_file(out.file("runs.csv"), bench::tracking_runs_csv(all_tracking));
  std::filesystem::remove(out.file("plots/.keep"));
  out.commit();
  if (!o.quiet) std::cerr << "wrote " << out.committed_files().size() << " files to " << out.out().string() << "\n";
}

namespace {

std::vector<std::string> file_strings(const Args& args) {
  std::vector<std::string> files;
  for (const auto& p : expand_scenarios(args.get_all("SCENARIO"))) files.push_back(p.string());
  return files;
}

std::vector<bench::GridArg> grid_args(const Args& args) {
  std::vector<bench::GridArg> grid;
  for (const std::string& g : args.get_all("grid")) grid.push_back(bench::parse_grid_arg(g));
  return grid;
}

// One shard's share into DIR/part.otsimu.
int write_shard(const Job& job, bench::ShardSpec shard, const Args& args) {
  const int threads = static_cast<int>(args.get_int("threads"));
  const bool quiet = args.flag("quiet");
  OutputDir out(args.get("out"));
  const auto parts = compute_shard(job, shard, threads, quiet);
  bench::write_part(out.file(bench::kPartFileName), job_header(job, shard, threads), parts);
  out.commit();
  if (!quiet) {
    std::size_t pairs = 0;
    for (const auto& p : parts) pairs += p.result.mc.runs.size();
    std::cerr << "shard " << shard.index << "/" << shard.count << ": " << pairs << " runs of " << parts.size()
              << " variants in " << (out.out() / bench::kPartFileName).string() << " (combine with `otsimu merge`)\n";
  }
  return kExitOk;
}

void common_options(CLI::App& c) {
  c.add_option("-o,--out", "output folder (with --shard: the part, DIR/part.otsimu)")->type_name("DIR")->required();
  c.add_option("--runs", "Monte Carlo runs per variant (default: the scenario's `runs`)")->type_name("N")->check(integer(1, 1000000));
  c.add_option("--threads", "worker threads (results are identical for any count)")->type_name("K")->check(integer(1, 256))->default_str(std::to_string(std::max(1u, std::thread::hardware_concurrency())));
  c.add_option("--shard", "compute only shard I of N (0 <= I < N) of the (variant, run) pairs and write a part for "
           "`otsimu merge` (the same numbers for any N)")->type_name("I/N")->check(check([](std::string_view v) {
        try {
          (void)bench::parse_shard(v);
          return std::string();
        } catch (const std::invalid_argument&) {
          return std::string("expects I/N with 0 <= I < N");
        }
      }));
}

}  // namespace

int run_bench_shard(const Args& args) {
  if (args.has("check")) throw UsageError("otsimu bench: --check applies to the merged result, not to a --shard part");
  const Job job = load_job("bench", file_strings(args), {},
                           args.has("runs") ? static_cast<int>(args.get_int("runs")) : 0);
  return write_shard(job, bench::parse_shard(args.get("shard")), args);
}

void add_sweep(Cli& cmds) {
  CLI::App& c = cmds.add("sweep", "Monte Carlo over a parameter grid of scenario keys (shardable)", run_sweep);
  c.description("Expands each scenario into the cartesian product of the --grid values (and of a `grid:` key in\n"
      "the file), each variant validated like any scenario and labelled by its values, and runs the\n"
      "Monte Carlo of `otsimu bench` on every variant. Besides bench's outputs, summary.json has a\n"
      "\"sweep\" block and plots/sweep_<scenario>_<key>.png the divergence rate and tip error against\n"
      "each swept key. With --shard I/N only that share is computed; `otsimu merge` combines the parts.");
  positionals(c, "SCENARIO", "scenario YAML files, or folders of them", 1, kMany);
  repeated(c.add_option("--grid", "a swept key (dotted, e.g. occlusion.accumulate_s=5,10,20); repeatable")->type_name("KEY=V1,V2,..."))->check(check([](std::string_view v) {
        try {
          (void)bench::parse_grid_arg(std::string(v));
          return std::string();
        } catch (const std::invalid_argument&) {
          return std::string("expects KEY=V1,V2,...");
        }
      }));
  common_options(c);
  flag(c, "--no-plots", "skip the figures");
  add_figures_option(c);
  flag(c, "--quiet", "no progress on stderr");
  c.footer("examples:\n  otsimu sweep scenarios/paper/table5.yaml --grid occlusion.window_s=5,10 --grid ots.rate_hz=10,20 "
      "--runs 20 --out out/sweep\n"
      "  seq 0 3 | parallel otsimu sweep S.yaml --grid ... --shard {}/4 --threads 1 --out out/part{}\n"
      "  otsimu merge out/part* --out out/sweep");
}

int run_sweep(const Args& args) {
  const Job job = load_job("sweep", file_strings(args), grid_args(args),
                           args.has("runs") ? static_cast<int>(args.get_int("runs")) : 0);
  if (args.has("shard")) return write_shard(job, bench::parse_shard(args.get("shard")), args);
  const int threads = static_cast<int>(args.get_int("threads"));
  auto parts = compute_shard(job, bench::ShardSpec{0, 1}, threads, args.flag("quiet"));
  std::vector<bench::TrackingVariantResult> results(job.flat.size());
  for (auto& p : parts) results[p.variant] = std::move(p.result);
  OutputOptions o;
  o.plots = !args.flag("no-plots");
  o.figures = figures_format(args);
  o.quiet = args.flag("quiet");
  o.threads = threads;
  write_job_outputs(job, std::move(results), args.get("out"), o);
  return kExitOk;
}

}  // namespace otsimu::cli
