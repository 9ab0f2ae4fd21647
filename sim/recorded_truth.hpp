#pragma once
// Ground truth along a recorded motion (sim/recorded_motion.hpp) in the hand-held rig
// (models/handheld.xml): the marker is a mocap body that follows the recording's smoothed pose,
// the OTS (and IMU1 on it) stands still. No dynamics is integrated; MuJoCo places the bodies
// (mj_kinematics) only when line of sight is asked for. Beside sim/truth_recorder.hpp, which
// steps the stage's servos instead.
//
// Sample k (t_k = k dt, k = 0 .. floor(duration / dt)) is the recording's instant
// origin_ns + t_k, with O the OTS frame, W the world and g_O = R_OW g_W:
//   R_OM, p_OM_O            the spline's pose; tip p_OT_O = p_OM_O + R_OM p_MT_M
//   R_OI2 = R_OM R_MI2      R_OI1 = the site's fixed pose on the OTS
//   omega_I2 = R_MI2^T omega_M (the spline's analytic rate; exact at t_k, so the trapezoid rule
//     over the samples integrates to the spline's rotation without drift); omega_I1 = 0
//   f_I2 = R_OI2^T (a_O + R_OM (alpha_M x r_M + omega_M x (omega_M x r_M)) - g_O), r_M the IMU2
//     site in M: what an accelerometer at the site reads (+g0 up at rest)
//   f_I1 = R_OI1^T (-g_O)
//   sphere_visible_mask by line of sight (Testbed::line_of_sight_mask) every
//     line_of_sight_period_ns when asked, held in between; else 0xF; stage_angle_rad = 0.
// The rig geometry is the model's (sphere centres, R_MI2, tip); its stage axis, which a hand-held
// rig does not have, is reported as "up" (-gravity direction in O).
#include <optional>
#include <string>
#include <vector>

#include "fusion/types.hpp"
#include "sim/ots_pose.hpp"
#include "sim/recorded_motion.hpp"
#include "sim/sensors/truth.hpp"
#include "sim/testbed.hpp"
#include "sim/truth_recorder.hpp"

namespace otsimu::sim {

// models/handheld.xml, found where default_testbed_model_path() finds testbed.xml.
std::string default_handheld_model_path();

// recorded_truth_step_ns (the truth step for given IMU periods): sim/recorded_motion.hpp.

struct RecordedTruthOptions {
  TimeNs duration_ns = 0;         // recorded span [0, duration]
  TimeNs dt_ns = 1'000'000;       // truth step
  TimeNs origin_ns = 0;           // the recording's time of truth t = 0
  std::optional<OtsPose> ots;     // default: the model file's (O = W in models/handheld.xml)
  std::vector<HandWaypoint> hand;  // empty: the hand stays parked
  bool line_of_sight = false;
  TimeNs line_of_sight_period_ns = 5'000'000;  // with line_of_sight: a whole number of dt_ns

  void validate() const;  // std::invalid_argument naming the field
};

// Resets `testbed`'s World and records the truth. Throws std::invalid_argument for bad options or
// a model whose IMU2 and tip sites are not on the marker body, or IMU1 not on the OTS.
TruthTrajectory record_recorded_truth(Testbed& testbed, const RecordedMotion& motion, const RecordedTruthOptions& options);

}  // namespace otsimu::sim
