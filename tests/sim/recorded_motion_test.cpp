// The smoothing spline of a recorded pose series (sim/recorded_motion.hpp) against an analytic
// trajectory, its own consistency (rates integrate to its orientation), continuity across knots,
// gaps and errors.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "fusion/so3.hpp"
#include "sim/recorded_motion.hpp"
#include "sim/sensors/analytic_trajectory.hpp"

using namespace otsimu;
using namespace otsimu::sim;
using Catch::Matchers::Contains;

namespace {

constexpr double kRateHz = 285.714;  // BROAD's optical rate

TimeNs frame_time(std::size_t i) { return static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / kRateHz)); }

// A turn about a tilted axis that does not pass through the marker origin (so it also moves),
// angle 0.5 sin(2 pi t / 2 s) + 0.3 sin(2 pi t / 1.5 s): a hand's motion, up to 2.8 rad/s and
// 10 rad/s^2 (the spline's own approximation error grows with the fourth derivative f4 of the
// motion: about h^3 f4 / 24 on the rate).
sensors::AxisRotationScene scene() {
  sensors::AxisRotationScene sc;
  sc.rig.stage_axis_O = Vec3(0.3, -0.2, 1.0).normalized();
  sc.rig.gravity_dir_O = -Vec3::UnitZ();
  sc.p_OA_O = Vec3(0.08, -0.05, 1.0);
  return sc;
}
sensors::AxisMotion motion_at(double t) {
  const double w1 = 2 * kPi / 2.0, w2 = 2 * kPi / 1.5;
  return {0.5 * std::sin(w1 * t) + 0.3 * std::sin(w2 * t), 0.5 * w1 * std::cos(w1 * t) + 0.3 * w2 * std::cos(w2 * t),
          -0.5 * w1 * w1 * std::sin(w1 * t) - 0.3 * w2 * w2 * std::sin(w2 * t)};
}
TruthSample truth_at(TimeNs t) { return sensors::axis_rotation_sample(scene(), motion_at(ns_to_s(t)), t); }

PoseSeries recording(double duration_s) {
  PoseSeries s;
  for (std::size_t i = 0; frame_time(i) <= s_to_ns(duration_s); ++i) {
    const TruthSample t = truth_at(frame_time(i));
    s.t_ns.push_back(t.t_ns);
    // Either sign of a quaternion is the same rotation: the fit aligns them.
    s.q_OM.push_back(i % 3 == 0 ? Quat(-t.q_OM.coeffs()) : t.q_OM);
    s.p_OM_O.push_back(t.p_OM_O);
  }
  return s;
}

// The analytic body rate, angular acceleration and origin acceleration of the scene.
void analytic(TimeNs t, Vec3& omega_M, Vec3& alpha_M, Vec3& a_O) {
  const sensors::AxisRotationScene sc = scene();
  const sensors::AxisMotion m = motion_at(ns_to_s(t));
  const TruthSample s = truth_at(t);
  const Vec3 n = sc.rig.stage_axis_O;
  omega_M = s.q_OM.conjugate() * (n * m.rate_rad_s);
  alpha_M = s.q_OM.conjugate() * (n * m.accel_rad_s2);  // fixed axis: no omega x omega term
  const Vec3 r = s.p_OM_O - sc.p_OA_O;
  const Vec3 w = n * m.rate_rad_s;
  a_O = (n * m.accel_rad_s2).cross(r) + w.cross(w.cross(r));
}

}  // namespace

TEST_CASE("The spline of a noiseless recording gives its rates and accelerations", "[sim][recorded]") {
  const RecordedMotion fit(recording(10.0));
  CHECK(fit.begin_ns() == 0);
  CHECK(fit.has_position());
  CHECK(fit.knot_spacing_s() == Approx(0.025).epsilon(0.01));
  CHECK(fit.rms_orientation_residual_rad() < 1e-5);
  CHECK(fit.rms_position_residual_m() < 1e-6);
  double max_q = 0, max_w = 0, max_al = 0, max_p = 0, max_a = 0;
  for (TimeNs t = s_to_ns(0.5); t <= s_to_ns(9.5); t += 1'000'000) {  // away from the ends
    const MotionState m = fit.evaluate(t);
    const TruthSample s = truth_at(t);
    Vec3 w, al, a;
    analytic(t, w, al, a);
    max_q = std::max(max_q, so3::angle_between(m.q_OM, s.q_OM));
    max_w = std::max(max_w, (m.omega_M - w).norm());
    max_al = std::max(max_al, (m.alpha_M - al).norm());
    max_p = std::max(max_p, (m.p_O - s.p_OM_O).norm());
    max_a = std::max(max_a, (m.a_O - a).norm());
  }
  CHECK(max_q < 1e-5);    // rad
  CHECK(max_w < 1e-3);    // rad/s, of up to 2.8
  CHECK(max_al < 0.05);   // rad/s^2, of up to 10
  CHECK(max_p < 1e-6);    // m
  CHECK(max_a < 1e-2);    // m/s^2
}

TEST_CASE("The spline's rates integrate to its own orientation without drift", "[sim][recorded]") {
  const RecordedMotion fit(recording(10.0));
  const TimeNs dt = 250'000;
  Quat q = fit.evaluate(s_to_ns(1.0)).q_OM;
  for (TimeNs t = s_to_ns(1.0); t < s_to_ns(9.0); t += dt) {
    // Midpoint rule on the body rate: O(dt^3) per step.
    const Vec3 w = fit.evaluate(t + dt / 2).omega_M;
    q = (q * so3::exp_quat(w * ns_to_s(dt))).normalized();
  }
  CHECK(so3::angle_between(q, fit.evaluate(s_to_ns(9.0)).q_OM) < 1e-6);
  // And the velocity integrates to the position.
  Vec3 p = fit.evaluate(s_to_ns(1.0)).p_O;
  for (TimeNs t = s_to_ns(1.0); t < s_to_ns(9.0); t += dt) p += fit.evaluate(t + dt / 2).v_O * ns_to_s(dt);
  CHECK((p - fit.evaluate(s_to_ns(9.0)).p_O).norm() < 1e-7);
}

TEST_CASE("Rates and accelerations are continuous across knots of a noisy recording", "[sim][recorded]") {
  PoseSeries s = recording(4.0);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 2e-3);  // ~0.1 deg, 2 mm
  for (std::size_t i = 0; i < s.q_OM.size(); ++i) {
    s.q_OM[i] = (s.q_OM[i] * so3::exp_quat(Vec3(noise(rng), noise(rng), noise(rng)))).normalized();
    s.p_OM_O[i] += Vec3(noise(rng), noise(rng), noise(rng));
  }
  const RecordedMotion fit(s);
  const double h = fit.knot_spacing_s();
  double jump_w = 0, jump_al = 0, jump_a = 0, typical_al = 0;
  for (int j = 1; j * h < 3.9; ++j) {
    const TimeNs knot = fit.begin_ns() + s_to_ns(j * h);
    const MotionState a = fit.evaluate(knot - 1), b = fit.evaluate(knot + 1);
    jump_w = std::max(jump_w, (a.omega_M - b.omega_M).norm());
    jump_al = std::max(jump_al, (a.alpha_M - b.alpha_M).norm());
    jump_a = std::max(jump_a, (a.a_O - b.a_O).norm());
    typical_al = std::max(typical_al, a.alpha_M.norm());
  }
  CHECK(typical_al > 1.0);  // the noise makes the accelerations rough, so a jump would show
  CHECK(jump_w < 1e-6);
  CHECK(jump_al < 1e-3);
  CHECK(jump_a < 1e-3);
}

TEST_CASE("Frames the tracker lost are bridged by the spline", "[sim][recorded]") {
  PoseSeries s = recording(10.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < s.t_ns.size(); ++i) {
    const double t = ns_to_s(s.t_ns[i]);
    if (t > 4.0 && t < 4.2) s.q_OM[i] = Quat(nan, nan, nan, nan);  // 0.2 s lost
    if (t > 6.0 && t < 6.1) s.p_OM_O[i] = Vec3::Constant(nan);
    if (t < 0.3) s.q_OM[i] = Quat(nan, nan, nan, nan);  // not yet seen
  }
  const RecordedMotion fit(s);
  CHECK(fit.begin_ns() > s_to_ns(0.3) - 4'000'000);
  for (const double t : {4.1, 6.05}) {
    const MotionState m = fit.evaluate(s_to_ns(t));
    CHECK(so3::angle_between(m.q_OM, truth_at(s_to_ns(t)).q_OM) < 1e-3);
    CHECK((m.p_O - truth_at(s_to_ns(t)).p_OM_O).norm() < 1e-3);
  }
  // Before the first frame the pose is held, at rest.
  const MotionState before = fit.evaluate(0);
  CHECK(so3::angle_between(before.q_OM, fit.evaluate(fit.begin_ns()).q_OM) < 1e-12);
  CHECK(before.omega_M.norm() == 0.0);
  CHECK(before.a_O.norm() == 0.0);
}

TEST_CASE("A recording without positions holds the marker at the origin", "[sim][recorded]") {
  PoseSeries s = recording(2.0);
  s.p_OM_O.clear();
  const RecordedMotion fit(s);
  CHECK_FALSE(fit.has_position());
  CHECK(fit.evaluate(s_to_ns(1.0)).p_O.norm() == 0.0);
  CHECK(fit.evaluate(s_to_ns(1.0)).omega_M.norm() > 0.1);
}

TEST_CASE("Bad pose series are refused with the reason", "[sim][recorded]") {
  PoseSeries s = recording(1.0);
  PoseSeries few;
  for (std::size_t i = 0; i < 3; ++i) {
    few.t_ns.push_back(s.t_ns[i]);
    few.q_OM.push_back(s.q_OM[i]);
  }
  CHECK_THROWS_WITH(RecordedMotion(few), Contains("at least 4 are needed"));
  PoseSeries back = s;
  back.t_ns[5] = back.t_ns[4];
  CHECK_THROWS_WITH(RecordedMotion(back), Contains("frame times must increase"));
  PoseSeries mismatched = s;
  mismatched.p_OM_O.pop_back();
  CHECK_THROWS_WITH(RecordedMotion(mismatched), Contains("positions"));
  RecordedMotionOptions o;
  o.knot_s = 0.0;
  CHECK_THROWS_WITH(RecordedMotion(s, o), Contains("knot_s"));
  o.knot_s = 5.0;  // longer than the 1 s recording
  CHECK_THROWS_WITH(RecordedMotion(s, o), Contains("less than one knot interval"));
}

TEST_CASE("A 200 s recording at 285.7 Hz is fitted in well under a second", "[sim][recorded]") {
  const PoseSeries s = recording(200.0);
  const auto t0 = std::chrono::steady_clock::now();
  const RecordedMotion fit(s);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(fit.control_points() == 8003);
  CHECK(wall < 0.5);
}
