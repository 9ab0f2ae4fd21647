// Truth along a recorded motion in the hand-held rig (sim/recorded_truth.hpp): an analytic
// trajectory fed as a recording comes back as its rates and specific forces.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "fusion/so3.hpp"
#include "sim/recorded_truth.hpp"
#include "sim/sensors/analytic_trajectory.hpp"

using namespace otsimu;
using namespace otsimu::sim;
using Catch::Matchers::Contains;

namespace {

std::string handheld_xml() {
  std::ifstream in(default_handheld_model_path());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// IMU2 off the marker origin and tilted, to exercise the lever-arm terms and R_MI2.
const Vec3 kImu2Pos(-0.03, 0.01, 0.044);
Quat imu2_quat() { return so3::exp_quat(Vec3(0.4, -0.3, 0.9)); }

World tilted_imu2_world() {
  std::string xml = handheld_xml();
  const std::string site = "<site name=\"imu2\" pos=\"0 0 0\"/>";
  const auto at = xml.find(site);
  REQUIRE(at != std::string::npos);
  const Quat q = imu2_quat();
  std::ostringstream repl;
  repl.precision(17);
  repl << "<site name=\"imu2\" pos=\"" << kImu2Pos.x() << " " << kImu2Pos.y() << " " << kImu2Pos.z() << "\" quat=\""
       << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << "\"/>";
  xml.replace(at, site.size(), repl.str());
  return World::from_xml(xml, "handheld_tilted.xml");
}

// A hand-like turn about a tilted axis off the marker origin, in O = W (gravity -z).
sensors::AxisRotationScene scene() {
  sensors::AxisRotationScene sc;
  sc.rig.stage_axis_O = Vec3(0.3, -0.2, 1.0).normalized();
  sc.rig.gravity_dir_O = -Vec3::UnitZ();
  sc.rig.q_MI2 = imu2_quat();
  sc.rig.p_MT_M = Vec3(0, 0, -0.3);  // models/handheld.xml's tip
  sc.p_MI2_M = kImu2Pos;
  sc.p_OA_O = Vec3(0.08, -0.05, 1.0);
  return sc;
}
sensors::AxisMotion motion_at(double t) {
  const double w1 = 2 * kPi / 2.0, w2 = 2 * kPi / 1.5;
  return {0.5 * std::sin(w1 * t) + 0.3 * std::sin(w2 * t), 0.5 * w1 * std::cos(w1 * t) + 0.3 * w2 * std::cos(w2 * t),
          -0.5 * w1 * w1 * std::sin(w1 * t) - 0.3 * w2 * w2 * std::sin(w2 * t)};
}

// The scene's marker pose at BROAD's frame times, on a clock that starts at 3 s.
constexpr TimeNs kClock0 = 3'000'000'000;
PoseSeries recording(double duration_s) {
  PoseSeries s;
  for (std::size_t i = 0;; ++i) {
    const TimeNs t = static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / 285.714));
    if (t > s_to_ns(duration_s)) break;
    const TruthSample x = sensors::axis_rotation_sample(scene(), motion_at(ns_to_s(t)), t);
    s.t_ns.push_back(kClock0 + t);
    s.q_OM.push_back(x.q_OM);
    s.p_OM_O.push_back(x.p_OM_O);
  }
  return s;
}

}  // namespace

TEST_CASE("The truth step divides the IMU periods and is at most 1 ms", "[sim][recorded]") {
  CHECK(recorded_truth_step_ns({3'500'004}) == 875'001);  // BROAD's 285.714 Hz
  CHECK(recorded_truth_step_ns({3'500'000, 3'500'000}) == 875'000);
  CHECK(recorded_truth_step_ns({10'000'000}) == 1'000'000);
  CHECK(recorded_truth_step_ns({2'500'000}) == 625'000);
  CHECK(recorded_truth_step_ns({500'000, 1'000'000}) == 500'000);
  CHECK(recorded_truth_step_ns({10'000'000, 3'500'004}) == 4);  // unrelated rates: the loader refuses
  CHECK_THROWS_WITH(recorded_truth_step_ns({}), Contains("no sampling period"));
  CHECK_THROWS_WITH(recorded_truth_step_ns({0}), Contains("sampling period is 0"));
}

TEST_CASE("The hand-held model binds as a testbed with the marker on a mocap body", "[sim][recorded]") {
  World w = World::load(default_handheld_model_path());
  Testbed tb(w);
  CHECK(w.model()->body_mocapid[tb.ids().marker_body] >= 0);
  const RigGeometry rig = tb.rig_geometry();
  CHECK(so3::angle_between(rig.q_MI2, Quat::Identity()) == 0.0);  // BROAD: M = I2
  CHECK(rig.p_MT_M.norm() == Approx(0.3));
  CHECK(rig.sphere_centres_M[2].z() == Approx(0.088));
}

TEST_CASE("Truth along an analytic trajectory fed as a recording gives its rates and specific force", "[sim][recorded]") {
  World w = tilted_imu2_world();
  Testbed tb(w);
  const RecordedMotion motion(recording(8.0));
  RecordedTruthOptions o;
  o.duration_ns = s_to_ns(6.0);
  o.dt_ns = 875'001;
  o.origin_ns = kClock0 + s_to_ns(1.0);  // truth t = 0 is 1 s into the recording
  const TruthTrajectory tr = record_recorded_truth(tb, motion, o);
  REQUIRE(tr.samples.size() == static_cast<std::size_t>(s_to_ns(6.0) / 875'001 + 1));
  CHECK(tr.dt_ns == 875'001);
  CHECK(tr.rig.gravity_dir_O.isApprox(-Vec3::UnitZ()));
  CHECK(so3::angle_between(tr.rig.q_MI2, imu2_quat()) < 1e-12);
  double max_q = 0, max_w = 0, max_f = 0, max_tip = 0, max_imu1 = 0;
  for (const TruthSample& s : tr.samples) {
    const TimeNs t_rec = s.t_ns + s_to_ns(1.0);
    const TruthSample x = sensors::axis_rotation_sample(scene(), motion_at(ns_to_s(t_rec)), t_rec);
    max_q = std::max(max_q, so3::angle_between(s.q_OI2, x.q_OI2));
    max_w = std::max(max_w, (s.omega_I2_I2 - x.omega_I2_I2).norm());
    max_f = std::max(max_f, (s.f_I2_I2 - x.f_I2_I2).norm());
    max_tip = std::max(max_tip, (s.p_OT_O - x.p_OT_O).norm());
    // IMU1 on the still OTS, z up.
    max_imu1 = std::max({max_imu1, (s.f_I1_I1 - Vec3(0, 0, kStandardGravity)).norm(), s.omega_I1_I1.norm()});
  }
  CHECK(max_imu1 < 1e-12);
  CHECK(max_q < 1e-5);
  CHECK(max_w < 1e-3);  // rad/s
  CHECK(max_f < 1e-2);  // m/s^2
  CHECK(max_tip < 1e-5);
}

TEST_CASE("Line of sight follows the marker and the hand in the hand-held rig", "[sim][recorded]") {
  World w = World::load(default_handheld_model_path());
  Testbed tb(w);
  // The marker 1 m above the OTS (which looks up +z_O = +z_W), its face (x_M) towards the camera.
  PoseSeries s;
  const Quat q_OM = Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitY()));  // x_M -> -z_O
  for (int i = 0; i < 20; ++i) {
    s.t_ns.push_back(i * 100'000'000LL);
    s.q_OM.push_back(q_OM);
    s.p_OM_O.push_back(Vec3(0, 0, 1.0));
  }
  const RecordedMotion motion(s);
  RecordedTruthOptions o;
  o.duration_ns = s_to_ns(1.5);
  o.line_of_sight = true;
  o.line_of_sight_period_ns = 5'000'000;
  // The palm parked until 1 s, then 0.1 m above the right lens, across all its rays.
  o.hand = {{0, Vec3(3, 3, -3)}, {999'000'000, Vec3(3, 3, -3)}, {1'000'000'000, Vec3(0.095, 0, 0.1)}};
  const TruthTrajectory tr = record_recorded_truth(tb, motion, o);
  CHECK(tr.samples[static_cast<std::size_t>(s_to_ns(0.5) / o.dt_ns)].sphere_visible_mask == 0xF);
  CHECK(tr.samples.back().sphere_visible_mask == 0);
}

TEST_CASE("Bad recorded-truth options are refused", "[sim][recorded]") {
  World w = World::load(default_handheld_model_path());
  Testbed tb(w);
  const RecordedMotion motion(recording(2.0));
  RecordedTruthOptions o;
  o.duration_ns = s_to_ns(1.0);
  o.dt_ns = 875'001;
  o.line_of_sight = true;
  o.line_of_sight_period_ns = 5'000'000;
  CHECK_THROWS_WITH(record_recorded_truth(tb, motion, o), Contains("multiple of dt_ns"));
  o.line_of_sight_period_ns = 875'001 * 5;
  o.dt_ns = 0;
  CHECK_THROWS_WITH(record_recorded_truth(tb, motion, o), Contains("dt_ns must be > 0"));
  // The stage model's marker is on joints, not a mocap body.
  World stage = World::load(default_testbed_model_path());
  Testbed stage_tb(stage);
  o.dt_ns = 875'001;
  CHECK_THROWS_WITH(record_recorded_truth(stage_tb, motion, o), Contains("mocap"));
}
