#include <catch2/catch.hpp>

#include <Eigen/Cholesky>
#include <cmath>
#include <vector>

#include "fusion/filters/chi2.hpp"
#include "fusion/filters/eskf.hpp"
#include "fusion/filters/filters.hpp"
#include "fusion/filters/paper_filter.hpp"
#include "synthetic_stream.hpp"

using namespace otsimu;
using namespace otsimu::testing;

namespace {

double rel_s(const SyntheticOptions& o, TimeNs t) { return ns_to_s(t - o.t0_ns); }
bool at_time(const SyntheticOptions& o, TimeNs t, double t_s) { return std::abs(rel_s(o, t) - t_s) < 1e-6; }

// Error state (dtheta_O, db) of an estimate: R_true = Exp(dtheta_O) R_est, b_true = b_est + db.
Eigen::Matrix<double, 6, 1> error_state(const Event& e, const FilterEstimate& est) {
  Eigen::Matrix<double, 6, 1> d;
  d << so3::log(e.q_OM_true * est.q_OM.conjugate()), e.gyro_bias_I2_true - est.gyro_bias_I2;
  return d;
}

double nees(const Eigen::VectorXd& err, const Eigen::MatrixXd& P) { return err.dot(P.llt().solve(err)); }

struct Band {
  double lo, hi;
};
// 95% band of the average of n independent chi2(dof) values: chi2(n dof) / n.
Band averaged_band(int dof, int n) {
  return {chi2_quantile(0.025, dof * n) / n, chi2_quantile(0.975, dof * n) / n};
}

}  // namespace

TEST_CASE("eskf initialises from the first visible OTS frame", "[filters][eskf]") {
  SyntheticOptions o;
  o.duration_s = 1.0;
  o.occlusions = {{0.0, 0.22}};  // frames at 0, 50, ..., 200 ms occluded; 250 ms is the first seen
  const FilterConfig cfg = matching_config(o);
  const FusionCalibration cal = calibration_for(o);
  EskfFilter f(cfg, cal);
  bool checked = false;
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (e.is_imu || checked) return;
    if (!e.ots.visible) {
      CHECK_FALSE(f.estimate().initialised);
      return;
    }
    checked = true;
    const FilterEstimate est = f.estimate();
    REQUIRE(est.initialised);
    CHECK(rel_s(o, est.t_ns) == Approx(0.25));
    // The first frame is taken as it is (no latency: it is at the state's time).
    CHECK(so3::angle_between(est.q_OM, e.ots.q_OM) < 1e-12);
    CHECK((est.gyro_bias_I2 - cal.gyro_bias_I2).norm() == 0.0);
    CHECK((est.cov_theta_O - ots_orientation_covariance(cfg.noise)).norm() < 1e-20);
    const double sb = cfg.initial_gyro_bias_sigma_rad_s;
    CHECK((est.cov_gyro_bias - Mat3::Identity() * sb * sb).norm() < 1e-20);
    CHECK(f.diagnostics().ots_occluded == 5);
    CHECK(f.diagnostics().ots_accepted == 1);
  });
  CHECK(checked);
}

TEST_CASE("eskf is consistent: averaged NEES and NIS lie in their 95% chi-square bands",
          "[filters][eskf][consistency]") {
  // 50 seeds of the paper's experiment: 10 deg / 5 s sine, visible for 20 s, then 5 s occluded.
  // The start-up bias error is drawn from the filter's own prior and the tilt correction runs
  // with its true noise (perfect synthetic calibration: no misalignment floor), so the filter's
  // model is the truth's and every averaged statistic must fall in its band.
  constexpr int kSeeds = 50;
  SyntheticOptions o;
  o.duration_s = 25.0;
  o.occlusions = {{20.0, 26.0}};
  FilterConfig cfg = matching_config(o);
  cfg.eskf.tilt.misalignment_sigma_rad = 0.0;
  const std::vector<double> checkpoints = {5.0, 20.0, 24.9};
  std::vector<double> nees_sum(checkpoints.size(), 0.0);
  double nis_sum = 0.0;
  int nis_count = 0;
  std::int64_t tilt_updates = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    o.seed = static_cast<std::uint64_t>(seed + 1);
    Rng prior(900 + static_cast<std::uint64_t>(seed));
    const FusionCalibration cal = calibration_for(o, cfg.initial_gyro_bias_sigma_rad_s * prior.normal3());
    EskfFilter f(cfg, cal);
    std::int64_t seen = 0;
    generate(o, [&](const Event& e) {
      feed(f, e);
      const FilterDiagnostics& d = f.diagnostics();
      if (!e.is_imu) {
        const std::int64_t n = d.ots_accepted + d.ots_gated;
        if (n > seen && n > 1) {  // every update but the initialisation
          nis_sum += d.last_nis;
          ++nis_count;
        }
        seen = n;
        return;
      }
      if (e.imu.imu != ImuId::I2) return;
      for (std::size_t i = 0; i < checkpoints.size(); ++i)
        if (at_time(o, e.imu.t_ns, checkpoints[i])) nees_sum[i] += nees(error_state(e, f.estimate()), f.covariance());
    });
    tilt_updates += f.diagnostics().tilt_updates;
  }
  const Band nees_band = averaged_band(6, kSeeds);
  for (std::size_t i = 0; i < checkpoints.size(); ++i) {
    const double avg = nees_sum[i] / kSeeds;
    INFO("t = " << checkpoints[i] << " s: average NEES " << avg << " in [" << nees_band.lo << ", " << nees_band.hi << "]");
    CHECK(avg > nees_band.lo);
    CHECK(avg < nees_band.hi);
  }
  const Band nis_band = averaged_band(3, nis_count);
  const double avg_nis = nis_sum / nis_count;
  INFO("average NIS " << avg_nis << " over " << nis_count << " updates, band [" << nis_band.lo << ", " << nis_band.hi << "]");
  CHECK(nis_count == kSeeds * 399);  // frames at 0.05 .. 19.95 s (the one at 0 initialises)
  CHECK(avg_nis > nis_band.lo);
  CHECK(avg_nis < nis_band.hi);
  // 5 s of occlusion, one tilt update per 0.5 s at most.
  CHECK(tilt_updates >= kSeeds * 9);
  CHECK(tilt_updates <= kSeeds * 10);
}

TEST_CASE("eskf bias: error matches its sigma, and the sigma is near the estimation floor",
          "[filters][eskf][bias]") {
  // The paper's figures: OTS 0.12 deg per axis at 20 Hz, gyro 0.005 deg/s/sqrt(Hz). A broad
  // prior (1 deg/s) so that the data, not the prior, decide.
  constexpr int kSeeds = 50;
  SyntheticOptions o;
  o.duration_s = 20.0;
  FilterConfig cfg = matching_config(o);
  cfg.initial_gyro_bias_sigma_rad_s = 1.0 * kRadPerDeg;
  const std::vector<double> times = {5.0, 10.0, 20.0};

  // The floor: the optimal linear estimator of a single axis' angle theta and bias b, in
  // information form (Y = P^-1), independent of the filter's covariance form:
  //   theta' = theta - dt b + w, w ~ N(0, sigma_g^2 dt);  b' = b + u, u ~ N(0, sigma_bw^2 dt);
  //   prediction: M = F^-T Y F^-1, Y^- = M - M (M + Q^-1)^-1 M;  OTS frame: Y += H^T H / sigma_ots^2.
  // Start: no information on the angle, 1/sigma_b0^2 on the bias; the first frame at t = 0.
  std::vector<double> floor_sigma;
  {
    using M2 = Eigen::Matrix2d;
    const double dt = ns_to_s(o.imu_dt_ns);
    M2 F;
    F << 1, -dt, 0, 1;
    const M2 Fi = F.inverse();
    const M2 Qi = Eigen::Vector2d(1.0 / (o.gyro_noise_density * o.gyro_noise_density * dt),
                                  1.0 / (o.gyro_random_walk * o.gyro_random_walk * dt))
                      .asDiagonal();
    M2 Y = Eigen::Vector2d(0.0, 1.0 / std::pow(cfg.initial_gyro_bias_sigma_rad_s, 2)).asDiagonal();
    const int per_frame = static_cast<int>(o.ots_dt_ns / o.imu_dt_ns);
    for (int k = 0; k <= 2000; ++k) {
      if (k > 0) {
        const M2 M = Fi.transpose() * Y * Fi;
        Y = M - M * (M + Qi).inverse() * M;
      }
      if (k % per_frame == 0) Y(0, 0) += 1.0 / (o.ots_sigma_rad * o.ots_sigma_rad);
      for (double t : times)
        if (k == static_cast<int>(std::lround(t / dt))) floor_sigma.push_back(std::sqrt(Y.inverse()(1, 1)));
    }
  }
  REQUIRE(floor_sigma.size() == 3);
  // The design brief quotes about 0.0087 / 0.0034 / 0.0016 deg/s; the recursion gives
  // 0.00852 / 0.00340 / 0.00163 deg/s (the brief's 5 s figure is 2 % high).
  CHECK(floor_sigma[0] * kDegPerRad == Approx(0.0085).epsilon(0.02));
  CHECK(floor_sigma[1] * kDegPerRad == Approx(0.0034).epsilon(0.02));
  CHECK(floor_sigma[2] * kDegPerRad == Approx(0.0016).epsilon(0.03));

  std::vector<double> bias_nees(times.size(), 0.0);
  std::vector<Vec3> sigma(times.size(), Vec3::Zero());
  for (int seed = 0; seed < kSeeds; ++seed) {
    o.seed = static_cast<std::uint64_t>(100 + seed);
    Rng prior(5000 + static_cast<std::uint64_t>(seed));
    EskfFilter f(cfg, calibration_for(o, cfg.initial_gyro_bias_sigma_rad_s * prior.normal3()));
    generate(o, [&](const Event& e) {
      feed(f, e);
      if (e.is_imu) return;  // read after the OTS frame of that instant
      for (std::size_t i = 0; i < times.size(); ++i) {
        if (!at_time(o, e.ots.t_ns, times[i])) continue;
        const FilterEstimate est = f.estimate();
        const Vec3 db = e.gyro_bias_I2_true - est.gyro_bias_I2;
        bias_nees[i] += db.dot(est.cov_gyro_bias.llt().solve(db));
        sigma[i] = est.cov_gyro_bias.diagonal().cwiseSqrt();
      }
    });
  }
  const Band band = averaged_band(3, kSeeds);
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double avg = bias_nees[i] / kSeeds;
    INFO("after " << times[i] << " s: bias NEES " << avg << " in [" << band.lo << ", " << band.hi << "], sigma "
                  << (sigma[i] * kDegPerRad).transpose() << " deg/s, floor " << floor_sigma[i] * kDegPerRad);
    CHECK(avg > band.lo);
    CHECK(avg < band.hi);
    for (int a = 0; a < 3; ++a) {
      CHECK(sigma[i][a] / floor_sigma[i] < 1.2);
      CHECK(sigma[i][a] / floor_sigma[i] > 0.97);  // not below the optimum
    }
  }
}

TEST_CASE("eskf occlusion: no OTS update inside the window, covariance grows as predicted",
          "[filters][eskf][occlusion]") {
  // A still marker (the formula below is exact for it), tilt correction off.
  SyntheticOptions o;
  o.amplitude_deg = 0.0;
  o.duration_s = 15.0;
  o.occlusions = {{10.0, 16.0}};
  FilterConfig cfg = matching_config(o);
  cfg.eskf.tilt.enabled = false;
  EskfFilter f(cfg, calibration_for(o, Vec3(0.02, -0.03, 0.01) * kRadPerDeg));

  // While the marker is still, dtheta_O(t) = dtheta_0 - R_OI2 int_0^t db ds + gyro noise, with
  // db(s) = db_0 + (bias random walk), so (q = sigma_g^2, qb = sigma_bw^2, C = -R_OI2 P_b(theta)_0):
  //   P_theta(t) = P0 + t (C + C^T) + t^2 R_OI2 P_b R_OI2^T + q t I + qb t^3 / 3 I.
  Eigen::Matrix<double, 6, 6> P0;
  Mat3 R_OI2;
  std::int64_t accepted_at_start = -1, occluded_at_start = -1;
  bool have_start = false;
  int checked = 0;
  double last_trace = 0.0;
  generate(o, [&](const Event& e) {
    feed(f, e);
    const double t = rel_s(o, e.is_imu ? e.imu.t_ns : e.ots.t_ns);
    if (!e.is_imu && at_time(o, e.ots.t_ns, 9.95)) {
      have_start = true;
      P0 = f.covariance();
      R_OI2 = (f.estimate().q_OM * o.q_MI2).toRotationMatrix();
      accepted_at_start = f.diagnostics().ots_accepted;
      occluded_at_start = f.diagnostics().ots_occluded;
      last_trace = P0.topLeftCorner<3, 3>().trace();
      return;
    }
    if (!have_start || !e.is_imu || e.imu.imu != ImuId::I2) return;
    const FilterEstimate est = f.estimate();
    REQUIRE(est.q_OM.coeffs().allFinite());
    CHECK(est.cov_theta_O.trace() > last_trace);
    last_trace = est.cov_theta_O.trace();
    for (double tc : {11.0, 12.5, 15.0}) {
      if (!at_time(o, e.imu.t_ns, tc)) continue;
      const double tau = t - 9.95;
      const double q = cfg.noise.gyroscope_noise_density * cfg.noise.gyroscope_noise_density;
      const double qb = cfg.noise.gyroscope_random_walk * cfg.noise.gyroscope_random_walk;
      const Mat3 C = -R_OI2 * P0.block<3, 3>(3, 0);
      const Mat3 expected = P0.topLeftCorner<3, 3>() + tau * (C + C.transpose()) +
                            tau * tau * R_OI2 * P0.block<3, 3>(3, 3) * R_OI2.transpose() +
                            (q * tau + qb * tau * tau * tau / 3.0) * Mat3::Identity();
      INFO("tau = " << tau << " s");
      // The filter turns its A with the estimate (the integrated bias error, ~1e-4 rad): 1e-3.
      CHECK((est.cov_theta_O - expected).norm() / expected.norm() < 1e-3);
      ++checked;
    }
  });
  CHECK(checked == 3);
  CHECK(f.diagnostics().ots_accepted == accepted_at_start);                   // nothing used inside
  CHECK(f.diagnostics().ots_occluded - occluded_at_start == 5 * 20 + 1);      // 10.00 .. 15.00 s
  CHECK(f.diagnostics().tilt_updates == 0);
}

TEST_CASE("eskf gates an injected OTS outlier", "[filters][eskf][robustness]") {
  SyntheticOptions o;
  o.duration_s = 12.0;
  o.outliers = {{8.0, Vec3(0.0, 5.0 * kRadPerDeg, 0.0)}};  // a 5 deg jump in one frame
  EskfFilter f(matching_config(o), calibration_for(o));
  double max_err_after = 0.0;
  bool outlier_seen = false;
  generate(o, [&](const Event& e) {
    const std::int64_t gated_before = f.diagnostics().ots_gated;
    feed(f, e);
    if (!e.is_imu && at_time(o, e.ots.t_ns, 8.0)) {
      outlier_seen = true;
      CHECK(f.diagnostics().ots_gated == gated_before + 1);
      CHECK_FALSE(f.diagnostics().last_update_accepted);
      // NIS of a 5 deg residual against S ~ R_ots: (5 / 0.12)^2 ~ 1700 >> the 21.1 gate.
      CHECK(f.diagnostics().last_nis > 1000.0);
      CHECK(f.diagnostics().last_nis_dof == 3);
    }
    if (outlier_seen && e.is_imu) max_err_after = std::max(max_err_after, orientation_error(e.q_OM_true, f.estimate().q_OM));
  });
  CHECK(outlier_seen);
  CHECK(f.diagnostics().ots_gated <= 2);  // the outlier (and at most one 1e-4 tail event)
  CHECK(max_err_after * kDegPerRad < 0.15);
  CHECK(f.diagnostics().healthy);
}

TEST_CASE("eskf rejects and counts duplicate and out-of-order timestamps", "[filters][eskf][robustness]") {
  SyntheticOptions o;
  o.duration_s = 6.0;
  const FilterConfig cfg = matching_config(o);
  EskfFilter clean(cfg, calibration_for(o)), dirty(cfg, calibration_for(o));
  std::vector<Event> history;
  int dup_imu = 0, old_imu = 0, dup_ots = 0, old_ots = 0, n = 0;
  generate(o, [&](const Event& e) {
    feed(clean, e);
    feed(dirty, e);
    history.push_back(e);
    ++n;
    if (n % 97 == 0) {  // the same sample again
      feed(dirty, e);
      e.is_imu ? ++dup_imu : ++dup_ots;
    }
    if (n % 131 == 0 && history.size() > 20) {  // a sample from the past, of the same kind
      for (auto it = history.rbegin() + 10; it != history.rend(); ++it) {
        if (it->is_imu == e.is_imu && (!e.is_imu || it->imu.imu == e.imu.imu)) {
          feed(dirty, *it);
          e.is_imu ? ++old_imu : ++old_ots;
          break;
        }
      }
    }
  });
  REQUIRE(dup_imu + dup_ots > 0);
  REQUIRE(old_imu + old_ots > 0);
  const FilterDiagnostics& d = dirty.diagnostics();
  CHECK(d.rejected_duplicate == dup_imu + dup_ots);
  CHECK(d.rejected_out_of_order == old_imu + old_ots);
  CHECK(d.healthy);
  // Rejected samples leave no trace: the state is bit-for-bit that of the clean run.
  CHECK(dirty.estimate().q_OM.coeffs() == clean.estimate().q_OM.coeffs());
  CHECK(dirty.covariance() == clean.covariance());
}

TEST_CASE("eskf handles OTS latency by time, the paper filter (as written) does not", "[filters][eskf][latency]") {
  // A fast sine (10 deg, 2 s period: up to 31 deg/s) and 40 ms latency: used at arrival, a frame
  // is up to 31 * 0.04 = 1.3 deg old. Orientation RMS over the visible run, after 2 s of settling.
  SyntheticOptions o;
  o.period_s = 2.0;
  o.duration_s = 12.0;
  const auto rms = [&](TimeNs latency, bool paper) {
    SyntheticOptions oo = o;
    oo.ots_latency_ns = latency;
    const FilterConfig cfg = matching_config(oo);
    EskfFilter eskf(cfg, calibration_for(oo));
    PaperFilter pf(cfg, calibration_for(oo));
    Filter& f = paper ? static_cast<Filter&>(pf) : static_cast<Filter&>(eskf);
    double sum = 0.0;
    int cnt = 0;
    generate(oo, [&](const Event& e) {
      feed(f, e);
      if (e.is_imu && e.imu.imu == ImuId::I2 && rel_s(oo, e.imu.t_ns) > 2.0) {
        sum += std::pow(orientation_error(e.q_OM_true, f.estimate().q_OM), 2);
        ++cnt;
      }
    });
    return std::sqrt(sum / cnt);
  };
  const double eskf0 = rms(0, false), eskf40 = rms(40'000'000, false);
  const double paper0 = rms(0, true), paper40 = rms(40'000'000, true);
  INFO("RMS error deg: eskf no latency " << eskf0 * kDegPerRad << ", eskf 40 ms " << eskf40 * kDegPerRad
                                         << "; paper no latency " << paper0 * kDegPerRad << ", paper 40 ms "
                                         << paper40 * kDegPerRad);
  // With latency the newest 40 ms are dead reckoning (drift ~ sigma_g sqrt(0.04 s) ~ 1e-3 deg):
  // nearly the same accuracy.
  CHECK(eskf40 < 1.15 * eskf0);
  // Fusion removes the scattering: well below the OTS's 0.12 deg per axis (0.21 deg in angle).
  CHECK(eskf0 * kDegPerRad < 0.06);
  // Used at arrival, a frame is omega L old: RMS 31 / sqrt(2) deg/s * 0.04 s = 0.9 deg, far above
  // the 0.21 deg of OTS noise the paper filter is tuned for, so its error must grow clearly.
  CHECK(paper40 > 2.0 * paper0);
  CHECK(paper40 > 2.0 * eskf40);
}

TEST_CASE("eskf tilt correction bounds the tilt error during a long occlusion", "[filters][eskf][tilt]") {
  // 3 s visible, then 30 s occluded, with a start-up bias 0.3 deg/s off. 3 s of OTS leave a bias
  // error of order 0.01 deg/s (the floor at 3 s), so without the tilt correction the error grows
  // to a few tenths of a degree; Eq. (2) holds the tilt, not the rotation about gravity.
  SyntheticOptions o;
  o.duration_s = 33.0;
  o.occlusions = {{3.0, 40.0}};
  const Vec3 bias_error = Vec3(0.3, -0.3, 0.2) * kRadPerDeg;
  FilterConfig with = matching_config(o);
  with.eskf.tilt.misalignment_sigma_rad = 0.05 * kRadPerDeg;
  FilterConfig without = with;
  without.eskf.tilt.enabled = false;
  EskfFilter f_with(with, calibration_for(o, bias_error)), f_without(without, calibration_for(o, bias_error));
  Vec3 err_with = Vec3::Zero(), err_without = Vec3::Zero();
  generate(o, [&](const Event& e) {
    feed(f_with, e);
    feed(f_without, e);
    if (e.is_imu && e.imu.imu == ImuId::I2 && at_time(o, e.imu.t_ns, 33.0)) {
      err_with = so3::log(e.q_OM_true * f_with.estimate().q_OM.conjugate());
      err_without = so3::log(e.q_OM_true * f_without.estimate().q_OM.conjugate());
    }
  });
  const Vec3 up = vertical_O(o);
  const auto tilt = [&](const Vec3& v) { return (v - v.dot(up) * up).norm(); };
  INFO("tilt error deg: with " << tilt(err_with) * kDegPerRad << ", without " << tilt(err_without) * kDegPerRad
                               << "; about gravity: with " << err_with.dot(up) * kDegPerRad << ", without "
                               << err_without.dot(up) * kDegPerRad);
  CHECK(f_with.diagnostics().tilt_updates >= 55);  // 30 s at one per 0.5 s (a few skipped)
  CHECK(f_with.diagnostics().tilt_updates <= 60);
  CHECK(f_without.diagnostics().tilt_updates == 0);
  CHECK(tilt(err_without) * kDegPerRad > 0.2);
  CHECK(tilt(err_with) < 0.1 * tilt(err_without));
  // The rotation about gravity is unobservable by Eq. (2): left to the gyro (within 20 %).
  CHECK(std::abs(err_with.dot(up)) == Approx(std::abs(err_without.dot(up))).epsilon(0.2));
  // And the tilt-axis covariance reflects it.
  const Mat3 P = f_with.estimate().cov_theta_O, Pw = f_without.estimate().cov_theta_O;
  const Mat3 T = Mat3::Identity() - up * up.transpose();
  CHECK((T * P * T).trace() < 0.1 * (T * Pw * T).trace());
}

TEST_CASE("eskf tilt correction applies the calibration's accelerometer correction and sigma",
          "[filters][eskf][tilt]") {
  // Both accelerometers read raw = D a (scale 2 %, -1.5 %, 1 % and 10 mrad of cross-axis terms):
  // the gravity direction of each is then off by ~0.5 deg. With FusionCalibration's correction
  // M = D^-1 (extended Eq. 1: a = M (s - b)) the tilt update sees the true directions again and
  // holds the tilt as with ideal sensors; with M = I it pulls toward a wrong tilt.
  SyntheticOptions o;
  o.duration_s = 33.0;
  o.occlusions = {{3.0, 40.0}};
  const Vec3 bias_error = Vec3(0.3, -0.3, 0.2) * kRadPerDeg;
  Mat3 D;
  D << 1.02, 0.01, -0.01,  //
      -0.01, 0.985, 0.01,  //
      0.01, 0.01, 1.01;
  FilterConfig cfg = matching_config(o);
  cfg.eskf.tilt.misalignment_sigma_rad = 5.0 * kRadPerDeg;  // overridden by the calibration's sigma
  FusionCalibration corrected = calibration_for(o, bias_error), uncorrected = corrected;
  corrected.accel_correction_I1 = corrected.accel_correction_I2 = D.inverse();
  corrected.tilt_sigma_rad = uncorrected.tilt_sigma_rad = 0.05 * kRadPerDeg;
  FusionCalibration loose = corrected;
  loose.tilt_sigma_rad = -1.0;  // unknown: TiltOptions' 5 deg, nearly no tilt information
  EskfFilter f_corr(cfg, corrected), f_unc(cfg, uncorrected), f_loose(cfg, loose);
  Vec3 err_corr = Vec3::Zero(), err_unc = Vec3::Zero(), err_loose = Vec3::Zero();
  generate(o, [&](const Event& e) {
    Event d = e;
    if (d.is_imu) d.imu.accel_m_s2 = D * e.imu.accel_m_s2;  // synthetic accelerometers have no bias
    feed(f_corr, d);
    feed(f_unc, d);
    feed(f_loose, d);
    if (e.is_imu && e.imu.imu == ImuId::I2 && at_time(o, e.imu.t_ns, 33.0)) {
      err_corr = so3::log(e.q_OM_true * f_corr.estimate().q_OM.conjugate());
      err_unc = so3::log(e.q_OM_true * f_unc.estimate().q_OM.conjugate());
      err_loose = so3::log(e.q_OM_true * f_loose.estimate().q_OM.conjugate());
    }
  });
  const Vec3 up = vertical_O(o);
  const auto tilt = [&](const Vec3& v) { return (v - v.dot(up) * up).norm(); };
  INFO("tilt error deg: corrected " << tilt(err_corr) * kDegPerRad << ", uncorrected " << tilt(err_unc) * kDegPerRad
                                    << ", loose sigma " << tilt(err_loose) * kDegPerRad);
  CHECK(f_corr.diagnostics().tilt_updates >= 55);
  CHECK(tilt(err_corr) * kDegPerRad < 0.05);
  CHECK(tilt(err_unc) * kDegPerRad > 0.2);
  CHECK(tilt(err_loose) > 3.0 * tilt(err_corr));
  // The calibration's sigma, not TiltOptions', sets the tilt-axis covariance; and, the
  // calibration's error being the same for every update, 60 updates never make the tilt better
  // known than that sigma (the per-update variance V_n of EskfFilterT::apply_tilt).
  const Mat3 T = Mat3::Identity() - up * up.transpose();
  const double tilt_var = (T * f_corr.estimate().cov_theta_O * T).trace() / 2.0;
  CHECK(tilt_var < 0.25 * (T * f_loose.estimate().cov_theta_O * T).trace() / 2.0);
  CHECK(tilt_var > std::pow(corrected.tilt_sigma_rad, 2));
}

TEST_CASE("eskf with gyro scale states learns a scale-factor error", "[filters][eskf][scale]") {
  // IMU2 mounted so that the marker's rate axis is (1, 1, 1)/sqrt(3) in I2: a scale error of any
  // I2 axis shows as a rate error on that axis, so each one is observable.
  SyntheticOptions o;
  o.q_MI2 = Quat::FromTwoVectors(Vec3::Ones().normalized(), o.q_OM0.conjugate() * vertical_O(o));
  REQUIRE((rate_axis_I2(o) - Vec3::Ones().normalized()).norm() < 1e-12);
  o.duration_s = 60.0;
  o.period_s = 3.0;
  o.amplitude_deg = 20.0;
  o.gyro_scale_error_I2 = Vec3(0.01, -0.008, 0.012);
  FilterConfig cfg = matching_config(o);
  cfg.eskf.estimate_gyro_scale = true;
  EskfScaleFilter f(cfg, calibration_for(o));
  generate(o, [&](const Event& e) { feed(f, e); });
  const Eigen::Matrix<double, 9, 9> P = f.covariance();
  const Vec3 sigma = P.block<3, 3>(6, 6).diagonal().cwiseSqrt();
  // The filter's s is the inverse model's correction: omega = (I - diag(s)) (gyro - b), and the
  // truth gyro = (I + diag(e)) omega + b, so s = e / (1 + e) ~ e to first order.
  const Vec3 s_true = o.gyro_scale_error_I2.cwiseQuotient(Vec3::Ones() + o.gyro_scale_error_I2);
  INFO("scale estimate " << f.gyro_scale().transpose() << ", truth " << s_true.transpose() << ", sigma "
                         << sigma.transpose());
  for (int i = 0; i < 3; ++i) {
    CHECK(std::abs(f.gyro_scale()[i] - s_true[i]) < 4.0 * sigma[i]);
    CHECK(sigma[i] < 0.2 * cfg.eskf.initial_gyro_scale_sigma);
  }
  CHECK(f.diagnostics().healthy);
}

TEST_CASE("eskf: one hour keeps P symmetric positive definite and q unit", "[filters][eskf][robustness]") {
  // An hour of motion with a 10 s occlusion every minute, 30 ms latency, tilt on (~1 s at Release).
  SyntheticOptions o;
  o.duration_s = 3600.0;
  o.ots_latency_ns = 30'000'000;
  for (int m = 0; m < 60; ++m) o.occlusions.push_back({60.0 * m + 40.0, 60.0 * m + 50.0});
  EskfFilter f(matching_config(o), calibration_for(o, Vec3(0.05, 0.05, -0.05) * kRadPerDeg));
  double worst_asym = 0.0, worst_norm = 0.0, worst_err = 0.0;
  bool pd = true;
  std::int64_t n = 0;
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (!e.is_imu || e.imu.imu != ImuId::I2 || (++n % 100) != 0) return;
    const Eigen::Matrix<double, 6, 6> P = f.covariance();
    worst_asym = std::max(worst_asym, (P - P.transpose()).cwiseAbs().maxCoeff() / P.cwiseAbs().maxCoeff());
    pd = pd && Eigen::LLT<Eigen::Matrix<double, 6, 6>>(P).info() == Eigen::Success;
    worst_norm = std::max(worst_norm, std::abs(f.estimate().q_OM.norm() - 1.0));
    worst_err = std::max(worst_err, orientation_error(e.q_OM_true, f.estimate().q_OM));
  });
  INFO("asymmetry " << worst_asym << ", |q| - 1 " << worst_norm << ", max error " << worst_err * kDegPerRad << " deg");
  CHECK(pd);
  CHECK(worst_asym < 1e-12);
  CHECK(worst_norm < 1e-12);
  CHECK(worst_err * kDegPerRad < 0.5);
  CHECK(f.diagnostics().healthy);
  CHECK(f.diagnostics().numerical_repairs == 0);
  CHECK(f.diagnostics().predictions == 360000);
}

TEST_CASE("eskf: a frame at an IMU instant and one a nanosecond later update alike", "[filters][eskf]") {
  // A frame exposed at the IMU2 instant takes the short path (no prediction, H = [I, 0]); one
  // exposed 1 ns later takes the general one. Their updates must agree to the nanosecond's rotation
  // (~2e-10 rad here).
  SyntheticOptions o;
  o.duration_s = 3.0;
  const FilterConfig cfg = matching_config(o);
  const FusionCalibration cal = calibration_for(o);
  for (const bool scale : {false, true}) {
    FilterConfig c = cfg;
    c.eskf.estimate_gyro_scale = scale;
    auto at_instant = make_filter("eskf", c, cal);
    auto just_after = make_filter("eskf", c, cal);
    int compared = 0;
    bool compare_next = false;  // the later frame waits for the next IMU2 sample to be placed
    generate(o, [&](const Event& e) {
      if (!e.is_imu) {
        OtsSample late = e.ots;
        late.t_ns += 1;
        late.arrival_ns += 1;
        at_instant->update(e.ots);
        just_after->update(late);
        compare_next = e.ots.visible;
        return;
      }
      at_instant->predict(e.imu);
      just_after->predict(e.imu);
      if (!compare_next || e.imu.imu != ImuId::I2) return;
      compare_next = false;
      const FilterEstimate a = at_instant->estimate(), b = just_after->estimate();
      REQUIRE(a.initialised);
      REQUIRE(b.initialised);
      CHECK(so3::angle_between(a.q_OM, b.q_OM) < 1e-9);
      CHECK((a.gyro_bias_I2 - b.gyro_bias_I2).norm() < 1e-9);
      // (the nanosecond's gyro noise and motion move the covariance by ~2e-9 of itself)
      CHECK((a.cov_theta_O - b.cov_theta_O).norm() < 1e-8 * a.cov_theta_O.norm());
      ++compared;
    });
    CHECK(compared > 40);
  }
}
