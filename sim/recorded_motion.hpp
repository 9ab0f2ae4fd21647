#pragma once
// A recorded pose trajectory (a tracker's orientation and position series) as a smooth function of
// time, so that a simulated IMU sees continuous angular rates and accelerations along it. Pure
// maths, no MuJoCo.
//
// The fit: a uniform cubic B-spline (knots every knot_s, shrunk so that a whole number of them
// spans [first frame, last frame]) fitted by linear least squares to
//   - the four components of the hemisphere-aligned unit quaternion q_OM (each frame's sign
//     chosen to agree with the previous frame's), and
//   - the three components of p_OM_O,
// with a small penalty on the second differences of the control points (a P-spline) so that gaps
// (frames the tracker lost, NaN) are bridged smoothly and the banded normal equations stay
// positive definite. Their bandwidth is 3, solved by a banded Cholesky factorisation: O(n) in the
// number of frames and knots (200 s at 285.7 Hz: tens of milliseconds).
//
// The evaluation: with p(t) the fitted 4-vector and n = |p|,
//   q = p / n,  q' = (p' - q n') / n,  q'' = (p'' - 2 q' n' - q n'') / n,
//   n' = q . p',  n'' = q' . p' + q . p'',
// and, for a unit quaternion (q . q' = 0), the body rates
//   omega_M = 2 vec(q* (x) q'),  alpha_M = d omega_M / dt = 2 vec(q* (x) q'')
// (the term q*' (x) q' = |q'|^2 is real). Position, velocity and acceleration in O are the
// spline's value and its first two derivatives. Both are C2 in time: rates and accelerations are
// continuous across knots.
//
// Outside [first frame, last frame] the pose is held at the end value with zero rates.
#include <cstddef>
#include <vector>

#include "fusion/types.hpp"

namespace otsimu::sim {

// A recorded pose series on the recording's clock. A frame whose quaternion has a non-finite
// component is a gap of the orientation fit; one whose position has a non-finite component is a
// gap of the position fit. Without positions (p_OM_O empty) the position is zero throughout.
struct PoseSeries {
  std::vector<TimeNs> t_ns;    // strictly increasing
  std::vector<Quat> q_OM;      // R_OM per frame (need not be normalised; normalised by the fit)
  std::vector<Vec3> p_OM_O;    // empty, or one per frame [m]
};

struct RecordedMotionOptions {
  // Knot spacing: the shortest motion detail the fit keeps [s]. 25 ms: along BROAD trial 03's
  // optical poses the fitted rate is then closest to the trial's own gyro (RMS difference 5.8
  // deg/s of 128; 15 deg/s at 50 ms, which smooths the hand's quick turns, 6.8 at 15 ms, which
  // starts to follow the tracker's noise).
  double knot_s = 0.025;
  // Weight of the second-difference penalty, relative to the mean data weight per control point
  // (small: it only bridges gaps and keeps the system definite).
  double penalty = 1e-4;

  void validate() const;  // std::invalid_argument naming the field
};

// The pose and its derivatives at one instant.
struct MotionState {
  Quat q_OM = Quat::Identity();
  Vec3 omega_M = Vec3::Zero();  // angular velocity of M relative to O, in M [rad/s]
  Vec3 alpha_M = Vec3::Zero();  // its time derivative, in M [rad/s^2]
  Vec3 p_O = Vec3::Zero();      // p_OM_O [m]
  Vec3 v_O = Vec3::Zero();      // its velocity in O [m/s]
  Vec3 a_O = Vec3::Zero();      // its acceleration in O [m/s^2]
};

class RecordedMotion {
 public:
  // Throws std::invalid_argument (naming what is wrong) for bad options, series of mismatched
  // lengths, non-increasing times, fewer than 4 frames with a finite orientation, or a span
  // shorter than one knot interval.
  RecordedMotion(const PoseSeries& series, const RecordedMotionOptions& options = {});

  MotionState evaluate(TimeNs t_ns) const;

  TimeNs begin_ns() const noexcept { return t_begin_ns_; }  // first frame with a finite orientation
  TimeNs end_ns() const noexcept { return t_end_ns_; }      // last one
  double knot_spacing_s() const noexcept { return h_s_; }   // the knot spacing used
  std::size_t control_points() const noexcept { return quat_ctrl_.size(); }
  bool has_position() const noexcept { return !pos_ctrl_.empty(); }
  // RMS over the fitted frames of the angle between the frame and the fit [rad], and of the
  // position residual [m]: how much the fit smoothed away.
  double rms_orientation_residual_rad() const noexcept { return rms_q_rad_; }
  double rms_position_residual_m() const noexcept { return rms_p_m_; }

 private:
  using Vec4 = Eigen::Vector4d;  // quaternion as [w x y z]
  TimeNs t_begin_ns_ = 0, t_end_ns_ = 0;
  double h_s_ = 0.0;
  std::size_t segments_ = 0;
  std::vector<Vec4> quat_ctrl_;
  std::vector<Vec3> pos_ctrl_;  // empty without positions
  double rms_q_rad_ = 0.0, rms_p_m_ = 0.0;
};

// The truth step for IMUs of these sampling periods: the largest divisor of their greatest common
// divisor that is at most max_dt_ns (ImuModel integrates whole truth steps per reading). E.g.
// BROAD's 285.714 Hz (3 500 004 ns) gives 875 001 ns. Throws std::invalid_argument for an empty
// list or a period <= 0.
TimeNs recorded_truth_step_ns(const std::vector<TimeNs>& periods_ns, TimeNs max_dt_ns = 1'000'000);

}  // namespace otsimu::sim
