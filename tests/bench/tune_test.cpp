// otsimu tune (bench/studies/tune.hpp): the optimiser on analytic objectives, the parameter space, the
// tuning problem's determinism and errors, the scenarios' top-level `tuning:` key, and (slow) the
// round trip from a mis-tuned eskf back to the covariances derived by formula.
#include <catch2/catch.hpp>

#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "bench/studies/tune.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "tests/support/temp_dir.hpp"

using otsimu::testing::TempDir;

using namespace otsimu;
using namespace otsimu::bench;
namespace fs = std::filesystem;

namespace {

const fs::path kSynthetic = fs::path(OTSIMU_SOURCE_DIR) / "scenarios/tune/synthetic.yaml";

// f(x) = sum_i a_i (x_i - c_i)^2: minimum 0 at c, condition number max a / min a.
BatchObjective quadratic(const Eigen::VectorXd& c, const Eigen::VectorXd& a, int* calls = nullptr) {
  return [c, a, calls](const std::vector<Eigen::VectorXd>& xs) -> std::optional<std::vector<double>> {
    if (calls) ++*calls;
    std::vector<double> f;
    for (const auto& x : xs) f.push_back((a.array() * (x - c).array().square()).sum());
    return f;
  };
}

bool in_band(const VariantScore& v) {
  for (double m : {v.nees_theta_start, v.nees_theta_end, v.nees_bias_start})
    if (!(m >= v.nees_band.lower && m <= v.nees_band.upper)) return false;
  return true;
}

}  // namespace

TEST_CASE("CMA-ES finds the minimum of a shifted, ill-conditioned quadratic in log space", "[tune]") {
  // The optimum of a 100x-off tuning: ln(100) = 4.6 from the start in each coordinate.
  Eigen::VectorXd c(3), a(3);
  c << std::log(100.0), -std::log(100.0), std::log(3.0);
  a << 1.0, 10.0, 100.0;
  CmaesOptions o;
  o.budget = 500;
  o.seed = 3;
  const CmaesResult r = minimise_cmaes(quadratic(c, a), Eigen::VectorXd::Zero(3), o);
  REQUIRE(r.evaluations.size() == 500u);
  CHECK(r.evaluations.front().x.isZero());  // evaluation 0 is the start
  CHECK(r.evaluations.front().generation == 0);
  const Eigen::VectorXd& best = r.evaluations[r.best].x;
  // Within 2 % of every optimal scale (0.02 in ln units).
  CHECK((best - c).cwiseAbs().maxCoeff() < 0.02);
  CHECK(r.evaluations[r.best].f < 1e-3);
  CHECK(r.evaluations.front().f > 1e5 * r.evaluations[r.best].f);
  // The best is the lowest of all evaluations.
  for (const auto& e : r.evaluations) CHECK(e.f >= r.evaluations[r.best].f);
}

TEST_CASE("CMA-ES: the population is 4 + floor(3 ln n), the box is respected, restarts happen", "[tune]") {
  Eigen::VectorXd c(2), a(2);
  c << 5.0, -5.0;  // outside the box [-1, 1]^2: the optimum is the corner (1, -1)
  a << 1.0, 1.0;
  CmaesOptions o;
  o.budget = 300;
  o.lower = -1.0;
  o.upper = 1.0;
  int calls = 0;
  const CmaesResult r = minimise_cmaes(quadratic(c, a, &calls), Eigen::VectorXd::Zero(2), o);
  for (const auto& e : r.evaluations) CHECK(((e.x.array() >= -1.0) && (e.x.array() <= 1.0)).all());
  CHECK(std::abs(r.evaluations[r.best].x[0] - 1.0) < 1e-3);
  CHECK(std::abs(r.evaluations[r.best].x[1] + 1.0) < 1e-3);
  // n = 2: lambda = 4 + floor(3 ln 2) = 6; generation 1 has that many evaluations.
  int gen1 = 0;
  for (const auto& e : r.evaluations) gen1 += e.generation == 1;
  CHECK(gen1 == 6);
  // Converged into a corner long before the budget: the step collapses and IPOP restarts.
  CHECK(r.restarts >= 1);
  CHECK(calls == 1 + r.generations);
}

TEST_CASE("CMA-ES is deterministic for a seed and differs between seeds", "[tune]") {
  Eigen::VectorXd c = Eigen::VectorXd::Constant(3, 2.0), a = Eigen::VectorXd::Ones(3);
  CmaesOptions o;
  o.budget = 50;
  o.seed = 7;
  const CmaesResult r1 = minimise_cmaes(quadratic(c, a), Eigen::VectorXd::Zero(3), o);
  const CmaesResult r2 = minimise_cmaes(quadratic(c, a), Eigen::VectorXd::Zero(3), o);
  o.seed = 8;
  const CmaesResult r3 = minimise_cmaes(quadratic(c, a), Eigen::VectorXd::Zero(3), o);
  REQUIRE(r1.evaluations.size() == r2.evaluations.size());
  for (std::size_t k = 0; k < r1.evaluations.size(); ++k) {
    CHECK(r1.evaluations[k].x == r2.evaluations[k].x);
    CHECK(r1.evaluations[k].f == r2.evaluations[k].f);
  }
  CHECK(r1.evaluations[1].x != r3.evaluations[1].x);
}

TEST_CASE("CMA-ES: a budget of 1 evaluates only the start, and bad options are errors", "[tune]") {
  const Eigen::VectorXd c = Eigen::VectorXd::Ones(2), a = Eigen::VectorXd::Ones(2);
  CmaesOptions o;
  o.budget = 1;
  const CmaesResult r = minimise_cmaes(quadratic(c, a), Eigen::VectorXd::Zero(2), o);
  CHECK(r.evaluations.size() == 1u);
  CHECK(r.best == 0u);
  o.budget = 0;
  CHECK_THROWS_WITH(minimise_cmaes(quadratic(c, a), Eigen::VectorXd::Zero(2), o),
                    Catch::Contains("budget must be at least 1") && Catch::Contains("got 0"));
  o.budget = 10;
  CHECK_THROWS_WITH(minimise_cmaes(quadratic(c, a), Eigen::VectorXd(), o), Catch::Contains("at least one parameter"));
  // A stop request (nullopt from the objective) ends the search at once.
  int calls = 0;
  const BatchObjective stop_second = [&](const std::vector<Eigen::VectorXd>& xs) -> std::optional<std::vector<double>> {
    if (++calls > 1) return std::nullopt;
    return std::vector<double>(xs.size(), 1.0);
  };
  const CmaesResult s = minimise_cmaes(stop_second, Eigen::VectorXd::Zero(2), o);
  CHECK(s.stopped);
  CHECK(s.evaluations.size() == 1u);
}

TEST_CASE("Parameter space: log scales, defaults, and clear errors for bad names", "[tune]") {
  const ParameterSpace d = make_parameter_space({});
  CHECK(d.keys == default_tuning_keys());
  const ParameterSpace s = make_parameter_space({"ots_orientation_scale", "gyro_noise_scale"});
  Eigen::VectorXd x(2);
  x << std::log(0.01), std::log(100.0);
  const NoiseTuning t = s.apply(NoiseTuning{}, x);
  CHECK(t.ots_orientation_scale == Approx(0.01));
  CHECK(t.gyro_noise_scale == Approx(100.0));
  CHECK(t.gyro_bias_rw_scale == 1.0);  // not searched: the base's value
  CHECK((s.to_log(t) - x).cwiseAbs().maxCoeff() < 1e-12);
  CHECK_THROWS_WITH(make_parameter_space({"gyro_nois_scale"}),
                    Catch::Contains("unknown tuning parameter 'gyro_nois_scale'") &&
                        Catch::Contains("did you mean 'gyro_noise_scale'") && Catch::Contains("ots_position_scale"));
  CHECK_THROWS_WITH(make_parameter_space({"gyro_noise_scale", "gyro_noise_scale"}), Catch::Contains("given twice"));
  CHECK_THROWS_WITH(parse_objective("speed"), Catch::Contains("divergence, rms, nees, weighted"));
  CHECK(parse_objective("nees") == TuneObjective::kNees);
}

TEST_CASE("Held-out variant: the last by default, by label or none, and unknown labels are errors", "[tune]") {
  const auto v = load_scenario(kSynthetic);
  REQUIRE(v.size() == 3u);
  CHECK(choose_holdout(v, "") == std::optional<std::size_t>(2));
  CHECK(choose_holdout(v, "none") == std::nullopt);
  CHECK(choose_holdout(v, "period 2 s") == std::optional<std::size_t>(1));
  CHECK(choose_holdout(v, "synthetic/period 4 s") == std::optional<std::size_t>(0));
  CHECK(choose_holdout({v.front()}, "") == std::nullopt);
  CHECK_THROWS_WITH(choose_holdout(v, "period 3 s"), Catch::Contains("matches no variant") && Catch::Contains("period 2 s"));
}

TEST_CASE("Tuning problem: same results for any thread count, errors for a filter not in the scenario", "[tune]") {
  auto v = load_scenario(kSynthetic);
  TuneOptions o;
  o.filter = "eskf";
  o.runs = 3;
  o.budget = 15;
  o.threads = 1;
  const TuneProblem p1({v[0], v[1]}, {v[2]}, o);
  o.threads = 2;
  const TuneProblem p2({v[0], v[1]}, {v[2]}, o);
  const TuneResult r1 = tune(p1), r2 = tune(p2);
  REQUIRE(r1.evaluations.size() == 15u);
  REQUIRE(r2.evaluations.size() == 15u);
  for (std::size_t k = 0; k < r1.evaluations.size(); ++k) {
    CHECK(r1.evaluations[k].score.objective == r2.evaluations[k].score.objective);
    CHECK(r1.evaluations[k].x_log == r2.evaluations[k].x_log);
  }
  CHECK(r1.best == r2.best);
  REQUIRE(r1.holdout_after);
  CHECK(r1.holdout_after->objective == r2.holdout_after->objective);
  // The start is the scenario's tuning (all 1 here), so it is the formula point.
  CHECK(r1.start().score.objective == r1.formula.objective);
  CHECK(r1.best_evaluation().score.objective <= r1.start().score.objective);
  // Common random numbers: evaluating a tuning again gives the same figure.
  const auto again = p1.evaluate({r1.best_evaluation().tuning});
  REQUIRE(again);
  CHECK(again->front().objective == r1.best_evaluation().score.objective);

  o.filter = "paper";
  auto no_paper = v[0];
  FilterSpec eskf_only;
  eskf_only.name = "eskf";
  no_paper.filters = {eskf_only};
  CHECK_THROWS_WITH(TuneProblem({no_paper}, {}, o), Catch::Contains("filter 'paper' is not in the filters") &&
                                                        Catch::Contains("synthetic / period 4 s"));
  o.filter = "eskf";
  o.params = {"bogus"};
  CHECK_THROWS_WITH(TuneProblem({v[0]}, {}, o), Catch::Contains("unknown tuning parameter 'bogus'"));
  o.params = {};
  o.budget = 0;
  const TuneProblem p3({v[0]}, {}, o);
  CHECK_THROWS_WITH(tune(p3), Catch::Contains("budget must be at least 1"));
  CHECK_THROWS_WITH(TuneProblem({}, {v[0]}, o), Catch::Contains("no variant left to search"));
}

TEST_CASE("Scenario key `tuning:` applies per filter name, through an include, and checks its keys", "[tune][scenario]") {
  TempDir d;
  d.write("tuned.yaml", "tuning:\n  eskf:\n    gyro_noise_scale: 2.5\n    ots_orientation_scale: 0.5\n");
  const auto with = d.write("with.yaml",
                            "include: [" + kSynthetic.string() + ", tuned.yaml]\n"
                            "filters: [paper, {name: eskf, tuning: {gyro_bias_rw_scale: 3}}]\n");
  const auto v = load_scenario(with);
  REQUIRE(v.size() == 3u);
  for (const Scenario& s : v) {
    REQUIRE(s.filters.size() == 2u);
    CHECK(s.filters[0].tuning.gyro_noise_scale == 1.0);  // paper: not named in `tuning:`
    CHECK(s.filters[1].tuning.gyro_noise_scale == 2.5);
    CHECK(s.filters[1].tuning.ots_orientation_scale == 0.5);
    CHECK(s.filters[1].tuning.gyro_bias_rw_scale == 3.0);  // the filter's own key stays
  }
  // A valid filter that the file does not run is fine (the fragment fits any file).
  d.write("gyro_only.yaml", "include: " + kSynthetic.string() + "\ntuning: {gyro: {gyro_noise_scale: 2}}\n");
  CHECK_NOTHROW(load_scenario(d.path / "gyro_only.yaml"));

  d.write("bad_filter.yaml", "include: " + kSynthetic.string() + "\ntuning:\n  eskff: {gyro_noise_scale: 2}\n");
  CHECK_THROWS_WITH(load_scenario(d.path / "bad_filter.yaml"),
                    Catch::Contains("bad_filter.yaml:3:") && Catch::Contains("unknown filter 'eskff'"));
  d.write("bad_key.yaml", "include: " + kSynthetic.string() + "\ntuning:\n  eskf:\n    gyro_noise_scal: 2\n");
  CHECK_THROWS_WITH(load_scenario(d.path / "bad_key.yaml"),
                    Catch::Contains("bad_key.yaml:4:5") && Catch::Contains("tuning.eskf.gyro_noise_scal") &&
                        Catch::Contains("gyro_noise_scale"));
  d.write("bad_value.yaml", "include: " + kSynthetic.string() + "\ntuning:\n  eskf:\n    gyro_noise_scale: -1\n");
  CHECK_THROWS_WITH(load_scenario(d.path / "bad_value.yaml"),
                    Catch::Contains("bad_value.yaml:4:23") && Catch::Contains("> 0"));
}

TEST_CASE("Tuning the eskf from Q and R off by 100x comes back to the formula's objective, NEES in band", "[tune][slow]") {
  // Deliberately mis-tuned: the process noise 100x too large, the OTS noise 100x too small.
  auto v = load_scenario(fs::path(OTSIMU_SOURCE_DIR) / "scenarios/tune/mistuned.yaml");
  REQUIRE(v.size() == 3u);
  for (const Scenario& s : v) {
    REQUIRE(s.filters.front().name == "eskf");
    REQUIRE(s.filters.front().tuning.gyro_noise_scale == 100.0);
    REQUIRE(s.filters.front().tuning.gyro_bias_rw_scale == 100.0);
    REQUIRE(s.filters.front().tuning.ots_orientation_scale == 0.01);
  }
  TuneOptions o;
  o.filter = "eskf";
  o.runs = 16;
  o.budget = 150;
  o.threads = 2;
  o.seed = 1;
  const TuneProblem problem({v[0], v[1]}, {v[2]}, o);
  const TuneResult r = tune(problem);
  REQUIRE_FALSE(r.interrupted);
  const double formula = r.formula.objective;
  const double start = r.start().score.objective;
  const double tuned = r.best_evaluation().score.objective;
  INFO("objective: start " << start << ", tuned " << tuned << ", formula " << formula);
  // The formula's covariances are right for this scenario: consistent, near the floor.
  for (const auto& vs : r.formula.variants) CHECK(in_band(vs));
  CHECK(start > 10.0 * formula);  // the mis-tuning is bad enough to be worth fixing
  CHECK(tuned <= 1.2 * formula);
  CHECK(tuned >= 0.8 * formula);  // no figure better than the formula's by more than the runs' noise
  for (const auto& vs : r.best_evaluation().score.variants) {
    INFO(vs.label << ": NEES " << vs.nees_theta_start << " / " << vs.nees_theta_end << " / " << vs.nees_bias_start);
    CHECK(in_band(vs));
    CHECK(vs.penalty == 0.0);
  }
  // The held-out variant improves as much.
  REQUIRE(r.holdout_after);
  CHECK(r.holdout_after->objective <= 1.2 * r.holdout_formula->objective);
  // The same seed gives the same result.
  const TuneResult again = tune(problem);
  CHECK(again.best == r.best);
  CHECK(again.best_evaluation().score.objective == tuned);
}
