#pragma once
// Ground truth from the MuJoCo testbed: steps physics at the model's rate (1 kHz) while the servos
// follow a StageTrajectory, and returns a TruthTrajectory (sim/sensors/truth.hpp) for the sensor
// models and metrics.
//
// Sample k (t_k = k dt, k = 0 .. floor(duration / dt)) holds the state at t_k:
// - poses (R_OM, p_OM_O, R_OI1, R_OI2 = R_OM R_MI2, tip p_OT_O) and the stage angle at t_k;
// - specific force f = R_WS^T (a - g) at each IMU site from qacc(t_k), what MuJoCo's
//   accelerometer reports (+g0 up at rest). It is computed here from MuJoCo's cdof, cdof_dot,
//   qvel, qacc and mj_objectAcceleration, the same arithmetic as the sensor minus the
//   force pass (mj_rnePostConstraint) that MuJoCo would run for every step; the model's own
//   sensors are switched off while recording (mjDSBL_SENSOR), which is a quarter of the step.
// - angular velocity at each IMU site, in the site frame, centred on t_k: the mean of the joint
//   rates before and after t_k (MuJoCo's semi-implicit Euler moves the joints over [t_k, t_k+1]
//   with qvel(t_k+1)), i.e. (angle(t_k+1) - angle(t_k-1)) / (2 dt) for the stage. The trapezoid
//   rule over these samples then integrates to the true rotation to O(dt^2) per interval with no
//   drift, where MuJoCo's gyro value (the rate over [t_k-1, t_k]) would lag by half a step.
//   `mujoco_sensors` gives MuJoCo's own accelerometer and gyro readings instead (slower).
// - sphere_visible_mask by line of sight (Testbed::line_of_sight_mask) when asked, else 0xF,
//   evaluated every line_of_sight_period_ns and held in between.
//
// Before t = 0 the recorder runs a warm-up: it sets the joints to the trajectory's reference at
// t = -warmup (angles and rates), then steps the servos through the trajectory's t < 0 part, so
// the stage is settled when recording starts. The world is reset first: equal inputs give
// bit-identical truth.
#include <optional>
#include <vector>

#include "fusion/types.hpp"
#include "sim/ots_pose.hpp"
#include "sim/sensors/truth.hpp"
#include "sim/testbed.hpp"
#include "sim/trajectory.hpp"
#include "sim/world.hpp"

namespace otsimu::sim {

// The hand's palm centre in the world from t_ns on; positions are interpolated linearly between
// waypoints and held before the first and after the last.
struct HandWaypoint {
  TimeNs t_ns = 0;
  Vec3 p_W = Vec3::Zero();
};

struct TruthRecordOptions {
  TimeNs duration_ns = 10 * kNsPerS;  // recorded span [0, duration]
  TimeNs warmup_ns = kNsPerS;         // settling before t = 0, not recorded (>= 0)
  // OTS pose from the start of the warm-up; default: the model file's pose (tracking placement).
  std::optional<OtsPose> ots;
  // Later OTS poses (times ascending; e.g. CalibrationSequence::ots_schedule()). The OTS is a
  // mocap body: it jumps, and IMU1 reads the static specific force of its new pose at once.
  std::vector<OtsPoseChange> ots_changes;
  std::vector<HandWaypoint> hand;  // empty: the hand stays parked
  bool line_of_sight = false;      // compute sphere_visible_mask (else 0xF)
  // Line of sight is recomputed on samples whose time is a multiple of this period and held in
  // between; a whole number of physics steps. The default, every step, is exact; a 20 Hz OTS
  // only looks every 50 ms, so 5-10 ms saves most of the cost (~1 us per evaluation).
  TimeNs line_of_sight_period_ns = 1'000'000;
  bool mujoco_sensors = false;     // f and omega from the model's accelerometer/gyro sensors
  // When set, the samples are published there as they are recorded (every 1000 and at the end;
  // finished also when the recording fails), for a reader on another thread.
  TruthProgress* progress = nullptr;

  // Throws std::invalid_argument naming the field and value.
  void validate() const;
};

// Steps `testbed`'s World (reset first) and records the truth. Throws std::invalid_argument for
// bad options and MujocoError when the physics fails (with the simulated time).
TruthTrajectory record_truth(Testbed& testbed, const StageTrajectory& trajectory, const TruthRecordOptions& options);
TruthTrajectory record_truth(World& world, const StageTrajectory& trajectory, const TruthRecordOptions& options);
// Same, into `out`, reusing its storage: a 60 s recording is 19 MB of samples, and touching fresh
// pages costs ~5 % of the recording.
void record_truth(Testbed& testbed, const StageTrajectory& trajectory, const TruthRecordOptions& options,
                  TruthTrajectory& out);

// A calibration sequence's static poses without their moves and holds: each pose starts at its
// commanded angles at rest, the servos settle under gravity (until every joint rate is below
// still_rad_s, within the pose's move + settle time and max_settle_s), and one step then gives
// the pose's truth, held over its recording interval. Reset first; the hand stays parked. This
// replaces (move_s + settle_s + record_s) of 1 kHz dynamics per pose by the few tens of
// milliseconds the servos need (tests/sim/truth_recorder_test.cpp compares the two).
struct StaticPoseOptions {
  std::optional<OtsPose> ots;              // OTS pose before the first change (default: the model's)
  std::vector<OtsPoseChange> ots_changes;  // e.g. CalibrationSequence::ots_schedule()
  bool line_of_sight = true;               // sphere_visible_mask per pose (else 0xF)
  double max_settle_s = 2.0;               // never step one pose longer than this
  double still_rad_s = 1e-7;               // "at rest": far below any gyro's noise in one sample

  void validate() const;
};
// Throws std::invalid_argument for bad options, std::runtime_error for a pose that does not come
// to rest, MujocoError when the physics fails (naming the pose).
StaticTruth record_static_poses(Testbed& testbed, const CalibrationSequence& sequence, const StaticPoseOptions& options);

// The hand position at t_ns for a waypoint list (empty: `park`).
Vec3 hand_position_at(const std::vector<HandWaypoint>& waypoints, TimeNs t_ns, const Vec3& park);

}  // namespace otsimu::sim
