#pragma once
// Error-state (multiplicative) Kalman filter on q_OM with IMU2 gyro-bias states (and optionally
// gyro scale-factor states, and with them IMU2 mounting-error states).
//
//   nominal state   q_OM, b (I2 gyro bias) [, s (I2 gyro scale-factor error)]
//   error state     dx = (dtheta_O, db [, ds]),  R_OM_true = Exp(dtheta_O) R_OM
//   prediction      IMU2 gyro (models::rotate_by_body_rate); the OTS camera is still
//   OTS update      orientation at the frame's exposure time t_ns: the state at the last IMU2
//                   sample before t_ns is corrected and the IMU2 samples after it re-propagated
//                   from a fixed-capacity history; chi-square gate, NIS recorded
//   tilt update     Eq. (2) from both accelerometers (models::tilt_model), de-weighted or skipped
//                   under motion; by default only while the marker is occluded
//   numerics        Joseph form, Cholesky (LLT) solves of S, P re-symmetrised, q renormalised,
//                   the ESKF reset Jacobian applied after each injection
//   position        not estimated: the last visible OTS position is reported
// No heap allocation after construction.
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "fusion/filter.hpp"
#include "fusion/filters/common.hpp"
#include "fusion/filters/config.hpp"
#include "fusion/so3.hpp"

namespace otsimu {

template <int N>
class EskfFilterT final : public Filter {
  static_assert(N == 6 || N == 9 || N == 12,
                "error state: (dtheta, dbias), (dtheta, dbias, dscale) or (dtheta, dbias, dscale, dmisalignment)");

 public:
  static constexpr int kDim = N;
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;

  // Throws std::invalid_argument on a bad config (FilterConfig::validate).
  EskfFilterT(const FilterConfig& config, const FusionCalibration& calibration);

  std::string_view name() const override { return "eskf"; }
  void predict(const ImuSample& imu) override;
  void update(const OtsSample& ots) override;
  FilterEstimate estimate() const override;
  const FilterDiagnostics& diagnostics() const override { return run_.diag; }

  // Full error-state covariance (dtheta_O, db [, ds]) at the filter's time; zero before
  // initialisation.
  MatN covariance() const;
  Vec3 gyro_scale() const;
  // The estimated IMU2 mounting error m (the filter turns rates by R_MI2 Exp(m)) [rad]; zero
  // unless N == 12.
  Vec3 gyro_misalignment() const;
  double gate_threshold() const { return setup_.gate; }
  // Back to the just-constructed state (keeps the buffers: no allocation).
  void reset();

 private:
  struct State {
    Quat q_OM = Quat::Identity();
    Vec3 b = Vec3::Zero();
    Vec3 s = Vec3::Zero();
    Vec3 m = Vec3::Zero();  // mounting error: rates turn by R_MI2 Exp(m) (N == 12)
    MatN P = MatN::Zero();
    bool initialised = false;
  };
  // One IMU2 instant: the raw sample of the interval ending at t_ns, and the state after all
  // measurements at or before t_ns.
  struct Entry {
    TimeNs t_ns = 0;
    bool has_gyro = false;  // false for an entry made by an OTS frame before any IMU2 sample
    Vec3 gyro_I2 = Vec3::Zero();
    double dt_s = 0.0;      // t_ns - previous entry's t_ns
    bool tilt_applied = false;
    int tilt_n = 0;         // 1-based index of this tilt update in the current occlusion
    Vec3 a_I1 = Vec3::Zero(), a_I2 = Vec3::Zero();
    State x;
  };
  enum class UpdateResult { kAccepted, kGated, kFailed };
  // The shapes of H: the OTS orientation's H = [I, H_rest] (H = [I, 0] for a frame at an IMU2
  // instant) and the tilt's H = [H_theta, 0]. kalman_update forms P H^T and H P H^T from the
  // non-trivial blocks only (half the products).
  enum class HShape { kIdentity, kIdentityTheta, kThetaOnly };

  // The i-th oldest entry, 0 <= i < run_.count <= setup_.capacity: run_.head + i < 2 setup_.capacity, so one
  // conditional subtraction wraps it (an integer division per access cost ~5% of a predict step).
  int slot(int i) const {
    const int k = run_.head + i;
    return k < setup_.capacity ? k : k - setup_.capacity;
  }
  Entry& at(int i) { return run_.ring[static_cast<std::size_t>(slot(i))]; }
  const Entry& at(int i) const { return run_.ring[static_cast<std::size_t>(slot(i))]; }
  Entry& push();
  void propagate(const State& from, const Vec3& gyro_I2, double dt_s, State& to) const;
  Mat3 mounting(const State& x) const {
    if constexpr (N == 12) return setup_.R_MI2 * so3::exp(x.m);
    return setup_.R_MI2;
  }
  UpdateResult kalman_update(State& x, const Eigen::Matrix<double, 3, N>& H, HShape shape, const Vec3& r, const Mat3& R,
                             double gate, double& nis, double robust_nis = 0.0);
  bool apply_tilt(Entry& e);
  void try_tilt_at_newest();
  void apply_ots(const OtsSample& ots);
  void initialise(State& x, const Quat& q_OM) const;
  void repropagate_from(int j);
  void check_health(int i);

  // What the filter is, fixed at construction: its configuration and what derives from it.
  struct Setup : detail::FilterSetup {
    Mat3 R_OI1;
    double gate, tilt_gate;
    double robust_nis = 0.0;  // EskfOptions::robust_probability as a chi2(3) point; 0: off
    int capacity, pending_capacity;
  };
  static Setup make_setup(const FilterConfig& config, const FusionCalibration& calibration);

  // What a run changes. reset() makes a fresh one that keeps the buffers.
  struct Run {
    std::vector<Entry> ring;
    int head = 0, count = 0;
    std::vector<OtsSample> pending;
    int pending_head = 0, pending_count = 0;
    detail::ImuGuards imu_guards;
    detail::TimestampGuard ots_guard;
    bool have_a1 = false, have_a2 = false;
    TimeNs a1_t = 0, a2_t = 0;
    Vec3 a1 = Vec3::Zero(), a2 = Vec3::Zero();
    bool occluded = false;
    bool have_tilt = false;
    TimeNs last_tilt_t = 0;
    int tilt_count = 0;    // tilt updates applied since the marker was last seen
    int consecutive_gated = 0;
    Mat3 adaptive_R = Mat3::Zero();  // EskfOptions::adaptive_ots_noise: running R estimate
    int adaptive_count = 0;
    bool have_position = false;
    Vec3 p_OM_O = Vec3::Zero();
    FilterDiagnostics diag;
  };

  const Setup setup_;
  Run run_;
};

using EskfFilter = EskfFilterT<6>;
using EskfScaleFilter = EskfFilterT<9>;
using EskfIntrinsicsFilter = EskfFilterT<12>;  // scale and misalignment states

extern template class EskfFilterT<6>;
extern template class EskfFilterT<9>;
extern template class EskfFilterT<12>;

}  // namespace otsimu
