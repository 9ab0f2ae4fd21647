#include "sim/recorded_truth.hpp"

#include <filesystem>
#include <numeric>
#include <stdexcept>

#include "fusion/so3.hpp"

namespace otsimu::sim {
namespace {

Vec3 vec3(const double* p) { return Vec3(p[0], p[1], p[2]); }

}  // namespace

std::string default_handheld_model_path() {
  return (std::filesystem::path(default_testbed_model_path()).parent_path() / "handheld.xml").string();
}

void RecordedTruthOptions::validate() const {
  const auto fail = [](const std::string& m) { throw std::invalid_argument("RecordedTruthOptions: " + m); };
  if (duration_ns < 0) fail("duration_ns must be >= 0; got " + std::to_string(duration_ns));
  if (dt_ns <= 0) fail("dt_ns must be > 0; got " + std::to_string(dt_ns));
  if (line_of_sight && (line_of_sight_period_ns <= 0 || line_of_sight_period_ns % dt_ns != 0))
    fail("line_of_sight_period_ns (" + std::to_string(line_of_sight_period_ns) + ") must be a positive multiple of dt_ns (" +
         std::to_string(dt_ns) + ")");
  if (ots && (!ots->p_WO_W.allFinite() || !ots->q_WO.coeffs().allFinite() || std::abs(ots->q_WO.norm() - 1.0) > 1e-6))
    fail("ots: position not finite or quaternion not unit");
  for (std::size_t i = 0; i < hand.size(); ++i) {
    if (!hand[i].p_W.allFinite()) fail("hand[" + std::to_string(i) + "].p_W is not finite");
    if (i > 0 && hand[i].t_ns < hand[i - 1].t_ns) fail("hand waypoints must be in time order");
  }
}

TruthTrajectory record_recorded_truth(Testbed& testbed, const RecordedMotion& motion, const RecordedTruthOptions& o) {
  o.validate();
  World& world = testbed.world();
  const mjModel* m = world.model();
  mjData* d = world.mutable_data();
  const Testbed::Ids& id = testbed.ids();
  const std::string model = "model '" + world.name() + "'";
  if (m->site_bodyid[id.imu2] != id.marker_body || m->site_bodyid[id.tip] != id.marker_body)
    throw std::invalid_argument(model + ": sites 'imu2' and 'tip' must be on body 'marker' for a recorded motion");
  if (m->body_mocapid[id.marker_body] < 0)
    throw std::invalid_argument(model + ": body 'marker' must be a mocap body for a recorded motion");
  const int marker_mocap = m->body_mocapid[id.marker_body];

  world.reset();
  const OtsPose ots = o.ots ? *o.ots : testbed.model_ots_pose();
  testbed.set_ots_pose(ots);
  const Vec3 park = testbed.hand_park_position_W();
  testbed.set_hand_position(hand_position_at(o.hand, 0, park));
  world.forward();

  TruthTrajectory truth;
  truth.dt_ns = o.dt_ns;
  truth.rig = testbed.rig_geometry();
  const Mat3 R_OW = ots.q_WO.toRotationMatrix().transpose();
  const Vec3 g_O = R_OW * vec3(m->opt.gravity);
  if (g_O.norm() > 0) truth.rig.gravity_dir_O = g_O.normalized();
  truth.rig.stage_axis_O = -truth.rig.gravity_dir_O;

  const Quat q_MI2 = truth.rig.q_MI2;
  const Mat3 R_I2M = q_MI2.toRotationMatrix().transpose();
  const Vec3 r_M = vec3(m->site_pos + 3 * id.imu2);
  const Vec3 p_MT_M = truth.rig.p_MT_M;
  const Quat q_OI1 = so3::quat_from_wxyz(m->site_quat + 4 * id.imu1).normalized();
  const Vec3 f_I1 = q_OI1.conjugate() * (-g_O);

  const std::int64_t n = o.duration_ns / o.dt_ns + 1;
  const std::int64_t los_every = o.line_of_sight_period_ns / o.dt_ns;
  std::uint8_t los = 0xF;
  truth.samples.resize(static_cast<std::size_t>(n));
  for (std::int64_t k = 0; k < n; ++k) {
    const TimeNs t = k * o.dt_ns;
    const MotionState ms = motion.evaluate(o.origin_ns + t);
    TruthSample& s = truth.samples[static_cast<std::size_t>(k)];
    s.t_ns = t;
    s.q_OM = ms.q_OM;
    s.p_OM_O = ms.p_O;
    const Mat3 R_OM = ms.q_OM.toRotationMatrix();
    s.p_OT_O = ms.p_O + R_OM * p_MT_M;
    s.q_OI1 = q_OI1;
    s.q_OI2 = (ms.q_OM * q_MI2).normalized();
    s.omega_I2_I2 = R_I2M * ms.omega_M;
    const Vec3& w = ms.omega_M;
    const Vec3 a_site_O = ms.a_O + R_OM * (ms.alpha_M.cross(r_M) + w.cross(w.cross(r_M)));
    s.f_I2_I2 = R_I2M * (R_OM.transpose() * (a_site_O - g_O));
    s.f_I1_I1 = f_I1;
    if (o.line_of_sight && k % los_every == 0) {
      // The marker's world pose, the hand's, then the bodies and geoms placed for the rays.
      const Vec3 p_W = ots.p_WO_W + ots.q_WO * ms.p_O;
      for (int i = 0; i < 3; ++i) d->mocap_pos[3 * marker_mocap + i] = p_W[i];
      so3::quat_to_wxyz((ots.q_WO * ms.q_OM).normalized(), d->mocap_quat + 4 * marker_mocap);
      if (!o.hand.empty()) testbed.set_hand_position(hand_position_at(o.hand, t, park));
      mj_kinematics(m, d);
      los = testbed.line_of_sight_mask();
    }
    s.sphere_visible_mask = los;
  }
  return truth;
}

}  // namespace otsimu::sim
