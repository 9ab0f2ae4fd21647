// Ground truth from the MuJoCo testbed.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>

#include "fusion/so3.hpp"
#include "sim/truth_recorder.hpp"

using namespace otsimu;
using namespace otsimu::sim;
using Catch::Matchers::Contains;

namespace {

World testbed_world() { return World::load(default_testbed_model_path()); }

TruthRecordOptions short_run(double duration_s, double warmup_s = 1.0) {
  TruthRecordOptions o;
  o.duration_ns = s_to_ns(duration_s);
  o.warmup_ns = s_to_ns(warmup_s);
  return o;
}

bool same(const TruthSample& a, const TruthSample& b) {
  return a.t_ns == b.t_ns && a.q_OM.coeffs() == b.q_OM.coeffs() && a.p_OM_O == b.p_OM_O &&
         a.q_OI1.coeffs() == b.q_OI1.coeffs() && a.q_OI2.coeffs() == b.q_OI2.coeffs() && a.omega_I1_I1 == b.omega_I1_I1 &&
         a.omega_I2_I2 == b.omega_I2_I2 && a.f_I1_I1 == b.f_I1_I1 && a.f_I2_I2 == b.f_I2_I2 && a.p_OT_O == b.p_OT_O &&
         a.stage_angle_rad == b.stage_angle_rad && a.sphere_visible_mask == b.sphere_visible_mask;
}

// The physics does not depend on which sensors are read out.
bool same_pose(const TruthSample& a, const TruthSample& b) {
  return a.q_OM.coeffs() == b.q_OM.coeffs() && a.p_OM_O == b.p_OM_O && a.stage_angle_rad == b.stage_angle_rad;
}

}  // namespace

TEST_CASE("Samples are evenly spaced from t = 0 to the duration, with the rig filled in", "[sim][truth]") {
  World w = testbed_world();
  const TruthTrajectory tr = record_truth(w, StageTrajectory(), short_run(0.25, 0.0));
  CHECK(tr.dt_ns == 1'000'000);
  REQUIRE(tr.samples.size() == 251);  // 0, 1, ..., 250 ms
  for (std::size_t k = 0; k < tr.samples.size(); ++k) CHECK(tr.samples[k].t_ns == static_cast<TimeNs>(k) * tr.dt_ns);
  CHECK(tr.rig.p_MT_M.norm() == Approx(0.3));
  // R_OI2 = R_OM R_MI2 holds sample by sample.
  for (const TruthSample& s : tr.samples) CHECK(so3::angle_between(s.q_OI2, s.q_OM * tr.rig.q_MI2) < 1e-14);
  // The tip is 300 mm from the marker origin, along R_OM p_MT_M.
  const TruthSample& s = tr.samples.back();
  CHECK((s.p_OT_O - (s.p_OM_O + s.q_OM * tr.rig.p_MT_M)).norm() < 1e-14);
  CHECK(s.sphere_visible_mask == 0xF);  // not computed
}

TEST_CASE("Settled at rest, both accelerometers read g0 along the true vertical", "[sim][truth]") {
  World w = testbed_world();
  // Zero angles (tracking) and a tilted cradle (a calibration pose).
  for (const auto& pose : {StageTrajectory::static_pose(0.0), StageTrajectory::static_pose(0.7, 0.6, -2.0)}) {
    const TruthTrajectory tr = record_truth(w, pose, short_run(0.5, 1.0));
    // At rest the specific force is -g: g0 "up", i.e. -g0 * gravity_dir_O in O.
    const Vec3 up_O = -kStandardGravity * tr.rig.gravity_dir_O;
    double worst = 0, worst_gyro = 0;
    for (const TruthSample& s : tr.samples) {
      worst = std::max(worst, (s.q_OI1 * s.f_I1_I1 - up_O).cwiseAbs().maxCoeff());
      worst = std::max(worst, (s.q_OI2 * s.f_I2_I2 - up_O).cwiseAbs().maxCoeff());
      worst_gyro = std::max({worst_gyro, s.omega_I1_I1.norm(), s.omega_I2_I2.norm()});
    }
    CHECK(worst / kStandardGravity < 1e-5);
    CHECK(worst_gyro < 1e-6);
  }
}

TEST_CASE("IMU2's gyro truth equals the stage rate in I2 axes while the stage turns", "[sim][truth]") {
  World w = testbed_world();
  const TruthTrajectory tr = record_truth(w, StageTrajectory::sine(10 * kRadPerDeg, 5.0), short_run(3.0));
  const double dt = ns_to_s(tr.dt_ns);
  double worst = 0, peak = 0;
  for (std::size_t k = 1; k + 1 < tr.samples.size(); ++k) {
    const TruthSample& s = tr.samples[k];
    // omega = axis * d(angle)/dt, centred on t_k (see truth_recorder.hpp); the axis in I2 is
    // R_OI2^T stage_axis_O.
    const double rate = (tr.samples[k + 1].stage_angle_rad - tr.samples[k - 1].stage_angle_rad) / (2 * dt);
    const Vec3 expected = s.q_OI2.conjugate() * (tr.rig.stage_axis_O * rate);
    worst = std::max(worst, (s.omega_I2_I2 - expected).norm());
    peak = std::max(peak, s.omega_I2_I2.norm());
    CHECK(s.omega_I1_I1 == Vec3::Zero());  // the OTS stands still
  }
  // Not exactly zero: the cradle servos give way slightly to the reaction of the stage's
  // acceleration, and those joint rates add to IMU2's; measured ~5e-9 rad/s against a 0.22 rad/s
  // stage rate, three orders below the gyro's noise (0.005 deg/s/sqrt(Hz) = 8.7e-5 rad/s/sqrt(Hz)).
  CHECK(worst < 1e-7);
  // The sine's peak rate is 10 deg * 2 pi / 5 s = 0.2193 rad/s.
  CHECK(peak == Approx(10 * kRadPerDeg * 2 * kPi / 5.0).epsilon(1e-3));

  // Trapezoid integration of the rate about the axis recovers the turned angle: the error
  // telescopes to dt/4 (v_a - v_a+1 - v_b + v_b+1) <= dt^2 alpha_max / 2 = 1.4e-7 rad for
  // alpha_max = 10 deg (2 pi / 5 s)^2 = 0.28 rad/s^2.
  double integral = 0;
  const std::size_t a = 100, b = 2900;
  for (std::size_t k = a; k < b; ++k) {
    const Vec3 axis_I2_k = tr.samples[k].q_OI2.conjugate() * tr.rig.stage_axis_O;
    const Vec3 axis_I2_k1 = tr.samples[k + 1].q_OI2.conjugate() * tr.rig.stage_axis_O;
    integral += 0.5 * dt * (tr.samples[k].omega_I2_I2.dot(axis_I2_k) + tr.samples[k + 1].omega_I2_I2.dot(axis_I2_k1));
  }
  CHECK(std::abs(integral - (tr.samples[b].stage_angle_rad - tr.samples[a].stage_angle_rad)) < 3e-7);
}

TEST_CASE("The computed accelerometer and gyro match MuJoCo's own sensors", "[sim][truth]") {
  World w = testbed_world();
  const auto traj = StageTrajectory::sine(10 * kRadPerDeg, 2.0);
  TruthRecordOptions o = short_run(1.0);
  const TruthTrajectory ours = record_truth(w, traj, o);
  o.mujoco_sensors = true;
  const TruthTrajectory mj = record_truth(w, traj, o);
  REQUIRE(ours.samples.size() == mj.samples.size());
  double df = 0, dw = 0;
  for (std::size_t k = 0; k + 1 < ours.samples.size(); ++k) {
    // Same arithmetic as mj_rnePostConstraint + the accelerometer, summed in another order.
    df = std::max({df, (ours.samples[k].f_I1_I1 - mj.samples[k].f_I1_I1).norm(),
                   (ours.samples[k].f_I2_I2 - mj.samples[k].f_I2_I2).norm()});
    // MuJoCo's gyro at t_k is the rate over [t_k-1, t_k]; ours is the mean of that and the next.
    const Vec3 mid = 0.5 * (mj.samples[k].omega_I2_I2 + mj.samples[k + 1].omega_I2_I2);
    dw = std::max(dw, (ours.samples[k].omega_I2_I2 - mid).norm());
    CHECK(same_pose(ours.samples[k], mj.samples[k]));
  }
  CHECK(df < 1e-11);
  CHECK(dw < 1e-10);
  // The specific force includes the motion, not just gravity: the sine's peak angular
  // acceleration 10 deg (2 pi / 2 s)^2 = 1.72 rad/s^2 at IMU2's ~2 cm lever arm is ~0.03 m/s^2.
  double dynamic = 0;
  for (const TruthSample& s : ours.samples) {
    dynamic = std::max(dynamic, (s.q_OI2 * s.f_I2_I2 + kStandardGravity * ours.rig.gravity_dir_O).norm());
  }
  CHECK(dynamic > 0.01);
}

TEST_CASE("The stage follows the 10 deg / 5 s sine within 0.025 deg after settling", "[sim][truth][servo]") {
  World w = testbed_world();
  const auto traj = StageTrajectory::sine(10 * kRadPerDeg, 5.0);
  const TruthTrajectory tr = record_truth(w, traj, short_run(10.0, 2.0));
  double worst = 0;
  for (const TruthSample& s : tr.samples) worst = std::max(worst, std::abs(s.stage_angle_rad - traj.evaluate(s.t_ns).platter().angle_rad));
  CHECK(worst * kDegPerRad < 0.025);  // PI miCos DT-65N accuracy (paper, section 3)
  // A servo, not a teleport: the inertia leaves a lag of about A (w / w_n)^2 = 6e-4 deg.
  CHECK(worst * kDegPerRad > 1e-5);
}

TEST_CASE("An occluder moved into the line of sight hides a sphere, moved away restores it", "[sim][truth][occlusion]") {
  World w = testbed_world();
  Testbed tb(w);
  // Static stage: the ray from the left lens to sphere 1 is fixed; put the palm on it.
  const Vec3 lens = Eigen::Map<const Vec3>(w.data()->site_xpos + 3 * tb.ids().lens_left);
  const Vec3 sphere1 = Eigen::Map<const Vec3>(w.data()->geom_xpos + 3 * tb.ids().sphere_geom[1]);
  const Vec3 park = tb.hand_park_position_W();
  const Vec3 block = lens + 0.3 * (sphere1 - lens);
  TruthRecordOptions o = short_run(0.6, 0.2);
  o.line_of_sight = true;
  // Parked until 0.1 s, moved in by 0.2 s, held until 0.4 s, back in the park by 0.5 s.
  o.hand = {{s_to_ns(0.1), park}, {s_to_ns(0.2), block}, {s_to_ns(0.4), block}, {s_to_ns(0.5), park}};
  const TruthTrajectory tr = record_truth(tb, StageTrajectory(), o);
  for (const TruthSample& s : tr.samples) {
    const double t = ns_to_s(s.t_ns);
    if (t < 0.1 || t >= 0.5) CHECK(int(s.sphere_visible_mask) == 0xF);
    if (t >= 0.2 && t <= 0.4) CHECK((s.sphere_visible_mask & 0b0010) == 0);
  }
  // Held between evaluations with a coarser period: the mask only changes on multiples of 10 ms.
  o.line_of_sight_period_ns = 10'000'000;
  const TruthTrajectory coarse = record_truth(tb, StageTrajectory(), o);
  for (std::size_t k = 0; k < coarse.samples.size(); ++k) {
    CHECK(coarse.samples[k].sphere_visible_mask == tr.samples[k - k % 10].sphere_visible_mask);
  }
}

TEST_CASE("Same inputs give bit-identical truth", "[sim][truth]") {
  const auto traj = StageTrajectory::after_rest(0.3, Sine{10 * kRadPerDeg, 2.0});
  TruthRecordOptions o = short_run(1.0, 0.5);
  o.line_of_sight = true;
  o.hand = {{0, Vec3(-0.5, 0.0, 1.2)}, {s_to_ns(1.0), Vec3(-0.5, 0.1, 1.2)}};
  World a = testbed_world();
  const TruthTrajectory first = record_truth(a, traj, o);
  a.step(123);  // disturb the world: record_truth resets it
  const TruthTrajectory again = record_truth(a, traj, o);
  World b = testbed_world();
  const TruthTrajectory fresh = record_truth(b, traj, o);
  REQUIRE(first.samples.size() == again.samples.size());
  REQUIRE(first.samples.size() == fresh.samples.size());
  bool all_same = true;
  for (std::size_t k = 0; k < first.samples.size(); ++k) {
    all_same = all_same && same(first.samples[k], again.samples[k]) && same(first.samples[k], fresh.samples[k]);
  }
  CHECK(all_same);
}

TEST_CASE("The OTS can be placed per recording and changed during one", "[sim][truth]") {
  World w = testbed_world();
  Testbed tb(w);
  const Vec3 target = tb.marker_centroid_W();
  TruthRecordOptions o = short_run(0.2, 0.1);
  o.ots = orbit_pose(target, 1.1, 0.9 * kPi, 25 * kRadPerDeg);
  o.ots_changes = {{s_to_ns(0.1), orbit_pose(target, 0.95, kPi, 5 * kRadPerDeg, 1.0)}};
  const TruthTrajectory tr = record_truth(tb, StageTrajectory(), o);
  CHECK(tr.samples[50].p_OM_O.norm() == Approx(1.1).margin(0.05));    // marker origin ~4 mm off the centroid
  CHECK(tr.samples[150].p_OM_O.norm() == Approx(0.95).margin(0.05));
  // IMU1 moved with the OTS: at rest in both places it reads g0 up in its new orientation.
  for (const std::size_t k : {std::size_t{50}, std::size_t{150}}) {
    const TruthSample& s = tr.samples[k];
    const OtsPose& p = k < 100 ? *o.ots : o.ots_changes[0].pose;
    const Vec3 up_O = p.q_WO.conjugate() * Vec3(0, 0, kStandardGravity);
    CHECK((s.q_OI1 * s.f_I1_I1 - up_O).norm() < 1e-9);
  }
  // The rig's O-frame directions are those of the pose at t = 0.
  CHECK((tr.rig.gravity_dir_O - o.ots->q_WO.conjugate() * Vec3(0, 0, -1)).norm() < 1e-12);
}

TEST_CASE("The calibration sequence holds the marker still with 'up' where it was asked", "[sim][truth][calibration]") {
  CalibrationSequenceOptions co;
  co.pose_count = 12;
  co.move_s = 0.5;
  co.settle_s = 0.5;
  co.record_s = 0.5;
  const CalibrationSequence seq(co);
  World w = testbed_world();
  Testbed tb(w);
  TruthRecordOptions o;
  o.duration_ns = seq.duration_ns();
  o.warmup_ns = kNsPerS / 2;
  o.ots_changes = seq.ots_schedule(tb.model_ots_pose(), tb.marker_centroid_W());
  const TruthTrajectory tr = record_truth(tb, seq.trajectory(), o);
  // R_CM: the marker's fixed pose in the cradle's inner frame, from the model.
  const Quat q_CM = so3::quat_from_wxyz(w.model()->body_quat + 4 * tb.ids().marker_body);
  int checked = 0;
  for (const TruthSample& s : tr.samples) {
    const int pose = seq.recording_pose(s.t_ns);
    if (pose < 0) continue;
    ++checked;
    CHECK(s.omega_I2_I2.norm() < 1e-6);
    // Measured up in C vs the requested one: apart only by the servos' sag under gravity,
    // torque / kp <= (0.06 kg * 9.81 * 0.10 m + the ring and holder) / 30 N m/rad ~ 0.2 deg.
    const Vec3 up_C = (q_CM * tr.rig.q_MI2 * s.f_I2_I2).normalized();
    CHECK(std::acos(std::clamp(up_C.dot(seq.poses()[static_cast<std::size_t>(pose)].up_C), -1.0, 1.0)) * kDegPerRad < 0.5);
    // IMU1 on the (static, re-placed) OTS reads g0 exactly.
    CHECK(std::abs(s.f_I1_I1.norm() - kStandardGravity) < 1e-9);
  }
  CHECK(checked == 12 * 500);
}

TEST_CASE("A static pose is the state the dynamics settle to", "[sim][truth][calibration]") {
  // The same 12-pose sequence recorded both ways: 1 kHz dynamics through every move, settle and
  // record, and record_static_poses' one settled sample per pose. Over each recording interval
  // the dynamic truth must equal the static sample (the servos are at rest there).
  CalibrationSequenceOptions co;
  co.pose_count = 12;
  co.move_s = 0.5;
  co.settle_s = 0.5;
  co.record_s = 0.5;
  const CalibrationSequence seq(co);
  World w = testbed_world();
  Testbed tb(w);
  TruthRecordOptions o;
  o.duration_ns = seq.duration_ns();
  o.warmup_ns = kNsPerS / 2;
  o.ots_changes = seq.ots_schedule(tb.model_ots_pose(), tb.marker_centroid_W());
  o.line_of_sight = true;
  const TruthTrajectory dense = record_truth(tb, seq.trajectory(), o);
  StaticPoseOptions so;
  so.ots_changes = o.ots_changes;
  const StaticTruth still = record_static_poses(tb, seq, so);
  REQUIRE(still.poses.size() == 12);
  CHECK(still.duration_ns == seq.duration_ns());
  CHECK(still.rig.gravity_dir_O.isApprox(dense.rig.gravity_dir_O, 1e-12));
  CHECK(still.rig.stage_axis_O.isApprox(dense.rig.stage_axis_O, 1e-12));
  int compared = 0, masks_equal = 0;
  for (std::size_t i = 0; i < 12; ++i) {
    const StaticPoseTruth& p = still.poses[i];
    CHECK(p.start_ns == seq.poses()[i].record_start_ns);
    CHECK(p.end_ns == seq.poses()[i].record_end_ns);
    CHECK(p.settle_steps < 300);  // the servos need tens of milliseconds, not the 1 s they get
    for (const TruthSample& d : dense.samples) {
      if (d.t_ns < p.start_ns || d.t_ns >= p.end_ns) continue;
      ++compared;
      CHECK(so3::angle_between(d.q_OM, p.sample.q_OM) < 1e-7);
      CHECK(so3::angle_between(d.q_OI2, p.sample.q_OI2) < 1e-7);
      CHECK((d.p_OM_O - p.sample.p_OM_O).norm() < 1e-8);
      CHECK((d.f_I2_I2 - p.sample.f_I2_I2).norm() < 1e-6);
      CHECK((d.f_I1_I1 - p.sample.f_I1_I1).norm() < 1e-9);
      CHECK((d.omega_I2_I2 - p.sample.omega_I2_I2).norm() < 1e-6);
      masks_equal += d.sphere_visible_mask == p.sample.sphere_visible_mask;
    }
  }
  CHECK(compared == 12 * 500);
  CHECK(masks_equal == compared);
  // Too little time to settle is an error naming the pose, not a moving "static" truth.
  StaticPoseOptions hasty = so;
  hasty.still_rad_s = 1e-30;
  hasty.max_settle_s = 0.02;
  CHECK_THROWS_WITH(record_static_poses(tb, seq, hasty), Contains("calibration pose 0 is not still"));
}

TEST_CASE("Bad recording options and unstable physics give clear errors", "[sim][truth]") {
  World w = testbed_world();
  TruthRecordOptions o = short_run(0.1);
  o.duration_ns = -1;
  CHECK_THROWS_WITH(record_truth(w, StageTrajectory(), o), Contains("duration_ns"));
  o = short_run(0.1);
  o.hand = {{10, Vec3::Zero()}, {5, Vec3::Zero()}};
  CHECK_THROWS_WITH(record_truth(w, StageTrajectory(), o), Contains("time order"));
  o = short_run(0.1);
  o.line_of_sight_period_ns = 1'500'000;
  CHECK_THROWS_WITH(record_truth(w, StageTrajectory(), o), Contains("whole number"));

  // A servo a billion times too stiff, without its torque limit, blows up the explicit step
  // within a few steps: the recorder reports MuJoCo's warning and the recording time.
  Testbed tb(w);
  const int u = tb.ids().servo[0];
  w.mutable_model()->actuator_gainprm[mjNGAIN * u] *= 1e9;
  w.mutable_model()->actuator_biasprm[mjNBIAS * u + 1] *= 1e9;
  w.mutable_model()->actuator_forcelimited[u] = 0;
  o = short_run(0.5, 0.0);
  try {
    record_truth(tb, StageTrajectory::sine(0.1, 1.0), o);
    FAIL("no exception");
  } catch (const MujocoError& e) {
    CHECK_THAT(e.what(), Contains("recording time t = ") && Contains("mjWARN_BADQACC"));
  }
}

TEST_CASE("hand_position_at interpolates and holds", "[sim][truth]") {
  const Vec3 park(9, 9, 9);
  CHECK(hand_position_at({}, 5, park) == park);
  const std::vector<HandWaypoint> w{{100, Vec3(0, 0, 0)}, {200, Vec3(1, 2, 3)}, {200, Vec3(5, 5, 5)}};
  CHECK(hand_position_at(w, 0, park) == Vec3(0, 0, 0));
  CHECK((hand_position_at(w, 150, park) - Vec3(0.5, 1, 1.5)).norm() < 1e-15);
  CHECK(hand_position_at(w, 200, park) == Vec3(5, 5, 5));  // a jump: the later waypoint wins
  CHECK(hand_position_at(w, 999, park) == Vec3(5, 5, 5));
}

TEST_CASE("record_truth publishes its samples as it goes and finishes, also when it fails", "[sim][truth]") {
  World w = testbed_world();
  const StageTrajectory traj = StageTrajectory::sine(10.0 * kRadPerDeg, 5.0);
  TruthProgress progress;
  TruthRecordOptions o = short_run(2.5, 0.1);
  o.progress = &progress;
  bool chunks_of_1000 = true;
  TruthProgress::Seen last{0, false, false};
  std::thread reader([&] {
    const TruthProgress::Reading r(progress);
    // How many chunks this thread sees depends on when it runs; each is a multiple of 1000.
    for (last = r.wait_beyond(0); !last.finished; last = r.wait_beyond(last.count))
      chunks_of_1000 = chunks_of_1000 && last.count % 1000 == 0;
  });
  const TruthTrajectory t = record_truth(w, traj, o);
  reader.join();
  CHECK(chunks_of_1000);
  CHECK(last.finished);
  CHECK_FALSE(last.abandoned);
  CHECK(last.count == t.samples.size());  // 2501: published every 1000, then the end

  // Bad options fail before any sample: a waiting reader is released, with nothing to read.
  TruthProgress failed;
  TruthRecordOptions bad = short_run(1.0);
  bad.line_of_sight_period_ns = 1'500'000;  // not a whole number of steps
  bad.progress = &failed;
  TruthProgress::Seen end{1, false, false};
  std::thread waiting([&] { end = TruthProgress::Reading(failed).wait_beyond(0); });
  CHECK_THROWS_AS(record_truth(w, traj, bad), std::invalid_argument);
  waiting.join();
  CHECK(end.finished);
  CHECK(end.abandoned);
  CHECK(end.count == 0);
}
