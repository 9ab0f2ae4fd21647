// otsimu tune: searches a filter's noise scales over scenario variants (bench/studies/tune.hpp), writes the
// result as a scenario fragment (tuned.yaml), every evaluation (tune.json) and the search's course
// (tune.png), and prints the before/after table.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <sstream>
#include <thread>

#include "bench/cli/cli_common.hpp"
#include "bench/io/json.hpp"
#include "bench/io/output_dir.hpp"
#include "bench/report/plot.hpp"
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

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string fmt(double x, const char* f = "%.4g") {
  if (!std::isfinite(x)) return std::isinf(x) ? "inf" : "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

std::string pad(const std::string& s, std::size_t w) { return s.size() >= w ? s : s + std::string(w - s.size(), ' '); }
std::string lpad(const std::string& s, std::size_t w) { return s.size() >= w ? s : std::string(w - s.size(), ' ') + s; }

Json tuning_json(const bench::ParameterSpace& space, const NoiseTuning& t) {
  Json j = Json::object();
  for (const std::string& k : space.keys)
    for (const bench::NoiseTuningKey& nk : bench::noise_tuning_keys())
      if (k == nk.name) j[k] = nk.of(t);
  return j;
}

Json variant_json(const bench::VariantScore& v, bool full) {
  Json j = Json::object();
  j["label"] = v.label;
  j["value"] = v.value;
  j["term"] = v.term;
  j["penalty"] = v.penalty;
  if (!full) return j;
  j["divergence_rate_rms_deg_s"] = v.divergence_rms_deg_s;
  j["floor_deg_s"] = v.floor_deg_s;
  j["divergence_ratio"] = v.divergence_ratio;
  j["rms_visible_deg"] = v.rms_visible_deg;
  j["ots_predicted_rms_deg"] = v.ots_rms_deg;
  j["rms_ratio"] = v.rms_ratio;
  Json nees = Json::object();
  nees["theta_at_occlusion_start"] = v.nees_theta_start;
  nees["theta_at_occlusion_end"] = v.nees_theta_end;
  nees["bias_at_occlusion_start"] = v.nees_bias_start;
  nees["dof"] = 3;
  nees["band95"] = Json::array_of(std::vector<double>{v.nees_band.lower, v.nees_band.upper});
  j["nees"] = nees;
  Json nis = Json::object();
  nis["mean"] = v.nis_mean;
  nis["dof"] = v.nis_dof;
  j["nis"] = nis;
  return j;
}

Json score_json(const bench::CandidateScore& s, bool full) {
  Json j = Json::object();
  j["objective"] = s.objective;
  Json vs = Json::array();
  for (const auto& v : s.variants) vs.push_back(variant_json(v, full));
  j["variants"] = vs;
  return j;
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

bool in_band(const bench::VariantScore& v) {
  for (double m : {v.nees_theta_start, v.nees_theta_end, v.nees_bias_start})
    if (!(m >= v.nees_band.lower && m <= v.nees_band.upper)) return false;
  return true;
}

std::string nees_text(const bench::VariantScore& v) {
  return fmt(v.nees_theta_start, "%.2f") + "/" + fmt(v.nees_theta_end, "%.2f") + "/" + fmt(v.nees_bias_start, "%.2f") +
         (in_band(v) ? "" : " !");
}

}  // namespace

void add_tune(CommandSet& cmds) {
  Command& c = cmds.add("tune", "Tune a filter's noise covariances over scenarios (CMA-ES, consistent NEES)");
  c.description(
      "Searches the filter's noise scales (variance multipliers on the covariances derived by formula;\n"
      "1 = derived) in log space with CMA-ES. Every candidate runs on the same Monte Carlo runs of every\n"
      "search variant (common random numbers); the objective is the mean over variants of the chosen\n"
      "term plus a penalty for a mean NEES outside its 95 % chi-square band (bench/studies/tune.hpp has the\n"
      "formulas). One variant is held out of the search and reported separately. Writes tuned.yaml (a\n"
      "fragment a scenario can `include:`), tune.json (every evaluation) and tune.png into --out.");
  c.positional("SCENARIO", "scenario YAML files, or folders of them; their variants are searched together").one_or_more();
  c.option("out", "DIR", "output folder").required().short_name('o');
  c.option("filter", "NAME", "the filter to tune").required().choices({"paper", "eskf", "gyro"});
  c.option("params", "KEY,...",
           "noise scales to search (default gyro_noise_scale,gyro_bias_rw_scale,ots_orientation_scale; "
           "any of the `tuning` keys of scenarios/README.md)");
  c.option("objective", "NAME", "what to minimise besides the consistency penalty")
      .choices({"divergence", "rms", "nees", "weighted"})
      .default_value("divergence");
  c.option("budget", "N", "objective evaluations, the start included").integer(0, 1000000).default_value("150");
  c.option("runs", "N",
           "Monte Carlo runs per variant and candidate (default: the scenarios' `runs`, at most " +
               std::to_string(kDefaultRunsCap) + ")")
      .integer(1, 1000000);
  c.option("threads", "K", "worker threads (results are identical for any count)")
      .integer(1, 256)
      .default_value(std::to_string(std::max(1u, std::thread::hardware_concurrency())));
  c.option("seed", "S", "the optimiser's seed (the sensor noise keeps the scenarios' seeds)").integer(0).default_value("1");
  c.option("holdout", "LABEL",
           "variant kept out of the search and reported separately: a label or SCENARIO/LABEL, or `none` "
           "(default: the last variant when there are two or more)");
  c.option("step", "F", "CMA-ES initial step in ln units (1.5: a factor of 4.5)").number(0, 20, true).default_value("1.5");
  c.option("consistency-weight", "F", "cost of one e-fold of mean NEES outside its band").number(0, 1e6).default_value("10");
  c.flag("no-plots", "skip tune.png");
  c.flag("quiet", "no progress on stderr");
  c.epilog("examples:\n  otsimu tune scenarios/tune/synthetic.yaml --filter eskf --out out/tune\n"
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
    if (!quiet) std::fprintf(stderr, "tune %s: %d/%d evaluations, best objective %s\n", o.filter.c_str(), done, budget, fmt(best).c_str());
  };
  if (!quiet) std::fprintf(stderr, "tune %s: preparing %zu variants\n", o.filter.c_str(), variants.size());
  const bench::TuneProblem problem(std::move(search), std::move(holdout), o);
  const bench::TuneResult r = bench::tune(problem);
  if (r.interrupted) throw Interrupted{};
  const bench::ParameterSpace& space = problem.space();
  const bench::TuneEvaluation& start = r.start();
  const bench::TuneEvaluation& best = r.best_evaluation();
  const std::string cmd = command_line(args);

  // tuned.yaml: the fragment, its provenance in comments.
  {
    std::ostringstream y;
    y << "# otsimu tune: noise scales of the `" << o.filter
      << "` filter (variance multipliers on the covariances derived by formula; 1 = derived)\n";
    y << "# command: " << cmd << "\n";
    y << "# objective " << bench::objective_name(o.objective) << " (+ NEES consistency), mean over "
      << problem.search_labels().size() << " search variants, " << problem.runs() << " runs each: start "
      << fmt(start.score.objective) << ", tuned " << fmt(best.score.objective) << ", formula "
      << fmt(r.formula.objective) << "\n";
    if (r.holdout_after)
      y << "# held out (" << join(problem.holdout_labels()) << "): start " << fmt(r.holdout_before->objective)
        << ", tuned " << fmt(r.holdout_after->objective) << ", formula " << fmt(r.holdout_formula->objective) << "\n";
    y << "# use: `include: tuned.yaml` in a scenario; applies to every `" << o.filter << "` in its filters\n";
    y << bench::tuned_yaml(o.filter, best.tuning, space);
    write_text_file(out.file("tuned.yaml"), y.str());
  }
  // tune.json: settings, start / tuned / formula per variant, held out, every evaluation.
  {
    Json j = Json::object();
    j["command"] = cmd;
    j["filter"] = o.filter;
    j["objective"] = bench::objective_name(o.objective);
    j["parameters"] = Json::array();
    for (const auto& k : space.keys) j["parameters"].push_back(k);
    j["log_bounds"] = Json::array_of(std::vector<double>{space.lower_log, space.upper_log});
    j["runs_per_variant"] = problem.runs();
    j["budget"] = o.budget;
    j["seed"] = o.seed;
    j["step"] = o.sigma0;
    j["consistency_weight"] = o.consistency_weight;
    j["search_variants"] = Json::array();
    for (const auto& l : problem.search_labels()) j["search_variants"].push_back(l);
    j["holdout_variants"] = Json::array();
    for (const auto& l : problem.holdout_labels()) j["holdout_variants"].push_back(l);
    auto point = [&](const NoiseTuning& t, const bench::CandidateScore& s, int index) {
      Json p = score_json(s, true);
      p["tuning"] = tuning_json(space, t);
      if (index >= 0) p["evaluation"] = index;
      return p;
    };
    j["start"] = point(start.tuning, start.score, start.index);
    j["tuned"] = point(best.tuning, best.score, best.index);
    j["formula"] = point(NoiseTuning{}, r.formula, -1);
    if (r.holdout_after) {
      Json h = Json::object();
      h["start"] = score_json(*r.holdout_before, true);
      h["tuned"] = score_json(*r.holdout_after, true);
      h["formula"] = score_json(*r.holdout_formula, true);
      j["holdout"] = h;
    }
    Json evs = Json::array();
    for (const auto& e : r.evaluations) {
      Json ej = score_json(e.score, false);
      ej["index"] = e.index;
      ej["generation"] = e.generation;
      ej["restart"] = e.restart;
      ej["params"] = tuning_json(space, e.tuning);
      evs.push_back(ej);
    }
    j["evaluations"] = evs;
    j["generations"] = r.generations;
    j["restarts"] = r.restarts;
    j["physics_s"] = problem.physics_s();
    j["wall_s"] = r.wall_s;
    write_text_file(out.file("tune.json"), j.dump() + "\n");
  }
  // tune.png: every evaluation's objective and the best so far, against the evaluation index.
  if (!args.flag("no-plots")) {
    std::vector<double> idx, f, best_so_far;
    double b = std::numeric_limits<double>::infinity();
    for (const auto& e : r.evaluations) {
      idx.push_back(e.index);
      const double v = e.score.objective;
      f.push_back(std::isfinite(v) ? v : std::nan(""));
      if (std::isfinite(v)) b = std::min(b, v);
      best_so_far.push_back(std::isfinite(b) ? b : std::nan(""));
    }
    plot::Figure fig(1000, 600);
    fig.title("otsimu tune " + o.filter + ": objective per evaluation");
    plot::Axes& ax = fig.axes();
    ax.scatter(idx, f, "evaluation", plot::ScatterStyle{plot::cycle_color(0), plot::Marker::kCircle, 6, 0.6});
    ax.line(idx, best_so_far, "best so far", plot::LineStyle{plot::cycle_color(1), 2.5});
    if (std::isfinite(r.formula.objective) && r.formula.objective > 0)
      ax.hline(r.formula.objective, "formula (every scale 1)", plot::LineStyle{plot::Color::rgb(0x444444), 1.5, plot::Dash::kDashed});
    ax.xlabel("evaluation").ylabel(std::string("objective (") + bench::objective_name(o.objective) + " + NEES penalty)").grid().log_y();
    fig.save_png(out.file("tune.png"));
  }
  if (interrupted()) throw Interrupted{};  // a signal (also SIGPIPE, SIGHUP): the staged files are dropped
  out.commit();

  // The table.
  std::ostringstream t;
  t << "\notsimu tune " << o.filter << ": objective " << bench::objective_name(o.objective) << " + consistency, "
    << r.evaluations.size() << " evaluations (" << r.generations << " generations, " << r.restarts << " restarts), "
    << problem.runs() << " runs per variant, " << fmt(r.wall_s, "%.1f") << " s\n\n";
  t << pad("parameter", 24) << lpad("start", 12) << lpad("tuned", 12) << "\n";
  const Json ts = tuning_json(space, start.tuning), tb = tuning_json(space, best.tuning);
  for (const auto& k : space.keys)
    t << pad(k, 24) << lpad(fmt(ts.at(k).as_double()), 12) << lpad(fmt(tb.at(k).as_double()), 12) << "\n";
  t << "\n" << pad("variant", 34) << pad("role", 10) << lpad("start", 10) << lpad("tuned", 10) << lpad("formula", 10)
    << "   NEES tuned (start/end/bias)  band\n";
  auto rows = [&](const bench::CandidateScore& a, const bench::CandidateScore& b, const bench::CandidateScore& c,
                  const char* role) {
    for (std::size_t i = 0; i < b.variants.size(); ++i) {
      const auto& v = b.variants[i];
      t << pad(v.label, 34) << pad(role, 10) << lpad(fmt(a.variants[i].value), 10) << lpad(fmt(v.value), 10)
        << lpad(fmt(c.variants[i].value), 10) << "   " << pad(nees_text(v), 29) << "[" << fmt(v.nees_band.lower, "%.2f")
        << ", " << fmt(v.nees_band.upper, "%.2f") << "]\n";
    }
  };
  rows(start.score, best.score, r.formula, "search");
  if (r.holdout_after) rows(*r.holdout_before, *r.holdout_after, *r.holdout_formula, "held out");
  t << pad("objective (mean over search)", 44) << lpad(fmt(start.score.objective), 10) << lpad(fmt(best.score.objective), 10)
    << lpad(fmt(r.formula.objective), 10) << "\n";
  if (r.holdout_after)
    t << pad("objective (mean over held out)", 44) << lpad(fmt(r.holdout_before->objective), 10)
      << lpad(fmt(r.holdout_after->objective), 10) << lpad(fmt(r.holdout_formula->objective), 10) << "\n";
  const char* term = o.objective == bench::TuneObjective::kDivergence ? "RMS divergence rate / bias floor"
                     : o.objective == bench::TuneObjective::kRms      ? "visible RMS error / OTS RMS error"
                     : o.objective == bench::TuneObjective::kNees     ? "mean |ln(NEES / 3)|"
                                                                      : "divergence + rms + nees terms";
  t << "objective per variant = " << term << " + " << fmt(o.consistency_weight)
    << " x the log distance of the mean NEES outside its 95 % band (! marks one outside);\n"
       "formula = every scale 1, the covariances derived from the sensor parameters.\n";
  std::cout << t.str() << std::flush;
  if (!quiet) std::cerr << "wrote " << out.committed_files().size() << " files to " << out.out().string() << "\n";
  return kExitOk;
}

}  // namespace otsimu::cli
