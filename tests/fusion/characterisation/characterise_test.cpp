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
