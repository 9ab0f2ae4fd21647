#include "sim/render/scene_renderer.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>

#include "fusion/so3.hpp"
#include "sim/render/mujoco_guard.hpp"
#include "sim/render/offscreen_context.hpp"
#include "sim/render/render_error.hpp"

namespace otsimu::render {
namespace {

Vec3 vec3(const double* p) { return Vec3(p[0], p[1], p[2]); }

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string vec_mm(const Vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f) mm", 1e3 * v.x(), 1e3 * v.y(), 1e3 * v.z());
  return buf;
}

std::string time_text(TimeNs t_ns) { return fmt("t = %.6f s", ns_to_s(t_ns)); }

bool is_unit_quat(const Quat& q) { return q.coeffs().allFinite() && std::abs(q.norm() - 1.0) < 1e-6; }

// Margin of the scene geom buffer over the model's geoms: the overlays add 8 rays, 4 ghost
// spheres, a shaft, two tip markers, a connector and the estimated port.
constexpr int kOverlayGeoms = 32;

// Palette (linear RGBA).
constexpr float kSeen[4] = {0.10f, 0.90f, 0.20f, 1.0f};
constexpr float kBlocked[4] = {0.95f, 0.10f, 0.10f, 1.0f};
constexpr float kGhost[4] = {0.25f, 0.75f, 1.00f, 0.40f};
constexpr float kGhostTip[4] = {0.25f, 0.75f, 1.00f, 0.85f};
constexpr float kPortEstimate[4] = {1.00f, 0.55f, 0.10f, 0.90f};
constexpr float kTrueTip[4] = {1.00f, 1.00f, 1.00f, 1.0f};
constexpr float kTipError[4] = {1.00f, 0.85f, 0.10f, 1.0f};

// Joints and fixed rotations of the testbed's gimbal, R_WM = Q_S Rz(s) Rx(r) Ry(p) Q_M: Q_S the
// fixed chain from the world to the platter body, Q_M the marker body's rotation in the inner
// cradle. Throws std::invalid_argument when the model is built differently.
struct Gimbal {
  Quat q_WS0 = Quat::Identity();  // Q_S: platter frame at zero stage angle, in W
  Quat q_CM = Quat::Identity();   // Q_M: marker in the inner cradle
};

Gimbal gimbal_of(const sim::Testbed& testbed) {
  const mjModel* m = testbed.world().model();
  const auto& ids = testbed.ids();
  const std::string model = "model '" + testbed.world().name() + "'";
  auto fail = [&](const std::string& why) -> void {
    throw std::invalid_argument(model + ": the renderer poses the marker through the testbed's gimbal (hinge 'stage' "
                                "about z carrying 'cradle_roll' about x carrying 'cradle_pitch' about y carrying "
                                "body 'marker', the cradle bodies unrotated); " + why);
  };
  const int b_s = m->jnt_bodyid[ids.joint[0]];
  const int b_r = m->jnt_bodyid[ids.joint[1]];
  const int b_p = m->jnt_bodyid[ids.joint[2]];
  if (m->body_parentid[ids.marker_body] != b_p || m->body_parentid[b_p] != b_r || m->body_parentid[b_r] != b_s) {
    fail("the body chain differs");
  }
  for (const int b : {b_s, b_r, b_p}) {
    if (m->body_jntnum[b] != 1) fail("body '" + std::string(mj_id2name(m, mjOBJ_BODY, b)) + "' has more than one joint");
  }
  const std::array<Vec3, 3> axes{Vec3::UnitZ(), Vec3::UnitX(), Vec3::UnitY()};
  for (std::size_t a = 0; a < 3; ++a) {
    if ((vec3(m->jnt_axis + 3 * ids.joint[a]) - axes[a]).norm() > 1e-9) fail("a joint axis differs");
  }
  for (const int b : {b_r, b_p}) {
    if (so3::quat_from_wxyz(m->body_quat + 4 * b).angularDistance(Quat::Identity()) > 1e-9) {
      fail("a cradle body is rotated in its parent");
    }
  }
  Gimbal g;
  for (int b = b_s; b > 0; b = m->body_parentid[b]) {
    if (b != b_s && (m->body_jntnum[b] != 0 || m->body_mocapid[b] >= 0)) fail("the platter's parents move");
    g.q_WS0 = so3::quat_from_wxyz(m->body_quat + 4 * b) * g.q_WS0;
  }
  g.q_CM = so3::quat_from_wxyz(m->body_quat + 4 * ids.marker_body);
  return g;
}

Mat3 rot_x(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rot_y(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rot_z(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

int font_scale_for(int height) {
  if (height < 360) return mjFONTSCALE_50;
  if (height < 900) return mjFONTSCALE_100;
  if (height < 1400) return mjFONTSCALE_150;
  return mjFONTSCALE_200;
}

}  // namespace

// ------------------------------------------------------------------------------------------------

SceneSchedule SceneSchedule::from(const sim::TruthRecordOptions& options) {
  SceneSchedule s;
  s.ots = options.ots;
  s.ots_changes = options.ots_changes;
  s.hand = options.hand;
  return s;
}

void SceneSchedule::validate() const {
  auto check_pose = [](const sim::OtsPose& p, const std::string& what) {
    if (!p.p_WO_W.allFinite() || !is_unit_quat(p.q_WO)) {
      throw std::invalid_argument("SceneSchedule: " + what + " must have a finite position and a unit quaternion; " +
                                  "got |q| = " + fmt("%.9g", p.q_WO.norm()));
    }
  };
  if (ots) check_pose(*ots, "ots");
  for (std::size_t i = 0; i < ots_changes.size(); ++i) {
    check_pose(ots_changes[i].pose, "ots_changes[" + std::to_string(i) + "]");
    if (i > 0 && ots_changes[i].t_ns < ots_changes[i - 1].t_ns) {
      throw std::invalid_argument("SceneSchedule: ots_changes times must ascend; [" + std::to_string(i) +
                                  "] at " + std::to_string(ots_changes[i].t_ns) + " ns follows " +
                                  std::to_string(ots_changes[i - 1].t_ns) + " ns");
    }
  }
  for (std::size_t i = 0; i < hand.size(); ++i) {
    if (!hand[i].p_W.allFinite()) {
      throw std::invalid_argument("SceneSchedule: hand[" + std::to_string(i) + "] position is not finite");
    }
    if (i > 0 && hand[i].t_ns < hand[i - 1].t_ns) {
      throw std::invalid_argument("SceneSchedule: hand waypoint times must ascend; [" + std::to_string(i) + "] at " +
                                  std::to_string(hand[i].t_ns) + " ns follows " + std::to_string(hand[i - 1].t_ns) +
                                  " ns");
    }
  }
}

std::string_view to_string(CameraView view) {
  switch (view) {
    case CameraView::kSide: return "side";
    case CameraView::kTop: return "top";
    case CameraView::kOts: return "ots";
  }
  return "?";
}

CameraView parse_camera_view(std::string_view name) {
  for (const CameraView v : {CameraView::kSide, CameraView::kTop, CameraView::kOts}) {
    if (name == to_string(v)) return v;
  }
  throw std::invalid_argument("camera '" + std::string(name) + "' is not one of: side, top, ots");
}

std::string_view to_string(RenderQuality quality) { return quality == RenderQuality::kFast ? "fast" : "full"; }

RenderQuality parse_render_quality(std::string_view name) {
  if (name == "fast") return RenderQuality::kFast;
  if (name == "full") return RenderQuality::kFull;
  throw std::invalid_argument("render quality '" + std::string(name) + "' is not one of: fast, full");
}

void RenderOptions::validate() const {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("RenderOptions: width and height must be positive; got " + std::to_string(width) +
                                " x " + std::to_string(height) + " px");
  }
  if (!std::isfinite(ghost_error_gain) || ghost_error_gain < 1.0) {
    throw std::invalid_argument("RenderOptions: ghost_error_gain must be finite and >= 1; got " +
                                fmt("%g", ghost_error_gain));
  }
  scene.validate();
}

sim::StageReference joint_angles_from_truth(const sim::Testbed& testbed, const TruthSample& truth,
                                            const sim::OtsPose& ots) {
  if (!is_unit_quat(truth.q_OM) || !std::isfinite(truth.stage_angle_rad)) {
    throw std::invalid_argument("truth at " + time_text(truth.t_ns) +
                                ": q_OM must be a finite unit quaternion and the stage angle finite; got |q_OM| = " +
                                fmt("%.9g", truth.q_OM.norm()) + ", stage " + fmt("%g rad", truth.stage_angle_rad));
  }
  const Gimbal g = gimbal_of(testbed);
  const double s = truth.stage_angle_rad;
  // R_WC = R_WO R_OM Q_M^T = Q_S Rz(s) Rx(r) Ry(p); with the stage angle known,
  // A = Rz(s)^T Q_S^T R_WC = Rx(r) Ry(p) = [cp 0 sp; sr sp, cr, -sr cp; -cr sp, sr, cr cp].
  const Mat3 R_WC = (ots.q_WO * truth.q_OM * g.q_CM.conjugate()).toRotationMatrix();
  const Mat3 A = rot_z(s).transpose() * g.q_WS0.toRotationMatrix().transpose() * R_WC;
  const double roll = std::atan2(A(2, 1), A(1, 1));
  const double pitch = std::atan2(A(0, 2), A(0, 0));
  const double residual = so3::log(Mat3(rot_x(roll) * rot_y(pitch) * A.transpose())).norm();
  if (!(residual <= 1e-6)) {
    throw std::invalid_argument("truth at " + time_text(truth.t_ns) + ": R_OM cannot be reached by the testbed's " +
                                "gimbal with the stage at " + fmt("%.6f deg", s * kDegPerRad) + " (residual " +
                                fmt("%.3g deg", residual * kDegPerRad) +
                                "); was the truth recorded with this model and OTS pose?");
  }
  sim::StageReference ref;
  ref[sim::StageAxis::kPlatter].angle_rad = s;
  ref[sim::StageAxis::kCradleRoll].angle_rad = roll;
  ref[sim::StageAxis::kCradlePitch].angle_rad = pitch;
  return ref;
}

// ------------------------------------------------------------------------------------------------

struct SceneRenderer::Impl {
  RenderOptions opt;
  sim::World world;
  sim::Testbed testbed;
  RigGeometry rig;
  Vec3 hand_park_W;
  sim::OtsPose ots_default;
  int ots_camera = -1;
  int port_mocap = -1;  // models/mis.xml's trocar port
  Vec3 port_default_W = Vec3::Zero();  // its place in the model file
  double sphere_radius = 0.00575;
  OffscreenContext gl;
  mjvScene scn{};
  mjvOption vopt{};
  mjvCamera cam{};
  mjrContext con{};
  mjrRect viewport{0, 0, 0, 0};
  std::vector<unsigned char> raw;  // bottom row first, as OpenGL reads it
  RgbImage image;
  LineOfSight los;
  sim::OtsPose ots_now;

  Impl(const sim::World& source, const RenderOptions& options);
  ~Impl();
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void pose(const ClipFrame& frame);
  void update_camera();
  void update_scene();
  void add_overlays(const ClipFrame& frame);
  void draw_text(const ClipFrame& frame);
  void read_pixels();
};

SceneRenderer::Impl::Impl(const sim::World& source, const RenderOptions& options)
    : opt((options.validate(), options)), world(source.clone()), testbed(world) {
  world.reset();
  rig = testbed.rig_geometry();
  hand_park_W = testbed.hand_park_position_W();
  ots_default = opt.scene.ots.value_or(testbed.model_ots_pose());
  if (!testbed.marker_is_mocap()) (void)gimbal_of(testbed);  // fail now for a model the renderer cannot pose
  mjModel* m = world.mutable_model();
  if (const int port = mj_name2id(m, mjOBJ_BODY, "port"); port >= 0 && m->body_mocapid[port] >= 0) {
    port_mocap = m->body_mocapid[port];
    port_default_W = vec3(m->body_pos + 3 * port);
  }
  sphere_radius = m->geom_size[3 * testbed.ids().sphere_geom[0]];
  if (opt.camera == CameraView::kOts) {
    ots_camera = mj_name2id(m, mjOBJ_CAMERA, "ots_view");
    if (ots_camera < 0 || m->cam_bodyid[ots_camera] != testbed.ids().ots_body) {
      throw std::invalid_argument("model '" + world.name() + "': camera 'ots' needs a camera 'ots_view' on body 'ots'");
    }
  }

  const int limit = gl.max_framebuffer_size();
  if (opt.width > limit || opt.height > limit) {
    throw std::invalid_argument("RenderOptions: " + std::to_string(opt.width) + " x " + std::to_string(opt.height) +
                                " px exceeds this OpenGL's framebuffer limit of " + std::to_string(limit) + " px (" +
                                gl.renderer() + ")");
  }
  // The offscreen framebuffer is exactly the frame (the model's offwidth/offheight, 1280 x 720,
  // only bound the default).
  m->vis.global.offwidth = opt.width;
  m->vis.global.offheight = opt.height;
  if (opt.quality == RenderQuality::kFast) {
    m->vis.quality.offsamples = 0;
    m->vis.quality.shadowsize = 16;  // shadows are switched off; keep the unused map small
  }

  mjv_defaultOption(&vopt);
  mjv_defaultCamera(&cam);
  mjv_defaultScene(&scn);
  mjr_defaultContext(&con);
  const int maxgeom = m->ngeom + kOverlayGeoms;
  const int fontscale = font_scale_for(opt.height);
  mjvScene* scn_p = &scn;
  mjrContext* con_p = &con;
  detail::mujoco_call("mjv_makeScene", [m, scn_p, maxgeom] { mjv_makeScene(m, scn_p, maxgeom); });
  try {
    detail::mujoco_call("mjr_makeContext", [m, con_p, fontscale] {
      mjr_makeContext(m, con_p, fontscale);
      mjr_setBuffer(mjFB_OFFSCREEN, con_p);
    });
    if (con.currentBuffer != mjFB_OFFSCREEN || con.offWidth < opt.width || con.offHeight < opt.height) {
      throw RenderError("MuJoCo could not set up its " + std::to_string(opt.width) + " x " +
                        std::to_string(opt.height) + " px offscreen buffer (got " + std::to_string(con.offWidth) +
                        " x " + std::to_string(con.offHeight) + ", buffer " + std::to_string(con.currentBuffer) +
                        ") on " + gl.renderer());
    }
  } catch (...) {
    mjr_freeContext(&con);
    mjv_freeScene(&scn);
    throw;
  }
  viewport = mjrRect{0, 0, opt.width, opt.height};
  raw.resize(3 * static_cast<std::size_t>(opt.width) * static_cast<std::size_t>(opt.height));
  image.width = opt.width;
  image.height = opt.height;
  image.rgb.resize(raw.size());
}

SceneRenderer::Impl::~Impl() {
  // MuJoCo's GL objects belong to our context: make it current before freeing them.
  try {
    gl.make_current();
  } catch (...) {
  }
  mjr_freeContext(&con);
  mjv_freeScene(&scn);
}

void SceneRenderer::Impl::pose(const ClipFrame& frame) {
  const TruthSample& truth = frame.truth;
  if (!truth.p_OM_O.allFinite()) {
    throw std::invalid_argument("ClipFrame at " + time_text(frame.t_ns) + ": truth.p_OM_O is not finite");
  }
  sim::OtsPose ots = ots_default;
  for (const sim::OtsPoseChange& c : opt.scene.ots_changes) {
    if (c.t_ns <= frame.t_ns) ots = c.pose;
  }
  testbed.set_ots_pose(ots);
  testbed.set_hand_position(sim::hand_position_at(opt.scene.hand, frame.t_ns, hand_park_W));
  if (testbed.marker_is_mocap()) {
    if (!is_unit_quat(truth.q_OM)) {
      throw std::invalid_argument("truth at " + time_text(truth.t_ns) + ": q_OM must be a finite unit quaternion");
    }
    testbed.set_marker_pose(ots.q_WO * truth.q_OM, ots.p_WO_W + ots.q_WO * truth.p_OM_O);
  } else {
    testbed.set_joint_state(joint_angles_from_truth(testbed, truth, ots));
  }
  if (port_mocap >= 0) {
    // The model's own place when the frame has no port: frames draw the same in any order.
    const Vec3 p_W = frame.port_O && frame.port_O->allFinite() ? Vec3(ots.p_WO_W + ots.q_WO * *frame.port_O)
                                                               : port_default_W;
    for (int i = 0; i < 3; ++i) world.mutable_data()->mocap_pos[3 * port_mocap + i] = p_W[i];
  }
  world.forward();
  ots_now = testbed.ots_pose();

  const mjData* d = world.data();
  const Vec3 p_WM = vec3(d->xpos + 3 * testbed.ids().marker_body);
  const Vec3 p_OM_O = ots.q_WO.conjugate() * (p_WM - ots.p_WO_W);
  // The gimbal's centre is fixed, so a marker that lands elsewhere means another OTS pose.
  if ((p_OM_O - truth.p_OM_O).norm() > 1e-4) {
    throw std::invalid_argument("ClipFrame at " + time_text(frame.t_ns) + ": the truth puts the marker at " +
                                vec_mm(truth.p_OM_O) + " in O, the scene at " + vec_mm(p_OM_O) +
                                "; is the scene schedule (OTS pose) the one the truth was recorded with?");
  }

  const mjModel* m = world.model();
  const auto& ids = testbed.ids();
  auto lens_mask = [&](int site) {
    std::uint8_t mask = 0;
    const Vec3 L = vec3(d->site_xpos + 3 * site);
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec3 v = vec3(d->geom_xpos + 3 * ids.sphere_geom[i]) - L;
      int hit = -1;
      mj_ray(m, d, L.data(), v.data(), nullptr, 1, ids.ots_body, &hit);
      if (hit == ids.sphere_geom[i]) mask = static_cast<std::uint8_t>(mask | (1u << i));
    }
    return mask;
  };
  los.left = lens_mask(ids.lens_left);
  los.right = lens_mask(ids.lens_right);
}

void SceneRenderer::Impl::update_camera() {
  if (opt.camera == CameraView::kOts) {
    cam.type = mjCAMERA_FIXED;
    cam.fixedcamid = ots_camera;
    return;
  }
  // Framed on the OTS and the marker; the horizontal OTS-to-marker direction runs image-right.
  const Vec3 p_O = ots_now.p_WO_W;
  const Vec3 c = testbed.marker_centroid_W();
  Vec3 d = c - p_O;
  const double separation = std::max(d.norm(), 0.2);
  d.z() = 0.0;
  const Vec3 dh = d.norm() > 1e-6 ? Vec3(d.normalized()) : Vec3(Vec3::UnitX());
  const Vec3 mid = 0.5 * (p_O + c);
  cam.type = mjCAMERA_FREE;
  if (opt.camera == CameraView::kSide) {
    // MuJoCo's free camera looks along (cos el cos az, cos el sin az, sin el); image right is
    // forward x up_W, so a forward of z_W x dh puts the OTS left. Turned 30 deg towards the
    // marker's front so the shaft (along -y_W when tracking) is not end-on.
    const Vec3 f = Vec3::UnitZ().cross(dh);
    const double az = std::atan2(f.y(), f.x()) * kDegPerRad + 30.0;
    cam.azimuth = az;
    cam.elevation = -15.0;
    cam.distance = 1.0 * separation + 0.3;
    cam.lookat[0] = mid.x() + 0.05 * separation * dh.x();
    cam.lookat[1] = mid.y() + 0.05 * separation * dh.y();
    cam.lookat[2] = mid.z() - 0.08;
  } else {
    // Looking down, image up = (cos az, sin az, 0) and right = (sin az, -cos az, 0) = dh.
    cam.azimuth = std::atan2(dh.x(), -dh.y()) * kDegPerRad;
    cam.elevation = -90.0;
    cam.distance = 1.05 * separation + 0.45;
    cam.lookat[0] = mid.x() + 0.10 * dh.x();
    cam.lookat[1] = mid.y() + 0.10 * dh.y();
    cam.lookat[2] = mid.z();
  }
}

void SceneRenderer::Impl::update_scene() {
  update_camera();
  const mjModel* m = world.model();
  mjData* d = world.mutable_data();
  mjvOption* vopt_p = &vopt;
  mjvCamera* cam_p = &cam;
  mjvScene* scn_p = &scn;
  detail::mujoco_call("mjv_updateScene",
                      [m, d, vopt_p, cam_p, scn_p] { mjv_updateScene(m, d, vopt_p, nullptr, cam_p, mjCAT_ALL, scn_p); });
  const bool full = opt.quality == RenderQuality::kFull;
  scn.flags[mjRND_SHADOW] = full;
  scn.flags[mjRND_REFLECTION] = full;
  scn.flags[mjRND_SKYBOX] = full;
  scn.flags[mjRND_SEGMENT] = 0;
  scn.flags[mjRND_IDCOLOR] = 0;
}

void SceneRenderer::Impl::add_overlays(const ClipFrame& frame) {
  // mjv_initGeom resets every field it is not given, so the decor fields are set after it.
  auto add = [this](int type, const mjtNum* size, const mjtNum* pos, const float rgba[4], float emission) -> mjvGeom* {
    if (scn.ngeom >= scn.maxgeom) return nullptr;
    mjvGeom* g = scn.geoms + scn.ngeom++;
    mjv_initGeom(g, type, size, pos, nullptr, rgba);
    g->category = mjCAT_DECOR;
    g->objtype = mjOBJ_UNKNOWN;
    g->objid = -1;
    g->segid = -1;
    g->emission = emission;
    return g;
  };
  auto connector = [&](int type, double width, const Vec3& a, const Vec3& b, const float rgba[4], float emission) {
    if (mjvGeom* g = add(type, nullptr, nullptr, rgba, emission)) {
      mjv_makeConnector(g, type, width, a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
    }
  };
  auto sphere = [&](const Vec3& p, double r, const float rgba[4], float emission) {
    const mjtNum size[3] = {r, r, r};
    add(mjGEOM_SPHERE, size, p.data(), rgba, emission);
  };
  const mjData* d = world.data();
  const auto& ids = testbed.ids();
  // Line width in pixels, so rays stay visible whatever the distance.
  const double line_px = std::max(1.0, opt.height / 300.0);

  if (opt.show_lines_of_sight) {
    const std::array<std::pair<int, std::uint8_t>, 2> lenses{{{ids.lens_left, los.left}, {ids.lens_right, los.right}}};
    for (const auto& [site, mask] : lenses) {
      const Vec3 L = vec3(d->site_xpos + 3 * site);
      for (std::size_t i = 0; i < 4; ++i) {
        const Vec3 S = vec3(d->geom_xpos + 3 * ids.sphere_geom[i]);
        const bool seen = (mask >> i) & 1u;
        connector(mjGEOM_LINE, line_px, L, S, seen ? kSeen : kBlocked, 1.0f);
      }
    }
  }

  if (opt.show_estimate && frame.has_estimate && is_unit_quat(frame.q_OM_est)) {
    const Quat q_OM_true = frame.truth.q_OM;
    // R_OM_true = Exp(dtheta_O) R_OM_est (the filters' convention); drawn with gain * dtheta.
    const Vec3 minus_dtheta_O = so3::log(Quat(frame.q_OM_est * q_OM_true.conjugate()));
    const Quat q_OM_drawn = so3::exp_quat(opt.ghost_error_gain * minus_dtheta_O) * q_OM_true;
    const Quat q_WM_drawn = ots_now.q_WO * q_OM_drawn;
    // Through the estimated tip when the filter has one (its offset then is the position error).
    const Vec3 p_WM = frame.tip_O_est && frame.tip_O_est->allFinite()
                          ? Vec3(ots_now.p_WO_W + ots_now.q_WO * *frame.tip_O_est - q_WM_drawn * rig.p_MT_M)
                          : vec3(d->xpos + 3 * ids.marker_body);
    for (const Vec3& c_M : rig.sphere_centres_M) sphere(p_WM + q_WM_drawn * c_M, 1.35 * sphere_radius, kGhost, 0.3f);
    const Vec3 tip_ghost = p_WM + q_WM_drawn * rig.p_MT_M;
    connector(mjGEOM_CAPSULE, 0.0055, p_WM, tip_ghost, kGhost, 0.3f);
    sphere(tip_ghost, 0.004, kGhostTip, 0.5f);
    const Vec3 tip_true = vec3(d->site_xpos + 3 * ids.tip);
    sphere(tip_true, 0.003, kTrueTip, 0.5f);
    if ((tip_true - tip_ghost).norm() > 1e-4) connector(mjGEOM_LINE, line_px, tip_true, tip_ghost, kTipError, 1.0f);
  }
  if (opt.show_estimate && frame.port_O_est && frame.port_O_est->allFinite()) {
    sphere(ots_now.p_WO_W + ots_now.q_WO * *frame.port_O_est, 0.009, kPortEstimate, 0.5f);
  }
}

void SceneRenderer::Impl::draw_text(const ClipFrame& frame) {
  auto value = [&](double v, const char* unit) {
    if (!frame.has_estimate || std::isnan(v)) return std::string("n/a");
    if (!std::isfinite(v)) return std::string("not finite");
    const char* f = std::abs(v) >= 100 ? "%.1f %s" : std::abs(v) >= 1 ? "%.3f %s" : "%.4f %s";
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v, unit);
    return std::string(buf);
  };
  const bool estimate_finite = frame.has_estimate && is_unit_quat(frame.q_OM_est);
  const std::string spheres = std::to_string(std::popcount(los.both())) + "/4";
  const std::string filter = opt.filter_name.empty() ? std::string("-") : opt.filter_name;
  std::string left, right;
  if (opt.height < 200) {
    // A thumbnail has room for three lines at MuJoCo's smallest font.
    left = "t\n" + filter + "\nerror";
    right = fmt("%.3f s", ns_to_s(frame.t_ns)) + "\n" + spheres + (frame.visible ? " seen" : " OCCLUDED") + "\n" +
            value(frame.error_deg, "deg");
  } else {
    left = "time\nOTS\nin sight\nfilter\norient. error\ntip error";
    right = fmt("%.3f s", ns_to_s(frame.t_ns)) + "\n" + (frame.visible ? "visible" : "OCCLUDED") + "\n" + spheres +
            " spheres\n" + filter + "\n" + value(frame.error_deg, "deg") + "\n" + value(frame.tip_error_mm, "mm");
    if (frame.port_O_est) {
      left += "\nport error";
      right += "\n" + value(frame.port_error_mm, "mm");
    }
    if (frame.has_estimate && !estimate_finite) {
      left += "\nestimate";
      right += "\nnot finite";
    } else if (opt.show_estimate && opt.ghost_error_gain != 1.0) {
      left += "\nghost error";
      right += fmt("\nx%g", opt.ghost_error_gain);
    }
  }
  const mjrRect vp = viewport;
  const mjrContext* con_p = &con;
  const char* l = left.c_str();
  const char* r = right.c_str();
  detail::mujoco_call("mjr_overlay", [vp, l, r, con_p] { mjr_overlay(mjFONT_NORMAL, mjGRID_BOTTOMLEFT, vp, l, r, con_p); });

  // Tracking state as a coloured banner, top right.
  // Small frames get the normal font: the big one would cover a third of a 160 x 120 picture.
  const char* banner = frame.visible ? "TRACKING" : "OCCLUDED";
  const bool big = opt.height >= 300;
  const int font = big ? mjFONT_BIG : mjFONT_NORMAL;
  const int char_h = big ? con.charHeightBig : con.charHeight;
  int text_w = 0;
  for (const char* c = banner; *c; ++c) {
    const int ch = static_cast<unsigned char>(*c) & 0x7F;
    text_w += big ? con.charWidthBig[ch] : con.charWidth[ch];
  }
  const int pad = char_h / 4 + 2;
  const int w = std::min(text_w + 2 * pad, opt.width);
  const int h = std::min(char_h + pad, opt.height);
  const mjrRect box{std::max(0, opt.width - w - pad), std::max(0, opt.height - h - pad), w, h};
  const float br = frame.visible ? 0.05f : 0.80f, bg = frame.visible ? 0.55f : 0.05f;
  detail::mujoco_call("mjr_label", [box, font, banner, br, bg, con_p] {
    mjr_label(box, font, banner, br, bg, 0.05f, 1.0f, 1.0f, 1.0f, 1.0f, con_p);
  });
}

void SceneRenderer::Impl::read_pixels() {
  const mjrRect vp = viewport;
  unsigned char* out = raw.data();
  const mjrContext* con_p = &con;
  detail::mujoco_call("mjr_readPixels", [out, vp, con_p] { mjr_readPixels(out, nullptr, vp, con_p); });
  const std::size_t stride = 3 * static_cast<std::size_t>(opt.width);
  for (int y = 0; y < opt.height; ++y) {
    const auto src = raw.begin() + static_cast<std::ptrdiff_t>(stride * static_cast<std::size_t>(opt.height - 1 - y));
    std::copy(src, src + static_cast<std::ptrdiff_t>(stride),
              image.rgb.begin() + static_cast<std::ptrdiff_t>(stride * static_cast<std::size_t>(y)));
  }
}

// ------------------------------------------------------------------------------------------------

SceneRenderer::SceneRenderer(const sim::World& world, const RenderOptions& options)
    : impl_(std::make_unique<Impl>(world, options)) {}
SceneRenderer::~SceneRenderer() = default;
SceneRenderer::SceneRenderer(SceneRenderer&&) noexcept = default;
SceneRenderer& SceneRenderer::operator=(SceneRenderer&&) noexcept = default;

const RgbImage& SceneRenderer::render(const ClipFrame& frame) {
  Impl& s = *impl_;
  s.gl.make_current();
  s.pose(frame);
  s.update_scene();
  s.add_overlays(frame);
  const mjrRect vp = s.viewport;
  mjvScene* scn_p = &s.scn;
  const mjrContext* con_p = &s.con;
  detail::mujoco_call("mjr_render", [vp, scn_p, con_p] { mjr_render(vp, scn_p, con_p); });
  if (s.opt.show_text) s.draw_text(frame);
  s.read_pixels();
  return s.image;
}

std::vector<int> SceneRenderer::render_geom_ids(const ClipFrame& frame) {
  Impl& s = *impl_;
  s.gl.make_current();
  s.pose(frame);
  s.update_scene();
  s.scn.flags[mjRND_SEGMENT] = 1;
  s.scn.flags[mjRND_IDCOLOR] = 1;
  s.scn.flags[mjRND_SHADOW] = 0;
  s.scn.flags[mjRND_REFLECTION] = 0;
  const mjrRect vp = s.viewport;
  mjvScene* scn_p = &s.scn;
  const mjrContext* con_p = &s.con;
  detail::mujoco_call("mjr_render", [vp, scn_p, con_p] { mjr_render(vp, scn_p, con_p); });
  s.read_pixels();
  // With mjRND_IDCOLOR MuJoCo paints scene geom k in colour k + 1 (r + 256 g + 65536 b); 0 is
  // the background.
  std::vector<int> model_geom(static_cast<std::size_t>(s.scn.ngeom) + 1, -1);
  for (int k = 0; k < s.scn.ngeom; ++k) {
    const mjvGeom& g = s.scn.geoms[k];
    if (g.segid >= 0 && g.segid < s.scn.ngeom && g.objtype == mjOBJ_GEOM) {
      model_geom[static_cast<std::size_t>(g.segid) + 1] = g.objid;
    }
  }
  std::vector<int> ids(static_cast<std::size_t>(s.opt.width) * static_cast<std::size_t>(s.opt.height), -1);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::uint8_t* p = s.image.rgb.data() + 3 * i;
    const std::size_t v = std::size_t{p[0]} | (std::size_t{p[1]} << 8) | (std::size_t{p[2]} << 16);
    if (v < model_geom.size()) ids[i] = model_geom[v];
  }
  return ids;
}

LineOfSight SceneRenderer::line_of_sight() const { return impl_->los; }
const RenderOptions& SceneRenderer::options() const { return impl_->opt; }
const sim::World& SceneRenderer::world() const { return impl_->world; }
const sim::Testbed& SceneRenderer::testbed() const { return impl_->testbed; }
const std::string& SceneRenderer::gl_renderer() const { return impl_->gl.renderer(); }

}  // namespace otsimu::render
