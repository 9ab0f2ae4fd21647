#pragma once
// The paper's filter (Oh et al., section 2.2), as written, with the readings chosen where the
// paper is vague (each one is also stated beside the code that implements it):
//
//  1. State: the ZYX Euler angles theta = (roll, pitch, yaw) of R_OM; covariance P (3x3, Euler).
//  2. Prediction, Eq. (5): theta_t = run_.theta{t-1} + dt C_ref(theta) R_OM(theta) R_MI2 (omega_I2 - omega_bias)
//     at each IMU2 sample (the reading is the mean rate over the interval ending at its stamp),
//     with C_ref R_OM evaluated at the interval's midpoint run_.theta{t-1/2} = run_.theta{t-1} + dt/2 (...)
//     (explicit midpoint rule). The paper does not say where C_ref is evaluated; at the interval's
//     start (forward Euler) the update misses the curvature of the Euler-angle path by ~dt^2/2
//     per step, a drift ~ omega^2 dt that does not average out over a sine (it is quadratic in the
//     rate) and is amplified near the pitch singularity. Measured on the bench rig's pose (pitch
//     ~75 deg, the 10 deg sine sweeps roll and yaw by +-33 deg) with noiseless sensors and the
//     exact bias: 0.175 deg/s of drift when occluded and 0.66 deg visible-phase RMS at a 2 s
//     period, 0.018 deg/s at 6 s (x9 = the rate squared; halving dt halves it) — 30x the
//     estimation floor, and it made the fused output worse than the raw OTS. The midpoint rule
//     leaves < 3e-5 deg/s there and with the pose moved to pitch 82 deg (tests "Eq. (5) tracks a
//     fast sine ...").
//     The KF prediction is the "traditional" one (section 2.2.1) with A = I and the gyro term as
//     the control input: P^- = P + C_ref (sigma_g^2 dt I) C_ref^T (the gyro's angle random walk in
//     Euler coordinates). With 0.005 deg/s/sqrt(Hz) against the 0.12 deg OTS the steady gain is
//     ~0.01 per frame (time constant ~5 s), so any rate error of the prediction is integrated for
//     seconds before the OTS pulls it back. The bias estimate's uncertainty is not in Q (the paper's
//     state has no bias): while occluded the error grows as db t but P only as sigma_g^2 t, hence
//     an orientation NEES of ~15-20 (3 dof) after 10 s of occlusion with the bias at the floor.
//  3. Estimation, Eq. (3)-(4), at each OTS frame: z = Euler angles of the OTS orientation, H = I
//     while visible (opt = 0); when occluded (opt = 1) H neglects the OTS, so K = 0 and the
//     estimate is the IMU prediction. R = C_ref R_ots C_ref^T is the OTS accuracy (0.12 deg) in
//     Euler coordinates; the IMU's uncertainty enters as Q and grows without bound, so the filter
//     trusts the OTS more than the IMU. (Reading: the paper's "IMU measurement correction" is its
//     Eq. (5) prediction; stacking the gyro-integrated pose as a second measurement of the state
//     it was predicted from would count the same data twice.)
//  4. Euler wrap: the innovation z - theta and the state's roll and yaw are wrapped into (-pi, pi].
//  5. Pitch singularity (C_ref has 1/cos(pitch)): beyond pitch_limit_deg the prediction rotates on
//     SO(3) and re-extracts the angles, and an OTS frame replaces the state; counted once per entry
//     into that zone as a numerical repair.
//  6. Gyro DC bias, section 2.2.2 ("updated using accumulated data during nonoccurrence of
//     occlusion"): least squares over the visible window. From the window's first visible frame
//     (R_gyro = R_OTS there) the gyro is integrated on SO(3) with a base bias b0; for each later
//     visible frame k, e_k = Log(R_gyro_k^T R_OTS_k) (M frame) = Phi_k c + J_k db + noise, where c is
//     the first frame's OTS error and db the bias correction in I2 axes (models::BiasSensitivity) —
//     a per-axis line of slope -db and intercept c when the marker barely turns. The window
//     closes at an occluded frame (and after bias_max_window_s); its information about db is
//     carried as a prior into the next window (decayed by the bias random walk for the time in
//     between). Until bias_min_window_s of visible data have accumulated the start-up-rest bias of
//     FusionCalibration is used. The reported bias covariance is the least squares' sandwich
//     A^-1 (A + q/sigma^2 D) A^-1: the gyro noise integrated into R_gyro makes the residuals a
//     random walk, Cov(e_k, e_l) = sigma_g^2 min(s_k, s_l) I (rotation of the frames neglected),
//     which unit-weight least squares alone would ignore and so under-report its error by ~20 %.
//  7. Latency: the paper does not model it; OTS frames are used when they arrive, against the
//     current state. With latency L and rate omega this costs about omega L of error.
#include <limits>
#include <string_view>

#include <Eigen/Core>

#include "fusion/filter.hpp"
#include "fusion/filters/common.hpp"
#include "fusion/filters/config.hpp"
#include "fusion/filters/models.hpp"

namespace otsimu {

class PaperFilter final : public Filter {
 public:
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;

  // Throws std::invalid_argument on a bad config (FilterConfig::validate).
  PaperFilter(const FilterConfig& config, const FusionCalibration& calibration);

  std::string_view name() const override { return "paper"; }
  void predict(const ImuSample& imu) override;
  void update(const OtsSample& ots) override;
  FilterEstimate estimate() const override;
  const FilterDiagnostics& diagnostics() const override { return run_.diag; }

  const Vec3& euler_zyx() const { return run_.theta; }     // (roll, pitch, yaw) [rad]
  const Mat3& covariance_euler() const { return run_.P; }  // [rad^2]
  // Visible time behind the current bias estimate [s], and whether it came from data yet.
  double accumulated_s() const;
  bool bias_from_data() const { return run_.bias_from_data; }
  void reset();

 private:
  void open_window(const Quat& q_z);
  void close_window();
  void add_to_window(const Quat& q_z);
  bool solve_window(Vec6& x, Mat3& cov_db_ols) const;
  Mat3 c_ref_clamped(const Vec3& theta) const;
  bool near_singularity(const Vec3& theta) const;
  const Mat3& rotation_at(const Vec3& theta) const;  // R_OM(theta), so3::euler_zyx_to_matrix
  const Mat3& c_ref_at(const Vec3& theta) const;     // C_ref(theta), so3::euler_zyx_rates_from_fixed_omega
  const Mat3& e_at(const Vec3& theta) const;         // E(theta) = C_ref^-1, models::euler_zyx_to_fixed_omega
  void check_health();

  // What the filter is, fixed at construction: its configuration and what derives from it.
  struct Setup : detail::FilterSetup {
    double ots_var;  // mean per-axis OTS variance: the least squares' noise level [rad^2]
    double pitch_limit_rad;
  };
  static Setup make_setup(const FilterConfig& config, const FusionCalibration& calibration);

  // What a run changes; reset() starts a fresh one.
  struct Run {
    // Run state: Kalman filter.
    detail::ImuGuards imu_guards;
    detail::TimestampGuard ots_guard;
    bool have_time = false, initialised = false, in_singular = false;
    TimeNs t_ns = 0;
    Vec3 theta = Vec3::Zero();
    Mat3 P = Mat3::Zero();
    Vec3 bias = Vec3::Zero();
    Mat3 bias_cov = Mat3::Zero();
    bool bias_from_data = false;
    bool have_position = false;
    Vec3 p_OM_O = Vec3::Zero();
    FilterDiagnostics diag;

    // Run state: the bias least squares (unknowns c, db; unit weights).
    bool window_open = false;
    TimeNs window_t0 = 0;
    Vec3 b_base = Vec3::Zero();
    models::BiasSensitivity sens;
    Mat6 A = Mat6::Zero();
    Vec6 y = Vec6::Zero();
    Mat6 D = Mat6::Zero();                                   // sum_kl M_k^T M_l min(s_k, s_l) [s]
    Eigen::Matrix<double, 3, 6> U = Eigen::Matrix<double, 3, 6>::Zero();  // sum_l s_l M_l
    int window_frames = 0;
    bool have_prior = false;
    Mat3 prior_info = Mat3::Zero();  // information about the bias, in units of 1 / ots_var
    Vec3 prior_mean = Vec3::Zero();
    TimeNs prior_t = 0;
    double carried_s = 0.0;
  };

  // The Euler maps of the last angles each was evaluated at. Each step evaluates them at the new
  // state, and the next step (and estimate()) at the same angles again: a third of the filter's
  // sines, cosines and tangents. Keyed by the angles' bits, so never stale. estimate() fills them
  // too: like every filter, one PaperFilter is used by one thread at a time.
  struct ThetaMap {
    Vec3 theta = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    Mat3 value = Mat3::Zero();
  };
  static const Mat3& cached(ThetaMap& map, const Vec3& theta, Mat3 (*evaluate)(const Vec3&));

  const Setup setup_;
  Run run_;
  mutable ThetaMap rotation_, c_ref_, e_;
};

}  // namespace otsimu
