#pragma once
// `otsimu tune`: searches a filter's noise tuning (the variance multipliers of NoiseTuning) so
// that it diverges least through occlusion over several scenario variants at once, without
// buying a small error with an overconfident filter. Library only: no printing, no exit.
//
// Parameters. x_i = ln(scale_i) for the chosen NoiseTuning keys (scenario.hpp's
// noise_tuning_keys), searched inside [ln 1e-6, ln 1e6]; the start is the scenarios' own tuning
// (1 = the covariances derived by formula). Log space because the scales are ratios: 10x too large
// and 10x too small are equally wrong, and a step means the same thing at any magnitude.
//
// Objective, lower is better. For a candidate tuning and each search variant v, the tuned filter
// runs alone on Monte Carlo runs 0..N-1 of v (common random numbers: every candidate sees the
// same sensor noise, so differences between candidates are not noise), and
//
//   J(x) = (1 / V) sum_v [ T_v(x) + P_v(x) ]
//
// with the term T_v chosen by `objective` (each dimensionless, about 1 or 0 at best, so that
// variants weigh equally whatever their absolute figures):
//   divergence  RMS over runs of the divergence rate / the bias estimation floor of v
//               (bias_floor_deg_s after the accumulation time: the best 1-sigma |bias error|)
//   rms         RMS over runs of the fused visible-phase error / the OTS's own predicted RMS
//               error sqrt(trace Sigma_theta) (what the filter improves on)
//   nees        (1/3) sum_s |ln(m_s / 3)| over the three NEES statistics s below (0 = consistent)
//   weighted    divergence + rms + nees (the sum of the three terms above)
// and the consistency penalty, always added:
//   P_v = w_c * sum_s d_s,   d_s = max(0, ln(m_s / upper), ln(lower / m_s))
// where m_s is the mean over the N runs of one NEES statistic of the 3-dof errors (orientation at
// the occlusion start, orientation at its end, gyro bias at its start) and [lower, upper] the
// two-sided 95 % band of a mean of N chi-square(3) values (metrics::chi_square_mean_band). d_s is
// the distance outside the band in log units (0 inside), so an e-fold of overconfidence costs w_c
// (default 10: ten times a filter's whole distance from the floor). A run whose metrics are not
// finite (a filter that never initialised or failed) makes J = +infinity.
//
// Optimiser: CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial", 2016, the default
// parameters of its table 1) with population lambda = 4 + floor(3 ln n), initial step sigma0 in ln
// units, candidates clamped into the box (and the clamped point is what the update sees), and
// IPOP restarts (from the best point so far, population doubled) when the step size has collapsed
// below 1e-3 ln units or its covariance has become ill-conditioned (largest / smallest axis
// beyond 1e7). Evaluation 0 is the start; the search stops after `budget` evaluations.
// The best evaluation (lowest J on the common runs) is the result. Random numbers come from a
// seeded xoshiro generator and every run is indexed, so the result is identical for any thread
// count and reproducible for a seed.
//
// Held-out variants are not searched; their J at the start and at the result is reported, as a
// check that the tuning did not fit the search runs' noise.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bench/eval/metrics.hpp"
#include "bench/eval/runner.hpp"
#include "bench/scenario/scenario.hpp"

namespace otsimu::bench {

enum class TuneObjective { kDivergence, kRms, kNees, kWeighted };
const char* objective_name(TuneObjective o);  // "divergence", ...
// Throws std::invalid_argument listing the valid names.
TuneObjective parse_objective(const std::string& name);

// The searched NoiseTuning keys and the box of x = ln(scale).
struct ParameterSpace {
  std::vector<std::string> keys;  // in the order of x
  double lower_log = -13.815510557964274;  // ln(1e-6)
  double upper_log = 13.815510557964274;   // ln(1e6)

  // `base` with scale_i = exp(x_i) for every searched key.
  NoiseTuning apply(const NoiseTuning& base, const Eigen::VectorXd& x) const;
  // ln(scale_i) of `tuning`'s searched keys.
  Eigen::VectorXd to_log(const NoiseTuning& tuning) const;
};

// The keys searched when none are given: those every filter uses (gyro white noise, gyro bias
// random walk, OTS orientation noise).
std::vector<std::string> default_tuning_keys();
// Throws std::invalid_argument for an unknown or repeated key, naming it and listing the valid
// ones; an empty list gives default_tuning_keys().
ParameterSpace make_parameter_space(const std::vector<std::string>& keys);
// tuned.yaml's body, `tuning: {<filter>: {<key>: scale}}` with the searched keys (in
// NoiseTuning::Serialize's order), numbers that read back exactly: what a scenario's top-level
// `tuning:` reads.
std::string tuned_yaml(const std::string& filter, const NoiseTuning& tuning, const ParameterSpace& space);

// ----- the optimiser, on any batch objective ------------------------------------------------

struct CmaesOptions {
  int budget = 150;         // objective evaluations, the start included (>= 1)
  int population = 0;       // 0: 4 + floor(3 ln n)
  double sigma0 = 1.5;      // initial step [ln units]
  double lower = -1e300, upper = 1e300;  // box, per coordinate
  std::uint64_t seed = 1;
  double restart_sigma = 1e-3;  // a step below this (times the largest axis of C) restarts
  int max_restarts = 4;
};

struct CmaesEvaluation {
  Eigen::VectorXd x;
  double f = 0.0;
  int generation = 0;  // 0: the start point
  int restart = 0;
};

struct CmaesResult {
  std::vector<CmaesEvaluation> evaluations;  // in order; [0] is the start
  std::size_t best = 0;                      // index of the lowest f (the first of ties)
  int generations = 0;
  int restarts = 0;
  bool stopped = false;                      // the batch objective asked to stop
};

// Evaluates a batch of points; returns one value per point (NaN or +inf rank last), or nullopt to
// stop the search (e.g. Ctrl-C).
using BatchObjective = std::function<std::optional<std::vector<double>>(const std::vector<Eigen::VectorXd>&)>;

// Minimises f from x0 (evaluated first). Throws std::invalid_argument for budget < 1, an empty x0,
// sigma0 <= 0 or an x0 outside the box.
CmaesResult minimise_cmaes(const BatchObjective& f, const Eigen::VectorXd& x0, const CmaesOptions& options);

// ----- the tuning problem ------------------------------------------------------------------

struct TuneOptions {
  std::string filter;                // must be in every variant's filters
  std::vector<std::string> params;   // empty: default_tuning_keys()
  TuneObjective objective = TuneObjective::kDivergence;
  int budget = 150;                  // objective evaluations (>= 1)
  int runs = 16;                     // Monte Carlo runs per variant; 0: each scenario's `runs`
  int threads = 1;
  std::uint64_t seed = 1;            // the optimiser's
  double sigma0 = 1.5;               // CMA-ES initial step [ln units]
  double consistency_weight = 10.0;  // w_c
  // Called after each generation with (evaluations done, budget, best J so far); serialised.
  std::function<void(int, int, double)> progress;
  std::function<bool()> stop;        // polled between runs
};

// One variant's share of J for one candidate.
struct VariantScore {
  std::string label;          // "scenario / variant label"
  double term = 0.0;          // T_v
  double penalty = 0.0;       // P_v
  double value = 0.0;         // T_v + P_v (+inf when a run failed)
  double divergence_rms_deg_s = 0.0;
  double divergence_ratio = 0.0;   // / floor
  double rms_visible_deg = 0.0;
  double rms_ratio = 0.0;          // / OTS predicted RMS
  double nees_theta_start = 0.0;   // means over runs
  double nees_theta_end = 0.0;
  double nees_bias_start = 0.0;
  double nis_mean = 0.0;           // over every OTS update of every run (reported, not scored)
  int nis_dof = 0;
  metrics::Band nees_band;         // 95 % band of the mean of N chi2(3)
  double floor_deg_s = 0.0;
  double ots_rms_deg = 0.0;
};

struct CandidateScore {
  double objective = 0.0;  // J: mean of the variants' values
  std::vector<VariantScore> variants;
};

// Variants prepared once (the MuJoCo truth is the expensive part) and evaluated for any tuning.
class TuneProblem {
 public:
  // `search` and `holdout` are variants (load_scenario output, any files). Throws
  // std::invalid_argument when the filter is not in a variant's filters, a variant is not a
  // tracking experiment, it has no accumulation time (no floor), or `search` is empty.
  TuneProblem(std::vector<Scenario> search, std::vector<Scenario> holdout, const TuneOptions& options);

  // J of each tuning on the search (or the held-out) variants, all runs of all candidates in one
  // parallel batch; nullopt when stop() turned true.
  std::optional<std::vector<CandidateScore>> evaluate(const std::vector<NoiseTuning>& tunings, bool holdout = false) const;

  // The filter's tuning as the scenarios give it (the first search variant's): the start.
  const NoiseTuning& start_tuning() const { return start_; }
  const ParameterSpace& space() const { return space_; }
  const TuneOptions& options() const { return options_; }
  std::vector<std::string> search_labels() const;
  std::vector<std::string> holdout_labels() const;
  int runs() const { return runs_; }
  double physics_s() const { return physics_s_; }

 private:
  struct Prepared {
    Scenario scenario;  // only the tuned filter
    VariantSetup setup;
    // The Monte Carlo runs every candidate is scored on (common random numbers): sensor streams
    // and calibration simulated once, each candidate then only runs its filter on them.
    std::vector<PreparedRun> runs;
    double floor_deg_s = 0.0;
    double ots_rms_deg = 0.0;
  };
  std::optional<std::vector<CandidateScore>> evaluate_on(const std::vector<Prepared>& variants,
                                                         const std::vector<NoiseTuning>& tunings) const;
  TuneOptions options_;
  ParameterSpace space_;
  NoiseTuning start_;
  std::vector<Prepared> search_, holdout_;
  int runs_ = 0;
  double physics_s_ = 0.0;
  bool prepared_ = false;  // every (variant, run) prepared (false: stop() interrupted it)
};

struct TuneEvaluation {
  int index = 0;
  int generation = 0;
  int restart = 0;
  NoiseTuning tuning;
  Eigen::VectorXd x_log;
  CandidateScore score;
};

struct TuneResult {
  std::vector<TuneEvaluation> evaluations;  // [0] is the start
  std::size_t best = 0;
  CandidateScore formula;                   // every scale 1: the covariances derived by formula
  std::optional<CandidateScore> holdout_before, holdout_after, holdout_formula;
  int generations = 0;
  int restarts = 0;
  bool interrupted = false;
  double wall_s = 0.0;

  const TuneEvaluation& start() const { return evaluations.front(); }
  const TuneEvaluation& best_evaluation() const { return evaluations[best]; }
};

// Runs the search. Throws std::invalid_argument for a budget < 1.
TuneResult tune(const TuneProblem& problem);

// Which variant is held out: "" = the last one when there are 2 or more (none otherwise),
// "none" = none, else the variant whose label (or "scenario/label") matches. Returns its index in
// `variants`, or nullopt. Throws std::invalid_argument for a label that matches none or several,
// listing the labels.
std::optional<std::size_t> choose_holdout(const std::vector<Scenario>& variants, const std::string& spec);

// "scenario / label" (or the name when the file has no variants).
std::string variant_name(const Scenario& s);

}  // namespace otsimu::bench
