// models/mis.xml (issue 17) against the analytic MIS scene (sim/sensors/mis_motion.hpp): with the
// mocap bodies set from mis_state and mj_kinematics, the tip and IMU2 sites fall where the
// analytic truth puts them, and IMU2's axes are the scene's R_MI2.
#include <catch2/catch.hpp>

#include <mujoco/mujoco.h>

#include <string>

#include "fusion/so3.hpp"
#include "sim/sensors/mis_motion.hpp"

using namespace otsimu;

TEST_CASE("mis model sites match the analytic scene", "[mis]") {
  const std::string path = std::string(OTSIMU_SOURCE_DIR) + "/models/mis.xml";
  char err[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
  INFO(err);
  REQUIRE(m != nullptr);
  mjData* d = mj_makeData(m);
  const int inst = m->body_mocapid[mj_name2id(m, mjOBJ_BODY, "instrument")];
  const int port = m->body_mocapid[mj_name2id(m, mjOBJ_BODY, "port")];
  const int tip = mj_name2id(m, mjOBJ_SITE, "tip"), imu2 = mj_name2id(m, mjOBJ_SITE, "imu2");
  REQUIRE(inst >= 0);
  REQUIRE(port >= 0);
  sensors::MisScene sc;
  sc.breathing.amplitude = 0.003;
  const Mat3 R_MI2 = sc.rig.q_MI2.toRotationMatrix();
  for (double t : {0.0, 3.3, 11.7}) {
    const sensors::MisState s = sensors::mis_state(sc, t);
    for (int i = 0; i < 3; ++i) {
      d->mocap_pos[3 * inst + i] = s.p_OM_O[i];
      d->mocap_pos[3 * port + i] = s.port_O[i];
    }
    so3::quat_to_wxyz(Quat(s.R_OM), d->mocap_quat + 4 * inst);
    mj_kinematics(m, d);
    const Vec3 tip_O(d->site_xpos[3 * tip], d->site_xpos[3 * tip + 1], d->site_xpos[3 * tip + 2]);
    CHECK((tip_O - s.p_OT_O).norm() < 1e-9);
    const Vec3 imu_O(d->site_xpos[3 * imu2], d->site_xpos[3 * imu2 + 1], d->site_xpos[3 * imu2 + 2]);
    CHECK((imu_O - (s.p_OM_O + s.R_OM * sc.p_MI2_M)).norm() < 1e-9);
    Mat3 R_site;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_site(r, c) = d->site_xmat[9 * imu2 + 3 * r + c];
    CHECK((R_site - s.R_OM * R_MI2).norm() < 1e-6);
  }
  CHECK(m->opt.gravity[1] == Approx(kStandardGravity));
  mj_deleteData(d);
  mj_deleteModel(m);
}
