#pragma once
// A hand-held minimally invasive motion about a trocar port (issue 17), in closed form: the
// instrument's shaft passes through the port at every instant, the surgeon pivots it about the
// port in two directions, rolls it about the shaft and changes the insertion depth; the port
// itself may move (the patient breathing). Every derivative is analytic, so the angular velocity
// and the specific force at each IMU site, and the tip, are exact (TruthTrajectory, truth.hpp).
//
//   port          c(t) = port_O + breathing_amplitude sin(2 pi t / breathing_period) n
//   shaft         d(t) = R_OM(t) (-z_M), the direction from the handle to the tip
//   orientation   R_OM(t) = Exp(alpha(t) a) Exp(beta(t) b) R0 Exp(gamma(t) z)   (a = x_O, b = z_O:
//                 both across the nominal shaft d0 = +y_O, down; gamma: roll about the shaft)
//                 alpha, beta, gamma = amplitude sin(2 pi t / period + phase)
//   depth         s(t) = tip's distance beyond the port along d, a sine between insertion_min and
//                 insertion_max; the tip p_OT_O = c + s d, the marker origin p_OM_O = c + (s - L) d
//                 (L = shaft_length: tip at (0, 0, -L) in M, as in models/testbed.xml)
//   R0            marker face (x_M) towards the OTS (-z_O), z_M up along the shaft (-y_O)
//
// Physics as in analytic_trajectory.hpp: O inertial, gravity g_O = g0 rig.gravity_dir_O (+y_O:
// the OTS's y points down), a point at r from M moves with a_M + alpha x r + omega x (omega x r).
#include "fusion/types.hpp"
#include "sim/sensors/truth.hpp"

namespace otsimu::sensors {

struct MisSine {
  double amplitude = 0.0;  // [rad] or [m]
  double period_s = 4.0;
  double phase_rad = 0.0;
};

struct MisScene {
  Vec3 port_O = Vec3(0.0, 0.15, 1.0);    // mean port position in O [m]
  Vec3 breathing_dir_O = Vec3(0, 1, 0);  // unit: along the body's normal (here the vertical)
  MisSine breathing{0.0, 4.0, 0.0};      // amplitude [m]
  MisSine pivot_a{15.0 * kRadPerDeg, 3.1, 0.0};  // about x_O [rad]
  MisSine pivot_b{15.0 * kRadPerDeg, 4.3, 1.0};  // about z_O [rad]
  MisSine roll{10.0 * kRadPerDeg, 5.3, 0.5};     // about the shaft [rad]
  double insertion_min_m = 0.05, insertion_max_m = 0.15;
  double insertion_period_s = 6.0, insertion_phase_rad = 0.0;
  double shaft_length_m = 0.300;          // marker origin to tip along -z_M
  Vec3 p_MI2_M = Vec3(-0.020, 0.006, 0.030);  // IMU2 on the handle (models/testbed.xml's site)
  RigGeometry rig = default_rig();
  Quat q_OI1 = default_q_OI1();
  double gravity_m_s2 = kStandardGravity;

  static RigGeometry default_rig();  // NDI 8700339 spheres, testbed IMU2 mounting, tip (0,0,-L)
  static Quat default_q_OI1();
  // Throws std::invalid_argument naming the field: periods > 0, 0 <= min <= max < L, unit vectors.
  void validate() const;
};

// The instant t: pose, rates, accelerations (all in O).
struct MisState {
  Mat3 R_OM = Mat3::Identity();
  Vec3 omega_O = Vec3::Zero(), alpha_O = Vec3::Zero();
  Vec3 port_O = Vec3::Zero();
  Vec3 d_O = Vec3::Zero();        // shaft direction (to the tip)
  double depth_m = 0.0;           // s(t)
  Vec3 p_OM_O = Vec3::Zero(), v_M_O = Vec3::Zero(), a_M_O = Vec3::Zero();
  Vec3 p_OT_O = Vec3::Zero();
};
MisState mis_state(const MisScene& scene, double t_s);

// One truth sample (IMU1 on the static OTS).
TruthSample mis_truth_sample(const MisScene& scene, TimeNs t_ns);
// Samples every dt_ns over [0, duration_s] (both ends). Validates the scene.
TruthTrajectory make_mis_trajectory(const MisScene& scene, double duration_s, TimeNs dt_ns = 1'000'000);

}  // namespace otsimu::sensors
