#include "bench/report/regression_check.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>

using namespace otsimu;
using namespace otsimu::bench;

namespace {

// A summary with one scenario, one variant, one filter and the three checked figures.
Json summary(const std::string& name, double mean, double p95, double tip) {
  Json rate = Json::object();
  rate["mean"] = mean;
  rate["p95"] = p95;
  Json tip_j = Json::object();
  tip_j["mean"] = tip;
  Json f = Json::object();
  f["divergence_rate_deg_s"] = rate;
  f["tip_error_mm"] = tip_j;
  Json filters = Json::object();
  filters["eskf"] = f;
  Json v = Json::object();
  v["label"] = name;
  v["filters"] = filters;
  Json variants = Json::array();
  variants.push_back(v);
  Json sc = Json::object();
  sc["name"] = name;
  sc["variants"] = variants;
  Json scs = Json::array();
  scs.push_back(sc);
  Json s = Json::object();
  s["scenarios"] = scs;
  return s;
}

// As written to summary.json and read back: NaN becomes null.
Json round_trip(const Json& j) { return parse_json(json_pretty(j), "baseline.json"); }

}  // namespace

TEST_CASE("check: a worse figure fails, an equal one passes", "[check]") {
  const Json base = round_trip(summary("s", 1.0, 2.0, 3.0));
  std::size_t n = 0;
  CHECK(check_against(summary("s", 1.0, 2.0, 3.0), base, 0.2, n).empty());
  CHECK(n == 3);
  const auto fails = check_against(summary("s", 1.5, 2.0, 3.0), base, 0.2, n);
  REQUIRE(fails.size() == 1);
  CHECK(fails[0].metric == "eskf.divergence_rate_deg_s.mean");
}

TEST_CASE("check: a NaN figure never passes", "[check]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Json base = round_trip(summary("s", 1.0, 2.0, 3.0));
  std::size_t n = 0;
  // Every figure NaN: three failures, not "no figure worse".
  const auto fails = check_against(summary("s", nan, nan, nan), base, 0.2, n);
  CHECK(fails.size() == 3);
  CHECK(std::isnan(fails[0].value));
  // Read back from a summary.json (null): the same.
  CHECK(check_against(round_trip(summary("s", nan, nan, nan)), base, 0.2, n).size() == 3);
}

TEST_CASE("check: a baseline that compares nothing is refused", "[check]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::size_t n = 7;
  // No matching scenario: nothing compared (the caller must not report success).
  CHECK(check_against(summary("s", 1, 1, 1), round_trip(summary("other", 1, 1, 1)), 0.2, n).empty());
  CHECK(n == 0);
  // Baseline figures that are null: nothing compared.
  CHECK(check_against(summary("s", 1, 1, 1), round_trip(summary("s", nan, nan, nan)), 0.2, n).empty());
  CHECK(n == 0);
  // Before the run: a baseline without this run's scenarios, and one that is not a summary.
  CHECK_THROWS_WITH(check_baseline_usable(round_trip(summary("other", 1, 1, 1)), "b.json", {"s"}),
                    Catch::Contains("b.json: --check: the baseline has none of this run's scenarios (s)"));
  CHECK_THROWS_WITH(check_baseline_usable(parse_json("[1]", "b.json"), "b.json", {"s"}),
                    Catch::Contains("not a summary.json"));
  CHECK_NOTHROW(check_baseline_usable(round_trip(summary("s", 1, 1, 1)), "b.json", {"t", "s"}));
}

TEST_CASE("NaN headline figures are listed for a warning", "[check]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(nan_figures(summary("s", 1, 1, 1)).empty());
  const auto v = nan_figures(summary("s", nan, 1, nan));
  REQUIRE(v.size() == 2);
  CHECK(v[0] == "s / s: eskf.divergence_rate_deg_s.mean");
  CHECK(v[1] == "s / s: eskf.tip_error_mm.mean");
}
