#include "sim/mis_scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <mujoco/mujoco.h>

namespace otsimu::sim {
namespace {

Vec3 sphere_centroid_O(const sensors::MisScene& scene, const sensors::MisState& st) {
  Vec3 c_M = Vec3::Zero();
  for (const Vec3& s : scene.rig.sphere_centres_M) c_M += s;
  return st.p_OM_O + st.R_OM * (c_M / 4.0);
}

}  // namespace

std::string default_mis_model_path() {
  return (std::filesystem::path(default_testbed_model_path()).parent_path() / "mis.xml").string();
}

void MisHandPass::validate() const {
  auto fail = [](const char* field, const std::string& why) {
    throw std::invalid_argument(std::string("MisHandPass: ") + field + " " + why);
  };
  if (!std::isfinite(t_in_s) || t_in_s < 0) fail("t_in_s", "must be finite and >= 0");
  if (!std::isfinite(t_out_s) || !(t_out_s > t_in_s)) fail("t_out_s", "must be finite and above t_in_s");
  if (!std::isfinite(slide_s) || !(slide_s > 0)) fail("slide_s", "must be finite and > 0");
  if (!std::isfinite(standoff_m) || !(standoff_m > 0)) fail("standoff_m", "must be finite and > 0");
  if (!std::isfinite(side_m) || !(side_m > 0)) fail("side_m", "must be finite and > 0");
}

std::vector<HandWaypoint> mis_hand_waypoints(const sensors::MisScene& scene, const MisHandPass& pass, const OtsPose& ots,
                                             TimeNs step_ns, const Vec3& park_W) {
  pass.validate();
  if (step_ns <= 0) throw std::invalid_argument("mis_hand_waypoints: step_ns must be > 0");
  const TimeNs t_a = s_to_ns(std::max(0.0, pass.t_in_s - pass.slide_s)), t_in = s_to_ns(pass.t_in_s);
  const TimeNs t_out = s_to_ns(pass.t_out_s), t_b = s_to_ns(pass.t_out_s + pass.slide_s);
  const Vec3 front(0, 0, -pass.standoff_m), side(-pass.side_m, 0, -pass.standoff_m);  // the forearm's side
  std::vector<HandWaypoint> w;
  if (t_a > 0) w.push_back({t_a - 1, park_W});
  for (TimeNs t = t_a;; t = std::min(t + step_ns, t_b)) {
    // Smoothstep from the side to the front while sliding in, and back while sliding out.
    double s = 1.0;
    if (t < t_in) s = static_cast<double>(t - t_a) / static_cast<double>(t_in - t_a);
    if (t > t_out) s = 1.0 - static_cast<double>(t - t_out) / static_cast<double>(t_b - t_out);
    s = s * s * (3.0 - 2.0 * s);
    const Vec3 c = sphere_centroid_O(scene, sensors::mis_state(scene, ns_to_s(t)));
    w.push_back({t, ots.p_WO_W + ots.q_WO * (c + s * front + (1.0 - s) * side)});
    if (t == t_b) break;
  }
  w.push_back({t_b + 1, park_W});
  return w;
}

void pose_mis(Testbed& testbed, const sensors::MisScene& scene, const TruthSample& truth,
              const std::vector<HandWaypoint>& hand) {
  const World& world = testbed.world();
  const int port = world.model()->body_mocapid[world.id(mjOBJ_BODY, "port")];
  if (port < 0) throw std::invalid_argument("model '" + world.name() + "': body 'port' must be a mocap body");
  const OtsPose ots = testbed.model_ots_pose();
  testbed.set_ots_pose(ots);
  testbed.set_marker_pose(ots.q_WO * truth.q_OM, ots.p_WO_W + ots.q_WO * truth.p_OM_O);
  const Vec3 port_W = ots.p_WO_W + ots.q_WO * sensors::mis_state(scene, ns_to_s(truth.t_ns)).port_O;
  mjData* d = testbed.world().mutable_data();
  for (int i = 0; i < 3; ++i) d->mocap_pos[3 * port + i] = port_W[i];
  testbed.set_hand_position(hand_position_at(hand, truth.t_ns, testbed.hand_park_position_W()));
  mj_kinematics(world.model(), d);
}

void mark_mis_line_of_sight(TruthTrajectory& truth, const sensors::MisScene& scene, Testbed& testbed,
                            const std::vector<HandWaypoint>& hand, TimeNs period_ns) {
  if (period_ns <= 0) throw std::invalid_argument("mark_mis_line_of_sight: period_ns must be > 0");
  std::uint8_t mask = 0xF;
  bool first = true;
  TimeNs last = 0;
  for (TruthSample& s : truth.samples) {
    if (first || s.t_ns - last >= period_ns) {
      pose_mis(testbed, scene, s, hand);
      mask = testbed.line_of_sight_mask();
      last = s.t_ns;
      first = false;
    }
    s.sphere_visible_mask = mask;
  }
}

}  // namespace otsimu::sim
