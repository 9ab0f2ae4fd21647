// The testbed model bound to a World: geometry, servo commands, line of sight.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "fusion/so3.hpp"
#include "sim/testbed.hpp"

using namespace otsimu;
using namespace otsimu::sim;
using Catch::Matchers::Contains;

TEST_CASE("The rig geometry comes from the model", "[sim][testbed]") {
  World w = World::load(default_testbed_model_path());
  Testbed tb(w);
  const RigGeometry rig = tb.rig_geometry();
  // NDI 8700339-like sphere centres (models/testbed.xml), in M.
  const std::array<Vec3, 4> ndi{Vec3(0, 0, 0), Vec3(0, 0.02859, 0.04102), Vec3(0, 0, 0.088), Vec3(0, -0.04432, 0.04045)};
  for (std::size_t i = 0; i < 4; ++i) CHECK((rig.sphere_centres_M[i] - ndi[i]).norm() < 1e-15);
  CHECK((rig.p_MT_M - Vec3(0, 0, -0.300)).norm() < 1e-15);
  CHECK(rig.p_MT_M.norm() == Approx(0.300));  // the 300 mm instrument
  // IMU2 is deliberately tilted on the marker: tens of degrees.
  const double tilt_deg = so3::log(rig.q_MI2).norm() * kDegPerRad;
  CHECK(tilt_deg > 20.0);
  CHECK(tilt_deg < 120.0);
  // The stage axis is vertical and gravity points down: opposite directions, in any O.
  CHECK((rig.stage_axis_O + rig.gravity_dir_O).norm() < 1e-12);
  // Default OTS pose: looking 15 deg down, so gravity in O is (0, cos 15, sin 15).
  CHECK((rig.gravity_dir_O - Vec3(0, std::cos(15 * kRadPerDeg), std::sin(15 * kRadPerDeg))).norm() < 1e-6);
  // The OTS looks at the marker from ~1 m: the gimbal centre is the sphere centroid.
  CHECK((tb.marker_centroid_W() - Vec3(0, 0, 1.115)).norm() < 1e-12);
  CHECK((tb.marker_centroid_W() - tb.ots_pose().p_WO_W).norm() == Approx(1.0).epsilon(1e-6));
}

TEST_CASE("Servo commands fold the velocity feed-forward into the position command", "[sim][testbed]") {
  World w = World::load(default_testbed_model_path());
  Testbed tb(w);
  StageReference r;
  r[StageAxis::kPlatter] = {0.1, 0.2};
  tb.set_reference(r);
  // testbed.xml stage servo: kp = 140, kv = 1.6 -> ctrl = 0.1 + (1.6 / 140) 0.2.
  CHECK(w.data()->ctrl[tb.ids().servo[0]] == Approx(0.1 + 1.6 / 140 * 0.2).epsilon(1e-15));
  CHECK(tb.ids().servo_kv_over_kp[1] == Approx(0.5 / 30).epsilon(1e-15));
}

TEST_CASE("A model without the testbed's parts is rejected by name", "[sim][testbed]") {
  World w = World::from_xml("<mujoco><worldbody><body><joint name='stage'/><geom size='0.1'/></body></worldbody></mujoco>",
                            "bare.xml");
  try {
    Testbed tb(w);
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    // The joint is there; its servo is the first thing missing.
    CHECK_THAT(e.what(), Contains("bare.xml") && Contains("stage_servo"));
  }
}

TEST_CASE("An occluder in the line of sight hides spheres, moving it away restores them", "[sim][testbed][occlusion]") {
  World w = World::load(default_testbed_model_path());
  Testbed tb(w);
  // Default pose: nothing lies between the lenses and the marker front.
  CHECK(tb.line_of_sight_mask() == 0xF);
  CHECK(tb.line_of_sight_mask_mj_ray() == 0xF);

  // Palm centre 30 % of the way from the left lens to sphere 1: that ray passes through the palm,
  // so sphere 1 is hidden from the left lens, hence not reported.
  const Vec3 lens = Eigen::Map<const Vec3>(w.data()->site_xpos + 3 * tb.ids().lens_left);
  const Vec3 sphere1 = Eigen::Map<const Vec3>(w.data()->geom_xpos + 3 * tb.ids().sphere_geom[1]);
  tb.set_hand_position(lens + 0.3 * (sphere1 - lens));
  w.forward();
  const std::uint8_t hidden = tb.line_of_sight_mask();
  CHECK((hidden & 0b0010) == 0);
  CHECK(hidden == tb.line_of_sight_mask_mj_ray());

  tb.park_hand();
  w.forward();
  CHECK(tb.line_of_sight_mask() == 0xF);
}

TEST_CASE("Fast line of sight agrees with mj_ray everywhere", "[sim][testbed][occlusion]") {
  World w = World::load(default_testbed_model_path());
  Testbed tb(w);
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3 target = tb.marker_centroid_W();
  const Vec3 ots = tb.ots_pose().p_WO_W;
  int partly_hidden = 0, self_occluded = 0;
  for (int i = 0; i < 400; ++i) {
    // Random stage and cradle angles (self-occlusion and back views) and a hand near the line of
    // sight, sometimes parked.
    StageReference s;
    s[StageAxis::kPlatter].angle_rad = kPi * u(rng);
    s[StageAxis::kCradleRoll].angle_rad = 0.5 * kPi * u(rng);
    s[StageAxis::kCradlePitch].angle_rad = kPi * u(rng);
    if (i % 4 == 0) s = StageReference{};
    tb.set_joint_state(s);
    const double along = 0.5 * (u(rng) + 1.0);
    if (i % 5 == 0) {
      tb.park_hand();
    } else {
      tb.set_hand_position(ots + along * (target - ots) + Vec3(0.08 * u(rng), 0.08 * u(rng), 0.08 * u(rng)));
    }
    w.forward();
    const std::uint8_t fast = tb.line_of_sight_mask();
    REQUIRE(int(fast) == int(tb.line_of_sight_mask_mj_ray()));
    if (fast != 0xF && fast != 0) ++partly_hidden;
    if (fast != 0xF && i % 5 == 0) ++self_occluded;
  }
  // The sample exercised both kinds of occlusion.
  CHECK(partly_hidden > 10);
  CHECK(self_occluded > 5);
}

TEST_CASE("The OTS and hand are placed through their mocap bodies", "[sim][testbed]") {
  World w = World::load(default_testbed_model_path());
  Testbed tb(w);
  const OtsPose model = tb.model_ots_pose();
  CHECK((tb.ots_pose().p_WO_W - model.p_WO_W).norm() == 0.0);
  const OtsPose other = orbit_pose(tb.marker_centroid_W(), 1.2, 0.9 * kPi, 30 * kRadPerDeg, 0.4);
  tb.set_ots_pose(other);
  w.forward();
  CHECK((tb.ots_pose().p_WO_W - other.p_WO_W).norm() < 1e-15);
  CHECK(so3::angle_between(tb.ots_pose().q_WO, other.q_WO) < 1e-12);
  CHECK(tb.line_of_sight_mask() == tb.line_of_sight_mask_mj_ray());
  CHECK_THROWS_AS(tb.set_ots_pose(OtsPose{Vec3::Zero(), Quat(2, 0, 0, 0)}), std::invalid_argument);
}
