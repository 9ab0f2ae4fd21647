#include "sim/sensors/mis_motion.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "fusion/so3.hpp"
#include "sim/sensors/analytic_trajectory.hpp"

namespace otsimu::sensors {
namespace {

struct Sine3 {
  double x = 0, dx = 0, ddx = 0;
};
Sine3 sine(const MisSine& s, double t) {
  const double w = 2.0 * kPi / s.period_s, ph = w * t + s.phase_rad;
  return {s.amplitude * std::sin(ph), s.amplitude * w * std::cos(ph), -s.amplitude * w * w * std::sin(ph)};
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("MisScene: " + what);
}

Mat3 base_rotation() {
  Mat3 R0;  // columns: x_M = -z_O, y_M = x_O, z_M = -y_O
  R0.col(0) = Vec3(0, 0, -1);
  R0.col(1) = Vec3(1, 0, 0);
  R0.col(2) = Vec3(0, -1, 0);
  return R0;
}

}  // namespace

RigGeometry MisScene::default_rig() {
  RigGeometry rig = AxisRotationScene::default_rig();
  // models/testbed.xml's imu2 site: euler="-25 35 50" (degrees, MuJoCo's default xyz intrinsic).
  rig.q_MI2 = Quat(Eigen::AngleAxisd(-25 * kRadPerDeg, Vec3::UnitX()) * Eigen::AngleAxisd(35 * kRadPerDeg, Vec3::UnitY()) *
                   Eigen::AngleAxisd(50 * kRadPerDeg, Vec3::UnitZ()));
  rig.p_MT_M = Vec3(0, 0, -0.300);
  rig.stage_axis_O = Vec3::UnitY();
  rig.gravity_dir_O = Vec3::UnitY();
  return rig;
}

Quat MisScene::default_q_OI1() { return AxisRotationScene::default_q_OI1(); }

void MisScene::validate() const {
  for (const MisSine* s : {&breathing, &pivot_a, &pivot_b, &roll})
    require(std::isfinite(s->amplitude) && std::isfinite(s->phase_rad) && std::isfinite(s->period_s) && s->period_s > 0,
            "every sine needs a finite amplitude and phase and a period > 0");
  require(std::abs(breathing_dir_O.norm() - 1.0) < 1e-9, "breathing_dir_O must be a unit vector");
  require(std::abs(rig.gravity_dir_O.norm() - 1.0) < 1e-9, "rig.gravity_dir_O must be a unit vector");
  require(insertion_period_s > 0 && std::isfinite(insertion_period_s), "insertion_period_s must be > 0");
  require(0.0 <= insertion_min_m && insertion_min_m <= insertion_max_m && insertion_max_m < shaft_length_m,
          "need 0 <= insertion_min_m <= insertion_max_m < shaft_length_m; got " + std::to_string(insertion_min_m) +
              ", " + std::to_string(insertion_max_m) + ", " + std::to_string(shaft_length_m));
}

MisState mis_state(const MisScene& sc, double t) {
  MisState st;
  const Vec3 a = Vec3::UnitX(), b = Vec3::UnitZ(), z = Vec3::UnitZ();
  const Sine3 al = sine(sc.pivot_a, t), be = sine(sc.pivot_b, t), ga = sine(sc.roll, t);
  const Mat3 A = so3::exp(al.x * a), B = so3::exp(be.x * b), G = so3::exp(ga.x * z);
  const Mat3 ABR0 = A * B * base_rotation();
  st.R_OM = ABR0 * G;
  // omega = alpha' a + beta' A b + gamma' u, u = A B R0 z (the shaft axis, fixed in A B R0);
  // its derivative with the frame rates: d(A b)/dt = (alpha' a) x A b, du/dt = omega_AB x u.
  const Vec3 Ab = A * b, u = ABR0 * z;
  const Vec3 w_ab = al.dx * a + be.dx * Ab;
  st.omega_O = w_ab + ga.dx * u;
  st.alpha_O = al.ddx * a + be.ddx * Ab + be.dx * (al.dx * a).cross(Ab) + ga.ddx * u + ga.dx * w_ab.cross(u);
  // Shaft direction d = -u (roll leaves it unchanged): d' = omega x d, d'' = alpha x d + omega x (omega x d).
  st.d_O = -u;
  const Vec3 dd = w_ab.cross(st.d_O);
  const Vec3 w_ab_dot = al.ddx * a + be.ddx * Ab + be.dx * (al.dx * a).cross(Ab);
  const Vec3 ddd = w_ab_dot.cross(st.d_O) + w_ab.cross(dd);
  // Depth: mean + half-range sin.
  const double mid = 0.5 * (sc.insertion_min_m + sc.insertion_max_m), half = 0.5 * (sc.insertion_max_m - sc.insertion_min_m);
  const Sine3 s = sine(MisSine{half, sc.insertion_period_s, sc.insertion_phase_rad}, t);
  st.depth_m = mid + s.x;
  const Sine3 br = sine(sc.breathing, t);
  st.port_O = sc.port_O + br.x * sc.breathing_dir_O;
  // Marker origin m = c + (s - L) d.
  const double l = st.depth_m - sc.shaft_length_m;
  st.p_OM_O = st.port_O + l * st.d_O;
  st.v_M_O = br.dx * sc.breathing_dir_O + s.dx * st.d_O + l * dd;
  st.a_M_O = br.ddx * sc.breathing_dir_O + s.ddx * st.d_O + 2.0 * s.dx * dd + l * ddd;
  st.p_OT_O = st.port_O + st.depth_m * st.d_O;
  return st;
}

TruthSample mis_truth_sample(const MisScene& sc, TimeNs t_ns) {
  const MisState st = mis_state(sc, ns_to_s(t_ns));
  TruthSample ts;
  ts.t_ns = t_ns;
  ts.q_OM = Quat(st.R_OM);
  ts.p_OM_O = st.p_OM_O;
  ts.q_OI1 = sc.q_OI1;
  const Mat3 R_MI2 = sc.rig.q_MI2.toRotationMatrix();
  const Mat3 R_OI2 = st.R_OM * R_MI2;
  ts.q_OI2 = Quat(R_OI2);
  const Vec3 g_O = sc.gravity_m_s2 * sc.rig.gravity_dir_O;
  const Vec3 r = st.R_OM * sc.p_MI2_M;
  const Vec3 a_I2 = st.a_M_O + st.alpha_O.cross(r) + st.omega_O.cross(st.omega_O.cross(r));
  ts.omega_I2_I2 = R_OI2.transpose() * st.omega_O;
  ts.f_I2_I2 = R_OI2.transpose() * (a_I2 - g_O);
  ts.omega_I1_I1 = Vec3::Zero();
  ts.f_I1_I1 = sc.q_OI1.conjugate() * (-g_O);
  ts.p_OT_O = st.p_OT_O;
  ts.stage_angle_rad = 0.0;
  return ts;
}

TruthTrajectory make_mis_trajectory(const MisScene& scene, double duration_s, TimeNs dt_ns) {
  scene.validate();
  if (!(dt_ns > 0) || !(duration_s >= 0) || !std::isfinite(duration_s))
    throw std::invalid_argument("make_mis_trajectory: need dt_ns > 0 and a finite duration >= 0");
  TruthTrajectory tr;
  tr.dt_ns = dt_ns;
  tr.rig = scene.rig;
  tr.rig.p_MT_M = Vec3(0, 0, -scene.shaft_length_m);
  const TimeNs end = s_to_ns(duration_s);
  tr.samples.reserve(static_cast<std::size_t>(end / dt_ns + 1));
  for (TimeNs t = 0; t <= end; t += dt_ns) tr.samples.push_back(mis_truth_sample(scene, t));
  return tr;
}

}  // namespace otsimu::sensors
