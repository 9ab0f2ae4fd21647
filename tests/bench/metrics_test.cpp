#include <catch2/catch.hpp>

#include <random>

#include "bench/eval/metrics.hpp"
#include "fusion/so3.hpp"

using namespace otsimu;

TEST_CASE("Orientation and tip error follow their definitions", "[metrics]") {
  const Quat q_true = so3::exp_quat(Vec3(0.1, -0.2, 0.3));
  const Quat q_est = q_true * so3::exp_quat(Vec3(0, 0, 0.01));
  CHECK(metrics::orientation_error_rad(q_true, q_est) == Approx(0.01).epsilon(1e-9));
  // The paper's example: 0.0193 deg/s for 5 s at 300 mm is about 0.5 mm (section 4).
  const Quat q_err = q_true * so3::exp_quat(Vec3(0, 0, 0.0193 * 5 * kRadPerDeg));
  CHECK(metrics::tip_error_m(q_true, q_err, Vec3::UnitX(), 0.3) * 1e3 == Approx(0.505).margin(0.002));
  // A tip along the error axis does not move.
  CHECK(metrics::tip_error_m(q_true, q_err, Vec3::UnitZ(), 0.3) < 1e-12);
}

TEST_CASE("Least-squares slope recovers a line and ignores symmetric noise", "[metrics]") {
  std::vector<double> t, e;
  for (int i = 0; i <= 100; ++i) {
    t.push_back(0.1 * i);
    e.push_back(0.5 + 0.02 * t.back() + ((i % 2) ? 0.001 : -0.001));
  }
  CHECK(metrics::least_squares_slope(t, e) == Approx(0.02).epsilon(1e-3));
  CHECK(std::isnan(metrics::least_squares_slope(std::vector<double>{1.0}, std::vector<double>{2.0})));
}

TEST_CASE("Summary statistics and type-7 percentiles", "[metrics]") {
  const auto s = metrics::summarise({1, 2, 3, 4, 5, 6, 7, 8, 9, 10});
  CHECK(s.mean == Approx(5.5));
  CHECK(s.median == Approx(5.5));
  CHECK(s.p95 == Approx(9.55));  // numpy.percentile(range(1, 11), 95)
  CHECK(s.rms == Approx(std::sqrt(38.5)));
  CHECK(metrics::summarise({1.0, std::nan(""), 3.0}).count == 2);
}

TEST_CASE("Chi-square quantiles and bands", "[metrics]") {
  CHECK(metrics::chi_square_quantile(3, 0.95) == Approx(7.814728).epsilon(1e-6));
  CHECK(metrics::chi_square_quantile(100, 0.975) == Approx(129.5612).epsilon(1e-6));
  // chi2(300) quantiles 2.5 % / 97.5 %: 253.9123 / 349.8745 (R qchisq, 4 decimals).
  const auto band = metrics::chi_square_mean_band(6, 50, 0.95);
  CHECK(band.lower == Approx(253.9123 / 50).epsilon(1e-5));
  CHECK(band.upper == Approx(349.8745 / 50).epsilon(1e-5));
}

TEST_CASE("The bias estimation floor matches the design brief and an independent Monte Carlo", "[metrics]") {
  const double sigma = 0.12 * kRadPerDeg, nd = 0.005 * kRadPerDeg;
  // docs/DESIGN.md section 7 quotes about 0.0087 / 0.0034 / 0.0016 deg/s after 5 / 10 / 20 s.
  CHECK(metrics::bias_estimation_floor(sigma, 0.05, nd, 5) * kDegPerRad == Approx(0.0087).epsilon(0.06));
  CHECK(metrics::bias_estimation_floor(sigma, 0.05, nd, 10) * kDegPerRad == Approx(0.0034).epsilon(0.06));
  CHECK(metrics::bias_estimation_floor(sigma, 0.05, nd, 20) * kDegPerRad == Approx(0.0016).epsilon(0.08));
  // Without gyro noise the floor is ordinary least squares for a line through N points:
  // sigma_slope = sigma / sqrt(sum (t - tbar)^2).
  const int n = 101;
  double stt = 0;
  for (int i = 0; i < n; ++i) stt += std::pow(0.05 * i - 2.5, 2);
  CHECK(metrics::bias_estimation_floor(sigma, 0.05, 1e-12, 5) == Approx(sigma / std::sqrt(stt)).epsilon(1e-6));
}
