#include "bench/studies/tune.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "bench/io/did_you_mean.hpp"
#include "bench/scenario/archive.hpp"
#include "sim/sensors/rng.hpp"

namespace otsimu::bench {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

std::vector<std::string> all_tuning_key_names() {
  std::vector<std::string> out;
  for (const NoiseTuningKey& k : noise_tuning_keys()) out.emplace_back(k.name);
  return out;
}

const NoiseTuningKey* field_of(const std::string& key) {
  for (const NoiseTuningKey& k : noise_tuning_keys())
    if (key == k.name) return &k;
  return nullptr;
}

// NaN ranks after everything (CMA-ES needs only the order of the values).
double rank_value(double f) { return std::isnan(f) ? kInf : f; }

// Distance of m outside [lo, hi] in log units: max(0, ln(m / hi), ln(lo / m)); +inf when m is
// not a positive finite number.
double log_distance_outside(double m, const metrics::Band& band) {
  if (!(m > 0) || !std::isfinite(m)) return kInf;
  return std::max({0.0, std::log(m / band.upper), std::log(band.lower / m)});
}

}  // namespace

const char* objective_name(TuneObjective o) {
  switch (o) {
    case TuneObjective::kDivergence: return "divergence";
    case TuneObjective::kRms: return "rms";
    case TuneObjective::kNees: return "nees";
    case TuneObjective::kWeighted: return "weighted";
  }
  return "?";
}

TuneObjective parse_objective(const std::string& name) {
  for (TuneObjective o : {TuneObjective::kDivergence, TuneObjective::kRms, TuneObjective::kNees, TuneObjective::kWeighted})
    if (name == objective_name(o)) return o;
  throw std::invalid_argument("unknown objective '" + name + "'; known: divergence, rms, nees, weighted");
}

NoiseTuning ParameterSpace::apply(const NoiseTuning& base, const Eigen::VectorXd& x) const {
  if (x.size() != static_cast<Eigen::Index>(keys.size()))
    throw std::invalid_argument("ParameterSpace::apply: " + std::to_string(x.size()) + " values for " +
                                std::to_string(keys.size()) + " keys");
  NoiseTuning t = base;
  for (std::size_t i = 0; i < keys.size(); ++i) field_of(keys[i])->of(t) = std::exp(x[static_cast<Eigen::Index>(i)]);
  return t;
}

Eigen::VectorXd ParameterSpace::to_log(const NoiseTuning& tuning) const {
  Eigen::VectorXd x(static_cast<Eigen::Index>(keys.size()));
  for (std::size_t i = 0; i < keys.size(); ++i) x[static_cast<Eigen::Index>(i)] = std::log(field_of(keys[i])->of(tuning));
  return x;
}

std::vector<std::string> default_tuning_keys() {
  return {"gyro_noise_scale", "gyro_bias_rw_scale", "ots_orientation_scale"};
}

std::string tuned_yaml(const std::string& filter, const NoiseTuning& tuning, const ParameterSpace& space) {
  const auto searched = [](std::string_view key, const void* keys) {
    const auto& k = *static_cast<const std::vector<std::string>*>(keys);
    return std::find(k.begin(), k.end(), key) != k.end();
  };
  NoiseTuning t = tuning;
  YamlWriteArchive y(0, searched, &space.keys);
  y.VisitMap("tuning", [&](YamlWriteArchive* a) { a->VisitMap(filter, [&](YamlWriteArchive* f) { t.Serialize(f); }); });
  return y.str();
}

ParameterSpace make_parameter_space(const std::vector<std::string>& keys) {
  ParameterSpace space;
  space.keys = keys.empty() ? default_tuning_keys() : keys;
  for (std::size_t i = 0; i < space.keys.size(); ++i) {
    const std::string& k = space.keys[i];
    if (!field_of(k)) {
      const std::vector<std::string> valid = all_tuning_key_names();
      const auto hint = cli::closest_match(k, valid);
      throw std::invalid_argument("unknown tuning parameter '" + k + "'" +
                                  (hint ? "; did you mean '" + *hint + "'?" : "") + " (valid: " + join(valid) + ")");
    }
    for (std::size_t j = 0; j < i; ++j)
      if (space.keys[j] == k) throw std::invalid_argument("tuning parameter '" + k + "' is given twice");
  }
  return space;
}

// ----- CMA-ES -----------------------------------------------------------------------------

CmaesResult minimise_cmaes(const BatchObjective& f, const Eigen::VectorXd& x0, const CmaesOptions& o) {
  using Eigen::MatrixXd;
  using Eigen::VectorXd;
  if (o.budget < 1) throw std::invalid_argument("the budget must be at least 1 objective evaluation, got " + std::to_string(o.budget));
  if (x0.size() == 0) throw std::invalid_argument("CMA-ES needs at least one parameter");
  if (!(o.sigma0 > 0)) throw std::invalid_argument("CMA-ES: sigma0 must be > 0, got " + std::to_string(o.sigma0));
  if ((x0.array() < o.lower).any() || (x0.array() > o.upper).any())
    throw std::invalid_argument("CMA-ES: the start point lies outside the box");
  const auto n = static_cast<int>(x0.size());
  const double dn = n;
  Rng rng = Rng::for_stream(o.seed, 0, "tune.cmaes");
  auto clamp = [&](const VectorXd& x) -> VectorXd { return x.cwiseMax(o.lower).cwiseMin(o.upper); };

  CmaesResult res;
  auto record = [&](const std::vector<VectorXd>& xs, const std::vector<double>& fs, int generation, int restart) {
    for (std::size_t k = 0; k < xs.size(); ++k) res.evaluations.push_back({xs[k], fs[k], generation, restart});
  };
  auto best_so_far = [&] {
    std::size_t b = 0;
    for (std::size_t k = 1; k < res.evaluations.size(); ++k)
      if (rank_value(res.evaluations[k].f) < rank_value(res.evaluations[b].f)) b = k;
    return b;
  };

  const auto f0 = f({x0});
  if (!f0) {
    res.stopped = true;
    return res;
  }
  record({x0}, *f0, 0, 0);
  int evals = 1;
  const int lambda0 = o.population > 0 ? o.population : 4 + static_cast<int>(std::floor(3.0 * std::log(dn)));
  // E||N(0, I)||, the tutorial's approximation.
  const double chi_n = std::sqrt(dn) * (1.0 - 1.0 / (4.0 * dn) + 1.0 / (21.0 * dn * dn));

  for (int restart = 0; evals < o.budget; ++restart) {
    // Strategy parameters (tutorial, table 1) for this run's population.
    const int lambda = lambda0 << restart;
    const int mu = lambda / 2;
    VectorXd w(mu);
    for (int i = 0; i < mu; ++i) w[i] = std::log(mu + 0.5) - std::log(i + 1.0);
    w /= w.sum();
    const double mueff = 1.0 / w.squaredNorm();
    const double cs = (mueff + 2.0) / (dn + mueff + 5.0);
    const double ds = 1.0 + 2.0 * std::max(0.0, std::sqrt((mueff - 1.0) / (dn + 1.0)) - 1.0) + cs;
    const double cc = (4.0 + mueff / dn) / (dn + 4.0 + 2.0 * mueff / dn);
    const double c1 = 2.0 / ((dn + 1.3) * (dn + 1.3) + mueff);
    const double cmu = std::min(1.0 - c1, 2.0 * (mueff - 2.0 + 1.0 / mueff) / ((dn + 2.0) * (dn + 2.0) + mueff));

    VectorXd m = restart == 0 ? x0 : res.evaluations[best_so_far()].x;
    double sigma = o.sigma0;
    MatrixXd C = MatrixXd::Identity(n, n), B = MatrixXd::Identity(n, n);
    VectorXd D = VectorXd::Ones(n), pc = VectorXd::Zero(n), ps = VectorXd::Zero(n);
    bool collapsed = false;
    for (int g = 1; evals < o.budget; ++g) {
      // Sample x_k = m + sigma B D z_k, z_k ~ N(0, I); clamped into the box, and the step the
      // update sees is the clamped one (y_k = (x_k - m) / sigma).
      const int count = std::min(lambda, o.budget - evals);
      std::vector<VectorXd> xs(static_cast<std::size_t>(count)), ys(static_cast<std::size_t>(count));
      for (int k = 0; k < count; ++k) {
        VectorXd z(n);
        for (int i = 0; i < n; ++i) z[i] = rng.normal();
        const VectorXd x = clamp(m + sigma * (B * D.asDiagonal() * z));
        xs[static_cast<std::size_t>(k)] = x;
        ys[static_cast<std::size_t>(k)] = (x - m) / sigma;
      }
      const auto fs = f(xs);
      if (!fs) {
        res.stopped = true;
        break;
      }
      ++res.generations;
      record(xs, *fs, res.generations, restart);
      evals += count;
      if (count < lambda) break;  // the budget ended inside this generation

      std::vector<int> order(static_cast<std::size_t>(count));
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return rank_value((*fs)[static_cast<std::size_t>(a)]) < rank_value((*fs)[static_cast<std::size_t>(b)]); });
      // Mean: m' = m + sigma y_w, y_w = sum_i w_i y_i:lambda.
      VectorXd yw = VectorXd::Zero(n);
      for (int i = 0; i < mu; ++i) yw += w[i] * ys[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])];
      m += sigma * yw;
      // Step-size path: p_s = (1 - c_s) p_s + sqrt(c_s (2 - c_s) mu_eff) C^-1/2 y_w.
      const MatrixXd C_inv_sqrt = B * D.cwiseInverse().asDiagonal() * B.transpose();
      ps = (1.0 - cs) * ps + std::sqrt(cs * (2.0 - cs) * mueff) * (C_inv_sqrt * yw);
      // h_sigma stalls the rank-one update while p_s is long (a fast-moving mean).
      const double ps_norm = ps.norm();
      const bool hs = ps_norm / std::sqrt(1.0 - std::pow(1.0 - cs, 2.0 * g)) / chi_n < 1.4 + 2.0 / (dn + 1.0);
      pc = (1.0 - cc) * pc + (hs ? std::sqrt(cc * (2.0 - cc) * mueff) : 0.0) * yw;
      // C = (1 - c1 - cmu + (1 - h) c1 cc (2 - cc)) C + c1 pc pc^T + cmu sum_i w_i y_i y_i^T.
      MatrixXd rank_mu = MatrixXd::Zero(n, n);
      for (int i = 0; i < mu; ++i) {
        const VectorXd& y = ys[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])];
        rank_mu += w[i] * y * y.transpose();
      }
      C = (1.0 - c1 - cmu + (hs ? 0.0 : c1 * cc * (2.0 - cc))) * C + c1 * pc * pc.transpose() + cmu * rank_mu;
      // sigma = sigma exp((c_s / d_s) (||p_s|| / E||N(0, I)|| - 1)), kept below the box's width.
      sigma *= std::exp((cs / ds) * (ps_norm / chi_n - 1.0));
      if (std::isfinite(o.upper - o.lower)) sigma = std::min(sigma, o.upper - o.lower);
      C = 0.5 * (C + C.transpose());
      const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(C);
      B = eig.eigenvectors();
      D = eig.eigenvalues().cwiseMax(1e-300).cwiseSqrt();
      if (sigma * D.maxCoeff() < o.restart_sigma || D.maxCoeff() > 1e7 * D.minCoeff()) {
        collapsed = true;
        break;
      }
    }
    if (res.stopped || !collapsed || restart >= o.max_restarts) break;
    res.restarts = restart + 1;
  }
  res.best = best_so_far();
  return res;
}

// ----- the tuning problem -----------------------------------------------------------------

std::string variant_name(const Scenario& s) { return s.variant_count > 1 ? s.name + " / " + s.label : s.name; }

TuneProblem::TuneProblem(std::vector<Scenario> search, std::vector<Scenario> holdout, const TuneOptions& options)
    : options_(options), space_(make_parameter_space(options.params)) {
  if (search.empty()) throw std::invalid_argument("tune: no variant left to search (all are held out)");
  if (options_.threads < 1) throw std::invalid_argument("tune: threads must be >= 1");
  if (options_.runs < 0) throw std::invalid_argument("tune: runs must be >= 0");
  if (!(options_.consistency_weight >= 0)) throw std::invalid_argument("tune: the consistency weight must be >= 0");
  if (!(options_.sigma0 > 0)) throw std::invalid_argument("tune: the initial step must be > 0");
  // Every variant is checked before any is prepared (the MuJoCo truth is the slow part).
  for (std::vector<Scenario>* list : {&search, &holdout})
    for (Scenario& s : *list) {
      const std::string where = variant_name(s) + " (" + s.file.string() + ")";
      if (s.experiment != Experiment::kTracking)
        throw std::invalid_argument("tune: " + where + " is a calibration experiment; tuning needs tracking scenarios");
      auto it = std::find_if(s.filters.begin(), s.filters.end(), [&](const FilterSpec& f) { return f.name == options_.filter; });
      if (it == s.filters.end()) {
        std::vector<std::string> names;
        for (const auto& f : s.filters) names.push_back(f.name);
        throw std::invalid_argument("tune: filter '" + options_.filter + "' is not in the filters of " + where +
                                    " (" + join(names) + ")");
      }
      // Only the tuned filter runs: the others do not change with its tuning.
      const FilterSpec spec = *it;
      s.filters = {spec};
    }
  auto prepare = [&](std::vector<Scenario>& in, std::vector<Prepared>& out) {
    const VariantSetup* previous = nullptr;
    for (Scenario& s : in) {
      const std::string where = variant_name(s) + " (" + s.file.string() + ")";
      Prepared p;
      p.setup = prepare_variant(s, previous);
      p.floor_deg_s = bias_floor_deg_s(s, p.setup, s.occlusion.accumulate_s);
      if (!(p.floor_deg_s > 0) || !std::isfinite(p.floor_deg_s))
        throw std::invalid_argument("tune: " + where + " has no visible time before the occlusion "
                                    "(occlusion.accumulate_s = 0), so no bias floor to normalise by");
      p.ots_rms_deg = std::sqrt(std::max(0.0, p.setup.ots_cov_theta_O.trace())) * kDegPerRad;
      physics_s_ += p.setup.physics_s;
      p.scenario = std::move(s);
      out.push_back(std::move(p));
      previous = &out.back().setup;
    }
  };
  search_.reserve(search.size());
  holdout_.reserve(holdout.size());
  prepare(search, search_);
  prepare(holdout, holdout_);
  start_ = search_.front().scenario.filters.front().tuning;
  runs_ = options_.runs > 0 ? options_.runs : search_.front().scenario.runs;
  // The sensor streams and calibrations of every (variant, run), once for the whole search.
  std::vector<std::pair<Prepared*, int>> jobs;
  for (auto* list : {&search_, &holdout_})
    for (Prepared& p : *list) {
      const int n = options_.runs > 0 ? options_.runs : p.scenario.runs;
      p.runs.resize(static_cast<std::size_t>(n));
      for (int r = 0; r < n; ++r) jobs.emplace_back(&p, r);
    }
  prepared_ = parallel_runs(
      static_cast<int>(jobs.size()), options_.threads,
      [&](int j) {
        auto [p, r] = jobs[static_cast<std::size_t>(j)];
        p->runs[static_cast<std::size_t>(r)] = prepare_run(p->scenario, p->setup, static_cast<std::uint64_t>(r));
      },
      {}, options_.stop);
}

std::vector<std::string> TuneProblem::search_labels() const {
  std::vector<std::string> out;
  for (const auto& p : search_) out.push_back(variant_name(p.scenario));
  return out;
}

std::vector<std::string> TuneProblem::holdout_labels() const {
  std::vector<std::string> out;
  for (const auto& p : holdout_) out.push_back(variant_name(p.scenario));
  return out;
}

std::optional<std::vector<CandidateScore>> TuneProblem::evaluate(const std::vector<NoiseTuning>& tunings, bool holdout) const {
  if (!prepared_) return std::nullopt;  // stopped while the runs were being prepared
  return evaluate_on(holdout ? holdout_ : search_, tunings);
}

std::optional<std::vector<CandidateScore>> TuneProblem::evaluate_on(const std::vector<Prepared>& variants,
                                                                    const std::vector<NoiseTuning>& tunings) const {
  std::vector<CandidateScore> out(tunings.size());
  if (variants.empty() || tunings.empty()) return out;
  // Runs per variant: the --runs override, else each scenario's own.
  std::vector<int> runs, offset;
  int per_candidate = 0;
  for (const Prepared& p : variants) {
    offset.push_back(per_candidate);
    runs.push_back(options_.runs > 0 ? options_.runs : p.scenario.runs);
    per_candidate += runs.back();
  }
  // Every run of every candidate in one batch, results by index: independent of the thread count.
  // Run r of a variant is the same sensor noise for every candidate (common random numbers).
  const int total = per_candidate * static_cast<int>(tunings.size());
  std::vector<FilterRunMetrics> results(static_cast<std::size_t>(total));
  const bool complete = parallel_runs(
      total, options_.threads,
      [&](int j) {
        const auto c = static_cast<std::size_t>(j / per_candidate);
        const int k = j % per_candidate;
        std::size_t v = 0;
        while (v + 1 < variants.size() && k >= offset[v + 1]) ++v;
        const auto run = static_cast<std::uint64_t>(k - offset[v]);
        const Prepared& p = variants[v];
        FilterSpec spec = p.scenario.filters.front();  // the variant's own settings ...
        spec.tuning = tunings[c];                       // ... with the candidate's tuning
        results[static_cast<std::size_t>(j)] = run_filter(p.scenario, p.setup, p.runs[run], spec);
      },
      {}, options_.stop);
  if (!complete) return std::nullopt;

  for (std::size_t c = 0; c < tunings.size(); ++c) {
    CandidateScore& cs = out[c];
    double sum = 0.0;
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const Prepared& p = variants[v];
      const int n = runs[v];
      const FilterRunMetrics* m = &results[static_cast<std::size_t>(static_cast<int>(c) * per_candidate + offset[v])];
      VariantScore vs;
      vs.label = variant_name(p.scenario);
      vs.floor_deg_s = p.floor_deg_s;
      vs.ots_rms_deg = p.ots_rms_deg;
      double rate_sq = 0, vis_sq = 0, nees_ts = 0, nees_te = 0, nees_b = 0, nis_sum = 0;
      std::int64_t nis_count = 0;
      bool finite = true;
      for (int r = 0; r < n; ++r) {
        const FilterRunMetrics& x = m[r];
        for (double q : {x.divergence_rate_deg_s, x.rms_visible_deg, x.nees_theta_start, x.nees_theta_end, x.nees_bias_start})
          finite = finite && std::isfinite(q);
        rate_sq += x.divergence_rate_deg_s * x.divergence_rate_deg_s;
        vis_sq += x.rms_visible_deg * x.rms_visible_deg;
        nees_ts += x.nees_theta_start;
        nees_te += x.nees_theta_end;
        nees_b += x.nees_bias_start;
        if (x.nis_count > 0 && std::isfinite(x.nis_mean)) {
          nis_sum += x.nis_mean * static_cast<double>(x.nis_count);
          nis_count += x.nis_count;
          vs.nis_dof = x.nis_dof;
        }
      }
      vs.divergence_rms_deg_s = std::sqrt(rate_sq / n);
      vs.divergence_ratio = vs.divergence_rms_deg_s / p.floor_deg_s;
      vs.rms_visible_deg = std::sqrt(vis_sq / n);
      vs.rms_ratio = p.ots_rms_deg > 0 ? vs.rms_visible_deg / p.ots_rms_deg : kInf;
      vs.nees_theta_start = nees_ts / n;
      vs.nees_theta_end = nees_te / n;
      vs.nees_bias_start = nees_b / n;
      vs.nis_mean = nis_count ? nis_sum / static_cast<double>(nis_count) : std::nan("");
      vs.nees_band = metrics::chi_square_mean_band(3, static_cast<std::size_t>(n));
      // P_v = w_c sum_s d_s (tune.hpp).
      double outside = 0.0, nees_term = 0.0;
      for (double ms : {vs.nees_theta_start, vs.nees_theta_end, vs.nees_bias_start}) {
        outside += log_distance_outside(ms, vs.nees_band);
        nees_term += ms > 0 ? std::abs(std::log(ms / 3.0)) / 3.0 : kInf;
      }
      vs.penalty = options_.consistency_weight * outside;
      switch (options_.objective) {
        case TuneObjective::kDivergence: vs.term = vs.divergence_ratio; break;
        case TuneObjective::kRms: vs.term = vs.rms_ratio; break;
        case TuneObjective::kNees: vs.term = nees_term; break;
        case TuneObjective::kWeighted: vs.term = vs.divergence_ratio + vs.rms_ratio + nees_term; break;
      }
      vs.value = finite && std::isfinite(vs.term) && std::isfinite(vs.penalty) ? vs.term + vs.penalty : kInf;
      sum += vs.value;
      cs.variants.push_back(vs);
    }
    cs.objective = sum / static_cast<double>(variants.size());
  }
  return out;
}

TuneResult tune(const TuneProblem& problem) {
  const TuneOptions& o = problem.options();
  if (o.budget < 1)
    throw std::invalid_argument("the budget must be at least 1 objective evaluation, got " + std::to_string(o.budget));
  const auto t0 = std::chrono::steady_clock::now();
  const ParameterSpace& space = problem.space();
  TuneResult result;
  std::vector<CandidateScore> scores;  // in evaluation order, as CMA-ES asks
  std::vector<NoiseTuning> tunings;
  double best = kInf;
  const BatchObjective objective = [&](const std::vector<Eigen::VectorXd>& xs) -> std::optional<std::vector<double>> {
    std::vector<NoiseTuning> batch;
    for (const auto& x : xs) batch.push_back(space.apply(problem.start_tuning(), x));
    auto s = problem.evaluate(batch);
    if (!s) return std::nullopt;
    std::vector<double> f;
    for (std::size_t k = 0; k < s->size(); ++k) {
      f.push_back((*s)[k].objective);
      best = std::min(best, rank_value((*s)[k].objective));
      scores.push_back((*s)[k]);
      tunings.push_back(batch[k]);
    }
    if (o.progress) o.progress(static_cast<int>(scores.size()), o.budget, best);
    return f;
  };
  CmaesOptions co;
  co.budget = o.budget;
  co.sigma0 = o.sigma0;
  co.seed = o.seed;
  co.lower = space.lower_log;
  co.upper = space.upper_log;
  const Eigen::VectorXd x0 = space.to_log(problem.start_tuning()).cwiseMax(co.lower).cwiseMin(co.upper);
  const CmaesResult cr = minimise_cmaes(objective, x0, co);
  result.generations = cr.generations;
  result.restarts = cr.restarts;
  result.best = cr.best;
  for (std::size_t k = 0; k < cr.evaluations.size(); ++k) {
    TuneEvaluation e;
    e.index = static_cast<int>(k);
    e.generation = cr.evaluations[k].generation;
    e.restart = cr.evaluations[k].restart;
    e.x_log = cr.evaluations[k].x;
    e.tuning = tunings[k];
    e.score = scores[k];
    result.evaluations.push_back(std::move(e));
  }
  if (cr.stopped || result.evaluations.empty()) {
    result.interrupted = true;
    return result;
  }
  // The covariances derived by formula (every scale 1), the reference the search is judged by.
  const auto formula = problem.evaluate({NoiseTuning{}});
  if (!formula) {
    result.interrupted = true;
    return result;
  }
  result.formula = formula->front();
  if (!problem.holdout_labels().empty()) {
    const auto h = problem.evaluate({result.start().tuning, result.best_evaluation().tuning, NoiseTuning{}}, true);
    if (!h) {
      result.interrupted = true;
      return result;
    }
    result.holdout_before = (*h)[0];
    result.holdout_after = (*h)[1];
    result.holdout_formula = (*h)[2];
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

std::optional<std::size_t> choose_holdout(const std::vector<Scenario>& variants, const std::string& spec) {
  if (spec == "none") return std::nullopt;
  if (spec.empty()) return variants.size() >= 2 ? std::optional<std::size_t>(variants.size() - 1) : std::nullopt;
  std::vector<std::size_t> hits;
  std::vector<std::string> names;
  for (std::size_t i = 0; i < variants.size(); ++i) {
    const Scenario& s = variants[i];
    names.push_back("'" + s.name + "/" + s.label + "'");
    if (spec == s.label || spec == s.name + "/" + s.label || spec == variant_name(s)) hits.push_back(i);
  }
  if (hits.size() == 1) return hits.front();
  throw std::invalid_argument("--holdout '" + spec + "' matches " + (hits.empty() ? "no variant" : "several variants") +
                              "; the variants: " + join(names) + " (or none)");
}

}  // namespace otsimu::bench
