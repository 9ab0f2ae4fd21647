// The trocar port as the point closest to the shaft lines (fusion/characterisation/port_estimate.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "fusion/characterisation/port_estimate.hpp"
#include "fusion/so3.hpp"

using otsimu::Mat3;
using otsimu::Vec3;
using otsimu::characterisation::PortEstimate;

TEST_CASE("port estimate recovers the common point of exact lines", "[port]") {
  const Vec3 c(0.1, -0.2, 1.3);
  PortEstimate pe(0.3e-3);
  for (int i = 0; i < 20; ++i) {
    const Vec3 d = otsimu::so3::exp(Vec3(0.3 * std::sin(i), 0.3 * std::cos(1.7 * i), 0.0)) * Vec3::UnitZ();
    pe.add_line(c + (0.05 + 0.01 * i) * d, 3.0 * d);  // any point on the line, any length of d
  }
  REQUIRE(pe.ok());
  CHECK((pe.port() - c).norm() < 1e-12);
  CHECK(pe.rms_residual_m() < 1e-9);
}

TEST_CASE("port estimate is not ok for parallel lines", "[port]") {
  PortEstimate pe;
  for (int i = 0; i < 10; ++i) pe.add_line(Vec3(0.001 * i, 0.0, 1.0), Vec3::UnitZ());
  CHECK_FALSE(pe.ok());
  CHECK(pe.condition() < 1e-12);
  pe.add_line(Vec3::Zero(), Vec3::Zero());  // ignored
  CHECK(pe.count() == 10);
}

TEST_CASE("port estimate covariance matches the scatter of noisy fits", "[port]") {
  // Lines through c with perpendicular noise sigma per axis: the Monte Carlo covariance of the fit
  // is sigma^2 A^-1 within sampling error.
  const Vec3 c(0.0, 0.15, 1.0);
  const double sigma = 0.3e-3;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, sigma);
  const int trials = 400;
  Mat3 scatter = Mat3::Zero();
  Mat3 predicted = Mat3::Zero();
  for (int t = 0; t < trials; ++t) {
    PortEstimate pe(sigma);
    for (int i = 0; i < 100; ++i) {
      const Vec3 d = otsimu::so3::exp(Vec3(0.25 * std::sin(0.3 * i), 0.25 * std::cos(0.21 * i), 0.0)) * Vec3::UnitY();
      Vec3 e(n(rng), n(rng), n(rng));
      e -= d * d.dot(e);  // perpendicular, 2 axes of sigma each
      pe.add_line(c + e - 0.2 * d, d);
    }
    const Vec3 err = pe.port() - c;
    scatter += err * err.transpose() / trials;
    predicted = pe.covariance();
  }
  // Per-axis variances within 25 % (400 trials: the standard error of a variance is 7 %).
  for (int i = 0; i < 3; ++i) CHECK(scatter(i, i) == Approx(predicted(i, i)).epsilon(0.25));
}
