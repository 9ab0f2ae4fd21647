#pragma once
// The named parts of models/testbed.xml bound to a World: servo inputs, OTS and hand placement,
// the rig's fixed geometry, and line of sight from the OTS lenses to the marker spheres.
//
// Read-outs use the World's current kinematics, i.e. the state at the start of the last step()
// (mj_step computes positions before it integrates) or after the last forward().
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fusion/types.hpp"
#include "sim/ots_pose.hpp"
#include "sim/sensors/truth.hpp"
#include "sim/trajectory.hpp"
#include "sim/world.hpp"

namespace otsimu::sim {

// Element names the testbed model must define (see models/testbed.xml).
struct TestbedNames {
  static constexpr std::array<const char*, kStageAxisCount> joints{"stage", "cradle_roll", "cradle_pitch"};
  // One PD servo per joint: an affine "general" actuator, tau = kp ctrl - kp q - kv qdot.
  static constexpr std::array<const char*, kStageAxisCount> servos{"stage_servo", "cradle_roll_servo",
                                                                   "cradle_pitch_servo"};
  static constexpr std::array<const char*, 4> spheres{"sphere0", "sphere1", "sphere2", "sphere3"};
  static constexpr const char* marker_body = "marker";
  static constexpr const char* ots_body = "ots";
  static constexpr const char* hand_body = "hand";
  static constexpr const char* lens_left_site = "lens_left";
  static constexpr const char* lens_right_site = "lens_right";
  static constexpr const char* imu1_site = "imu1";
  static constexpr const char* imu2_site = "imu2";
  static constexpr const char* tip_site = "tip";
  static constexpr const char* imu1_accel = "imu1_accel";
  static constexpr const char* imu1_gyro = "imu1_gyro";
  static constexpr const char* imu2_accel = "imu2_accel";
  static constexpr const char* imu2_gyro = "imu2_gyro";
};

// Path of the project's testbed model: $OTSIMU_MODELS_DIR/testbed.xml when set, else the source
// tree's models/ when it exists (a build tree), else share/otsimu/models/ beside the running
// program's bin/ (an installed tree), else the configured install prefix's.
std::string default_testbed_model_path();

class Testbed {
 public:
  // Resolves every element of TestbedNames. Throws std::invalid_argument naming what is missing
  // or malformed (OTS or hand not mocap, spheres not rigidly on the marker, a joint not a hinge).
  // The World must outlive the Testbed.
  explicit Testbed(World& world);

  World& world() noexcept { return *world_; }
  const World& world() const noexcept { return *world_; }

  // Inputs (take effect at the next step()/forward()).
  // Servo commands: ctrl = angle + (kv / kp) rate, so tau = kp (angle - q) + kv (rate - qdot).
  void set_reference(const StageReference& ref);
  void set_joint_state(const StageReference& state);    // qpos and qvel of the three joints
  void set_ots_pose(const OtsPose& pose);               // the OTS mocap body
  void set_hand_position(const Vec3& p_W);              // the hand mocap body (palm centre)
  // A model whose marker is a mocap body (models/handheld.xml, models/mis.xml) is posed directly;
  // set_marker_pose throws std::logic_error on the testbed's gimbal-carried marker.
  bool marker_is_mocap() const noexcept { return ids_.marker_mocap >= 0; }
  void set_marker_pose(const Quat& q_WM, const Vec3& p_WM);
  void park_hand();                                     // back to the model's parking place

  // The model file's poses: the default (tracking) OTS placement and the hand's parking place.
  OtsPose model_ots_pose() const;
  Vec3 hand_park_position_W() const;

  // Read-outs of the current kinematics.
  OtsPose ots_pose() const;
  Vec3 marker_centroid_W() const;  // mean of the four sphere centres
  // Fixed rig geometry: from the model (sphere centres, R_MI2, tip offset; exact) and the
  // current OTS pose (stage axis and gravity direction in O).
  RigGeometry rig_geometry() const;
  // Bit i set when sphere i is seen from both lenses: a ray from the lens towards the sphere's
  // centre hits that sphere before any other geom (the OTS body itself excluded). Same answer as
  // mj_ray (line_of_sight_mask_mj_ray), much faster: geoms whose bounding sphere cannot meet the
  // rays are culled first.
  std::uint8_t line_of_sight_mask() const;
  std::uint8_t line_of_sight_mask_mj_ray() const;  // plain mj_ray per ray, for tests

  // Resolved ids.
  struct Ids {
    std::array<int, kStageAxisCount> joint{}, qpos{}, dof{}, servo{};
    std::array<double, kStageAxisCount> servo_kv_over_kp{};
    std::array<int, 4> sphere_geom{};
    int marker_body = -1, ots_body = -1, hand_body = -1, ots_mocap = -1, hand_mocap = -1;
    int marker_mocap = -1;  // -1: the marker rides the stage's gimbal
    int lens_left = -1, lens_right = -1, imu1 = -1, imu2 = -1, tip = -1;
    int imu1_accel_adr = -1, imu1_gyro_adr = -1, imu2_accel_adr = -1, imu2_gyro_adr = -1;  // sensordata
  };
  const Ids& ids() const noexcept { return ids_; }

 private:
  std::uint8_t lens_mask(int lens_site) const;

  World* world_;
  Ids ids_;
  std::vector<int> ray_geoms_;     // geoms mj_ray would test (OTS body and invisible ones excluded)
  std::vector<int> ray_unbounded_; // planes and height fields: no bounding sphere, always tested
  mutable std::vector<int> survivors_;  // scratch for line_of_sight_mask
};

}  // namespace otsimu::sim
