#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "fusion/so3.hpp"
#include "sim/sensors/analytic_trajectory.hpp"
#include "sim/sensors/ots_model.hpp"

using namespace otsimu;
using namespace otsimu::sensors;

namespace {

// The paper's set-up at angle 0 (analytic_trajectory.hpp).
TruthSample paper_pose() { return axis_rotation_sample(AxisRotationScene{}, AxisMotion{}, 0); }

OtsParams quiet_timing() {
  OtsParams p;
  p.arrival_jitter_s = 0.0;
  return p;
}

// Sample covariance of [dtheta_O; dp_O] over `n` frames of a static marker.
Eigen::Matrix<double, 6, 6> monte_carlo_cov(const OtsParams& p, const TruthSample& truth, const RigGeometry& rig, int n,
                                            std::uint64_t seed) {
  OtsModel ots(p, Rng::for_stream(seed, 0, "ots"));
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  TruthSample at = truth;
  for (int k = 0; k < n; ++k) {
    at.t_ns = static_cast<TimeNs>(k) * 50'000'000;
    const OtsModel::Frame f = ots.measure(at, rig);
    REQUIRE(f.sample.visible);
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = so3::log(f.sample.q_OM * truth.q_OM.conjugate());  // R_meas = Exp(dtheta) R_true
    e.tail<3>() = f.sample.p_OM_O - truth.p_OM_O;
    C += e * e.transpose();
  }
  return C / n;
}

}  // namespace

TEST_CASE("Default FLE gives about 0.12 deg about the stage axis in the paper's set-up", "[ots][paper]") {
  // Independent derivation: the marker faces the camera, so the centred sphere offsets lie in the
  // x_O-y_O plane, s_i = (sx_i, sy_i, 0). For rotations about x_O and y_O the displacement
  // dtheta x s_i is along z_O only, so only the axial FLE a enters, and the least-squares
  // rotation error has covariance a^2 [[Syy, -Sxy], [-Sxy, Sxx]]^-1 with Sxx = sum sx^2 etc.
  // About the stage axis (y_O): sigma = a sqrt(Syy / (Sxx Syy - Sxy^2)).
  const AxisRotationScene scene;
  const TruthSample t = paper_pose();
  const Mat3 R = t.q_OM.toRotationMatrix();
  Vec3 c = Vec3::Zero();
  for (const Vec3& r : scene.rig.sphere_centres_M) c += r / 4.0;
  double Sxx = 0, Syy = 0, Sxy = 0;
  for (const Vec3& r : scene.rig.sphere_centres_M) {
    const Vec3 s = R * (r - c);
    REQUIRE(std::abs(s.z()) < 1e-15);
    Sxx += s.x() * s.x();
    Syy += s.y() * s.y();
    Sxy += s.x() * s.y();
  }
  const OtsParams p;
  const double lever = std::sqrt((Sxx * Syy - Sxy * Sxy) / Syy);
  CHECK(lever == Approx(0.06231).epsilon(1e-3));  // 62.31 mm, as stated in ots_model.hpp
  const double sigma_stage = p.fle_axial_sigma_m / lever;
  CHECK(sigma_stage * kDegPerRad == Approx(0.1195).epsilon(2e-3));
  CHECK(sigma_stage * kDegPerRad == Approx(0.12).epsilon(0.01));  // the Vicra's 0.12 deg

  // The library's general formula agrees, about the stage axis and in the other stated figures.
  const OtsCovariance cov = predicted_covariance(p, scene.rig, t.q_OM, t.p_OM_O);
  const Vec3 n = scene.rig.stage_axis_O;
  CHECK(std::sqrt(n.dot(cov.theta_O * n)) == Approx(sigma_stage).epsilon(1e-9));
  CHECK(std::sqrt(cov.theta_O(0, 0)) * kDegPerRad == Approx(0.143).epsilon(0.01));
  CHECK(std::sqrt(cov.theta_O(2, 2)) * kDegPerRad == Approx(0.0305).epsilon(0.01));
  // About the viewing axis only the lateral FLE enters: sigma = l / sqrt(Sxx + Syy).
  CHECK(std::sqrt(cov.theta_O(2, 2)) == Approx(p.fle_lateral_sigma_m / std::sqrt(Sxx + Syy)).epsilon(1e-9));
  CHECK(std::sqrt(cov.p_O(0, 0)) * 1e3 == Approx(0.022).epsilon(0.03));
  CHECK(std::sqrt(cov.p_O(1, 1)) * 1e3 == Approx(0.031).epsilon(0.03));
  CHECK(std::sqrt(cov.p_O(2, 2)) * 1e3 == Approx(0.110).epsilon(0.02));
  CHECK(std::sqrt(cov.p_O.trace()) * 1e3 == Approx(0.117).epsilon(0.02));
}

TEST_CASE("Fiducial-mode noise matches the covariance the FLE model predicts", "[ots]") {
  // 4000 frames: a sample sd has a relative sd of 1/sqrt(2 * 4000) = 1.1 %; allow 5 %.
  const AxisRotationScene scene;
  for (const double angle_deg : {0.0, 8.0}) {
    TruthSample t = axis_rotation_sample(scene, AxisMotion{angle_deg * kRadPerDeg, 0, 0}, 0);
    const OtsParams p = quiet_timing();
    const auto C = monte_carlo_cov(p, t, scene.rig, 4000, 21);
    const OtsCovariance pred = predicted_covariance(p, scene.rig, t.q_OM, t.p_OM_O);
    for (int i = 0; i < 3; ++i) {
      CHECK(std::sqrt(C(i, i)) == Approx(std::sqrt(pred.theta_O(i, i))).epsilon(0.05));
      CHECK(std::sqrt(C(3 + i, 3 + i)) == Approx(std::sqrt(pred.p_O(i, i))).epsilon(0.05));
    }
    // The strong cross-correlation of theta_y and p_z (the origin sits 42 mm from the centroid
    // along x_O, so a turn about y_O moves it along z_O) shows up as predicted.
    const double rho_pred = pred.theta_p(1, 2) / std::sqrt(pred.theta_O(1, 1) * pred.p_O(2, 2));
    const double rho = C(1, 5) / std::sqrt(C(1, 1) * C(5, 5));
    CHECK(rho_pred > 0.5);
    CHECK(rho == Approx(rho_pred).margin(0.03));
  }
}

TEST_CASE("Fitting only the seen spheres: 3 of 4 still gives a pose, with the noise predicted", "[ots]") {
  const AxisRotationScene scene;
  TruthSample t = paper_pose();
  t.sphere_visible_mask = 0b1011;  // sphere 2 (the far end, 88 mm) hidden
  const OtsParams p = quiet_timing();
  const auto C = monte_carlo_cov(p, t, scene.rig, 4000, 5);
  const OtsCovariance pred = predicted_covariance(p, scene.rig, t.q_OM, t.p_OM_O, 0b1011);
  const OtsCovariance pred4 = predicted_covariance(p, scene.rig, t.q_OM, t.p_OM_O, 0xF);
  CHECK(std::sqrt(C(1, 1)) == Approx(std::sqrt(pred.theta_O(1, 1))).epsilon(0.05));
  CHECK(pred.theta_O(1, 1) > 1.5 * pred4.theta_O(1, 1));  // losing the long lever costs accuracy
  OtsModel ots(p, Rng(1));
  const OtsModel::Frame f = ots.measure(t, scene.rig);
  CHECK(f.sample.visible);
  CHECK(f.sample.spheres_seen == 3);
}

TEST_CASE("Pose-mode noise matches its sigmas", "[ots]") {
  OtsParams p = quiet_timing();
  p.mode = OtsNoiseMode::pose;
  const AxisRotationScene scene;
  const auto C = monte_carlo_cov(p, paper_pose(), scene.rig, 4000, 8);
  for (int i = 0; i < 3; ++i) {
    CHECK(std::sqrt(C(i, i)) * kDegPerRad == Approx(0.12).epsilon(0.05));
    CHECK(std::sqrt(C(3 + i, 3 + i)) * 1e3 == Approx(0.25 / std::sqrt(3.0)).epsilon(0.05));
  }
  const OtsCovariance pred = predicted_covariance(p, scene.rig, Quat::Identity(), Vec3::Zero());
  CHECK(std::sqrt(pred.theta_O(0, 0)) == Approx(0.12 * kRadPerDeg));
  CHECK(std::sqrt(pred.p_O.trace()) == Approx(0.25e-3));
}

TEST_CASE("Rigid fit is exact without noise and always proper, also for a planar marker", "[ots]") {
  const auto model = ndi_8700339_sphere_centres_M();  // planar: all x_M = 0
  Rng r(77);
  for (int trial = 0; trial < 200; ++trial) {
    const Quat q = so3::exp_quat(Vec3(r.normal(), r.normal(), r.normal()));
    const Vec3 t(r.normal(), r.normal(), 1.0 + r.normal());
    std::vector<Vec3> meas;
    for (const Vec3& m : model) meas.push_back(q * m + t);
    const RigidFit fit = fit_rigid(model, meas);
    REQUIRE(fit.ok);
    REQUIRE(so3::angle_between(fit.q, q) < 1e-9);
    REQUIRE((fit.t - t).norm() < 1e-12);
    REQUIRE(fit.q.toRotationMatrix().determinant() == Approx(1.0));
    REQUIRE(fit.rms_m < 1e-12);
  }
  // Collinear points leave a rotation free: refused.
  const std::vector<Vec3> line = {Vec3(0, 0, 0), Vec3(0, 0, 0.05), Vec3(0, 0, 0.1)};
  CHECK_FALSE(fit_rigid(line, line).ok);
  CHECK_FALSE(fit_rigid(std::vector<Vec3>(model.begin(), model.begin() + 2), std::vector<Vec3>(model.begin(), model.begin() + 2)).ok);
}

TEST_CASE("Scheduled windows hide exactly their frames", "[ots][occlusion]") {
  const TruthTrajectory traj = make_axis_rotation(AxisRotationScene{}, sine_profile(0.17, 5.0), 12.0);
  OtsParams p = quiet_timing();
  p.occlusion.windows = {{2.0, 3.5}, {10.0, 10.05}};
  OtsModel ots(p, Rng::for_stream(3, 0, "ots"));
  std::vector<OtsHidden> why;
  const std::vector<OtsSample> s = ots.simulate(traj, &why);
  REQUIRE(s.size() == 241);  // frames at 0, 0.05, ..., 12.0 s
  int hidden = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const TimeNs t = s[k].t_ns;
    CHECK(t == static_cast<TimeNs>(k) * 50'000'000);
    const bool in = (t >= 2'000'000'000 && t < 3'500'000'000) || (t >= 10'000'000'000 && t < 10'050'000'000);
    REQUIRE(s[k].visible == !in);
    REQUIRE(why[k] == (in ? OtsHidden::scheduled : OtsHidden::visible));
    if (in) {
      ++hidden;
      CHECK(s[k].spheres_seen == 0);
    }
  }
  // [2.0, 3.5) holds 30 frames (2.0 ... 3.45), [10.0, 10.05) one.
  CHECK(hidden == 31);
}

TEST_CASE("Outside the measurement volume the marker is not reported", "[ots][occlusion]") {
  const AxisRotationScene scene;
  OtsParams p = quiet_timing();
  OtsModel ots(p, Rng(2));
  TruthSample t = paper_pose();
  CHECK(ots.measure(t, scene.rig).sample.visible);
  for (const double z : {0.40, 1.50}) {  // nearer than 0.557 m, farther than 1.336 m
    t.p_OM_O = Vec3(0, 0, z);
    const OtsModel::Frame f = ots.measure(t, scene.rig);
    CHECK_FALSE(f.sample.visible);
    CHECK(f.reason == OtsHidden::out_of_volume);
  }
  // At 1 m the x half-width is tan(19.3 deg) = 0.3502 m. The spheres sit at x = p_x + z_M
  // (0, 41.0, 88.0, 40.5 mm): with p_x = 0.2902 only sphere 2 (at 0.3782) is outside, and the
  // pose is fitted to the other three; with p_x = 0.3152 three spheres are outside.
  t.p_OM_O = Vec3(0.2902, 0, 1.0);
  OtsModel::Frame f = ots.measure(t, scene.rig);
  CHECK(f.sample.visible);
  CHECK(f.sample.spheres_seen == 3);
  t.p_OM_O = Vec3(0.3152, 0, 1.0);
  f = ots.measure(t, scene.rig);
  CHECK_FALSE(f.sample.visible);
  CHECK(f.reason == OtsHidden::out_of_volume);
  CHECK(f.sample.spheres_seen == 1);
  // Switched off, the volume hides nothing.
  p.occlusion.volume.enabled = false;
  OtsModel unlimited(p, Rng(2));
  t.p_OM_O = Vec3(0, 0, 3.0);
  CHECK(unlimited.measure(t, scene.rig).sample.visible);
}

TEST_CASE("Fewer than 3 spheres in line of sight: not reported", "[ots][occlusion]") {
  const AxisRotationScene scene;
  OtsModel ots(quiet_timing(), Rng(4));
  TruthSample t = paper_pose();
  t.sphere_visible_mask = 0b0101;
  OtsModel::Frame f = ots.measure(t, scene.rig);
  CHECK_FALSE(f.sample.visible);
  CHECK(f.reason == OtsHidden::line_of_sight);
  CHECK(f.sample.spheres_seen == 2);
  CHECK(f.sample.q_OM.coeffs() == Quat::Identity().coeffs());  // hidden frames carry no pose
  t.sphere_visible_mask = 0b1110;
  f = ots.measure(t, scene.rig);
  CHECK(f.sample.visible);
  CHECK(f.sample.spheres_seen == 3);
  CHECK(so3::angle_between(f.sample.q_OM, t.q_OM) < 10 * 0.2 * kRadPerDeg);
  t.sphere_visible_mask = 0;
  CHECK(ots.measure(t, scene.rig).reason == OtsHidden::line_of_sight);
}

TEST_CASE("Drop-out rates match their probabilities", "[ots][occlusion]") {
  const Vec3 spheres[4] = {Vec3(0, 0, 1), Vec3(0.01, 0, 1), Vec3(0, 0.01, 1), Vec3(0.01, 0.01, 1)};
  SECTION("independent per frame") {
    // n = 20000, p = 0.1: sd of the fraction sqrt(p (1 - p) / n) = 0.0021; allow 4 sd.
    OcclusionParams op;
    op.dropout.frame_probability = 0.1;
    OcclusionModel m(op, Rng(10));
    int dropped = 0;
    const int n = 20000;
    for (int k = 0; k < n; ++k)
      if (has(m.decide(static_cast<TimeNs>(k) * 50'000'000, spheres, 4, 0xF).reason, OtsHidden::dropout)) ++dropped;
    CHECK(std::abs(dropped / static_cast<double>(n) - 0.1) < 4 * 0.0021);
  }
  SECTION("Markov bursts") {
    // p_start = 0.02, mean 5 frames: pi = 0.02 / (0.02 + 0.2) = 0.0909. The chain's lag-one
    // correlation is 1 - 0.02 - 0.2 = 0.78, inflating the variance of the fraction by
    // (1 + 0.78) / (1 - 0.78) = 8.1: sd sqrt(0.0909 * 0.909 / 1e5 * 8.1) = 0.0026; allow 4 sd.
    // Burst lengths are geometric with mean 5 and sd 4.47: ~1800 bursts give a mean within 2 %.
    OcclusionParams op;
    op.dropout.burst_start_probability = 0.02;
    op.dropout.burst_mean_frames = 5.0;
    CHECK(op.dropout.expected_drop_fraction() == Approx(0.02 / 0.22));
    OcclusionModel m(op, Rng(11));
    const int n = 100000;
    int dropped = 0, bursts = 0;
    bool prev = false;
    for (int k = 0; k < n; ++k) {
      const bool d = has(m.decide(static_cast<TimeNs>(k) * 50'000'000, spheres, 4, 0xF).reason, OtsHidden::dropout);
      dropped += d;
      if (d && !prev) ++bursts;
      prev = d;
    }
    CHECK(std::abs(dropped / static_cast<double>(n) - 0.0909) < 4 * 0.0026);
    CHECK(dropped / static_cast<double>(bursts) == Approx(5.0).epsilon(0.08));
  }
}

TEST_CASE("Latency, arrival order and timestamp jitter", "[ots]") {
  const TruthTrajectory traj = make_axis_rotation(AxisRotationScene{}, static_profile(), 60.0);
  OtsParams p;
  p.latency_s = 0.030;
  p.arrival_jitter_s = 0.002;
  p.timestamp_jitter_s = 0.0005;
  OtsModel ots(p, Rng::for_stream(6, 0, "ots"));
  const auto s = ots.simulate(traj);
  REQUIRE(s.size() == 1201);
  double sum_delay = 0, ss_stamp = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const TimeNs exposure = static_cast<TimeNs>(k) * 50'000'000;
    if (k > 0) REQUIRE(s[k].arrival_ns >= s[k - 1].arrival_ns);
    REQUIRE(s[k].arrival_ns >= s[k].t_ns);
    sum_delay += ns_to_s(s[k].arrival_ns - exposure);
    ss_stamp += std::pow(ns_to_s(s[k].t_ns - exposure), 2);
  }
  // Mean delay = latency (jitter 2 ms is symmetric and, at 15 sd from zero, never clipped):
  // sd of the mean 2 ms / sqrt(1201) = 0.058 ms.
  CHECK(sum_delay / static_cast<double>(s.size()) == Approx(0.030).margin(4 * 0.058e-3));
  // Stamp jitter sd 0.5 ms (relative sd of the estimate 2 %).
  CHECK(std::sqrt(ss_stamp / static_cast<double>(s.size())) == Approx(0.0005).epsilon(0.08));
}

TEST_CASE("Truth interpolation between samples, and parameter validation", "[ots]") {
  const TruthTrajectory traj = make_axis_rotation(AxisRotationScene{}, constant_rate_profile(1.0), 0.01);
  const TruthSample mid = truth_at(traj, 2'500'000);
  const TruthSample exact = axis_rotation_sample(AxisRotationScene{}, AxisMotion{0.0025, 1.0, 0.0}, 2'500'000);
  CHECK(so3::angle_between(mid.q_OM, exact.q_OM) < 1e-12);  // slerp is exact for a constant rate
  CHECK(mid.stage_angle_rad == Approx(0.0025));
  CHECK(truth_at(traj, -5).t_ns == 0);
  CHECK(truth_at(traj, 1'000'000'000).t_ns == 10'000'000);

  OtsParams p;
  p.fle_axial_sigma_m = -1e-3;
  CHECK_THROWS_WITH(OtsModel(p, Rng(1)), Catch::Contains("fle_axial_sigma_m") && Catch::Contains("-0.001"));
  p = OtsParams{};
  p.occlusion.windows = {{3.0, 2.0}};
  CHECK_THROWS_WITH(OtsModel(p, Rng(1)), Catch::Contains("windows[0]"));
  p = OtsParams{};
  p.occlusion.dropout.frame_probability = 1.5;
  CHECK_THROWS_WITH(OtsModel(p, Rng(1)), Catch::Contains("frame_probability") && Catch::Contains("1.5"));
  const AxisRotationScene scene;
  CHECK_THROWS_AS(predicted_covariance(OtsParams{}, scene.rig, Quat::Identity(), Vec3::Zero(), 0b0011),
                  std::invalid_argument);
}

TEST_CASE("Motion blur grows the noise with the marker's angular speed", "[ots][real-rig]") {
  // sigma(w) = sigma (1 + k |w|): at 1 rad/s with k = 2 the whole covariance is 9 times the
  // still marker's (the FLE scales as a whole). 3000 frames resolve a variance to ~3 %.
  const AxisRotationScene scene;
  OtsParams p = quiet_timing();
  p.motion_noise_per_rad_s = 2.0;
  TruthSample moving = paper_pose();
  moving.omega_I2_I2 = Vec3(0.0, 0.6, 0.8);  // |w| = 1 rad/s
  const auto still = monte_carlo_cov(p, paper_pose(), scene.rig, 3000, 21);
  const auto blurred = monte_carlo_cov(p, moving, scene.rig, 3000, 21);
  // Same seed, same draws: the sphere errors scale by 3 exactly, the fitted pose's to first order
  // (the rigid fit is nonlinear at the 1e-4 level for errors of this size).
  CHECK(blurred.trace() / still.trace() == Approx(9.0).epsilon(1e-3));
  // And against the prediction for the still marker: the blur is on top of the model's figure.
  const OtsCovariance c = predicted_covariance(p, scene.rig, paper_pose().q_OM, paper_pose().p_OM_O);
  CHECK(still.topLeftCorner<3, 3>().trace() == Approx(c.theta_O.trace()).epsilon(0.08));
  p.motion_noise_per_rad_s = -1.0;
  CHECK_THROWS_WITH(OtsModel(p, Rng(1)), Catch::Contains("motion_noise_per_rad_s"));
}

TEST_CASE("Outlier frames come at their rate and leave the rest of the stream untouched", "[ots][real-rig]") {
  const AxisRotationScene scene;
  OtsParams clean = quiet_timing();
  OtsParams dirty = clean;
  dirty.outlier_probability = 0.1;
  dirty.three_sphere_probability = 0.2;
  OtsModel a(clean, Rng::for_stream(5, 0, "ots"));
  OtsModel b(dirty, Rng::for_stream(5, 0, "ots"));
  const TruthSample truth = paper_pose();
  TruthSample at = truth;
  const int n = 4000;
  int outliers = 0, three = 0, same = 0;
  double err_outlier_sq = 0, min_outlier_rms = 1e9;
  double err_three_sq = 0, err_four_sq = 0;
  int four = 0;
  for (int k = 0; k < n; ++k) {
    at.t_ns = static_cast<TimeNs>(k) * 50'000'000;
    const OtsModel::Frame fa = a.measure(at, scene.rig);
    const OtsModel::Frame fb = b.measure(at, scene.rig);
    REQUIRE(fb.sample.visible);  // a tracker reports an outlier as a pose like any other
    const double e = so3::angle_between(fb.sample.q_OM, truth.q_OM) * kDegPerRad;
    if (fb.outlier) {
      ++outliers;
      // Two spheres swapped keep the centroid but not the shape: the fit's residual is millimetres
      // (what a real tracker's error value would show, against 0.1 mm for a good frame) and the
      // orientation is off by up to tens of degrees (nearly nothing for the marker's one pair
      // that is close to a symmetry: the ambiguity that makes such mismatches happen).
      err_outlier_sq += e * e;
      min_outlier_rms = std::min(min_outlier_rms, fb.fit_rms_m);
    } else if (fb.sample.spheres_seen == 3) {
      ++three;
      err_three_sq += e * e;
    } else {
      ++four;
      err_four_sq += e * e;
      // Frames with neither fault are the clean model's frames, bit for bit.
      same += fb.sample.q_OM.coeffs() == fa.sample.q_OM.coeffs() && fb.sample.p_OM_O == fa.sample.p_OM_O;
    }
  }
  // Three-sphere poses 20 % of frames; outliers 10 % of the rest (binomial sigmas ~0.6 %, 0.5 %).
  CHECK(three / double(n) == Approx(0.2).margin(0.025));
  CHECK(outliers / double(n - three) == Approx(0.1).margin(0.02));
  CHECK(same == four);
  CHECK(min_outlier_rms > 2e-3);
  CHECK(std::sqrt(err_outlier_sq / outliers) > 50 * std::sqrt(err_four_sq / four));
  // Three spheres fix the pose less well than four.
  CHECK(std::sqrt(err_three_sq / three) > 1.1 * std::sqrt(err_four_sq / four));
  dirty.outlier_probability = 1.5;
  CHECK_THROWS_WITH(OtsModel(dirty, Rng(1)), Catch::Contains("outlier_probability"));
}
