#include "sim/testbed.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "fusion/so3.hpp"

namespace otsimu::sim {
namespace {

using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Vec3 vec3(const double* p) { return Vec3(p[0], p[1], p[2]); }
Mat3 mat3(const double* rowmajor9) { return Eigen::Map<const RowMat3>(rowmajor9); }

// Squared distance from points to one segment a-b, with the segment's constants computed once.
struct Segment3 {
  Vec3 a, ab;
  double inv_len2;
  Segment3(const Vec3& a_, const Vec3& b_) : a(a_), ab(b_ - a_) {
    const double l2 = ab.squaredNorm();
    inv_len2 = l2 > 0 ? 1.0 / l2 : 0.0;
  }
  double distance2(const double* p) const {
    const Vec3 w = Vec3(p[0], p[1], p[2]) - a;
    const double t = std::clamp(w.dot(ab) * inv_len2, 0.0, 1.0);
    return (w - t * ab).squaredNorm();
  }
};

// mj_ray's per-geom dispatch, for one geom.
double ray_geom(const mjModel* m, const mjData* d, int g, const double* pnt, const double* vec) {
  switch (m->geom_type[g]) {
    case mjGEOM_MESH: return mj_rayMesh(m, d, g, pnt, vec);
    case mjGEOM_HFIELD: return mj_rayHfield(m, d, g, pnt, vec);
    default: return mju_rayGeom(d->geom_xpos + 3 * g, d->geom_xmat + 9 * g, m->geom_size + 3 * g, pnt, vec, m->geom_type[g]);
  }
}

// Invisible geoms are skipped by mj_ray (engine_ray.c, ray_eliminate).
bool invisible(const mjModel* m, int g) {
  const int mat = m->geom_matid[g];
  return mat < 0 ? m->geom_rgba[4 * g + 3] == 0.0f : m->mat_rgba[4 * mat + 3] == 0.0f;
}

}  // namespace

std::string default_testbed_model_path() {
  // $OTSIMU_MODELS_DIR, else the source tree this library was built from (a build tree), else
  // the installed share/otsimu/models (an installed package, whose source tree may be gone).
  if (const char* env = std::getenv("OTSIMU_MODELS_DIR"); env != nullptr && *env != '\0') {
    return std::string(env) + "/testbed.xml";
  }
  const std::string built = std::string(OTSIMU_MODELS_DIR) + "/testbed.xml";
  std::error_code ec;
  if (std::filesystem::is_regular_file(built, ec)) return built;
  // An installed program finds the models beside it (PREFIX/bin/x -> PREFIX/share/otsimu), so an
  // install or a .deb works from whatever prefix it was put in.
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path beside = exe.parent_path().parent_path() / "share/otsimu/models/testbed.xml";
    if (std::filesystem::is_regular_file(beside, ec)) return beside.string();
  }
  return std::string(OTSIMU_INSTALLED_MODELS_DIR) + "/testbed.xml";
}

Testbed::Testbed(World& world) : world_(&world) {
  const mjModel* m = world.model();
  const std::string model = "model '" + world.name() + "'";
  for (std::size_t a = 0; a < kStageAxisCount; ++a) {
    const int j = world.id(mjOBJ_JOINT, TestbedNames::joints[a]);
    if (m->jnt_type[j] != mjJNT_HINGE) {
      throw std::invalid_argument(model + ": joint '" + TestbedNames::joints[a] + "' must be a hinge; its type is " +
                                  std::to_string(m->jnt_type[j]));
    }
    ids_.joint[a] = j;
    ids_.qpos[a] = m->jnt_qposadr[j];
    ids_.dof[a] = m->jnt_dofadr[j];
    const int u = world.id(mjOBJ_ACTUATOR, TestbedNames::servos[a]);
    const double kp = m->actuator_gainprm[mjNGAIN * u];
    const double kv = -m->actuator_biasprm[mjNBIAS * u + 2];
    if (m->actuator_trntype[u] != mjTRN_JOINT || m->actuator_trnid[2 * u] != j || m->actuator_dyntype[u] != mjDYN_NONE ||
        m->actuator_gaintype[u] != mjGAIN_FIXED || m->actuator_biastype[u] != mjBIAS_AFFINE || !(kp > 0) || !(kv >= 0) ||
        m->actuator_biasprm[mjNBIAS * u + 1] != -kp || m->actuator_biasprm[mjNBIAS * u] != 0.0) {
      throw std::invalid_argument(model + ": actuator '" + TestbedNames::servos[a] + "' must be a PD servo on joint '" +
                                  TestbedNames::joints[a] + "' (general, gainprm=\"kp\", biastype=\"affine\", " +
                                  "biasprm=\"0 -kp -kv\", kp > 0, kv >= 0); got kp = " + std::to_string(kp) +
                                  ", kv = " + std::to_string(kv));
    }
    ids_.servo[a] = u;
    ids_.servo_kv_over_kp[a] = kv / kp;
  }
  ids_.marker_body = world.id(mjOBJ_BODY, TestbedNames::marker_body);
  ids_.ots_body = world.id(mjOBJ_BODY, TestbedNames::ots_body);
  ids_.hand_body = world.id(mjOBJ_BODY, TestbedNames::hand_body);
  ids_.ots_mocap = m->body_mocapid[ids_.ots_body];
  ids_.hand_mocap = m->body_mocapid[ids_.hand_body];
  ids_.marker_mocap = m->body_mocapid[ids_.marker_body];
  if (ids_.ots_mocap < 0 || ids_.hand_mocap < 0) {
    throw std::invalid_argument(model + ": bodies 'ots' and 'hand' must be mocap bodies (mocap=\"true\")");
  }
  for (std::size_t i = 0; i < 4; ++i) {
    const int g = world.id(mjOBJ_GEOM, TestbedNames::spheres[i]);
    if (m->geom_type[g] != mjGEOM_SPHERE) {
      throw std::invalid_argument(model + ": geom '" + TestbedNames::spheres[i] + "' must be a sphere");
    }
    ids_.sphere_geom[i] = g;
  }
  ids_.lens_left = world.id(mjOBJ_SITE, TestbedNames::lens_left_site);
  ids_.lens_right = world.id(mjOBJ_SITE, TestbedNames::lens_right_site);
  ids_.imu1 = world.id(mjOBJ_SITE, TestbedNames::imu1_site);
  ids_.imu2 = world.id(mjOBJ_SITE, TestbedNames::imu2_site);
  ids_.tip = world.id(mjOBJ_SITE, TestbedNames::tip_site);
  if (m->site_bodyid[ids_.lens_left] != ids_.ots_body || m->site_bodyid[ids_.lens_right] != ids_.ots_body ||
      m->site_bodyid[ids_.imu1] != ids_.ots_body) {
    throw std::invalid_argument(model + ": sites 'lens_left', 'lens_right' and 'imu1' must be on body 'ots'");
  }
  auto sensor = [&](const char* name, int type, int site) {
    const int s = world.id(mjOBJ_SENSOR, name);
    if (m->sensor_type[s] != type || m->sensor_objid[s] != site) {
      throw std::invalid_argument(model + ": sensor '" + name + "' has the wrong type or site");
    }
    return m->sensor_adr[s];
  };
  ids_.imu1_accel_adr = sensor(TestbedNames::imu1_accel, mjSENS_ACCELEROMETER, ids_.imu1);
  ids_.imu1_gyro_adr = sensor(TestbedNames::imu1_gyro, mjSENS_GYRO, ids_.imu1);
  ids_.imu2_accel_adr = sensor(TestbedNames::imu2_accel, mjSENS_ACCELEROMETER, ids_.imu2);
  ids_.imu2_gyro_adr = sensor(TestbedNames::imu2_gyro, mjSENS_GYRO, ids_.imu2);

  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] == ids_.ots_body || invisible(m, g)) continue;
    if (m->geom_type[g] == mjGEOM_PLANE || m->geom_type[g] == mjGEOM_HFIELD) {
      ray_unbounded_.push_back(g);
    } else {
      ray_geoms_.push_back(g);
    }
  }
  survivors_.reserve(ray_geoms_.size());
  // Fail now, not in rig_geometry(), if the marker parts are not rigidly on the marker.
  (void)rig_geometry();
}

void Testbed::set_reference(const StageReference& ref) {
  mjData* d = world_->mutable_data();
  for (std::size_t a = 0; a < kStageAxisCount; ++a) {
    d->ctrl[ids_.servo[a]] = ref.axis[a].angle_rad + ids_.servo_kv_over_kp[a] * ref.axis[a].rate_rad_s;
  }
}

void Testbed::set_joint_state(const StageReference& state) {
  mjData* d = world_->mutable_data();
  for (std::size_t a = 0; a < kStageAxisCount; ++a) {
    d->qpos[ids_.qpos[a]] = state.axis[a].angle_rad;
    d->qvel[ids_.dof[a]] = state.axis[a].rate_rad_s;
  }
}

void Testbed::set_ots_pose(const OtsPose& pose) {
  if (!pose.p_WO_W.allFinite() || !pose.q_WO.coeffs().allFinite() || std::abs(pose.q_WO.norm() - 1.0) > 1e-6) {
    throw std::invalid_argument("Testbed::set_ots_pose: position must be finite and the quaternion unit; got norm " +
                                std::to_string(pose.q_WO.norm()));
  }
  mjData* d = world_->mutable_data();
  for (int i = 0; i < 3; ++i) d->mocap_pos[3 * ids_.ots_mocap + i] = pose.p_WO_W[i];
  so3::quat_to_wxyz(pose.q_WO.normalized(), d->mocap_quat + 4 * ids_.ots_mocap);
}

void Testbed::set_hand_position(const Vec3& p_W) {
  if (!p_W.allFinite()) throw std::invalid_argument("Testbed::set_hand_position: position must be finite");
  mjData* d = world_->mutable_data();
  for (int i = 0; i < 3; ++i) d->mocap_pos[3 * ids_.hand_mocap + i] = p_W[i];
}

void Testbed::set_marker_pose(const Quat& q_WM, const Vec3& p_WM) {
  if (!marker_is_mocap()) {
    throw std::logic_error("Testbed::set_marker_pose: body 'marker' of model '" + world_->name() +
                           "' rides the stage; pose it through the joints");
  }
  if (!p_WM.allFinite() || !q_WM.coeffs().allFinite() || std::abs(q_WM.norm() - 1.0) > 1e-6) {
    throw std::invalid_argument("Testbed::set_marker_pose: position must be finite and the quaternion unit; got norm " +
                                std::to_string(q_WM.norm()));
  }
  mjData* d = world_->mutable_data();
  for (int i = 0; i < 3; ++i) d->mocap_pos[3 * ids_.marker_mocap + i] = p_WM[i];
  so3::quat_to_wxyz(q_WM.normalized(), d->mocap_quat + 4 * ids_.marker_mocap);
}

void Testbed::park_hand() { set_hand_position(hand_park_position_W()); }

OtsPose Testbed::model_ots_pose() const {
  const mjModel* m = world_->model();
  OtsPose p;
  p.p_WO_W = vec3(m->body_pos + 3 * ids_.ots_body);
  p.q_WO = so3::quat_from_wxyz(m->body_quat + 4 * ids_.ots_body).normalized();
  return p;
}

Vec3 Testbed::hand_park_position_W() const { return vec3(world_->model()->body_pos + 3 * ids_.hand_body); }

OtsPose Testbed::ots_pose() const {
  const mjData* d = world_->data();
  OtsPose p;
  p.p_WO_W = vec3(d->xpos + 3 * ids_.ots_body);
  p.q_WO = so3::quat_from_wxyz(d->xquat + 4 * ids_.ots_body);
  return p;
}

Vec3 Testbed::marker_centroid_W() const {
  const mjData* d = world_->data();
  Vec3 c = Vec3::Zero();
  for (const int g : ids_.sphere_geom) c += vec3(d->geom_xpos + 3 * g);
  return c / 4.0;
}

RigGeometry Testbed::rig_geometry() const {
  const mjModel* m = world_->model();
  const mjData* d = world_->data();
  const int marker = ids_.marker_body;
  // Pose of a frame given in `body` expressed in the marker frame, walking up the tree through
  // bodies that carry no joint (so the result is fixed, and exact from the model's numbers).
  auto in_marker = [&](int body, Vec3 p, Quat q, const char* what) {
    while (body != marker) {
      if (body <= 0 || m->body_jntnum[body] != 0 || m->body_mocapid[body] >= 0) {
        throw std::invalid_argument("model '" + world_->name() + "': " + what +
                                    " is not rigidly attached to body 'marker'");
      }
      const Quat q_body = so3::quat_from_wxyz(m->body_quat + 4 * body);
      p = vec3(m->body_pos + 3 * body) + q_body * p;
      q = q_body * q;
      body = m->body_parentid[body];
    }
    return std::make_pair(p, q);
  };
  RigGeometry rig;
  for (std::size_t i = 0; i < 4; ++i) {
    const int g = ids_.sphere_geom[i];
    rig.sphere_centres_M[i] = in_marker(m->geom_bodyid[g], vec3(m->geom_pos + 3 * g), Quat::Identity(),
                                        TestbedNames::spheres[i]).first;
  }
  rig.q_MI2 = in_marker(m->site_bodyid[ids_.imu2], Vec3::Zero(), so3::quat_from_wxyz(m->site_quat + 4 * ids_.imu2),
                        "site 'imu2'").second.normalized();
  rig.p_MT_M = in_marker(m->site_bodyid[ids_.tip], vec3(m->site_pos + 3 * ids_.tip), Quat::Identity(), "site 'tip'").first;
  const Mat3 R_OW = mat3(d->xmat + 9 * ids_.ots_body).transpose();
  rig.stage_axis_O = (R_OW * vec3(d->xaxis + 3 * ids_.joint[0])).normalized();
  const Vec3 g = vec3(m->opt.gravity);
  if (g.norm() > 0) rig.gravity_dir_O = R_OW * g.normalized();
  return rig;
}

std::uint8_t Testbed::lens_mask(int lens_site) const {
  const mjModel* m = world_->model();
  const mjData* d = world_->data();
  const Vec3 L = vec3(d->site_xpos + 3 * lens_site);
  std::array<Vec3, 4> S;
  Vec3 c = Vec3::Zero();
  for (std::size_t i = 0; i < 4; ++i) {
    S[i] = vec3(d->geom_xpos + 3 * ids_.sphere_geom[i]);
    c += S[i];
  }
  c /= 4.0;
  double R = 0.0;
  for (const Vec3& s : S) R = std::max(R, (s - c).norm());

  // Broad phase: every ray from L to a sphere centre lies within R of the segment L-c (the rays
  // fan out from L and end within R of c), so a geom whose bounding sphere stays further away
  // cannot block any of them.
  const Segment3 axis(L, c);
  survivors_.clear();
  for (const int g : ray_geoms_) {
    const double reach = R + m->geom_rbound[g] + 1e-9;
    if (axis.distance2(d->geom_xpos + 3 * g) <= reach * reach) survivors_.push_back(g);
  }

  std::uint8_t mask = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const int target = ids_.sphere_geom[i];
    const Vec3 v = S[i] - L;
    const double x_target = ray_geom(m, d, target, L.data(), v.data());
    if (x_target < 0) continue;
    // Narrow phase on the part of the ray before it meets the target sphere.
    const Segment3 ray(L, L + x_target * v);
    // mj_ray keeps the nearest hit, the lowest geom id on a tie.
    auto blocks = [&](int g) {
      const double x = ray_geom(m, d, g, L.data(), v.data());
      return x >= 0 && (x < x_target || (x == x_target && g < target));
    };
    bool blocked = false;
    for (const int g : survivors_) {
      if (g == target) continue;
      const double rb = m->geom_rbound[g] + 1e-9;
      if (ray.distance2(d->geom_xpos + 3 * g) > rb * rb) continue;
      if (blocks(g)) {
        blocked = true;
        break;
      }
    }
    for (std::size_t k = 0; !blocked && k < ray_unbounded_.size(); ++k) blocked = blocks(ray_unbounded_[k]);
    if (!blocked) mask = static_cast<std::uint8_t>(mask | (1u << i));
  }
  return mask;
}

std::uint8_t Testbed::line_of_sight_mask() const {
  return static_cast<std::uint8_t>(lens_mask(ids_.lens_left) & lens_mask(ids_.lens_right));
}

std::uint8_t Testbed::line_of_sight_mask_mj_ray() const {
  const mjModel* m = world_->model();
  const mjData* d = world_->data();
  std::uint8_t mask = 0xF;
  for (const int lens : {ids_.lens_left, ids_.lens_right}) {
    const Vec3 L = vec3(d->site_xpos + 3 * lens);
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec3 v = vec3(d->geom_xpos + 3 * ids_.sphere_geom[i]) - L;
      int hit = -1;
      mj_ray(m, d, L.data(), v.data(), nullptr, 1, ids_.ots_body, &hit);
      if (hit != ids_.sphere_geom[i]) mask = static_cast<std::uint8_t>(mask & ~(1u << i));
    }
  }
  return mask;
}

}  // namespace otsimu::sim
