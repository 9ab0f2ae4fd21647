// models/mis.xml (issue 17) against the analytic MIS scene (sim/sensors/mis_motion.hpp): posed by
// sim/mis_scene.hpp, the tip and IMU2 sites fall where the analytic truth puts them, IMU2's axes
// are the scene's R_MI2, and the surgeon's other hand hides the marker by line of sight while it
// passes in front of it, and only then.
#include <catch2/catch.hpp>

#include <mujoco/mujoco.h>

#include <bit>
#include <string>

#include "fusion/so3.hpp"
#include "sim/mis_scene.hpp"
#include "sim/sensors/mis_motion.hpp"
#include "sim/testbed.hpp"
#include "sim/world.hpp"

using namespace otsimu;

namespace {

Vec3 site_O(const sim::Testbed& tb, const sim::OtsPose& ots, int site) {
  const double* x = tb.world().data()->site_xpos + 3 * site;
  return ots.q_WO.conjugate() * (Vec3(x[0], x[1], x[2]) - ots.p_WO_W);
}

}  // namespace

TEST_CASE("mis model sites match the analytic scene", "[mis]") {
  sim::World world = sim::World::load(std::string(OTSIMU_SOURCE_DIR) + "/models/mis.xml");
  sim::Testbed tb(world);
  REQUIRE(tb.marker_is_mocap());
  const sim::OtsPose ots = tb.model_ots_pose();
  sensors::MisScene sc;
  sc.breathing.amplitude = 0.003;
  const Mat3 R_MI2 = sc.rig.q_MI2.toRotationMatrix();
  for (double t : {0.0, 3.3, 11.7}) {
    const sensors::MisState s = sensors::mis_state(sc, t);
    sim::pose_mis(tb, sc, sensors::mis_truth_sample(sc, s_to_ns(t)), {});
    CHECK((site_O(tb, ots, tb.ids().tip) - s.p_OT_O).norm() < 1e-9);
    CHECK((site_O(tb, ots, tb.ids().imu2) - (s.p_OM_O + s.R_OM * sc.p_MI2_M)).norm() < 1e-9);
    const double* xm = world.data()->site_xmat + 9 * tb.ids().imu2;
    Mat3 R_site;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_site(r, c) = xm[3 * r + c];
    CHECK((ots.q_WO.conjugate().toRotationMatrix() * R_site - s.R_OM * R_MI2).norm() < 1e-6);
    const int port = world.id(mjOBJ_BODY, "port");
    const double* xp = world.data()->xpos + 3 * port;
    CHECK((ots.q_WO.conjugate() * (Vec3(xp[0], xp[1], xp[2]) - ots.p_WO_W) - s.port_O).norm() < 1e-9);
  }
  // The binding's rig is the scene's: spheres, IMU2 mounting, tip, gravity along +y_O.
  const RigGeometry rig = tb.rig_geometry();
  for (std::size_t i = 0; i < 4; ++i) CHECK((rig.sphere_centres_M[i] - sc.rig.sphere_centres_M[i]).norm() < 1e-12);
  CHECK(rig.q_MI2.angularDistance(sc.rig.q_MI2) < 1e-6);
  CHECK((rig.gravity_dir_O - Vec3(0, 1, 0)).norm() < 1e-12);
}

TEST_CASE("mis hand pass hides the marker by line of sight only while in front", "[mis]") {
  sim::World world = sim::World::load(std::string(OTSIMU_SOURCE_DIR) + "/models/mis.xml");
  sim::Testbed tb(world);
  const sensors::MisScene sc;
  sim::MisHandPass pass;
  pass.t_in_s = 4.0;
  pass.t_out_s = 7.0;
  TruthTrajectory truth = sensors::make_mis_trajectory(sc, 8.0);
  const auto hand = sim::mis_hand_waypoints(sc, pass, tb.model_ots_pose(), 10'000'000, tb.hand_park_position_W());
  sim::mark_mis_line_of_sight(truth, sc, tb, hand, 5'000'000);
  int seen_before = 0, hidden_during = 0, seen_after = 0, before = 0, during = 0, after = 0;
  for (const TruthSample& s : truth.samples) {
    const double t = ns_to_s(s.t_ns);
    const bool seen = std::popcount(s.sphere_visible_mask) >= 3;
    if (t < pass.t_in_s - pass.slide_s) seen_before += seen, ++before;
    if (t >= pass.t_in_s && t <= pass.t_out_s) hidden_during += !seen, ++during;
    if (t > pass.t_out_s + pass.slide_s) seen_after += seen, ++after;
  }
  CHECK(seen_before == before);
  CHECK(hidden_during == during);
  CHECK(seen_after == after);
  CHECK(during > 2900);
}

TEST_CASE("mis hand pass rejects a bad pass", "[mis]") {
  sim::MisHandPass p;
  p.t_out_s = p.t_in_s;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("t_out_s"));
  p = {};
  p.slide_s = 0;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("slide_s"));
}
