#pragma once
// Error-state Kalman filter with position (issue 17): the eskf's orientation and gyro bias, plus
// IMU2's position and velocity in O, IMU2's accelerometer bias, and the trocar port, with the port
// constraint (the shaft line passes through the port) as a 2-d pseudo-measurement.
//
//   nominal state  q_OM, b_g (I2 gyro bias), p = p_OI2_O, v (IMU2's velocity in O), b_a (I2
//                  accelerometer bias left after Eq. 1's), c (the port in O), E_a and E_g (IMU2's
//                  accelerometer and gyro scale and misalignment errors, 3x3 each: a MEMS part's
//                  1 % and 6 mrad turn gravity into centimetres within seconds)
//   error state    dx = (dtheta_O, db_g, dp, dv, db_a, dc, vec(dE_a), vec(dE_g), da_s, da_c, dg): 45
//                  (vec row-major); R_OM_true = Exp(dtheta_O) R_OM; da_s, da_c the breathing's
//                  amplitudes (port c(t) = c + a_s sin(w tau) + a_c cos(w tau) when it follows the
//                  fitted breathing, else a_s = a_c = 0 and their rows untouched); dg the error of
//                  gravity in O
//   gravity        g_O = g0 * (-R_OI1 a1 / |a1|) + g_corr, a1 the running mean of IMU1's corrected
//                  accelerometer (Eq. 1: a = M (s - b); Eq. 2: R_OI1), the OTS still;
//                  options.gravity_dir_O until IMU1 has spoken. IMU1's own scale and misalignment
//                  tilt a1 (a 6 mrad MEMS misalignment: 0.06 m/s^2 across gravity, which a tight
//                  gyro cannot hide as tilt), so g_corr is estimated: prior g0^2 times
//                  options.gravity_dir_cov_O (across gravity only), constant
//   prediction     R_OM' = R_OM Exp(R_MI2 w dt), w = (I - E_g)(gyro - b_g); a_O = R_OI2(mid) f + g_O,
//                  f = (I - E_a) M2 (accel - b2) - b_a; p' = p + v dt + a_O dt^2 / 2, v' = v + a_O dt;
//                  error: dtheta' = dtheta + A dw, dw = -db_g + J_g dE_g,
//                  dv' = dv + (-[R f]x dtheta + R df + dg) dt, df = -db_a + J_a dE_a,
//                  dp' = dp + dv dt + dg dt^2 / 2;
//                  (J(i, 3i + j) = -y_j for y the corrected reading); port: Gauss-Markov
//                  c' - c_mean = phi (c - c_mean); the breathing's amplitudes constant
//   OTS update     orientation and marker position together (6-d, chi-square gate): the frame at
//                  t_m is applied to the state at the filter's time t through the first-order
//                  prediction R(t_m) = R Exp(R_MI2 w tau), p_M(t_m) = p + v tau - R p_MI2_M
//                  (tau = t_m - t: no re-propagation history, unlike the eskf; frames should
//                  arrive with little latency)
//   port           while visible every frame's shaft line {p_OM + R t_M + lambda R u_M} feeds a
//                  recursive least-squares port (characterisation::PortEstimate) and, with a
//                  breathing period, the sine c0 + a_s sin + a_c cos through the same lines
//                  (PeriodicPortEstimate); when the marker is first hidden the conditioned one
//                  (the sine first) gives c (and a_s, a_c) with its covariance, plus the
//                  Gauss-Markov motion's variance
//   constraint     z = 0 = E^T [R_OM^T (c - p) - (t_M - p_MI2_M)], E two unit vectors across the
//                  shaft axis u_M: the port's offset from the shaft line in M; R = model_sigma^2 I;
//                  every constraint_interval_s while occluded (and while visible when asked)
//   numerics       Joseph form, P re-symmetrised, q renormalised, the reset Jacobian on dtheta
// No heap allocation after construction.
#include <string_view>

#include <Eigen/Core>

#include "fusion/characterisation/port_estimate.hpp"
#include "fusion/filter.hpp"
#include "fusion/filters/common.hpp"
#include "fusion/filters/config.hpp"

namespace otsimu {

struct PortConstraintOptions {
  bool enabled = true;
  bool while_visible = false;          // also while the OTS sees the marker (after the port is set)
  double interval_s = 0.01;            // at most one constraint update per interval (0: every IMU2 step)
  double model_sigma_m = 0.1e-3;       // per axis: shaft flex, port slack
  // The port's own motion (breathing) as a first-order Gauss-Markov process per axis: stationary
  // sigma [m] and correlation time [s]. 0: a fixed port.
  double port_motion_sigma_m = 0.0;
  double port_motion_tau_s = 1.0;
  // The direction the port moves along (the body's normal), when known: the motion's variance
  // then lies along it only. Zero: isotropic.
  Vec3 port_motion_dir_O = Vec3::Zero();
  // > 0: the port moves periodically with this period (breathing). While visible the lines fit
  // c(t) = c0 + a_s sin + a_c cos at that period (characterisation::PeriodicPortEstimate); when the
  // marker is first hidden and that fit is conditioned, c0 and the amplitudes become states with
  // the fit's covariance, and the Gauss-Markov motion has periodic_residual_sigma_m (what the sine
  // leaves: an irregular breath) instead of port_motion_sigma_m. Otherwise (0, or the fit not
  // conditioned) the fixed port's least squares with the Gauss-Markov motion.
  double port_motion_period_s = 0.0;
  double periodic_residual_sigma_m = 0.0;
  // The port least squares: per-line perpendicular noise [m] (< 0: from the OTS noise,
  // sqrt(sigma_p^2 + (sigma_theta * 0.25 m)^2)) and the smallest condition accepted.
  double line_sigma_m = -1.0;
  double min_condition = 1e-3;
};

struct EskfPositionOptions {
  Vec3 p_MI2_M = Vec3::Zero();                 // IMU2 in the marker frame [m] (CAD)
  Vec3 shaft_dir_M = Vec3(0, 0, -1);           // shaft axis (towards the tip) in M; the line passes through the tip
  Vec3 gravity_dir_O = Vec3(0, 1, 0);          // until IMU1 gives it
  double initial_accel_bias_sigma_m_s2 = 0.8;  // per axis
  double initial_velocity_sigma_m_s = 0.1;
  // IMU2's scale (diagonal of E) and misalignment (off-diagonal) errors, 1 sigma; 0: not estimated.
  double accel_scale_sigma = 0.0, accel_misalignment_sigma_rad = 0.0;
  double gyro_scale_sigma = 0.0, gyro_misalignment_sigma_rad = 0.0;
  // The error of the gravity direction that IMU1's calibration gives (Eq. 1-2) [rad^2], across
  // gravity (rank 2); zero: gravity taken as exact.
  Mat3 gravity_dir_cov_O = Mat3::Zero();
  double gate_probability = 0.9999;            // OTS (6 dof) and constraint (2 dof) gates; 1: none
  PortConstraintOptions constraint;
};

// What the filter believes beyond FilterEstimate.
struct PositionEstimate {
  Vec3 p_OI2_O = Vec3::Zero(), v_O = Vec3::Zero(), accel_bias_I2 = Vec3::Zero();
  Vec3 port_O = Vec3::Zero();
  bool port_set = false;
  bool port_periodic = false;  // the port follows the fitted breathing (else fixed, Gauss-Markov)
  Mat3 cov_tip = Mat3::Zero();   // [m^2]
  Mat3 cov_port = Mat3::Zero();  // [m^2]
  double last_constraint_nis = 0.0;
  long constraint_updates = 0;
};

class EskfPositionFilter final : public Filter {
 public:
  static constexpr int kDim = 45;
  using VecN = Eigen::Matrix<double, kDim, 1>;
  using MatN = Eigen::Matrix<double, kDim, kDim>;

  // Throws std::invalid_argument on a bad config.
  EskfPositionFilter(const FilterConfig& config, const EskfPositionOptions& options, const FusionCalibration& calibration);

  std::string_view name() const override { return setup_.opt.constraint.enabled ? "eskf_trocar" : "eskf_position"; }
  void predict(const ImuSample& imu) override;
  void update(const OtsSample& ots) override;
  FilterEstimate estimate() const override;
  const FilterDiagnostics& diagnostics() const override { return run_.diag; }
  PositionEstimate position_estimate() const;
  const MatN& covariance() const { return run_.x.P; }
  const characterisation::PortEstimate& port_estimate() const { return run_.port_ls; }
  const characterisation::PeriodicPortEstimate& periodic_port_estimate() const { return run_.port_periodic; }
  bool port_set() const { return run_.port_set; }
  // Sets the port state (e.g. from an offline `pivot` fit) instead of the online least squares.
  void set_port(const Vec3& c_O, const Mat3& cov);
  void reset();

  // The constraint's residual and Jacobian (public for the numerical check in the tests):
  // h(x) = E^T [R_OM^T (c - p) - (t_M - p_MI2_M)], H = dh/ddx (2 x kDim).
  struct Constraint {
    Eigen::Vector2d h;
    Eigen::Matrix<double, 2, kDim> H;
  };
  Constraint constraint_model(const Quat& q_OM, const Vec3& p, const Vec3& c) const;
  // The same for the breathing port c + a_s sin + a_c cos at a phase (sin, cos given): the
  // amplitudes' columns are the port's times sin and cos.
  Constraint constraint_model(const Quat& q_OM, const Vec3& p, const Vec3& c, const Vec3& a_s, const Vec3& a_c,
                              double sin_phase, double cos_phase) const;

 private:
  struct State {
    Quat q_OM = Quat::Identity();
    Vec3 bg = Vec3::Zero(), p = Vec3::Zero(), v = Vec3::Zero(), ba = Vec3::Zero(), c = Vec3::Zero();
    Vec3 c_mean = Vec3::Zero();
    Vec3 as = Vec3::Zero(), ac = Vec3::Zero();  // the breathing's amplitudes (zero for a fixed port)
    Vec3 g_corr = Vec3::Zero();                 // gravity in O less the calibration's
    Mat3 Ea = Mat3::Zero(), Eg = Mat3::Zero();
    MatN P = MatN::Zero();
    bool initialised = false;
  };
  template <int M>
  bool kalman_update(const Eigen::Matrix<double, M, 1>& r, const Eigen::Matrix<double, M, kDim>& H,
                     const Eigen::Matrix<double, M, M>& R, double gate, double& nis);
  void propagate(const Vec3& gyro, const Vec3& accel, double dt);
  void apply_ots(const OtsSample& ots);
  void apply_constraint();
  void set_port_from_lines();
  void place_port(const Vec3& c_O, const Mat3& cov, bool periodic);
  double port_motion_sigma(bool periodic) const {
    return periodic ? setup_.opt.constraint.periodic_residual_sigma_m : setup_.opt.constraint.port_motion_sigma_m;
  }
  Vec3 port_now() const;                      // the port at the filter's time
  Eigen::Matrix<double, 3, 9> port_jacobian() const;  // d port_now / d(dc, da_s, da_c)
  void initialise(const OtsSample& ots);
  Vec3 gravity_O() const;
  Vec3 rate(const Vec3& gyro) const { return (Mat3::Identity() - run_.x.Eg) * (gyro - run_.x.bg); }

  struct Setup : detail::FilterSetup {
    EskfPositionOptions opt;
    Mat3 R_OI1;
    Vec3 u_M, e1_M, e2_M, t_M;  // shaft axis, two unit vectors across it, the tip
    Mat3 port_motion_shape;     // n n^T for a known direction, else I
    double gate6, gate2, line_sigma;
    double accel_bias_psd;
  };
  static Setup make_setup(const FilterConfig& config, const EskfPositionOptions& options, const FusionCalibration& calib);

  struct Run {
    State x;
    TimeNs t_ns = 0;
    bool have_imu2 = false;
    Vec3 last_gyro = Vec3::Zero();
    detail::ImuGuards imu_guards;
    detail::TimestampGuard ots_guard;
    Vec3 a1_sum = Vec3::Zero();
    long a1_count = 0;
    bool occluded = false;
    bool port_set = false;
    TimeNs last_constraint_t = 0;
    bool have_constraint_t = false;
    double last_constraint_nis = 0.0;
    long constraint_updates = 0;
    characterisation::PortEstimate port_ls;
    characterisation::PeriodicPortEstimate port_periodic;
    bool port_follows_periodic = false;  // the port is c + a_s sin + a_c cos (State::as, ac)
    FilterDiagnostics diag;
  };

  const Setup setup_;
  Run run_;
};

}  // namespace otsimu
