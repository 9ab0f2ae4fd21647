// otsimu tune: searches a filter's noise scales over scenario variants (bench/studies/tune.hpp), writes the
// result as a scenario fragment (tuned.yaml), every evaluation (tune.json) and the search's course
// (tune.png), and prints the before/after table.
#include <iostream>
#include <thread>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/report/tune_report.hpp"
#include "bench/studies/tune.hpp"

namespace otsimu::cli {
namespace {

constexpr int kDefaultRunsCap = 16;

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s + ",") {
    if (c == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  return out;
}

// The command line as given (for tuned.yaml's header and tune.json).
std::string command_line(const Args& args) {
  std::string s = "otsimu tune";
  for (const std::string& f : args.get_all("SCENARIO")) s += " " + f;
  for (const char* o : {"filter", "params", "objective", "budget", "runs", "seed", "holdout", "step", "consistency-weight"})
    if (args.has(o)) s += std::string(" --") + o + " " + args.get(o);
  s += " --out " + args.get("out");
  return s;
}

}  // namespace

void add_tune(Cli& cmds) {
  CLI::App& c = cmds.add("tune", "Tune a filter's noise covariances over scenarios (CMA-ES, consistent NEES)", run_tune);
  c.description("Searches the filter's noise scales (variance multipliers on the covariances derived by formula;\n"
      "1 = derived) in log space with CMA-ES. Every candidate runs on the same Monte Carlo runs of every\n"
      "search variant (common random numbers); the objective is the mean over variants of the chosen\n"
      "term plus a penalty for a mean NEES outside its 95 % chi-square band (bench/studies/tune.hpp has the\n"
      "formulas). One variant is held out of the search and reported separately. Writes tuned.yaml (a\n"
      "fragment a scenario can `include:`), tune.json (every evaluation) and tune.png into --out.");
  positionals(c, "SCENARIO", "scenario YAML files, or folders of them; their variants are searched together", 1, kMany);
  c.add_option("-o,--out", "output folder")->type_name("DIR")->required();
  c.add_option("--filter", "the filter to tune")->type_name("NAME")->required()->check(choices({"paper", "eskf", "gyro"}));
  c.add_option("--params", "noise scales to search (default gyro_noise_scale,gyro_bias_rw_scale,ots_orientation_scale; "
           "any of the `tuning` keys of scenarios/README.md)")->type_name("KEY,...");
  c.add_option("--objective", "what to minimise besides the consistency penalty")->type_name("NAME")->check(choices({"divergence", "rms", "nees", "weighted"}))->default_str("divergence");
  c.add_option("--budget", "objective evaluations, the start included")->type_name("N")->check(integer(0, 1000000))->default_str("150");
  c.add_option("--runs")
      ->description("Monte Carlo runs per variant and candidate (default: the scenarios' `runs`, at most " +
                    std::to_string(kDefaultRunsCap) + ")")
      ->type_name("N")->check(integer(1, 1000000));
  c.add_option("--threads", "worker threads (results are identical for any count)")->type_name("K")->check(integer(1, 256))->default_str(std::to_string(std::max(1u, std::thread::hardware_concurrency())));
  c.add_option("--seed", "the optimiser's seed (the sensor noise keeps the scenarios' seeds)")->type_name("S")->check(integer(0))->default_str("1");
  c.add_option("--holdout", "variant kept out of the search and reported separately: a label or SCENARIO/LABEL, or `none` "
           "(default: the last variant when there are two or more)")->type_name("LABEL");
  c.add_option("--step", "CMA-ES initial step in ln units (1.5: a factor of 4.5)")->type_name("F")->check(number(0, 20, true))->default_str("1.5");
  c.add_option("--consistency-weight", "cost of one e-fold of mean NEES outside its band")->type_name("F")->check(number(0, 1e6))->default_str("10");
  flag(c, "--no-plots", "skip tune.png");
  add_figures_option(c);
  flag(c, "--quiet", "no progress on stderr");
  c.footer("examples:\n  otsimu tune scenarios/tune/synthetic.yaml --filter eskf --out out/tune\n"
           "  otsimu tune scenarios/paper/table4.yaml scenarios/paper/table5.yaml --filter eskf --budget 60 \\\n"
           "      --holdout 'table5/period 6 s' --out out/tune_paper");
}

int run_tune(const Args& args) {
  const bool quiet = args.flag("quiet");
  if (args.get_int("budget") < 1)
    throw UsageError("otsimu tune: --budget " + args.get("budget") +
                     ": nothing would be evaluated; give at least 1 (1 = the start point alone)");
  // Everything that can be wrong with the input is checked before MuJoCo runs.
  const auto files = expand_scenarios(args.get_all("SCENARIO"));
  std::vector<bench::Scenario> variants;
  for (const auto& f : files)
    for (auto& s : bench::load_scenario(f)) variants.push_back(std::move(s));
  bench::TuneOptions o;
  o.filter = args.get("filter");
  if (args.has("params")) {
    o.params = split_list(args.get("params"));
    if (o.params.empty()) throw UsageError("otsimu tune: --params names no parameter");
  }
  (void)bench::make_parameter_space(o.params);  // unknown names: a clear error now
  o.objective = bench::parse_objective(args.get("objective"));
  o.budget = static_cast<int>(args.get_int("budget"));
  o.threads = static_cast<int>(args.get_int("threads"));
  o.seed = static_cast<std::uint64_t>(args.get_int("seed"));
  o.sigma0 = args.get_double("step");
  o.consistency_weight = args.get_double("consistency-weight");
  if (args.has("runs")) {
    o.runs = static_cast<int>(args.get_int("runs"));
  } else {
    o.runs = kDefaultRunsCap;
    for (const auto& s : variants) o.runs = std::min(o.runs, s.runs);
  }
  const auto held = bench::choose_holdout(variants, args.has("holdout") ? args.get("holdout") : "");
  std::vector<bench::Scenario> search, holdout;
  for (std::size_t i = 0; i < variants.size(); ++i) (held && *held == i ? holdout : search).push_back(variants[i]);
  if (search.empty()) throw UsageError("otsimu tune: the only variant is held out; give --holdout none");
  OutputDir out(args.get("out"));

  o.stop = [] { return interrupted(); };
  o.progress = [&](int done, int budget, double best) {
    if (!quiet) std::cerr << bench::tune_progress_line(o.filter, done, budget, best);
  };
  if (!quiet) std::cerr << "tune " << o.filter << ": preparing " << variants.size() << " variants\n";
  const bench::TuneProblem problem(std::move(search), std::move(holdout), o);
  const bench::TuneResult r = bench::tune(problem);
  if (r.interrupted) throw Interrupted{};
  const std::string cmd = command_line(args);
  write_text_file(out.file("tuned.yaml"), bench::tuned_yaml(problem, r, cmd));
  write_text_file(out.file("tune.json"), json_pretty(bench::tune_json(problem, r, cmd)) + "\n");
  if (!args.flag("no-plots")) {
    const plot::FigureFormat figures = figures_format(args);
    bench::plot_tune(problem, r, out.file("tune" + plot::figure_extension(figures)), figures);
  }
  if (interrupted()) throw Interrupted{};  // a signal (also SIGPIPE, SIGHUP): the staged files are dropped
  out.commit();

  std::cout << bench::tune_table(problem, r) << std::flush;
  if (!quiet) std::cerr << "wrote " << out.committed_files().size() << " files to " << out.out().string() << "\n";
  return kExitOk;
}

}  // namespace otsimu::cli
