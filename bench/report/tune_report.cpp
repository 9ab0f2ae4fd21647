#include "bench/report/tune_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "bench/report/plot.hpp"

namespace otsimu::bench {
namespace {

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// %.4g (or %.{prec}f), "inf" and "-" for what is not a number.
std::string num(double x, int fixed_prec = -1) {
  if (!std::isfinite(x)) return std::isinf(x) ? "inf" : "-";
  return fixed_prec < 0 ? fmt::format("{:.4g}", x) : fmt::format("{:.{}f}", x, fixed_prec);
}

Json tuning_json(const ParameterSpace& space, const NoiseTuning& t) {
  Json j = Json::object();
  for (const std::string& k : space.keys)
    for (const NoiseTuningKey& nk : noise_tuning_keys())
      if (k == nk.name) j[k] = nk.of(t);
  return j;
}

Json variant_json(const VariantScore& v, bool full) {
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
  nees["band95"] = Json(std::vector<double>{v.nees_band.lower, v.nees_band.upper});
  j["nees"] = nees;
  Json nis = Json::object();
  nis["mean"] = v.nis_mean;
  nis["dof"] = v.nis_dof;
  j["nis"] = nis;
  return j;
}

Json score_json(const CandidateScore& s, bool full) {
  Json j = Json::object();
  j["objective"] = s.objective;
  Json vs = Json::array();
  for (const auto& v : s.variants) vs.push_back(variant_json(v, full));
  j["variants"] = vs;
  return j;
}

bool in_band(const VariantScore& v) {
  for (double m : {v.nees_theta_start, v.nees_theta_end, v.nees_bias_start})
    if (!(m >= v.nees_band.lower && m <= v.nees_band.upper)) return false;
  return true;
}

std::string nees_text(const VariantScore& v) {
  return num(v.nees_theta_start, 2) + "/" + num(v.nees_theta_end, 2) + "/" + num(v.nees_bias_start, 2) +
         (in_band(v) ? "" : " !");
}

// The rows of one role (search or held out): start, tuned, formula and the tuned NEES per variant.
std::string variant_rows(const CandidateScore& a, const CandidateScore& b, const CandidateScore& c, const char* role) {
  std::string t;
  for (std::size_t i = 0; i < b.variants.size(); ++i) {
    const auto& v = b.variants[i];
    t += fmt::format("{:<34}{:<10}{:>10}{:>10}{:>10}   {:<29}[{}, {}]\n", v.label, role, num(a.variants[i].value),
                     num(v.value), num(c.variants[i].value), nees_text(v), num(v.nees_band.lower, 2),
                     num(v.nees_band.upper, 2));
  }
  return t;
}

}  // namespace

std::string tune_progress_line(const std::string& filter, int done, int budget, double best) {
  return fmt::format("tune {}: {}/{} evaluations, best objective {}\n", filter, done, budget, num(best));
}

std::string tuned_yaml(const TuneProblem& problem, const TuneResult& r, const std::string& command) {
  const TuneOptions& o = problem.options();
  const TuneEvaluation& start = r.start();
  const TuneEvaluation& best = r.best_evaluation();
  std::string y;
  y += fmt::format("# otsimu tune: noise scales of the `{}` filter (variance multipliers on the covariances derived by "
                   "formula; 1 = derived)\n",
                   o.filter);
  y += fmt::format("# command: {}\n", command);
  y += fmt::format("# objective {} (+ NEES consistency), mean over {} search variants, {} runs each: start {}, tuned {}, "
                   "formula {}\n",
                   objective_name(o.objective), problem.search_labels().size(), problem.runs(),
                   num(start.score.objective), num(best.score.objective), num(r.formula.objective));
  if (r.holdout_after)
    y += fmt::format("# held out ({}): start {}, tuned {}, formula {}\n", join(problem.holdout_labels()),
                     num(r.holdout_before->objective), num(r.holdout_after->objective),
                     num(r.holdout_formula->objective));
  y += fmt::format("# use: `include: tuned.yaml` in a scenario; applies to every `{}` in its filters\n", o.filter);
  return y + bench::tuned_yaml(o.filter, best.tuning, problem.space());
}

Json tune_json(const TuneProblem& problem, const TuneResult& r, const std::string& command) {
  const TuneOptions& o = problem.options();
  const ParameterSpace& space = problem.space();
  const TuneEvaluation& start = r.start();
  const TuneEvaluation& best = r.best_evaluation();
  Json j = Json::object();
  j["command"] = command;
  j["filter"] = o.filter;
  j["objective"] = objective_name(o.objective);
  j["parameters"] = Json::array();
  for (const auto& k : space.keys) j["parameters"].push_back(k);
  j["log_bounds"] = Json(std::vector<double>{space.lower_log, space.upper_log});
  j["runs_per_variant"] = problem.runs();
  j["budget"] = o.budget;
  j["seed"] = o.seed;
  j["step"] = o.sigma0;
  j["consistency_weight"] = o.consistency_weight;
  j["search_variants"] = Json::array();
  for (const auto& l : problem.search_labels()) j["search_variants"].push_back(l);
  j["holdout_variants"] = Json::array();
  for (const auto& l : problem.holdout_labels()) j["holdout_variants"].push_back(l);
  auto point = [&](const NoiseTuning& t, const CandidateScore& s, int index) {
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
  return j;
}

void plot_tune(const TuneProblem& problem, const TuneResult& r, const std::filesystem::path& path,
               plot::FigureFormat format) {
  const TuneOptions& o = problem.options();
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
  ax.xlabel("evaluation").ylabel(std::string("objective (") + objective_name(o.objective) + " + NEES penalty)").grid().log_y();
  fig.save(path, format);
}

std::string tune_table(const TuneProblem& problem, const TuneResult& r) {
  const TuneOptions& o = problem.options();
  const ParameterSpace& space = problem.space();
  const TuneEvaluation& start = r.start();
  const TuneEvaluation& best = r.best_evaluation();
  std::string t;
  t += fmt::format("\notsimu tune {}: objective {} + consistency, {} evaluations ({} generations, {} restarts), {} runs "
                   "per variant, {} s\n\n",
                   o.filter, objective_name(o.objective), r.evaluations.size(), r.generations, r.restarts,
                   problem.runs(), num(r.wall_s, 1));
  t += fmt::format("{:<24}{:>12}{:>12}\n", "parameter", "start", "tuned");
  const Json ts = tuning_json(space, start.tuning), tb = tuning_json(space, best.tuning);
  for (const auto& k : space.keys)
    t += fmt::format("{:<24}{:>12}{:>12}\n", k, num(ts.at(k).get<double>()), num(tb.at(k).get<double>()));
  t += fmt::format("\n{:<34}{:<10}{:>10}{:>10}{:>10}   NEES tuned (start/end/bias)  band\n", "variant", "role", "start",
                   "tuned", "formula");
  t += variant_rows(start.score, best.score, r.formula, "search");
  if (r.holdout_after) t += variant_rows(*r.holdout_before, *r.holdout_after, *r.holdout_formula, "held out");
  t += fmt::format("{:<44}{:>10}{:>10}{:>10}\n", "objective (mean over search)", num(start.score.objective),
                   num(best.score.objective), num(r.formula.objective));
  if (r.holdout_after)
    t += fmt::format("{:<44}{:>10}{:>10}{:>10}\n", "objective (mean over held out)", num(r.holdout_before->objective),
                     num(r.holdout_after->objective), num(r.holdout_formula->objective));
  const char* term = o.objective == TuneObjective::kDivergence ? "RMS divergence rate / bias floor"
                     : o.objective == TuneObjective::kRms      ? "visible RMS error / OTS RMS error"
                     : o.objective == TuneObjective::kNees     ? "mean |ln(NEES / 3)|"
                                                               : "divergence + rms + nees terms";
  t += fmt::format("objective per variant = {} + {} x the log distance of the mean NEES outside its 95 % band (! marks "
                   "one outside);\nformula = every scale 1, the covariances derived from the sensor parameters.\n",
                   term, num(o.consistency_weight));
  return t;
}

}  // namespace otsimu::bench
