#include "fusion/filters/eskf.hpp"

#include <cmath>

#include "fusion/filters/chi2.hpp"
#include "fusion/filters/models.hpp"
#include "fusion/so3.hpp"

namespace otsimu {
namespace {

// A product of small fixed-size matrices. Beyond (rows + cols + depth) = 20 (the N = 9 filter)
// Eigen takes its blocked GEMM path, made for large matrices and several times slower here, so
// those are evaluated coefficient-wise (lazyProduct); below, Eigen's own choice is the faster.
template <class A, class B>
auto small_product(const A& a, const B& b) {
  using PA = typename A::PlainObject;
  using PB = typename B::PlainObject;
  constexpr int sum = PA::RowsAtCompileTime + PA::ColsAtCompileTime + PB::ColsAtCompileTime;
  using Result = Eigen::Matrix<double, PA::RowsAtCompileTime, PB::ColsAtCompileTime>;
  if constexpr (sum >= 20)
    return Result(a.lazyProduct(b));
  else
    return Result(a * b);
}

}  // namespace

template <int N>
typename EskfFilterT<N>::Setup EskfFilterT<N>::make_setup(const FilterConfig& config,
                                                          const FusionCalibration& calibration) {
  Setup s;
  static_cast<detail::FilterSetup&>(s) = detail::filter_setup(config, calibration);
  s.R_OI1 = calibration.q_OI1.normalized().toRotationMatrix();
  s.gate = chi2_quantile(config.eskf.gate_probability, 3);
  s.tilt_gate = s.gate;
  s.robust_nis = config.eskf.robust_probability > 0.0 ? chi2_quantile(config.eskf.robust_probability, 3) : 0.0;
  s.capacity = config.eskf.history_capacity;
  s.pending_capacity = config.eskf.pending_capacity;
  return s;
}

template <int N>
EskfFilterT<N>::EskfFilterT(const FilterConfig& config, const FusionCalibration& calibration)
    : setup_(make_setup(config, calibration)) {
  run_.ring.resize(static_cast<std::size_t>(setup_.capacity));
  run_.pending.resize(static_cast<std::size_t>(setup_.pending_capacity));
}

template <int N>
void EskfFilterT<N>::reset() {
  // A fresh run that keeps the buffers (moving vectors allocates nothing).
  Run fresh;
  fresh.ring = std::move(run_.ring);
  fresh.pending = std::move(run_.pending);
  run_ = std::move(fresh);
}

template <int N>
typename EskfFilterT<N>::Entry& EskfFilterT<N>::push() {
  if (run_.count < setup_.capacity) {
    ++run_.count;
  } else {
    run_.head = slot(1);
  }
  return at(run_.count - 1);
}

template <int N>
void EskfFilterT<N>::initialise(State& x, const Quat& q_OM) const {
  x.q_OM = q_OM.normalized();
  x.b = setup_.calib.gyro_bias_I2;
  x.s.setZero();
  x.m.setZero();
  x.P.setZero();
  x.P.template topLeftCorner<3, 3>() = setup_.R_ots;
  const double sb = setup_.config.initial_gyro_bias_sigma_rad_s;
  x.P.template block<3, 3>(3, 3) = Mat3::Identity() * (sb * sb);
  if constexpr (N >= 9) {
    const double ss = setup_.config.eskf.initial_gyro_scale_sigma;
    x.P.template block<3, 3>(6, 6) = Mat3::Identity() * (ss * ss);
  }
  if constexpr (N == 12) {
    const double sm = setup_.config.eskf.initial_gyro_misalignment_sigma_rad;
    x.P.template block<3, 3>(9, 9) = Mat3::Identity() * (sm * sm);
  }
  x.initialised = true;
}

// Nominal propagation, the SO(3) form of Eq. (5): R_OM' = R_OM Exp(R_MI2 omega_hat dt) with
// omega_hat = (I - S)(omega_I2 - b). Error-state propagation over the same IMU2 interval:
//   dtheta' = dtheta + A domega,  domega = J_omega_bias db + J_omega_scale ds - (I - S) n_g,
//   F = [I B; 0 I] with B = A [J_omega_bias, J_omega_scale], P' = F P F^T + Q,
//   Q = diag(sigma_g^2 dt I, sigma_bw^2 dt I [, sigma_sw^2 dt I])  (noise.hpp; A A^T ~ dt^2 I).
template <int N>
void EskfFilterT<N>::propagate(const State& from, const Vec3& gyro_I2, double dt_s, State& to) const {
  const Vec3 omega = models::corrected_rate_I2(gyro_I2, from.b, from.s);
  const Mat3 R_MI = mounting(from);
  const models::RotationStep step = models::rotate_by_body_rate(from.q_OM, R_MI, omega, dt_s);
  Eigen::Matrix<double, 3, N - 3> B;
  // A J_omega_bias = -A diag(1 - s), A J_omega_scale = -A diag(gyro - b): column scalings; the
  // misalignment m (R_MI2 Exp(m)) turns the rate by dm x omega: A J_omega_mis = -A hat(omega).
  if constexpr (N >= 9) {
    B.template leftCols<3>() = -step.A * (Vec3::Ones() - from.s).asDiagonal();
    B.template middleCols<3>(3) = -step.A * (gyro_I2 - from.b).asDiagonal();
    if constexpr (N == 12) B.template rightCols<3>() = -step.A * so3::hat(omega);
  } else {
    B = -step.A;
  }
  const double q_theta = (setup_.gyro_psd + setup_.gyro_rate_psd * omega.squaredNorm()) * dt_s;  // noise.hpp
  detail::propagate_error_covariance<N>(from.P, B, q_theta, setup_.bias_psd * dt_s, setup_.scale_psd * dt_s, to.P);
  to.q_OM = step.q_OM;
  to.b = from.b;
  to.s = from.s;
  to.m = from.m;
  to.initialised = from.initialised;
}

// Eq. (3)-(4) in error-state form: K = P H^T S^-1 with S = H P H^T + R solved by Cholesky,
// dx = K r; Joseph form P = (I - K H) P (I - K H)^T + K R K^T; then injection into the nominal
// state and the reset Jacobian G = I + hat(dtheta)/2 on the orientation block (the error is now
// measured from the corrected q: Exp(dtheta_new) = Exp(dtheta_old) Exp(-dtheta)).
template <int N>
typename EskfFilterT<N>::UpdateResult EskfFilterT<N>::kalman_update(State& x, const Eigen::Matrix<double, 3, N>& H,
                                                                     HShape shape, const Vec3& r, const Mat3& R,
                                                                     double gate, double& nis, double robust_nis) {
  constexpr int M = N - 3;
  Eigen::Matrix<double, N, 3> PHt;
  Mat3 HPHt;
  if (shape == HShape::kIdentity) {
    // H = [I, 0]: P H^T = P_left, H P H^T = P_theta (what kIdentityTheta gives with H_rest = 0).
    PHt = x.P.template leftCols<3>();
    HPHt = x.P.template topLeftCorner<3, 3>();
  } else if (shape == HShape::kIdentityTheta) {
    // H = [I, H_rest]: P H^T = P_left + P_right H_rest^T, H P H^T = (P H^T)_top + H_rest (P H^T)_bottom.
    const Eigen::Matrix<double, 3, M> H_rest = H.template rightCols<M>();
    PHt = x.P.template leftCols<3>() + small_product(x.P.template rightCols<M>(), H_rest.transpose());
    HPHt = PHt.template topRows<3>() + small_product(H_rest, PHt.template bottomRows<M>());
  } else {
    // H = [H_theta, 0]: P H^T = P_left H_theta^T, H P H^T = H_theta (P H^T)_top.
    const Mat3 H_theta = H.template leftCols<3>();
    PHt = small_product(x.P.template leftCols<3>(), H_theta.transpose());
    HPHt = H_theta * PHt.template topRows<3>();
  }
  const Mat3 S = HPHt + R;
  detail::Cholesky3 chol;
  if (!chol.compute(S)) {
    ++run_.diag.numerical_repairs;
    return UpdateResult::kFailed;
  }
  nis = r.dot(chol.solve(r));
  if (!(nis <= gate)) return UpdateResult::kGated;  // also rejects a NaN NIS
  // Robust (Huber-like) update: beyond robust_nis the innovation covariance is inflated so that
  // the NIS equals robust_nis, S' = f S with f = NIS / robust_nis, i.e. R' = R + (f - 1) S. An
  // outlier below the gate then moves the state by at most what a robust_nis innovation would.
  const double f = (robust_nis > 0.0 && nis > robust_nis) ? nis / robust_nis : 1.0;
  Eigen::Matrix<double, N, 3> K = chol.solve<N>(PHt.transpose()).transpose();
  if (f != 1.0) K /= f;  // (3 N divisions, skipped for the usual f = 1)
  const VecN dx = K * r;
  // Joseph form with (I - K H) applied in factored form: X = (I - K H) P = P - K (P H^T)^T, then
  //   X (I - K H)^T + K R K^T = X - (X H^T - K R) K^T,  X H^T = P H^T - K (H P H^T)^T,
  // so P = X - D K^T with D = P H^T - K ((H P H^T)^T + R). The same expression for any K (it uses
  // only P = P^T), with the products of the N x N X by H^T and of K R by K^T left out: about half
  // the flops of forming X H^T, K R and two N x N outer products.
  // P = X - D K^T = P - K (P H^T)^T - D K^T is the Joseph form, symmetric for any K: its lower
  // triangle is formed and mirrored (N (N + 1) / 2 entries of 6 products, not N^2 of 3 twice).
  const Mat3 Rk = f > 1.0 ? Mat3(R + (f - 1.0) * S) : R;
  const Eigen::Matrix<double, N, 3> D = PHt - small_product(K, Mat3(HPHt.transpose() + Rk));
#pragma GCC unroll 12
  for (int j = 0; j < N; ++j) {
#pragma GCC unroll 12
    for (int i = j; i < N; ++i) {
      const double v = x.P(i, j) - (K(i, 0) * PHt(j, 0) + K(i, 1) * PHt(j, 1) + K(i, 2) * PHt(j, 2)) -
                       (D(i, 0) * K(j, 0) + D(i, 1) * K(j, 1) + D(i, 2) * K(j, 2));
      x.P(i, j) = v;
      x.P(j, i) = v;
    }
  }

  const Vec3 dtheta = dx.template head<3>();
  x.q_OM = (models::exp_quat_small(dtheta) * x.q_OM).normalized();
  x.b += dx.template segment<3>(3);
  if constexpr (N >= 9) x.s += dx.template segment<3>(6);
  if constexpr (N == 12) x.m += dx.template segment<3>(9);

  // P <- G P G^T on the orientation rows and columns, with G y = y + h x y (h = dtheta / 2): cross
  // products instead of two 3 x 3 by 3 x N products with the mostly-known G. P is symmetric here,
  // so G P G^T = [G Ptt G^T, G Ptr; (G Ptr)^T, Prr]: G on every column's orientation rows, G^T on
  // the orientation block's rows, and the other rows' orientation columns mirrored.
  const Vec3 h = 0.5 * dtheta;
  for (int j = 0; j < N; ++j) {
    const Vec3 y = x.P.template block<3, 1>(0, j);
    x.P.template block<3, 1>(0, j) = y + h.cross(y);
  }
  for (int i = 0; i < 3; ++i) {
    const Vec3 y = x.P.template block<1, 3>(i, 0).transpose();
    x.P.template block<1, 3>(i, 0) = (y + h.cross(y)).transpose();
  }
  for (int i = 3; i < N; ++i) x.P.template block<1, 3>(i, 0) = x.P.template block<3, 1>(0, i).transpose();
  auto P_theta = x.P.template topLeftCorner<3, 3>();
  detail::symmetrize(P_theta);
  return UpdateResult::kAccepted;
}

// Eq. (2): R_OI1 (a_I1 - b1) = R_OM R_MI2 (a_I2 - b2), as a tilt measurement (models::tilt_model).
// a_Ik = M_k (s_Ik - b_k) (FusionCalibration::accel_correction_*, the ellipsoid fit's T K; I for
// the sphere model). Variance per direction axis [rad^2], w^2 = sigma_a^2 / |a_I1|^2 +
// sigma_a^2 / |a_I2|^2 (sigma_a^2 = accel PSD / dt, one sample):
//   var = V (1 + (|omega| / rate_scale)^2) (1 + (dev / norm_scale)^2),
//   V = w^2 + misalignment_sigma^2 (TiltOptions) when the calibration gave no sigma, else V_n
//   below with s = FusionCalibration::tilt_sigma_rad (bench: Eq. (2)'s residual after the fit,
//   the alignment's covariances and the accelerometer bias drift since the calibration).
// Beyond the limits the pair is skipped.
template <int N>
bool EskfFilterT<N>::apply_tilt(Entry& e) {
  const TiltOptions& o = setup_.config.eskf.tilt;
  // Extended Eq. (1): a = M (s - b) per IMU (M = I unless the ellipsoid model was fitted).
  const Vec3 a1 = setup_.calib.accel_correction_I1 * (e.a_I1 - setup_.calib.accel_bias_I1);
  const Vec3 a2 = setup_.calib.accel_correction_I2 * (e.a_I2 - setup_.calib.accel_bias_I2);
  const double n1 = a1.norm(), n2 = a2.norm();
  const double dev = std::max(std::abs(n1 - kStandardGravity), std::abs(n2 - kStandardGravity)) / kStandardGravity;
  const double rate = (e.gyro_I2 - e.x.b).norm();
  if (!(dev <= o.max_norm_deviation_g0) || !(rate <= o.max_rate_rad_s) || e.dt_s <= 0.0) return false;
  const double accel_var = setup_.accel_psd / e.dt_s;  // one sample: (density / sqrt(dt))^2
  const double white = accel_var / (n1 * n1) + accel_var / (n2 * n2);
  double var = white + o.misalignment_sigma_rad * o.misalignment_sigma_rad;
  if (setup_.calib.tilt_sigma_rad >= 0.0) {
    // The calibration's error is systematic, the same for every update of an occlusion (the pose
    // and the biases change little): n updates z_i = x + e + w_i, var(e) = s^2, var(w_i) = w^2,
    // carry the information n / (n s^2 + w^2) of their mean, not n / (s^2 + w^2). Processed one at
    // a time as if independent, the n-th update gets that exactly with
    //   V_n = (n s^2 + w^2) ((n - 1) s^2 + w^2) / w^2,
    // since sum_{i<=n} 1 / V_i = n / (n s^2 + w^2).
    const double s2 = setup_.calib.tilt_sigma_rad * setup_.calib.tilt_sigma_rad;
    const double n = static_cast<double>(std::max(e.tilt_n, 1));
    var = white > 0.0 ? (n * s2 + white) * ((n - 1.0) * s2 + white) / white : s2;
  }
  const double kr = rate / o.rate_scale_rad_s, kn = dev / o.norm_scale_g0;
  var *= (1.0 + kr * kr) * (1.0 + kn * kn);

  // (with mounting states, the accelerometer turns with the gyro: R_MI2 Exp(m); its H block for m
  // is left out, the tilt update then informs the orientation only)
  const models::TiltPrediction tp = models::tilt_model(e.x.q_OM, mounting(e.x), setup_.R_OI1, a1, a2);
  Eigen::Matrix<double, 3, N> H = Eigen::Matrix<double, 3, N>::Zero();
  H.template leftCols<3>() = tp.H_theta;
  const Vec3 r = tp.z_O - tp.h_O;
  double nis = 0.0;
  return kalman_update(e.x, H, HShape::kThetaOnly, r, Mat3::Identity() * var, setup_.tilt_gate, nis) ==
         UpdateResult::kAccepted;
}

template <int N>
void EskfFilterT<N>::try_tilt_at_newest() {
  const TiltOptions& o = setup_.config.eskf.tilt;
  if (!o.enabled || run_.count == 0 || !run_.have_a1 || !run_.have_a2) return;
  Entry& e = at(run_.count - 1);
  if (!e.has_gyro || !e.x.initialised || run_.a1_t != e.t_ns || run_.a2_t != e.t_ns) return;
  if (o.only_when_occluded && !run_.occluded) return;
  if (run_.have_tilt && ns_to_s(e.t_ns - run_.last_tilt_t) < o.min_interval_s) return;
  e.a_I1 = run_.a1;
  e.a_I2 = run_.a2;
  e.tilt_n = run_.tilt_count + 1;
  if (apply_tilt(e)) {
    run_.tilt_count = e.tilt_n;
    e.tilt_applied = true;
    run_.have_tilt = true;
    run_.last_tilt_t = e.t_ns;
    ++run_.diag.tilt_updates;
    check_health(run_.count - 1);
  }
}

template <int N>
void EskfFilterT<N>::predict(const ImuSample& imu) {
  if (!detail::is_finite(imu)) {
    ++run_.diag.numerical_repairs;  // a non-finite input is dropped, never integrated
    return;
  }
  if (!run_.imu_guards.accept(imu, run_.diag)) return;
  if (imu.imu == ImuId::I1) {
    run_.have_a1 = true;
    run_.a1_t = imu.t_ns;
    run_.a1 = imu.accel_m_s2;
    try_tilt_at_newest();
    return;
  }
  run_.have_a2 = true;
  run_.a2_t = imu.t_ns;
  run_.a2 = imu.accel_m_s2;
  // Older than the filter's time (it started from an OTS frame before any IMU2 sample): skip.
  if (run_.count > 0 && imu.t_ns <= at(run_.count - 1).t_ns) return;

  if (run_.count == 0) {
    Entry& e = push();
    e = Entry{};
    e.t_ns = imu.t_ns;
    e.has_gyro = true;
    e.gyro_I2 = imu.gyro_rad_s;
  } else {
    Entry& e = push();  // capacity >= 2: never overwrites the previous newest
    const Entry& p = at(run_.count - 2);
    e.t_ns = imu.t_ns;
    e.has_gyro = true;
    e.gyro_I2 = imu.gyro_rad_s;
    e.dt_s = ns_to_s(imu.t_ns - p.t_ns);
    e.tilt_applied = false;
    if (p.x.initialised) {
      propagate(p.x, e.gyro_I2, e.dt_s, e.x);
      ++run_.diag.predictions;
    } else {
      e.x = p.x;
    }
  }
  check_health(run_.count - 1);
  try_tilt_at_newest();

  // OTS frames that were waiting for the IMU to reach their exposure time.
  while (run_.pending_count > 0 && run_.pending[static_cast<std::size_t>(run_.pending_head)].t_ns <= imu.t_ns) {
    const OtsSample ots = run_.pending[static_cast<std::size_t>(run_.pending_head)];
    run_.pending_head = (run_.pending_head + 1) % setup_.pending_capacity;
    --run_.pending_count;
    apply_ots(ots);
  }
}

template <int N>
void EskfFilterT<N>::update(const OtsSample& ots) {
  if (!run_.ots_guard.accept(ots.t_ns, run_.diag)) return;
  run_.diag.last_update_accepted = false;
  if (!ots.visible) {
    ++run_.diag.ots_occluded;  // opt = 1: no OTS correction
    run_.occluded = true;
    return;
  }
  if (!detail::is_usable(ots)) {
    ++run_.diag.numerical_repairs;
    return;
  }
  run_.occluded = false;
  run_.tilt_count = 0;  // a new occlusion draws a new systematic tilt error
  run_.have_position = true;
  run_.p_OM_O = ots.p_OM_O;
  if (run_.count == 0) {
    // No IMU yet: start the history at the frame's exposure time.
    Entry& e = push();
    e = Entry{};
    e.t_ns = ots.t_ns;
    initialise(e.x, ots.q_OM);
    run_.diag.last_update_accepted = true;
    ++run_.diag.ots_accepted;
    return;
  }
  if (ots.t_ns > at(run_.count - 1).t_ns) {
    if (run_.pending_count == setup_.pending_capacity) {
      // The IMU stream lags too much: use the oldest waiting frame now, extrapolated.
      const OtsSample oldest = run_.pending[static_cast<std::size_t>(run_.pending_head)];
      run_.pending_head = (run_.pending_head + 1) % setup_.pending_capacity;
      --run_.pending_count;
      apply_ots(oldest);
    }
    run_.pending[static_cast<std::size_t>((run_.pending_head + run_.pending_count) % setup_.pending_capacity)] = ots;
    ++run_.pending_count;
    return;
  }
  apply_ots(ots);
}

// The OTS frame at exposure time t_m corrects the state of the last IMU2 instant t_j <= t_m,
// through the prediction R_OM(t_m) = R_OM(t_j) Exp(R_MI2 omega_hat tau), tau = t_m - t_j, with the
// rate of the interval containing t_m (models::rotate_by_body_rate):
//   r = Log(R_z R_pred^T) (O frame),  H = [I, A J_omega_bias, A J_omega_scale],
//   R = R_ots + sigma_g^2 tau I (the gyro noise over tau).
// Then the later IMU2 samples are re-propagated.
template <int N>
void EskfFilterT<N>::apply_ots(const OtsSample& ots) {
  int j = run_.count - 1;
  while (j >= 0 && at(j).t_ns > ots.t_ns) --j;
  if (j < 0) {
    ++run_.diag.rejected_out_of_order;  // older than the whole history: cannot be placed in time
    return;
  }
  Entry& e = at(j);
  const double tau = ns_to_s(ots.t_ns - e.t_ns);
  const Vec3 gyro = (j + 1 < run_.count) ? at(j + 1).gyro_I2 : e.gyro_I2;
  const Quat q_z = ots.q_OM.normalized();

  if (!e.x.initialised) {
    const Vec3 omega = models::corrected_rate_I2(gyro, setup_.calib.gyro_bias_I2, Vec3::Zero());
    const Quat back = so3::exp_quat(setup_.R_MI2 * omega * tau).conjugate();
    initialise(e.x, q_z * back);
    run_.diag.last_update_accepted = true;
    ++run_.diag.ots_accepted;
    run_.consecutive_gated = 0;
    repropagate_from(j);
    return;
  }

  const Vec3 omega = models::corrected_rate_I2(gyro, e.x.b, e.x.s);
  // A frame exposed at the IMU2 instant itself (a simulated 20 Hz OTS on a 100 Hz IMU without a
  // clock offset: every frame) needs no prediction: A = 0 and R_pred = R_OM, the values
  // rotate_by_body_rate gives for tau = 0 (its Exp(0) is exactly the identity), and H = [I, 0].
  const bool at_instant = tau == 0.0;
  const models::RotationStep pred = at_instant ? models::RotationStep{e.x.q_OM.normalized(), Mat3::Zero()}
                                               : models::rotate_by_body_rate(e.x.q_OM, mounting(e.x), omega, tau);
  Eigen::Matrix<double, 3, N> H;
  H.template leftCols<3>().setIdentity();
  // A J_omega_bias = -A diag(1 - s), A J_omega_scale = -A diag(gyro - b) (models.hpp): column
  // scalings, the same values as the products with the dense diagonal matrices (whose other terms
  // are exact zeros) in a third of the operations.
  H.template block<3, 3>(0, 3) = -pred.A * (Vec3::Ones() - e.x.s).asDiagonal();
  if constexpr (N >= 9) H.template block<3, 3>(0, 6) = -pred.A * (gyro - e.x.b).asDiagonal();
  if constexpr (N == 12) H.template block<3, 3>(0, 9) = -pred.A * so3::hat(omega);
  const Vec3 r = so3::log(q_z * pred.q_OM.conjugate());
  // Adaptive option (covariance matching, Mehra / Sage-Husa with forgetting): the OTS noise is the
  // running mean of r r^T - H P H^T over the last ~adaptive_window accepted frames, isotropic,
  // never below adaptive_floor times the configured R; the configured R until it has warmed up.
  Mat3 R = setup_.R_ots;
  Mat3 HPH = Mat3::Zero();
  const bool adaptive = setup_.config.eskf.adaptive_ots_noise;
  // The OTS noise in motion (noise.hpp: R(omega) = R + (k |omega|)^2 I), and the gyro noise over tau.
  const double k_omega = setup_.config.noise.ots_orientation_sigma_per_rad_s * omega.norm();
  const double extra = (setup_.gyro_psd + setup_.gyro_rate_psd * omega.squaredNorm()) * std::abs(tau) +
                       k_omega * k_omega * setup_.config.noise.tuning.ots_orientation_scale;
  if (adaptive) {
    // The running estimate is of the base R: the innovation's other terms are taken out of it.
    HPH = H * e.x.P * H.transpose();
    HPH.diagonal().array() += extra;
    if (run_.adaptive_count >= setup_.config.eskf.adaptive_window) {
      const double floor = setup_.config.eskf.adaptive_floor * setup_.R_ots.trace() / 3.0;
      R = Mat3::Identity() * std::max(run_.adaptive_R.trace() / 3.0, floor);
    }
  }
  R.diagonal().array() += extra;

  double nis = 0.0;
  const UpdateResult res = kalman_update(e.x, H, at_instant ? HShape::kIdentity : HShape::kIdentityTheta, r, R,
                                         setup_.gate, nis, setup_.robust_nis);
  run_.diag.last_nis = nis;
  run_.diag.last_nis_dof = 3;
  if (res == UpdateResult::kAccepted) {
    // Frames the robust update de-weighted (NIS beyond its point) would pull the estimate up by
    // their outliers: only the others feed it.
    if (adaptive && !(setup_.robust_nis > 0.0 && nis > setup_.robust_nis)) {
      const double a = 1.0 / std::min(run_.adaptive_count + 1, setup_.config.eskf.adaptive_window);
      run_.adaptive_R = (1.0 - a) * run_.adaptive_R + a * (r * r.transpose() - HPH);
      ++run_.adaptive_count;
    }
    run_.diag.last_update_accepted = true;
    ++run_.diag.ots_accepted;
    run_.consecutive_gated = 0;
    repropagate_from(j);
    return;
  }
  if (res == UpdateResult::kGated) ++run_.diag.ots_gated;
  if (++run_.consecutive_gated >= setup_.config.eskf.max_consecutive_gated) {
    // The OTS has disagreed for too long: the filter, not the tracker, is wrong. Restart the
    // orientation from the OTS and re-open the bias.
    const Vec3 b = e.x.b, sc = e.x.s, m = e.x.m;  // the calibration states are kept too
    initialise(e.x, q_z * so3::exp_quat(mounting(e.x) * omega * tau).conjugate());
    e.x.b = b;
    e.x.s = sc;
    e.x.m = m;
    ++run_.diag.numerical_repairs;
    run_.consecutive_gated = 0;
    repropagate_from(j);
  }
}

template <int N>
void EskfFilterT<N>::repropagate_from(int j) {
  check_health(j);
  for (int i = j + 1; i < run_.count; ++i) {
    Entry& e = at(i);
    if (!e.x.initialised) ++run_.diag.predictions;  // integrated for the first time
    propagate(at(i - 1).x, e.gyro_I2, e.dt_s, e.x);
    if (e.tilt_applied) apply_tilt(e);
    check_health(i);
  }
}

template <int N>
void EskfFilterT<N>::check_health(int i) {
  State& x = at(i).x;
  if (!x.initialised) return;
  // s and m are estimated only with N >= 9 / N == 12; otherwise they stay the zeros initialise() set.
  bool calibration_finite = true;
  if constexpr (N >= 9) calibration_finite = detail::all_finite(x.s);
  if constexpr (N == 12) calibration_finite = calibration_finite && detail::all_finite(x.m);
  if (detail::all_finite(x.q_OM.coeffs()) && detail::all_finite(x.b) && calibration_finite && detail::all_finite(x.P) &&
      (x.P.diagonal().array() > 0.0).all())
    return;
  // Non-finite or indefinite: nothing downstream can use this state. Forget the history so the
  // next visible OTS frame starts over.
  run_.diag.healthy = false;
  ++run_.diag.numerical_repairs;
  for (int k = 0; k < run_.count; ++k) at(k).x.initialised = false;
}

template <int N>
FilterEstimate EskfFilterT<N>::estimate() const {
  FilterEstimate est;
  if (run_.count == 0) return est;
  const Entry& e = at(run_.count - 1);
  est.t_ns = e.t_ns;
  est.p_OM_O = run_.p_OM_O;
  if (!e.x.initialised) return est;
  est.initialised = true;
  est.q_OM = e.x.q_OM;
  est.cov_theta_O = e.x.P.template topLeftCorner<3, 3>();
  est.gyro_bias_I2 = e.x.b;
  est.cov_gyro_bias = e.x.P.template block<3, 3>(3, 3);
  est.p_OT_O = detail::tip_position(est.q_OM, run_.p_OM_O, setup_.calib.p_MT_M);
  return est;
}

template <int N>
typename EskfFilterT<N>::MatN EskfFilterT<N>::covariance() const {
  if (run_.count == 0 || !at(run_.count - 1).x.initialised) return MatN::Zero();
  return at(run_.count - 1).x.P;
}

template <int N>
Vec3 EskfFilterT<N>::gyro_misalignment() const {
  if (run_.count == 0) return Vec3::Zero();
  return at(run_.count - 1).x.m;
}

template <int N>
Vec3 EskfFilterT<N>::gyro_scale() const {
  if (run_.count == 0) return Vec3::Zero();
  return at(run_.count - 1).x.s;
}

template class EskfFilterT<6>;
template class EskfFilterT<9>;
template class EskfFilterT<12>;

}  // namespace otsimu
