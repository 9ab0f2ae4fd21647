#include <catch2/catch.hpp>

#include <Eigen/Cholesky>
#include <cmath>

#include "fusion/filters/paper_filter.hpp"
#include "synthetic_stream.hpp"

using namespace otsimu;
using namespace otsimu::testing;

namespace {
double rel_s(const SyntheticOptions& o, TimeNs t) { return ns_to_s(t - o.t0_ns); }
bool at_time(const SyntheticOptions& o, TimeNs t, double t_s) { return std::abs(rel_s(o, t) - t_s) < 1e-6; }
}  // namespace

TEST_CASE("paper filter: first frame initialises, and cov_theta_O is its Euler P mapped to the O frame",
          "[filters][paper]") {
  SyntheticOptions o;
  o.duration_s = 0.5;
  const FilterConfig cfg = matching_config(o);
  PaperFilter f(cfg, calibration_for(o));
  CHECK_FALSE(f.estimate().initialised);
  bool done = false;
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (done || e.is_imu) return;
    done = true;
    const FilterEstimate est = f.estimate();
    REQUIRE(est.initialised);
    CHECK(so3::angle_between(est.q_OM, e.ots.q_OM) < 1e-12);
    // P = C R_ots C^T in Euler coordinates and E = C^-1, so E P E^T = R_ots exactly.
    CHECK((est.cov_theta_O - ots_orientation_covariance(cfg.noise)).norm() < 1e-18);
    CHECK(f.covariance_euler().isApprox(so3::euler_zyx_rates_from_fixed_omega(f.euler_zyx()) *
                                        ots_orientation_covariance(cfg.noise) *
                                        so3::euler_zyx_rates_from_fixed_omega(f.euler_zyx()).transpose()));
    CHECK_FALSE(f.bias_from_data());
  });
  CHECK(done);
}

TEST_CASE("paper filter: fusion removes OTS scattering while visible", "[filters][paper]") {
  // The paper's claim (abstract, section 2.2): the fused output is better than the raw OTS.
  SyntheticOptions o;
  o.duration_s = 20.0;
  PaperFilter f(matching_config(o), calibration_for(o));
  double fused = 0.0, raw = 0.0;
  int n = 0;
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (!e.is_imu && rel_s(o, e.ots.t_ns) > 3.0) {
      fused += std::pow(orientation_error(e.q_OM_true, f.estimate().q_OM), 2);
      raw += std::pow(orientation_error(e.q_OM_true, e.ots.q_OM), 2);
      ++n;
    }
  });
  const double fused_rms = std::sqrt(fused / n), raw_rms = std::sqrt(raw / n);
  INFO("RMS deg: fused " << fused_rms * kDegPerRad << ", raw OTS " << raw_rms * kDegPerRad);
  // Raw: |v| of a 3-axis 0.12 deg Gaussian has RMS 0.12 sqrt(3) = 0.208 deg.
  CHECK(raw_rms * kDegPerRad == Approx(0.208).epsilon(0.1));
  CHECK(fused_rms < 0.5 * raw_rms);
}

TEST_CASE("paper filter: the bias least squares over the visible window (section 2.2.2)", "[filters][paper][bias]") {
  // The start-up bias is 0.05 deg/s off per axis. Over 30 seeds, after 10 s visible, the bias
  // error must match the least squares' own sigma (average of |db|^2 / sigma^2 per axis ~ 1;
  // 90 values: 95% band of chi2(90)/90 is [0.72, 1.31]) and that sigma be near the floor
  // (0.0034 deg/s at 10 s, eskf_test.cpp); until bias_min_window_s the start-up bias is used.
  constexpr int kSeeds = 30;
  SyntheticOptions o;
  o.duration_s = 10.0;
  const Vec3 start_error = Vec3(0.05, -0.05, 0.05) * kRadPerDeg;
  const FilterConfig cfg = matching_config(o);
  double z2 = 0.0;
  Vec3 sigma = Vec3::Zero();
  for (int seed = 0; seed < kSeeds; ++seed) {
    o.seed = static_cast<std::uint64_t>(300 + seed);
    const FusionCalibration cal = calibration_for(o, start_error);
    PaperFilter f(cfg, cal);
    generate(o, [&](const Event& e) {
      feed(f, e);
      if (e.is_imu) return;
      const double t = rel_s(o, e.ots.t_ns);
      if (t < cfg.paper.bias_min_window_s - 1e-9) {
        CHECK_FALSE(f.bias_from_data());
        CHECK(f.estimate().gyro_bias_I2 == cal.gyro_bias_I2);
      }
      if (at_time(o, e.ots.t_ns, 10.0)) {
        CHECK(f.bias_from_data());
        CHECK(f.accumulated_s() == Approx(10.0));
        const FilterEstimate est = f.estimate();
        const Vec3 db = e.gyro_bias_I2_true - est.gyro_bias_I2;
        sigma = est.cov_gyro_bias.diagonal().cwiseSqrt();
        z2 += db.cwiseQuotient(sigma).squaredNorm();
      }
    });
  }
  const double avg = z2 / (3 * kSeeds);
  INFO("average normalised squared bias error " << avg << ", sigma " << (sigma * kDegPerRad).transpose() << " deg/s");
  CHECK(avg > 0.72);
  CHECK(avg < 1.31);
  // Unit-weight least squares ignores the gyro noise's correlation: a little above the floor.
  for (int i = 0; i < 3; ++i) CHECK(sigma[i] * kDegPerRad == Approx(0.0034).epsilon(0.15));
}

TEST_CASE("paper filter: occlusion switches H off (opt = 1) and carries the window's information",
          "[filters][paper][occlusion]") {
  SyntheticOptions o;
  o.duration_s = 20.0;
  o.occlusions = {{8.0, 12.0}};
  PaperFilter f(matching_config(o), calibration_for(o, Vec3(0.05, 0.05, 0.05) * kRadPerDeg));
  std::int64_t accepted_at_8 = -1;
  Vec3 bias_at_8 = Vec3::Zero();
  Mat3 bias_cov_at_8 = Mat3::Zero();
  double trace_prev = 0.0;
  generate(o, [&](const Event& e) {
    feed(f, e);
    const double t = rel_s(o, e.is_imu ? e.imu.t_ns : e.ots.t_ns);
    if (!e.is_imu && at_time(o, e.ots.t_ns, 7.95)) {
      accepted_at_8 = f.diagnostics().ots_accepted;
      bias_at_8 = f.estimate().gyro_bias_I2;
      bias_cov_at_8 = f.estimate().cov_gyro_bias;
      trace_prev = f.estimate().cov_theta_O.trace();
    }
    if (t > 8.0 && t < 12.0 && e.is_imu && e.imu.imu == ImuId::I2) {
      // No OTS correction: only the prediction; the bias frozen, P growing.
      CHECK(f.diagnostics().ots_accepted == accepted_at_8);
      CHECK(f.estimate().gyro_bias_I2 == bias_at_8);
      CHECK(f.estimate().cov_theta_O.trace() > trace_prev);
      trace_prev = f.estimate().cov_theta_O.trace();
    }
  });
  CHECK(f.diagnostics().ots_occluded == 80);
  // After the occlusion the next window starts from the carried prior: after 8 s more of data
  // the bias is better known than after the first 8 s (information adds up).
  CHECK(f.estimate().cov_gyro_bias.trace() < 0.8 * bias_cov_at_8.trace());
  CHECK(f.accumulated_s() == Approx(16.0).margin(0.06));
}

TEST_CASE("paper filter: Euler wrap at yaw = +-180 deg", "[filters][paper][euler]") {
  // The marker turns +-10 deg about O's z through yaw = 180 deg: the yaw wraps every 2.5 s.
  SyntheticOptions o;
  o.duration_s = 10.0;
  o.q_WO = Quat::Identity();  // O's z is vertical: the stage turns the yaw
  o.q_OM0 = Quat(Eigen::AngleAxisd(kPi, Vec3::UnitZ()) * Eigen::AngleAxisd(0.2, Vec3::UnitX()));
  PaperFilter f(matching_config(o), calibration_for(o));
  double worst = 0.0;
  int wraps = 0;
  double last_yaw = 0.0;
  bool first = true;
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (!e.is_imu || e.imu.imu != ImuId::I2 || !f.estimate().initialised) return;
    worst = std::max(worst, orientation_error(e.q_OM_true, f.estimate().q_OM));
    const double yaw = f.euler_zyx().z();
    if (!first && std::abs(yaw - last_yaw) > kPi) ++wraps;
    CHECK(std::abs(yaw) <= kPi);
    last_yaw = yaw;
    first = false;
  });
  CHECK(wraps >= 4);
  CHECK(worst * kDegPerRad < 0.2);
}

TEST_CASE("paper filter: near the pitch singularity it stays finite and accurate", "[filters][paper][euler]") {
  // R_WO = Rx(90 deg) makes O's y axis vertical, so the stage turns R_OM about y: from pitch
  // 88 deg the sine sweeps the pitch through the 90 deg singularity (78 .. 98 deg).
  SyntheticOptions o;
  o.duration_s = 10.0;
  o.q_WO = Quat(Eigen::AngleAxisd(0.5 * kPi, Vec3::UnitX()));
  o.q_OM0 = Quat(Eigen::AngleAxisd(88.0 * kRadPerDeg, Vec3::UnitY()));
  PaperFilter f(matching_config(o), calibration_for(o));
  double worst = 0.0;
  bool entered = false;
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (!e.is_imu || e.imu.imu != ImuId::I2 || !f.estimate().initialised) return;
    const FilterEstimate est = f.estimate();
    REQUIRE(est.q_OM.coeffs().allFinite());
    REQUIRE(est.cov_theta_O.allFinite());
    entered = entered || std::abs(f.euler_zyx().y()) > 85.0 * kRadPerDeg;
    worst = std::max(worst, orientation_error(e.q_OM_true, est.q_OM));
  });
  CHECK(entered);
  CHECK(f.diagnostics().numerical_repairs >= 1);  // entries into the singular zone
  CHECK(f.diagnostics().healthy);
  CHECK(worst * kDegPerRad < 0.6);
}

namespace {
// The bench rig's geometry (scenarios/, `otsimu simulate`): the stage turns the marker about
// O's axis (0, -0.966, -0.259), and R_OM sits at ZYX Euler angles near (-90, 75, 90) deg, so the
// 10 deg sine sweeps roll and yaw by about +-33 deg each while pitch stays in 72..75 deg: the
// Euler rates are ~3.3x the body rate. pitch0_deg moves the start pose closer to the singularity.
SyntheticOptions rig_geometry(double period_s, double pitch0_deg = 75.0) {
  SyntheticOptions o;
  o.period_s = period_s;
  o.q_WO = Quat::FromTwoVectors(Vec3(0.0, -0.9659258, -0.2588190), Vec3::UnitZ());
  o.q_OM0 = Quat(so3::euler_zyx_to_matrix(Vec3(-90.0, pitch0_deg, 90.0) * kRadPerDeg));
  o.q_MI2 = Quat(0.8713783, -0.0630106, 0.3533097, 0.3345174).normalized();
  return o;
}
}  // namespace

TEST_CASE("paper filter: Eq. (5) tracks a fast sine with exact sensors (no integration drift)",
          "[filters][paper][euler][motion]") {
  // Noiseless gyro and OTS, the filter told the usual noise figures: the Euler state must follow
  // the truth while visible and, with the bias known exactly, not drift when the OTS is lost.
  // Forward Euler on Eq. (5) (C_ref and R_OM at the interval's start) misses the curvature of the
  // Euler-angle path by ~dt^2/2 per step: in this geometry, at the 2 s period (31 deg/s peak),
  // 0.66 deg of visible-phase RMS error and 0.175 deg/s of drift, both ~ omega^2 dt.
  const double period = GENERATE(2.0, 6.0);
  const double pitch0 = GENERATE(75.0, 82.0);
  SyntheticOptions o = rig_geometry(period, pitch0);
  o.duration_s = 20.0;
  o.occlusions = {{10.0, 30.0}};
  o.gyro_noise_density = 0.0;
  o.gyro_random_walk = 0.0;
  o.ots_sigma_rad = 0.0;
  FilterConfig cfg = matching_config(o);
  cfg.noise.gyroscope_noise_density = 0.005 * kRadPerDeg;
  cfg.noise.gyroscope_random_walk = 2.0e-6;
  cfg.noise.ots_orientation_sigma_rad = 0.12 * kRadPerDeg;
  // The start-up bias is exact: any error is the prediction's.
  PaperFilter f(cfg, calibration_for(o));
  double s2 = 0.0, worst = 0.0, max_pitch = 0.0;
  int n = 0;
  std::vector<std::pair<double, double>> occluded;
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (e.is_imu || !f.estimate().initialised) return;
    const double t = rel_s(o, e.ots.t_ns);
    const double err = orientation_error(e.q_OM_true, f.estimate().q_OM) * kDegPerRad;
    max_pitch = std::max(max_pitch, std::abs(f.euler_zyx().y()) * kDegPerRad);
    if (e.ots.visible) {
      s2 += err * err;
      ++n;
      worst = std::max(worst, err);
    } else {
      occluded.emplace_back(t, err);
    }
  });
  const double rms = std::sqrt(s2 / n);
  const double slope = ls_slope(occluded);
  INFO("period " << period << " s, pitch0 " << pitch0 << " deg (max " << max_pitch << "): visible RMS " << rms
                 << " deg, worst " << worst << " deg; occluded drift " << slope << " deg/s");
  CHECK(max_pitch < cfg.paper.pitch_limit_deg);  // Eq. (5) itself, not the SO(3) fallback
  CHECK(f.diagnostics().numerical_repairs == 0);
  // 4 % of the OTS accuracy (forward Euler: 0.076 to 0.86 deg worst here; the midpoint rule
  // 0.0018 at 2 s, pitch 82 deg); 1/10 of the estimation floor (0.0054 deg/s).
  CHECK(worst < 0.005);
  CHECK(std::abs(slope) < 5e-4);
}

TEST_CASE("paper filter: the bias least squares is exact under fast motion (no leak of motion into db)",
          "[filters][paper][bias][motion]") {
  // Section 2.2.2 with the marker turning at up to 31 deg/s: with noiseless sensors e_k =
  // Phi_k c + J_k db holds to second order in db, so the learned bias must be the truth.
  const double period = GENERATE(2.0, 6.0);
  SyntheticOptions o = rig_geometry(period);
  o.duration_s = 10.0;
  o.gyro_noise_density = 0.0;
  o.gyro_random_walk = 0.0;
  o.ots_sigma_rad = 0.0;
  o.gyro_bias_step_I2 = Vec3(0.03, -0.03, 0.03) * kRadPerDeg;
  o.bias_step_s = 0.0;
  FilterConfig cfg = matching_config(o);
  cfg.noise.gyroscope_noise_density = 0.005 * kRadPerDeg;
  cfg.noise.ots_orientation_sigma_rad = 0.12 * kRadPerDeg;
  PaperFilter f(cfg, calibration_for(o));
  Vec3 db = Vec3::Constant(1.0);
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (!e.is_imu && at_time(o, e.ots.t_ns, 10.0)) db = e.gyro_bias_I2_true - f.estimate().gyro_bias_I2;
  });
  INFO("period " << period << " s: bias error " << (db * kDegPerRad).transpose() << " deg/s");
  CHECK(f.bias_from_data());
  CHECK(db.norm() * kDegPerRad < 1e-5);  // the step is 0.052 deg/s
}

TEST_CASE("paper filter: with no systematic error source, faster motion does not diverge faster",
          "[filters][paper][motion]") {
  // Table 5's setting on the rig geometry with only white gyro noise, the bias random walk, a
  // 0.03 deg/s/axis bias step and OTS noise: the divergence rate is the bias error's, the same
  // at a 2 s and a 6 s period (same seeds, same noise), and the fused output beats the raw OTS
  // while visible at either speed.
  constexpr int kSeeds = 12;
  double rate2[2] = {0.0, 0.0};
  double fused2[2] = {0.0, 0.0}, raw2[2] = {0.0, 0.0};
  int nvis[2] = {0, 0};
  const double periods[2] = {2.0, 6.0};
  for (int p = 0; p < 2; ++p) {
    for (int seed = 0; seed < kSeeds; ++seed) {
      SyntheticOptions o = rig_geometry(periods[p]);
      o.seed = static_cast<std::uint64_t>(900 + seed);
      o.duration_s = 20.0;
      o.occlusions = {{10.0, 30.0}};
      o.gyro_bias_step_I2 = Vec3(0.03, -0.03, 0.03) * kRadPerDeg;
      o.bias_step_s = 0.0;
      PaperFilter f(matching_config(o), calibration_for(o));
      std::vector<std::pair<double, double>> occluded;
      generate(o, [&](const Event& e) {
        feed(f, e);
        if (e.is_imu || !f.estimate().initialised) return;
        const double t = rel_s(o, e.ots.t_ns);
        const double err = orientation_error(e.q_OM_true, f.estimate().q_OM);
        if (!e.ots.visible) {
          occluded.emplace_back(t, err * kDegPerRad);
        } else if (t > 3.0) {
          fused2[p] += err * err;
          raw2[p] += std::pow(orientation_error(e.q_OM_true, e.ots.q_OM), 2);
          ++nvis[p];
        }
      });
      rate2[p] += std::pow(ls_slope(occluded), 2) / kSeeds;
    }
  }
  const double rate_fast = std::sqrt(rate2[0]), rate_slow = std::sqrt(rate2[1]);
  const double fused_fast = std::sqrt(fused2[0] / nvis[0]), raw_fast = std::sqrt(raw2[0] / nvis[0]);
  const double fused_slow = std::sqrt(fused2[1] / nvis[1]);
  INFO("RMS divergence rate deg/s: period 2 s " << rate_fast << ", 6 s " << rate_slow << "; visible RMS deg: fused "
                                                 << fused_fast * kDegPerRad << " / " << fused_slow * kDegPerRad
                                                 << ", raw OTS " << raw_fast * kDegPerRad);
  // Floor at 10 s: 0.0034 deg/s per axis (the bias least squares test above), ~0.006 deg/s in
  // |error| slope; forward Euler on Eq. (5) gave 0.175 deg/s at 2 s and 0.018 at 6 s here.
  CHECK(rate_fast < 1.5 * rate_slow);
  CHECK(rate_fast < 0.012);
  CHECK(fused_fast < 0.6 * raw_fast);
}
