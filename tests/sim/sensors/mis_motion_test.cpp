// The analytic MIS motion about a trocar port (sim/sensors/mis_motion.hpp): its derivatives
// against finite differences, the port on the shaft line, the specific force at rest.
#include <catch2/catch.hpp>

#include "fusion/so3.hpp"
#include "sim/sensors/mis_motion.hpp"

using namespace otsimu;
using namespace otsimu::sensors;

namespace {
MisScene moving_scene() {
  MisScene s;
  s.breathing.amplitude = 0.003;
  return s;
}
}  // namespace

TEST_CASE("mis motion derivatives match finite differences", "[mis]") {
  const MisScene sc = moving_scene();
  const double h = 1e-5;
  for (double t : {0.3, 2.7, 7.1, 12.9}) {
    const MisState a = mis_state(sc, t - h), b = mis_state(sc, t), c = mis_state(sc, t + h);
    // omega: R' R^T = hat(omega).
    const Vec3 w = so3::vee((c.R_OM - a.R_OM) / (2 * h) * b.R_OM.transpose());
    CHECK((w - b.omega_O).norm() < 1e-6);
    CHECK(((c.omega_O - a.omega_O) / (2 * h) - b.alpha_O).norm() < 1e-5);
    CHECK(((c.p_OM_O - a.p_OM_O) / (2 * h) - b.v_M_O).norm() < 1e-7);
    CHECK(((c.v_M_O - a.v_M_O) / (2 * h) - b.a_M_O).norm() < 1e-5);
    CHECK(((c.p_OM_O - 2 * b.p_OM_O + a.p_OM_O) / (h * h) - b.a_M_O).norm() < 1e-3);
  }
}

TEST_CASE("mis motion keeps the port on the shaft and the tip at the depth beyond it", "[mis]") {
  const MisScene sc = moving_scene();
  for (double t = 0.0; t < 15.0; t += 0.37) {
    const MisState s = mis_state(sc, t);
    const Vec3 d = s.R_OM * Vec3(0, 0, -1);
    CHECK((d - s.d_O).norm() < 1e-12);
    const Vec3 tip = s.p_OM_O + s.R_OM * Vec3(0, 0, -sc.shaft_length_m);
    CHECK((tip - s.p_OT_O).norm() < 1e-12);
    CHECK(((s.port_O - tip).cross(d)).norm() < 1e-12);  // port on the line
    CHECK((tip - s.port_O).dot(d) == Approx(s.depth_m).margin(1e-12));
    CHECK(s.depth_m >= sc.insertion_min_m - 1e-12);
    CHECK(s.depth_m <= sc.insertion_max_m + 1e-12);
  }
}

TEST_CASE("mis truth reads gravity at rest and validates the scene", "[mis]") {
  MisScene sc;
  sc.pivot_a.amplitude = sc.pivot_b.amplitude = sc.roll.amplitude = 0.0;
  sc.insertion_min_m = sc.insertion_max_m = 0.1;
  const TruthTrajectory tr = make_mis_trajectory(sc, 0.01);
  REQUIRE(tr.samples.size() == 11);
  const TruthSample& s = tr.samples[5];
  CHECK((s.q_OI2 * s.f_I2_I2 - Vec3(0, -kStandardGravity, 0)).norm() < 1e-12);
  CHECK(s.omega_I2_I2.norm() < 1e-15);
  CHECK((tr.rig.p_MT_M - Vec3(0, 0, -0.3)).norm() == 0.0);
  sc.insertion_max_m = 0.4;
  CHECK_THROWS_AS(make_mis_trajectory(sc, 1.0), std::invalid_argument);
}
