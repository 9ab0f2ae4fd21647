#pragma once
// Ground truth at the physics rate: what the sensor models corrupt and the metrics compare with.
// Filled by the MuJoCo world (sim/) or by an analytic trajectory (tests), so sensor models never
// need MuJoCo.
#include <array>
#include <cstdint>
#include <vector>

#include "fusion/types.hpp"

namespace otsimu {

struct TruthSample {
  TimeNs t_ns = 0;
  Quat q_OM = Quat::Identity();   // R_OM
  Vec3 p_OM_O = Vec3::Zero();     // marker origin in O [m]
  Quat q_OI1 = Quat::Identity();  // R_OI1
  Quat q_OI2 = Quat::Identity();  // R_OI2 = R_OM * R_MI2
  Vec3 omega_I1_I1 = Vec3::Zero();  // inertial angular velocity of IMU1, in I1 [rad/s]
  Vec3 omega_I2_I2 = Vec3::Zero();  // inertial angular velocity of IMU2, in I2 [rad/s]
  Vec3 f_I1_I1 = Vec3::Zero();      // specific force at IMU1, in I1 [m/s^2] (+g0 up at rest)
  Vec3 f_I2_I2 = Vec3::Zero();      // specific force at IMU2, in I2 [m/s^2]
  Vec3 p_OT_O = Vec3::Zero();       // instrument tip in O [m]
  double stage_angle_rad = 0.0;
  // Line of sight: bit i set when sphere i is seen from both OTS lenses. 0xF when not computed.
  std::uint8_t sphere_visible_mask = 0xF;
};

// Fixed geometry of the rig, as the simulator built it.
struct RigGeometry {
  std::array<Vec3, 4> sphere_centres_M{};  // fiducial centres in the marker frame [m]
  Quat q_MI2 = Quat::Identity();           // true R_MI2
  Vec3 p_MT_M = Vec3::Zero();              // true tip offset in M [m]
  Vec3 stage_axis_O = Vec3::UnitZ();       // rotation axis of the platter, in O (for reports)
  Vec3 gravity_dir_O = -Vec3::UnitZ();     // direction of gravity in O while the OTS is still
};

struct TruthTrajectory {
  TimeNs dt_ns = 1'000'000;          // physics step
  RigGeometry rig;
  std::vector<TruthSample> samples;  // samples[k].t_ns == k * dt_ns
};

// The truth of a sequence of static poses (the calibration's): constant over each pose's interval
// [start_ns, end_ns), and not defined between them (the moves, from which no reading is used).
// One settled sample per pose stands for thousands of identical physics steps.
struct StaticPoseTruth {
  TimeNs start_ns = 0;
  TimeNs end_ns = 0;
  TruthSample sample;  // sample.t_ns == start_ns
  std::int64_t settle_steps = 0;  // physics steps the servos took to come to rest (a diagnostic)
};
struct StaticTruth {
  RigGeometry rig;
  std::vector<StaticPoseTruth> poses;  // in time order, not overlapping
  TimeNs duration_ns = 0;              // of the whole sequence, moves included
};

}  // namespace otsimu
