// The pure fits of `otsimu characterise` (fusion/characterisation/characterise.hpp) on data of
// known parameters.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "fusion/characterisation/characterise.hpp"
#include "fusion/so3.hpp"

using namespace otsimu;
using namespace otsimu::characterisation;

TEST_CASE("fit_line recovers a line and its 1-sigma figures hold over many draws", "[characterise]") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  const std::vector<double> x{0, 1, 2, 3, 4, 5, 6, 7};
  const std::vector<double> s(x.size(), 0.1);
  double za = 0, zb = 0;
  const int draws = 400;
  for (int k = 0; k < draws; ++k) {
    std::vector<double> y;
    for (double xi : x) y.push_back(2.0 + 0.5 * xi + 0.1 * n01(rng));
    const LineFit f = fit_line(x, y, s);
    za += std::pow((f.a - 2.0) / f.sigma_a, 2);
    zb += std::pow((f.b - 0.5) / f.sigma_b, 2);
  }
  // The sigmas are at least the scatter (scaled up by chi2 when above 1): mean z^2 near or below 1.
  CHECK(za / draws < 1.2);
  CHECK(zb / draws < 1.2);
  CHECK(za / draws > 0.6);
  CHECK_THROWS_WITH(fit_line(std::vector<double>{1, 1}, std::vector<double>{1, 2}, std::vector<double>{1, 1}),
                    Catch::Contains("same x"));
  CHECK_THROWS_WITH(fit_line(std::vector<double>{1}, std::vector<double>{1}, std::vector<double>{1}),
                    Catch::Contains("at least 2"));
}

TEST_CASE("fit_ots_noise_growth recovers sigma0 (1 + c w) from speed bins and a rest point", "[characterise]") {
  const double s0 = 0.03 * kRadPerDeg, c = 0.5;  // per rad/s
  std::vector<calib::OtsNoiseEstimate::Bin> bins;
  for (double w : {0.5, 0.8, 1.1, 1.4, 1.7, 2.0}) {
    calib::OtsNoiseEstimate::Bin b;
    b.rate_rad_s = w;
    b.sigma_rad = s0 * (1 + c * w);
    b.n = 500;
    bins.push_back(b);
  }
  const OtsNoiseGrowth g = fit_ots_noise_growth(bins, StillNoise{s0, 1000});
  CHECK(g.sigma0_rad == Approx(s0).epsilon(1e-9));
  CHECK(g.growth_per_rad_s == Approx(c).epsilon(1e-9));
  CHECK(g.rate_rad_s.size() == 7u);
  CHECK(g.growth_sigma_per_rad_s > 0);
  // Bins with too few increments are not used; two are the least.
  bins.resize(1);
  CHECK_THROWS_WITH(fit_ots_noise_growth(bins), Catch::Contains("too few speed bins"));
}

TEST_CASE("still_frame_noise reads the per-axis OTS noise from consecutive still frames", "[characterise]") {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sigma = 0.05 * kRadPerDeg;
  const Quat q0 = so3::exp_quat(Vec3(0.3, -0.2, 1.0));
  std::vector<OtsSample> f;
  for (int k = 0; k < 4000; ++k) {
    OtsSample o;
    o.t_ns = static_cast<TimeNs>(k) * 50'000'000;
    o.visible = true;
    o.q_OM = (so3::exp_quat(sigma * Vec3(n01(rng), n01(rng), n01(rng))) * q0).normalized();
    f.push_back(o);
  }
  const StillNoise s = still_frame_noise(f, 75'000'000);
  CHECK(s.n == 3999u);
  CHECK(s.sigma_rad == Approx(sigma).epsilon(0.05));
  CHECK(still_frame_noise(std::span<const OtsSample>(f.data(), 5), 75'000'000).sigma_rad == 0.0);
}

TEST_CASE("stream_rate and estimate_dropouts see through missing frames", "[characterise]") {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<TimeNs> t;
  const double rate = 285.714;
  const std::size_t n = 20000;
  for (std::size_t i = 0; i < n; ++i)
    if (u(rng) > 0.05) t.push_back(static_cast<TimeNs>(std::llround(1e9 * static_cast<double>(i) / rate)));
  const RateEstimate r = stream_rate(t);
  CHECK(r.rate_hz == Approx(rate).epsilon(1e-6));
  CHECK(r.jitter_s < 1e-9);
  const std::vector<std::pair<TimeNs, TimeNs>> spans{{0, t.back()}};
  const DropoutEstimate d = estimate_dropouts(t, spans, rate);
  CHECK(std::abs(d.probability - 0.05) < 4 * d.sigma);
  CHECK(d.sigma < 0.003);
  CHECK(d.runs > 500u);
  CHECK(d.mean_run_frames < 1.2);
  CHECK_THROWS(stream_rate(std::vector<TimeNs>{0, 1}));
}

TEST_CASE("allan_fit_uncertainty gives a small sigma for N on white noise and bounds an unseen K", "[characterise]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double rate = 200, N = 1e-4;
  std::vector<double> y;
  for (int i = 0; i < 60 * 200; ++i) y.push_back(N * std::sqrt(rate) * n01(rng));
  const auto curve = overlapping_adev_curve(y, 1.0 / rate);
  const AllanNoiseFit fit = fit_allan_noise(curve);
  const AllanFitUncertainty u = allan_fit_uncertainty(curve, fit);
  CHECK(fit.white_density == Approx(N).epsilon(0.05));
  CHECK(u.white_density_sigma > 0);
  CHECK(u.white_density_sigma < 0.05 * N);
  CHECK(std::abs(fit.white_density - N) < 4 * u.white_density_sigma);
  CHECK_FALSE(u.random_walk_resolved);
  CHECK(u.random_walk_sigma > 0);
}

namespace {
// A gyro at `rate_hz` turning as a hand does (up to 2 rad/s at 0.15 to 1 Hz), with white noise of
// `density`, a slow bias wander and, when `quantum` > 0, quantised output.
void hand_gyro(double rate_hz, double seconds, double density, double quantum, std::vector<TimeNs>& t,
               std::vector<Vec3>& w, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double dt = 1.0 / rate_hz, sigma = density / std::sqrt(dt);
  Vec3 bias(0.01, -0.02, 0.005);
  for (int k = 0; k * dt < seconds; ++k) {
    const double s = k * dt;
    bias += Vec3(n01(rng), n01(rng), n01(rng)) * (1e-4 * std::sqrt(dt));
    Vec3 x = Vec3(2.0 * std::sin(2.0 * s), 1.5 * std::sin(0.9 * s + 1.0), 0.8 * std::sin(6.0 * s)) + bias +
             Vec3(n01(rng), n01(rng), n01(rng)) * sigma;
    if (quantum > 0) x = (x / quantum).array().round().matrix() * quantum;
    t.push_back(s_to_ns(s));
    w.push_back(x);
  }
}
}  // namespace

TEST_CASE("gyro_high_frequency_noise reads the white density through a hand's motion", "[characterise]") {
  std::vector<TimeNs> t;
  std::vector<Vec3> w;
  const double N = 1e-4;
  SECTION("plain") {
    hand_gyro(285.714, 60.0, N, 0.0, t, w, 7);
    const HighFrequencyNoise h = gyro_high_frequency_noise(t, w);
    for (int i = 0; i < 3; ++i) CHECK(h.density[i] == Approx(N).epsilon(0.10));
  }
  SECTION("quantised to about one per-sample sigma, as BROAD's gyro") {
    hand_gyro(285.714, 60.0, N, N * std::sqrt(285.714), t, w, 8);
    const HighFrequencyNoise h = gyro_high_frequency_noise(t, w);
    for (int i = 0; i < 3; ++i) CHECK(h.density[i] == Approx(N).epsilon(0.10));
  }
  SECTION("ten times the noise reads ten times the density") {
    hand_gyro(100.0, 60.0, 10 * N, 0.0, t, w, 9);
    const HighFrequencyNoise h = gyro_high_frequency_noise(t, w);
    for (int i = 0; i < 3; ++i) CHECK(h.density[i] == Approx(10 * N).epsilon(0.10));
  }
  SECTION("only inside the spans, across a gap") {
    hand_gyro(200.0, 60.0, N, 0.0, t, w, 10);
    // Ten times the noise outside [10 s, 40 s], and a dropped stretch inside it.
    std::mt19937_64 rng(11);
    std::normal_distribution<double> n01(0.0, 1.0);
    for (std::size_t k = 0; k < t.size(); ++k)
      if (t[k] < s_to_ns(10.0) || t[k] > s_to_ns(40.0))
        w[k] += Vec3(n01(rng), n01(rng), n01(rng)) * (9 * N / std::sqrt(0.005));
    // Five gaps of 0.5 s: their triplets would add some 25 % to the mean |d| if the spacing
    // check let them in.
    for (const int at : {2400, 3600, 4800, 6000, 7200}) {
      t.erase(t.begin() + at, t.begin() + at + 100);
      w.erase(w.begin() + at, w.begin() + at + 100);
    }
    const std::vector<std::pair<TimeNs, TimeNs>> spans{{s_to_ns(10.0), s_to_ns(40.0)}};
    const HighFrequencyNoise h = gyro_high_frequency_noise(t, w, spans);
    CHECK(h.triplets > 5000);
    CHECK(h.triplets < 6000 - 5 * 100);
    for (int i = 0; i < 3; ++i) CHECK(h.density[i] == Approx(N).epsilon(0.10));
  }
  SECTION("too few samples give zero") {
    hand_gyro(100.0, 0.5, N, 0.0, t, w, 12);
    CHECK(gyro_high_frequency_noise(t, w).triplets == 0);
  }
}

namespace {
// A hand-held marker tilting through +-40 deg (so gravity turns in the gyro's axes) with a gyro
// whose bias follows the specific force by K, white gyro noise, and 20 Hz OTS frames of 0.03 deg
// noise (`turning` 0: a still marker). The gyro is mounted by R (omega_M = R omega_meas, the gyro map
// G = R) and stamped offset_s late. Returns the fit over `seconds`.
GSensitivityFit g_sensitivity_of(const Mat3& K, double seconds, std::uint64_t seed, double turning = 1.0,
                                 const Mat3& R = Mat3::Identity(), double offset_s = 0.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double dt = 1.0 / 200.0, N = 1.5e-4, ots_sigma = 0.03 * kRadPerDeg;
  const Vec3 bias(0.004, -0.002, 0.003);
  std::vector<TimeNs> t;
  std::vector<Vec3> w, a;
  std::vector<OtsSample> frames;
  Quat q = Quat::Identity();
  for (int k = 0; k * dt <= seconds; ++k) {
    const double s = k * dt;
    Vec3 omega(0.7 * std::sin(0.31 * s) + 0.3 * std::sin(1.7 * s), 0.6 * std::sin(0.23 * s + 1.0) + 0.3 * std::sin(2.1 * s),
                     0.5 * std::sin(0.41 * s + 2.0));
    omega *= turning;
    if (k > 0) q = (q * so3::exp_quat(omega * dt)).normalized();
    // In the IMU's axes: the body's rate and specific force (still centre: f = -g) turned by R^T.
    const Vec3 f = R.transpose() * (q.conjugate() * Vec3(0, 0, kStandardGravity));
    t.push_back(s_to_ns(s + offset_s));
    a.push_back(f);
    w.push_back(R.transpose() * omega + bias + K * f + Vec3(n01(rng), n01(rng), n01(rng)) * (N / std::sqrt(dt)));
    if (k % 10 == 0) {
      OtsSample o;
      o.t_ns = s_to_ns(s);
      o.visible = true;
      o.q_OM = (q * so3::exp_quat(Vec3(n01(rng), n01(rng), n01(rng)) * ots_sigma)).normalized();
      frames.push_back(o);
    }
  }
  const calib::GyroIntegral gyro(t, w);
  const auto inc = calib::orientation_increments(frames, s_to_ns(0.075));
  return fit_g_sensitivity(gyro, inc, t, a, offset_s, R);
}
}  // namespace

TEST_CASE("fit_g_sensitivity recovers a gyro bias that follows the specific force", "[characterise]") {
  const double per_g = kRadPerDeg / kStandardGravity;  // 1 deg/s per g in rad/s per m/s^2
  SECTION("0.1 deg/s/g on the diagonal and 0.05 across, within 3 sigma and 20 %") {
    Mat3 K;
    K << 0.10, 0.05, 0.0, 0.0, 0.10, -0.05, 0.05, 0.0, 0.10;
    K *= per_g;
    const GSensitivityFit g = g_sensitivity_of(K, 240.0, 21);
    INFO("K [deg/s/g]\n" << g.K / per_g << "\nsigma\n" << g.K_sigma / per_g);
    CHECK(g.chunks >= 90u);
    CHECK(g.significant);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        CHECK(std::abs(g.K(r, c) - K(r, c)) < 3.0 * g.K_sigma(r, c));
        CHECK(std::abs(g.K(r, c) - K(r, c)) < 0.02 * per_g);
      }
  }
  SECTION("through a mounting rotation and a clock offset") {
    Mat3 K;
    K << 0.10, 0.0, 0.05, -0.05, 0.10, 0.0, 0.0, 0.05, 0.10;
    K *= per_g;
    const Mat3 R = so3::exp(Vec3(0.4, -0.6, 0.9));
    const GSensitivityFit g = g_sensitivity_of(K, 240.0, 22, 1.0, R, 0.012);
    INFO("K [deg/s/g]\n" << g.K / per_g << "\nsigma\n" << g.K_sigma / per_g);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) CHECK(std::abs(g.K(r, c) - K(r, c)) < std::max(3.0 * g.K_sigma(r, c), 0.01 * per_g));
  }
  SECTION("none: not significant in most of ten draws, and the sigmas hold") {
    int significant = 0;
    double z2 = 0;
    for (std::uint64_t seed = 30; seed < 40; ++seed) {
      const GSensitivityFit g = g_sensitivity_of(Mat3::Zero(), 120.0, seed);
      significant += g.significant ? 1 : 0;
      z2 += (g.K.array() / g.K_sigma.array()).square().sum() / 9.0;
    }
    CHECK(significant <= 2);
    CHECK(z2 / 10 < 1.6);
  }
  SECTION("a still marker (the force does not vary) and a short motion are errors") {
    CHECK_THROWS_AS(g_sensitivity_of(Mat3::Zero(), 120.0, 5, 0.0), std::invalid_argument);
    CHECK_THROWS_AS(g_sensitivity_of(Mat3::Zero(), 10.0, 5), std::invalid_argument);
  }
}
