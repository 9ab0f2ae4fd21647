#include "fusion/calibration/alignment.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "fusion/calibration/least_squares.hpp"
#include "fusion/calibration/residuals.hpp"
#include "fusion/so3.hpp"

namespace otsimu::calib {
namespace {

using detail::AlignmentProblem;
using detail::AlignmentState;
using detail::kabsch;
using detail::project_to_so3;

std::string vec_str(const Eigen::VectorXd& v) {
  std::ostringstream s;
  s.precision(6);
  s << "(";
  for (Eigen::Index i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v(i);
  s << ")";
  return s.str();
}

}  // namespace

Quat average_rotation(std::span<const Quat> q) {
  if (q.empty()) throw std::invalid_argument("average_rotation: no quaternions to average");
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double norm = q[i].coeffs().norm();
    if (!q[i].coeffs().allFinite() || !(norm > 0.0)) {
      std::ostringstream msg;
      msg << "average_rotation: quaternion " << i << " (x y z w) = " << vec_str(q[i].coeffs()) << " is not usable";
      throw std::invalid_argument(msg.str());
    }
    const Eigen::Vector4d v = q[i].coeffs() / norm;
    M += v * v.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(M);
  const Eigen::Vector4d v = eig.eigenvectors().col(3);
  return Quat(v(3), v(0), v(1), v(2)).normalized();
}

namespace {

// The poses' accelerations, their directions and R_OM, checked.
struct PoseData {
  std::vector<Vec3> a1, a2, u1, u2;
  std::vector<Mat3> R;
  std::size_t size() const { return R.size(); }
};

PoseData checked_poses(std::span<const AlignmentPose> poses, const AlignmentOptions& o) {
  std::ostringstream msg;
  const std::size_t need = std::max<std::size_t>(o.min_poses, 6);
  if (poses.size() < need) {
    msg << "align_axes: Eq. (2) needs at least " << need << " static poses, got " << poses.size();
    throw std::invalid_argument(msg.str());
  }
  if (!(o.gravity > 0.0 && std::isfinite(o.gravity)) || !(o.ots_still_max_spread_rad >= 0.0) ||
      !(o.min_relative_singular_value >= 0.0 && o.min_relative_singular_value < 1.0)) {
    msg << "align_axes: invalid options: gravity = " << o.gravity
        << " (> 0), ots_still_max_spread_rad = " << o.ots_still_max_spread_rad
        << " (>= 0), min_relative_singular_value = " << o.min_relative_singular_value << " (in [0, 1))";
    throw std::invalid_argument(msg.str());
  }
  const std::size_t n = poses.size();
  PoseData d;
  d.a1.resize(n);
  d.a2.resize(n);
  d.u1.resize(n);
  d.u2.resize(n);
  d.R.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const AlignmentPose& p = poses[i];
    const double qn = p.q_OM.coeffs().norm();
    if (!p.a_I1.allFinite() || !p.a_I2.allFinite() || !p.q_OM.coeffs().allFinite() || !(p.a_I1.norm() > 0.0) ||
        !(p.a_I2.norm() > 0.0) || std::abs(qn - 1.0) > 1e-6) {
      msg << "align_axes: pose " << i
          << " is invalid (need finite non-zero vectors and a unit quaternion): a_I1 = " << vec_str(p.a_I1)
          << ", a_I2 = " << vec_str(p.a_I2) << ", q_OM (x y z w) = " << vec_str(p.q_OM.coeffs()) << " with norm " << qn;
      throw std::invalid_argument(msg.str());
    }
    d.a1[i] = p.a_I1;
    d.a2[i] = p.a_I2;
    d.u1[i] = p.a_I1.normalized();
    d.u2[i] = p.a_I2.normalized();
    d.R[i] = p.q_OM.normalized().toRotationMatrix();
  }

  return d;
}

// How far the a_I1 directions spread: did the OTS (and IMU1) move between poses?
struct A1Spread {
  Eigen::SelfAdjointEigenSolver<Mat3> eig;  // of the directions' scatter, ascending
  Vec3 principal;                           // the mean direction (principal to first order)
  double lam_max = 0.0;
};

A1Spread a_I1_spread(const PoseData& d, const AlignmentOptions& o, AlignmentResult& out) {
  const std::size_t n = d.size();
  Mat3 S1 = Mat3::Zero();
  Vec3 u1_mean = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    S1 += d.u1[i] * d.u1[i].transpose();
    u1_mean += d.u1[i];
  }
  A1Spread sp{Eigen::SelfAdjointEigenSolver<Mat3>(S1), u1_mean.normalized(), 0.0};
  const auto& eig1 = sp.eig;
  sp.lam_max = eig1.eigenvalues()(2);
  const double lam1 = sp.lam_max;
  const double off_principal = (eig1.eigenvalues()(0) + eig1.eigenvalues()(1)) / lam1;
  out.a_I1_spread_rad = std::asin(std::min(1.0, std::sqrt(std::max(0.0, off_principal))));
  out.ots_moved = out.a_I1_spread_rad > o.ots_still_max_spread_rad;
  out.OI1_observable_dof = out.ots_moved ? 3 : 2;

  return sp;
}

// The closed-form start of Eq. (2)'s least squares.
AlignmentState closed_form(const PoseData& d, const A1Spread& sp, bool ots_moved, const AlignmentOptions& o) {
  const std::size_t n = d.size();
  const auto& u1 = d.u1;
  const auto& u2 = d.u2;
  const auto& R = d.R;
  const auto& eig1 = sp.eig;
  const double lam1 = sp.lam_max;
  const Vec3& u1_principal = sp.principal;
  // Closed form. Eq. (2) is linear in vec(Y) and vec(X) (column-major):
  //   (u1^T (x) I) vec(Y) - (u2^T (x) R_i) vec(X) = 0.
  // Eliminate Y by projecting onto the complement of its columns. A_Y^T A_Y = S1 (x) I, inverted
  // on the directions the a_I1 actually span (one when the OTS was still: then Y only supplies
  // the common gravity vector in O).
  const Eigen::Index rows = static_cast<Eigen::Index>(3 * n);
  Eigen::MatrixXd A_Y(rows, 9), A_X(rows, 9);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Index r0 = static_cast<Eigen::Index>(3 * i);
    for (int c = 0; c < 3; ++c) {
      A_Y.block<3, 3>(r0, 3 * c) = u1[i](c) * Mat3::Identity();
      A_X.block<3, 3>(r0, 3 * c) = u2[i](c) * R[i];
    }
  }
  Mat3 S1_pinv = Mat3::Zero();
  const double spread_tol = std::sin(o.ots_still_max_spread_rad);
  for (int k = 0; k < 3; ++k) {
    const double lam = eig1.eigenvalues()(k);
    const bool used = k == 2 || (ots_moved && std::sqrt(lam / lam1) > spread_tol);
    if (used) S1_pinv += eig1.eigenvectors().col(k) * eig1.eigenvectors().col(k).transpose() / lam;
  }
  Eigen::MatrixXd G_pinv = Eigen::MatrixXd::Zero(9, 9);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) G_pinv.block<3, 3>(3 * a, 3 * b) = S1_pinv(a, b) * Mat3::Identity();
  const Eigen::MatrixXd M = A_X - A_Y * (G_pinv * (A_Y.transpose() * A_X));
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeThinV);
  const Eigen::VectorXd x = svd.matrixV().col(8);
  Mat3 X0 = Eigen::Map<const Mat3>(x.data());
  if (X0.determinant() < 0) X0 = -X0;
  AlignmentState s;
  s.X = project_to_so3(X0);
  if (ots_moved) {
    Mat3 H = Mat3::Zero();
    for (std::size_t i = 0; i < n; ++i) H += (R[i] * s.X * u2[i]) * u1[i].transpose();
    s.Y = kabsch(H);
  } else {
    // One gravity vector in O for all poses; R_MI2 then by Wahba on gravity in M vs a_I2.
    Vec3 g_O = Vec3::Zero();
    for (std::size_t i = 0; i < n; ++i) g_O += R[i] * s.X * u2[i];
    g_O.normalize();
    Mat3 H = Mat3::Zero();
    for (std::size_t i = 0; i < n; ++i) H += (R[i].transpose() * g_O) * u2[i].transpose();
    s.X = kabsch(H);
    const Mat3 Y_prior = o.q_OI1_prior.normalized().toRotationMatrix();
    s.Y = Quat::FromTwoVectors(Y_prior * u1_principal, g_O).toRotationMatrix() * Y_prior;
  }

  return s;
}

// Residual statistics, the information matrix and the observability checks (which throw).
Eigen::MatrixXd information_checked(AlignmentProblem& problem, const AlignmentState& s, const PoseData& d,
                                    const std::vector<Vec3>& a1_fit, const AlignmentOptions& o, AlignmentResult& out) {
  const std::size_t n = d.size();
  const auto& a1 = d.a1;
  const auto& a2 = d.a2;
  const auto& u2 = d.u2;
  const auto& R = d.R;
  std::ostringstream msg;
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  problem.evaluate(s, r, &J);
  // Residual variance across gravity (2 components per pose) with 2N - p degrees of freedom;
  // along gravity the residual is only the two accelerometers' magnitude mismatch.
  const Eigen::Index p = problem.n_params();
  double across_sq = 0.0;
  Mat3 scatter = Mat3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 ri = problem.raw_residual(s, i);
    const Vec3 g_i = (s.Y * a1_fit[i]).normalized();
    across_sq += (ri - ri.dot(g_i) * g_i).squaredNorm();
    const Vec3 eq2 = (s.Y * a1[i] - R[i] * s.X * a2[i]) / o.gravity;
    scatter += eq2 * eq2.transpose();
  }
  const double dof_across = 2.0 * static_cast<double>(n) - static_cast<double>(p);
  out.residual_sigma_across_g0 = std::sqrt(across_sq / dof_across);
  out.residual_covariance_g0 = scatter / (static_cast<double>(n) - static_cast<double>(p) / 3.0);
  // Information of the whitened problem; a noise-free fit keeps a tiny floor so that it inverts.
  const double var_across = std::max(across_sq / dof_across, 1e-300);
  const Eigen::MatrixXd info = J.transpose() * J / var_across;
  out.observability = observability_from_information(info, o.min_relative_singular_value);
  const Eigen::Index ny = problem.n_params() - 3;
  const Eigen::MatrixXd I_xx = info.topLeftCorner(3, 3);
  const Eigen::MatrixXd I_xy = info.topRightCorner(3, ny);
  const Eigen::MatrixXd I_yy = info.bottomRightCorner(ny, ny);
  const Eigen::MatrixXd schur = I_xx - I_xy * I_yy.ldlt().solve(I_xy.transpose());
  out.observability_MI2 = observability_from_information(schur, o.min_relative_singular_value);

  Eigen::Matrix<double, Eigen::Dynamic, 3> gravity_M(static_cast<Eigen::Index>(n), 3);
  for (std::size_t i = 0; i < n; ++i) gravity_M.row(static_cast<Eigen::Index>(i)) = (s.X * u2[i]).transpose();
  out.gravity_M_singular_values = Eigen::JacobiSVD<Eigen::MatrixXd>(gravity_M).singularValues();

  if (!out.observability_MI2.full_rank()) {
    const Vec3 axis = out.observability_MI2.weakest_direction;
    const Eigen::VectorXd& sv = out.observability_MI2.singular_values;
    msg << "align_axes: R_MI2 is unobservable about the marker-frame axis " << vec_str(axis) << ": its singular values "
        << vec_str(sv) << " fall below " << o.min_relative_singular_value
        << " x the largest (the marker was rotated about one axis only, or gravity kept one direction in M; "
        << "singular values of the stacked gravity directions in M " << vec_str(out.gravity_M_singular_values)
        << "); add poses rotated about other axes";
    throw std::invalid_argument(msg.str());
  }
  if (!out.observability.full_rank()) {
    msg << "align_axes: the poses do not determine " << (out.ots_moved ? "R_OI1" : "gravity in O") << ": rank "
        << out.observability.rank << " of " << out.observability.parameters << ", singular values "
        << vec_str(out.observability.singular_values) << ", weakest direction (dtheta_M, dtheta_O) "
        << vec_str(out.observability.weakest_direction) << "; the a_I1 directions spread by "
        << out.a_I1_spread_rad * kDegPerRad << " deg";
    throw std::invalid_argument(msg.str());
  }

  return info;
}

// The covariances of R_MI2, R_OI1 and gravity in O from the information.
void fill_covariances(const Eigen::MatrixXd& info, const AlignmentProblem& problem, const AlignmentState& s,
                      const PoseData& d, const Vec3& u1_principal, AlignmentResult& out) {
  const std::size_t n = d.size();
  const auto& u1 = d.u1;
  const Eigen::Index ny = problem.n_params() - 3;
  const Eigen::MatrixXd cov = info.ldlt().solve(Eigen::MatrixXd::Identity(info.rows(), info.cols()));
  const Eigen::MatrixXd B = problem.y_basis(s);
  out.cov_MI2 = cov.topLeftCorner(3, 3);
  out.q_MI2 = Quat(s.X).normalized();
  out.q_OI1 = Quat(s.Y).normalized();
  out.gravity_dir_O = (s.Y * u1_principal).normalized();
  const Mat3 hg = so3::hat(out.gravity_dir_O);
  const Mat3 cov_y = B * cov.bottomRightCorner(ny, ny) * B.transpose();
  if (out.ots_moved) {
    out.cov_OI1 = cov_y;
    out.cov_gravity_dir_O = hg * cov_y * hg.transpose();
  } else {
    // Gravity in O comes from the marker side alone (the fitted tilt); R_OI1's tilt also carries
    // the noise of the mean a_I1 direction, estimated from the scatter of the a_I1 directions:
    // a direction error d maps to the rotation error g x (R_OI1 d).
    Mat3 scatter_u1 = Mat3::Zero();
    for (std::size_t i = 0; i < n; ++i) scatter_u1 += (u1[i] - u1_principal) * (u1[i] - u1_principal).transpose();
    const Mat3 cov_u1 = scatter_u1 / (static_cast<double>(n) * static_cast<double>(n - 1));
    out.cov_gravity_dir_O = hg * cov_y * hg.transpose();
    out.cov_OI1 = cov_y + hg * s.Y * cov_u1 * s.Y.transpose() * hg.transpose();
  }

}

}  // namespace

AlignmentResult align_axes(std::span<const AlignmentPose> poses, const AlignmentOptions& o) {
  const PoseData d = checked_poses(poses, o);
  const std::size_t n = d.size();
  const auto& a1 = d.a1;
  const auto& a2 = d.a2;
  const auto& R = d.R;
  AlignmentResult out;
  out.poses = n;
  const A1Spread sp = a_I1_spread(d, o, out);
  const Vec3& u1_principal = sp.principal;
  AlignmentState s = closed_form(d, sp, out.ots_moved, o);

  // Nonlinear least squares on the rotations, unweighted. Every Jacobian row of pose i lies
  // across gravity g_i (a rotation moves a vector perpendicular to itself), and across gravity the
  // residual noise is isotropic (accelerometer noise, plus the OTS's angular noise eps x g_i),
  // so plain least squares is already the weighted (efficient) one. Estimating a full 3x3 weight
  // from the same residuals would instead bias the covariance low (by ~1 + 10/N).
  // With the OTS still, a_I1 is one vector seen N times: fit its mean, so that IMU1's noise only
  // tilts R_OI1 (accounted for below) instead of entering R_MI2 and gravity in O pose by pose.
  std::vector<Vec3> a1_fit = a1;
  double a1_norm_mean = 0.0;
  for (const Vec3& v : a1) a1_norm_mean += v.norm() / static_cast<double>(n);
  if (!out.ots_moved) std::fill(a1_fit.begin(), a1_fit.end(), Vec3(a1_norm_mean * u1_principal));
  AlignmentProblem problem{a1_fit, a2, R, u1_principal, out.ots_moved, o.gravity};
  detail::LmOptions lm;
  lm.max_iterations = o.max_iterations;
  const detail::LmReport rep = detail::levenberg_marquardt(problem, s, lm);
  out.iterations = rep.iterations;
  out.converged = rep.converged;

  // Still OTS: put R_OI1's unobservable rotation about gravity back to the prior's.
  if (!out.ots_moved) {
    const Mat3 Y_prior = o.q_OI1_prior.normalized().toRotationMatrix();
    s.Y = Quat::FromTwoVectors(Y_prior * u1_principal, s.Y * u1_principal).toRotationMatrix() * Y_prior;
  }

  const Eigen::MatrixXd info = information_checked(problem, s, d, a1_fit, o, out);
  fill_covariances(info, problem, s, d, u1_principal, out);

  // Table 3: Eq. (2) pose by pose, with each pose's own a_I1.
  out.residuals_g0.resize(n);
  Vec3 sum = Vec3::Zero(), sum_sq = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    out.residuals_g0[i] = (s.Y * a1[i] - R[i] * s.X * a2[i]) / o.gravity;
    sum += out.residuals_g0[i];
    sum_sq += out.residuals_g0[i].cwiseProduct(out.residuals_g0[i]);
  }
  out.residual_mean_g0 = sum / static_cast<double>(n);
  out.residual_rms_g0 = (sum_sq / static_cast<double>(n)).cwiseSqrt();
  return out;
}

}  // namespace otsimu::calib
