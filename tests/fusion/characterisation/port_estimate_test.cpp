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

namespace {
// Shaft lines through a port breathing as c(t) = c0 + A n sin(w t + phase), the instrument pivoting
// +-15 deg about two axes; perpendicular noise sigma per axis. t from kT0 to kT0 + `seconds` at 20 Hz
// (not from 0: the fit's phase reference is its first line's time).
constexpr double kT0 = 37.3;
template <class Estimate>
void breathing_lines(Estimate& pe, const Vec3& c0, const Vec3& a_n, double w, double phase, double seconds,
                     double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, sigma);
  for (int i = 0; i * 0.05 <= seconds; ++i) {
    const double t = kT0 + i * 0.05;
    const Vec3 c = c0 + a_n * std::sin(w * t + phase);
    const Vec3 d = otsimu::so3::exp(Vec3(0.26 * std::sin(0.9 * t), 0.26 * std::sin(0.55 * t + 1.0), 0.0)) * Vec3::UnitY();
    Vec3 e(n(rng), n(rng), n(rng));
    e -= d * d.dot(e);
    pe.add_line(t, c + e - (0.1 + 0.02 * std::sin(t)) * d, d);
  }
}
struct Timed {  // PortEstimate with the periodic one's add_line signature
  PortEstimate& pe;
  void add_line(double, const Vec3& p, const Vec3& d) { pe.add_line(p, d); }
};
}  // namespace

TEST_CASE("periodic port estimate follows a breathing port that the fixed one averages", "[port]") {
  using otsimu::characterisation::PeriodicPortEstimate;
  const double w = 2.0 * 3.14159265358979323846 / 4.0;  // a 4 s breath
  const Vec3 c0(0.0, 0.15, 1.0), a_n = Vec3(0, 3e-3, 0);  // +-3 mm along y
  SECTION("exact lines: the motion recovered to rounding, at every phase") {
    std::mt19937_64 rng(1);
    PeriodicPortEstimate pp(w, 0.3e-3);
    breathing_lines(pp, c0, a_n, w, 0.7, 10.0, 0.0, rng);
    REQUIRE(pp.ok());
    for (double t : {kT0, kT0 + 3.3, kT0 + 10.0, kT0 + 12.5})
      CHECK((pp.port(t) - (c0 + a_n * std::sin(w * t + 0.7))).norm() < 1e-9);
    CHECK(pp.rms_residual_m() < 1e-9);
  }
  SECTION("noisy lines: errors within the covariance, far below the fixed fit's") {
    const double sigma = 0.17e-3;
    const int trials = 200;
    double z2 = 0, fixed_err2 = 0, periodic_err2 = 0;
    for (int k = 0; k < trials; ++k) {
      std::mt19937_64 rng(100 + static_cast<std::uint64_t>(k));
      // A per-line sigma a tenth of the truth: the covariance must come from the residual.
      PeriodicPortEstimate pp(w, 0.1 * sigma);
      PortEstimate fixed(sigma);
      Timed tf{fixed};
      const double phase = 0.03 * k;
      std::mt19937_64 rng2 = rng;
      breathing_lines(pp, c0, a_n, w, phase, 10.0, sigma, rng);
      breathing_lines(tf, c0, a_n, w, phase, 10.0, sigma, rng2);
      const double t = kT0 + 10.0;  // the first hidden instant
      const Vec3 e = pp.port(t) - (c0 + a_n * std::sin(w * t + phase));
      z2 += e.dot(pp.covariance(t).ldlt().solve(e)) / 3.0;
      periodic_err2 += e.squaredNorm() / trials;
      fixed_err2 += (fixed.port() - (c0 + a_n * std::sin(w * t + phase))).squaredNorm() / trials;
    }
    CHECK(z2 / trials == Approx(1.0).margin(0.25));
    CHECK(std::sqrt(periodic_err2) < 0.2e-3);
    CHECK(std::sqrt(fixed_err2) > 1e-3);  // the fixed fit lands near the mean, up to 3 mm off
  }
  SECTION("less than a spread of directions: not ok") {
    PeriodicPortEstimate pp(w);
    for (int i = 0; i < 50; ++i) pp.add_line(0.05 * i, Vec3(0.001 * i, 0, 1), Vec3::UnitZ());
    CHECK_FALSE(pp.ok());
    CHECK(pp.port(1.0).allFinite());
  }
}
