// The gyro-OTS disagreement in motion (fusion/characterisation/disagreement.hpp) on synthetic
// recordings of known parameters: a marker turning about a tilted axis, a gyro with white noise and
// a Gauss-Markov bias, an OTS with white and Gauss-Markov orientation errors.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "fusion/characterisation/disagreement.hpp"
#include "fusion/so3.hpp"

using namespace otsimu;
using namespace otsimu::characterisation;

namespace {

struct Truth {
  double ots_white_rad = 0, ots_corr_rad = 0, ots_tau_s = 1;
  double gyro_white = 0, gyro_bias_rad_s = 0, gyro_tau_s = 1;
};

struct Synthetic {
  std::vector<TimeNs> t_imu;
  std::vector<Vec3> w_imu;
  std::vector<calib::OrientationIncrement> inc;
};

// duration_s of a marker turning at a slowly varying rate, IMU at 200 Hz, OTS at 20 Hz; gaps
// (every gap_every_s, gap_s long) hide OTS frames.
Synthetic make(const Truth& p, double duration_s, std::uint64_t seed, double gap_every_s = 0, double gap_s = 0,
               double rate_scale = 1.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double imu_dt = 0.005, ots_dt = 0.05;
  const auto rate = [rate_scale](double t) -> Vec3 {  // a Vec3, not an Eigen expression over a temporary
    return rate_scale * Vec3(0.3 * std::sin(0.21 * t), 0.2 * std::cos(0.13 * t), 0.25 + 0.1 * std::sin(0.07 * t));
  };
  Synthetic s;
  Quat q = Quat::Identity();
  Vec3 bias = p.gyro_bias_rad_s * Vec3(n01(rng), n01(rng), n01(rng));
  Vec3 ec = p.ots_corr_rad * Vec3(n01(rng), n01(rng), n01(rng));
  const double phi_b = std::exp(-imu_dt / p.gyro_tau_s), phi_c = std::exp(-ots_dt / p.ots_tau_s);
  std::vector<std::pair<TimeNs, Quat>> frames;
  const int steps_per_frame = 10;
  const int n = static_cast<int>(duration_s / imu_dt);
  frames.push_back({0, q});
  for (int k = 1; k <= n; ++k) {
    const double t = k * imu_dt;
    const Vec3 w = rate(t - 0.5 * imu_dt);
    q = (q * so3::exp_quat(w * imu_dt)).normalized();
    bias = phi_b * bias + p.gyro_bias_rad_s * std::sqrt(1 - phi_b * phi_b) * Vec3(n01(rng), n01(rng), n01(rng));
    const Vec3 white = p.gyro_white / std::sqrt(imu_dt) * Vec3(n01(rng), n01(rng), n01(rng));
    s.t_imu.push_back(s_to_ns(t));
    s.w_imu.push_back(w + bias + white);
    if (k % steps_per_frame == 0) {
      ec = phi_c * ec + p.ots_corr_rad * std::sqrt(1 - phi_c * phi_c) * Vec3(n01(rng), n01(rng), n01(rng));
      const Vec3 e = ec + p.ots_white_rad * Vec3(n01(rng), n01(rng), n01(rng));
      const bool gap = gap_every_s > 0 && std::fmod(t, gap_every_s) < gap_s;
      if (!gap) frames.push_back({s_to_ns(t), (so3::exp_quat(e) * q).normalized()});
    }
  }
  for (std::size_t i = 1; i < frames.size(); ++i) {
    if (frames[i].first - frames[i - 1].first > s_to_ns(1.5 * ots_dt)) continue;
    calib::OrientationIncrement k;
    k.t0_ns = frames[i - 1].first;
    k.t1_ns = frames[i].first;
    k.q0_OM = frames[i - 1].second;
    k.q1_OM = frames[i].second;
    k.dtheta_M = so3::log(k.q0_OM.conjugate() * k.q1_OM);
    s.inc.push_back(k);
  }
  return s;
}

DisagreementFit fit(const Synthetic& s) {
  return fit_disagreement(calib::GyroIntegral(s.t_imu, s.w_imu), s.inc, 0.0, Mat3::Identity(), Vec3::Zero());
}

}  // namespace

TEST_CASE("fit_disagreement separates the white gyro noise from a correlated OTS error", "[disagreement]") {
  // The in-motion case of a real rig: a white OTS floor, an OTS error correlated over 0.4 s that
  // levels off, and a gyro white noise 10x a MEMS gyro's at rest.
  Truth p;
  p.ots_white_rad = 0.03 * kRadPerDeg;
  p.ots_corr_rad = 0.08 * kRadPerDeg;
  p.ots_tau_s = 0.4;
  p.gyro_white = 1e-3;
  const DisagreementFit f = fit(make(p, 600, 11));
  CHECK(f.lag_s.size() >= 10);
  CHECK(f.gyro_white_density == Approx(p.gyro_white).epsilon(0.10));
  CHECK(f.ots_correlated.resolved);
  CHECK(f.ots_correlated.sigma == Approx(p.ots_corr_rad).epsilon(0.15));
  CHECK(f.ots_correlated.tau_lo_s <= p.ots_tau_s);
  CHECK(f.ots_correlated.tau_hi_s >= p.ots_tau_s);
  CHECK(f.ots_white_rad == Approx(p.ots_white_rad).epsilon(0.25));
  CHECK_FALSE(f.gyro_bias.resolved);  // none in the data
  // The two-lag figure the motion calibration takes (0.4 to 0.8 s) would sit on the OTS term's
  // rise: the white term alone, fitted to those lags, is well above the truth.
  const double q_two_lag = (f.var_rad2[4] - f.var_rad2[3]) / (f.lag_s[4] - f.lag_s[3]);
  CHECK(std::sqrt(q_two_lag) > 1.3 * p.gyro_white);
}

TEST_CASE("fit_disagreement finds a Gauss-Markov gyro bias on the scale of occlusion windows", "[disagreement]") {
  Truth p;
  p.ots_white_rad = 0.04 * kRadPerDeg;
  p.gyro_white = 3e-4;
  p.gyro_bias_rad_s = 0.05 * kRadPerDeg;
  p.gyro_tau_s = 20;
  int resolved = 0;
  std::vector<double> sig;
  // A marker turning slowly (0.04 rad/s): the residual is in the marker frame, where a body-frame
  // bias on a marker that turns through radians within tau is averaged (not asserted: its effect
  // on tau varies from draw to draw).
  for (std::uint64_t seed : {21u, 22u, 23u}) {
    const DisagreementFit f = fit(make(p, 900, seed, 0, 0, 0.1));
    INFO("seed " << seed << ": bias " << f.gyro_bias.sigma << " tau " << f.gyro_bias.tau_s << ", ots " << f.ots_correlated.sigma
                 << " tau " << f.ots_correlated.tau_s << ", white " << f.gyro_white_density << ", chi2 " << f.chi2_per_dof);
    CHECK(f.gyro_bias.resolved);
    CHECK(f.gyro_bias.tau_lo_s <= p.gyro_tau_s);
    CHECK(f.gyro_bias.tau_hi_s >= p.gyro_tau_s);
    resolved += f.gyro_bias.resolved ? 1 : 0;
    sig.push_back(f.gyro_bias.sigma);
    // The white noise (3e-4) is below the bias's and the OTS's share at every interval: only a bound.
    CHECK(f.gyro_white_density < 2 * p.gyro_white);
    CHECK_FALSE(f.ots_correlated.resolved);
  }
  CHECK(resolved == 3);
  // Over lags up to 25.6 s of a 900 s recording: sigma within 40 % per draw (tau is loose: its
  // range is checked above).
  for (double s : sig) CHECK(s == Approx(p.gyro_bias_rad_s).epsilon(0.4));
}

TEST_CASE("fit_disagreement takes intervals across gaps and refuses too short a motion", "[disagreement]") {
  Truth p;
  p.ots_white_rad = 0.03 * kRadPerDeg;
  p.gyro_white = 1e-3;
  // 2 s gaps every 40 s: an interval needs only its two end frames, so the lags still reach 25.6 s.
  const DisagreementFit f = fit(make(p, 400, 31, 40, 2));
  CHECK(f.lag_s.back() > 25.0);
  // The fitted model follows the true one at every interval within 3 sigma of a median variance
  // from that many independent intervals (1.65 sqrt(2 / n)), the white share within 15 %.
  const DisagreementModel truth{p.ots_white_rad, 0.0, 1.0, p.gyro_white, 0.0, 1.0};
  for (std::size_t i = 0; i < f.lag_s.size(); ++i) {
    INFO("T " << f.lag_s[i] << " s");
    CHECK(std::abs(f.model_rad2[i] - truth(f.lag_s[i])) <= 3 * 1.65 * std::sqrt(2.0 / f.independent[i]) * truth(f.lag_s[i]));
  }
  CHECK(f.gyro_white_density == Approx(p.gyro_white).epsilon(0.15));
  // 10 s of motion: intervals up to 1.25 s, five lengths, too few.
  CHECK_THROWS_WITH(fit(make(p, 10, 32)), Catch::Contains("6 interval lengths"));
}

TEST_CASE("DisagreementModel levels off for the OTS term and grows without bound for the gyro's", "[disagreement]") {
  DisagreementModel ots{0.0, 1e-3, 0.5, 0.0, 0.0, 1.0};
  CHECK(ots(100.0) == Approx(2e-6).epsilon(1e-9));
  CHECK(ots(0.5) == Approx(2e-6 * (1 - std::exp(-1.0))).epsilon(1e-9));
  DisagreementModel bias{0.0, 0.0, 1.0, 0.0, 1e-3, 10.0};
  // T << tau: sigma^2 T^2 (a constant bias over the interval); T >> tau: 2 sigma^2 tau T.
  CHECK(bias(0.01) == Approx(1e-6 * 1e-4).epsilon(1e-3));
  CHECK(bias(1e4) == Approx(2e-6 * 10.0 * (1e4 - 10.0)).epsilon(1e-6));
}
