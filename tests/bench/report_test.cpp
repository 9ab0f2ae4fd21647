// bench/report/report: summary.json's entry, runs.csv and the printed table of a tracking
// variant, for a tiny hand-made Monte Carlo result whose statistics are computed by hand here.
// The JSON is read only through at() and dump() (the DOM type is being replaced), numbers by the
// text they print as.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "bench/eval/metrics.hpp"
#include "bench/report/report.hpp"

using namespace otsimu;
using namespace otsimu::bench;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <class J>
double num(const J& j) {
  const std::string text = j.dump();
  return text == "null" ? kNaN : std::stod(text);
}

FilterRunMetrics metrics_of(double rate, double rms_visible, double nees_end, double nis_mean, std::int64_t nis_count,
                            std::int64_t gated) {
  FilterRunMetrics m;
  m.divergence_rate_deg_s = rate;
  m.end_rate_deg_s = 2.0 * rate;
  m.end_error_deg = 10.0 * rate;
  m.tip_error_mm = 100.0 * rate;
  m.rms_visible_deg = rms_visible;
  m.predicted_rate_deg_s = 0.02;
  m.nees_theta_start = 3.0;
  m.nees_theta_end = nees_end;
  m.nees_bias_start = kNaN;
  m.nis_mean = nis_mean;
  m.nis_dof = 3;
  m.nis_count = nis_count;
  m.diagnostics.ots_gated = gated;
  m.diagnostics.ots_accepted = 100;
  return m;
}

// Two filters over four runs; eskf's rates 0.01 .. 0.04 deg/s.
TrackingVariantResult tiny_result() {
  TrackingVariantResult v;
  Scenario& s = v.scenario;
  s.name = "tiny";
  s.label = "first";
  s.calibration.source = CalibrationSpec::Source::kTruth;
  s.filters.resize(2);
  s.filters[0].name = "eskf";
  s.filters[1].name = "gyro";
  s.paper = PaperFigure{"4", "divergence rate [deg/s]", {0.0193}};
  v.floor_deg_s = 0.005;
  v.stage_axis_O = Vec3::UnitZ();
  v.ots_cov_theta_O = Mat3::Identity() * std::pow(0.1 * kRadPerDeg, 2);
  const double nees_end[4] = {3.0, kNaN, 5.0, 4.0};  // a run without a reference at the end
  for (int r = 0; r < 4; ++r) {
    RunMetrics run;
    run.run = static_cast<std::uint64_t>(r);
    run.rms_visible_raw_deg = 0.1 * (r + 1);
    run.ots_noise_about_stage_axis_deg = 0.1;
    run.gyro_bias_truth_change_deg_s = 0.001 * r;
    run.filters.push_back(metrics_of(0.01 * (r + 1), r % 2 ? 0.03 : 0.04, nees_end[r], r < 2 ? 2.0 : 4.0, r < 2 ? 10 : 30, r));
    run.filters.push_back(metrics_of(0.1 * (4 - r), 0.05, 6.0, kNaN, 0, 0));
    v.mc.runs.push_back(run);
  }
  return v;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream is(text);
  while (std::getline(is, item, sep)) out.push_back(item);
  return out;
}

}  // namespace

TEST_CASE("tracking_variant_json: the statistics of a tiny known result", "[bench][report]") {
  const TrackingVariantResult v = tiny_result();
  const auto j = tracking_variant_json(v);
  CHECK(num(j.at("runs")) == 4);
  CHECK(j.at("label").dump() == "\"first\"");
  // The window in seconds after the rest: [accumulate_s, accumulate_s + window_s] (defaults 10, 10).
  CHECK(num(j.at("occlusion_window_s")[std::size_t{0}]) == 10.0);
  CHECK(num(j.at("occlusion_window_s")[std::size_t{1}]) == 20.0);
  CHECK(num(j.at("paper_divergence_rate_deg_s")) == 0.0193);
  CHECK(num(j.at("estimation_floor_deg_s")) == 0.005);
  CHECK(num(j.at("rms_visible_raw_ots_deg")) == Approx(std::sqrt((0.01 + 0.04 + 0.09 + 0.16) / 4)));
  CHECK(num(j.at("ots_predicted_noise_about_stage_axis_deg")) == Approx(0.1));
  CHECK(num(j.at("gyro_bias_drift_since_rest_deg_s")) == Approx(0.0015));
  const auto& eskf = j.at("filters").at("eskf");
  const auto& rate = eskf.at("divergence_rate_deg_s");
  CHECK(num(rate.at("mean")) == Approx(0.025));
  CHECK(num(rate.at("rms")) == Approx(0.01 * std::sqrt(7.5)));
  CHECK(num(rate.at("median")) == Approx(0.025));
  CHECK(num(rate.at("p95")) == Approx(0.0385));  // type 7: x3 + 0.85 (x4 - x3)
  CHECK(num(eskf.at("end_rate_deg_s").at("mean")) == Approx(0.05));
  CHECK(num(eskf.at("tip_error_mm").at("mean")) == Approx(2.5));
  CHECK(num(eskf.at("predicted_divergence_rate_deg_s")) == Approx(0.02));
  // The visible RMS pools the squares: sqrt(mean(rms^2)).
  CHECK(num(eskf.at("rms_visible_deg")) == Approx(std::sqrt((0.0016 + 0.0009) / 2)));
  // NEES means skip runs without a value; the band is that of a mean of 4 chi2(3).
  CHECK(num(eskf.at("nees").at("theta_at_occlusion_end")) == Approx(4.0));
  CHECK(num(eskf.at("nees").at("theta_at_occlusion_start")) == Approx(3.0));
  CHECK(eskf.at("nees").at("bias_at_occlusion_start").dump() == "null");
  const metrics::Band band = metrics::chi_square_mean_band(3, 4);
  CHECK(num(eskf.at("nees").at("band95")[std::size_t{0}]) == Approx(band.lower));
  CHECK(num(eskf.at("nees").at("band95")[std::size_t{1}]) == Approx(band.upper));
  // NIS: pooled over the runs' updates, (2 * 10 + 2 * 10 + 4 * 30 + 4 * 30) / 80.
  CHECK(num(eskf.at("nis").at("mean")) == Approx(3.5));
  CHECK(num(eskf.at("nis").at("updates")) == 80);
  CHECK(num(eskf.at("nis").at("dof")) == 3);
  CHECK(num(eskf.at("diagnostics").at("ots_gated")) == 0 + 1 + 2 + 3);
  CHECK(num(eskf.at("diagnostics").at("ots_accepted")) == 400);
  // gyro has no NIS: mean null, no band.
  const auto& gyro = j.at("filters").at("gyro");
  CHECK(num(gyro.at("divergence_rate_deg_s").at("mean")) == Approx(0.25));
  CHECK(gyro.at("nis").at("mean").dump() == "null");
  CHECK(num(gyro.at("nis").at("updates")) == 0);
  CHECK_FALSE(gyro.at("nis").contains("band95"));
  // The calibration was the truth: no error statistics.
  CHECK(j.at("calibration").at("source").dump() == "\"truth\"");
  CHECK_FALSE(j.at("calibration").contains("q_MI2_error_deg"));
}

TEST_CASE("tracking_runs_csv: one row per run and filter with the run's numbers", "[bench][report]") {
  const std::vector<TrackingVariantResult> variants = {tiny_result()};
  const std::vector<std::string> lines = split(tracking_runs_csv(variants), '\n');
  REQUIRE(lines.size() == 1 + 4 * 2);
  const std::vector<std::string> head = split(lines[0], ',');
  CHECK(head.size() == 17);
  CHECK(head[0] == "scenario");
  CHECK(head[4] == "divergence_rate_deg_s");
  CHECK(head[12] == "nees_bias_start");
  // Run 2's gyro row (runs in order, filters in order within a run).
  const std::vector<std::string> row = split(lines[1 + 2 * 2 + 1], ',');
  REQUIRE(row.size() == head.size());
  CHECK(row[0] == "tiny");
  CHECK(row[1] == "\"first\"");
  CHECK(row[2] == "2");
  CHECK(row[3] == "gyro");
  CHECK(std::stod(row[4]) == Approx(0.2));
  CHECK(std::stod(row[15]) == Approx(0.3));  // the run's raw OTS RMS
  const std::vector<std::string> eskf_row = split(lines[1 + 1 * 2], ',');
  CHECK(eskf_row[3] == "eskf");
  CHECK(std::stod(eskf_row[14]) == 1);  // ots_gated of run 1
  CHECK(eskf_row[11] == "nan");         // no reference at run 1's window end
}

TEST_CASE("tracking_table: one line per filter with the variant figures on its first", "[bench][report]") {
  const std::vector<TrackingVariantResult> variants = {tiny_result()};
  const std::string table = tracking_table(variants);
  CHECK_THAT(table, Catch::Contains("tiny  (paper Table 4: divergence rate [deg/s])"));
  const std::vector<std::string> lines = split(table, '\n');
  std::vector<std::string> eskf, gyro;
  for (const std::string& l : lines) {
    if (l.find(" eskf ") != std::string::npos) eskf = split(l, ' ');
    if (l.find(" gyro ") != std::string::npos) gyro = split(l, ' ');
  }
  auto fields = [](std::vector<std::string> v) {
    v.erase(std::remove(v.begin(), v.end(), std::string()), v.end());
    return v;
  };
  const std::vector<std::string> e = fields(eskf), g = fields(gyro);
  // variant, filter, rate mean, rms, p95, predicted, floor, paper, tip, vis fused, vis OTS, NEES
  REQUIRE(e.size() == 12);
  CHECK(e[0] == "first");
  CHECK(e[1] == "eskf");
  CHECK(e[2] == "0.0250");
  CHECK(e[4] == "0.0385");
  CHECK(e[6] == "0.0050");
  CHECK(e[7] == "0.0193");
  CHECK(e[8] == "2.500");
  CHECK(e[11] == "4.00");
  // The second filter's line leaves the variant's columns (label, floor, paper, raw OTS) blank.
  REQUIRE(g.size() == 8);
  CHECK(g[0] == "gyro");
  CHECK(g[1] == "0.2500");
  CHECK(g[7] == "6.00");
  const metrics::Band band = metrics::chi_square_mean_band(3, 4);
  char text[64];
  std::snprintf(text, sizeof text, "95%% band ~[%.2f, %.2f]", band.lower, band.upper);
  CHECK_THAT(table, Catch::Contains(text));
  CHECK(tracking_table({}).empty());
}
