#include "fusion/characterisation/port_estimate.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace otsimu::characterisation {

PortEstimate::PortEstimate(double sigma_perp_m, double min_condition)
    : sigma_perp_(sigma_perp_m), min_condition_(min_condition) {}

void PortEstimate::reset() {
  A_.setZero();
  b_.setZero();
  c_ = 0.0;
  origin_.setZero();
  count_ = 0;
}

void PortEstimate::add_line(const Vec3& p_O, const Vec3& d_O) {
  const double n = d_O.norm();
  if (!(n > 0.0) || !std::isfinite(n) || !p_O.allFinite()) return;
  const Vec3 d = d_O / n;
  if (count_ == 0) origin_ = p_O;  // sums about the first point: no cancellation in the residual
  const Mat3 P = Mat3::Identity() - d * d.transpose();  // projector across the line
  A_ += P;
  const Vec3 q = p_O - origin_;
  const Vec3 Pp = P * q;
  b_ += Pp;
  c_ += q.dot(Pp);
  ++count_;
}

double PortEstimate::condition() const {
  if (count_ == 0) return 0.0;
  const Eigen::SelfAdjointEigenSolver<Mat3> es(A_, Eigen::EigenvaluesOnly);
  const Vec3 ev = es.eigenvalues();  // ascending
  return ev[2] > 0.0 ? std::max(ev[0], 0.0) / ev[2] : 0.0;
}

Vec3 PortEstimate::port() const {
  if (count_ == 0) return Vec3::Zero();
  const Eigen::SelfAdjointEigenSolver<Mat3> es(A_);
  const Vec3 ev = es.eigenvalues();
  const double cut = ev[2] * 1e-12;
  Mat3 inv = Mat3::Zero();
  for (int i = 0; i < 3; ++i)
    if (ev[i] > cut) inv += es.eigenvectors().col(i) * es.eigenvectors().col(i).transpose() / ev[i];
  return origin_ + inv * b_;
}

Mat3 PortEstimate::covariance() const {
  if (count_ == 0) return Mat3::Zero();
  const Eigen::SelfAdjointEigenSolver<Mat3> es(A_);
  const Vec3 ev = es.eigenvalues();
  const double cut = ev[2] * 1e-12;
  Mat3 inv = Mat3::Zero();
  for (int i = 0; i < 3; ++i)
    if (ev[i] > cut) inv += es.eigenvectors().col(i) * es.eigenvectors().col(i).transpose() / ev[i];
  double s2 = sigma_perp_ * sigma_perp_;
  if (count_ >= 2) {
    const double r = rms_residual_m();  // sqrt(J_min / N)
    s2 = std::max(s2, r * r * static_cast<double>(count_) / static_cast<double>(2 * count_ - 3));
  }
  return s2 * inv;
}

double PortEstimate::rms_residual_m() const {
  if (count_ == 0) return 0.0;
  // J(x) = x^T A x - 2 b^T x + c; at the minimum J = c - b^T x.
  const Vec3 x = port() - origin_;
  const double J = x.dot(A_ * x) - 2.0 * b_.dot(x) + c_;
  return std::sqrt(std::max(J, 0.0) / static_cast<double>(count_));
}

PeriodicPortEstimate::PeriodicPortEstimate(double omega_rad_s, double sigma_perp_m, double min_condition)
    : omega_(omega_rad_s), sigma_perp_(sigma_perp_m), min_condition_(min_condition) {}

void PeriodicPortEstimate::reset() {
  A_.setZero();
  b_.setZero();
  c_ = 0.0;
  origin_.setZero();
  t_first_ = 0.0;
  count_ = 0;
}

Eigen::Matrix<double, 3, 9> PeriodicPortEstimate::basis(double t_s) const {
  const double a = omega_ * (t_s - t_first_);
  Eigen::Matrix<double, 3, 9> J;
  J << Mat3::Identity(), std::sin(a) * Mat3::Identity(), std::cos(a) * Mat3::Identity();
  return J;
}

void PeriodicPortEstimate::add_line(double t_s, const Vec3& p_O, const Vec3& d_O) {
  const double n = d_O.norm();
  if (!(n > 0.0) || !std::isfinite(n) || !p_O.allFinite() || !std::isfinite(t_s)) return;
  const Vec3 d = d_O / n;
  if (count_ == 0) {
    origin_ = p_O;
    t_first_ = t_s;
  }
  const Mat3 P = Mat3::Identity() - d * d.transpose();
  const Eigen::Matrix<double, 3, 9> J = basis(t_s);
  const Eigen::Matrix<double, 9, 3> JtP = J.transpose() * P;
  A_ += JtP * J;
  const Vec3 q = p_O - origin_;
  b_ += JtP * q;
  c_ += q.dot(P * q);
  ++count_;
}

double PeriodicPortEstimate::condition() const {
  if (count_ == 0) return 0.0;
  const Eigen::SelfAdjointEigenSolver<Mat9> es(A_, Eigen::EigenvaluesOnly);
  const Vec9 ev = es.eigenvalues();
  return ev[8] > 0.0 ? std::max(ev[0], 0.0) / ev[8] : 0.0;
}

PeriodicPortEstimate::Vec9 PeriodicPortEstimate::solution() const {
  if (!ok()) return Vec9::Zero();
  return A_.ldlt().solve(b_);
}

Vec3 PeriodicPortEstimate::port(double t_s) const {
  if (count_ == 0) return Vec3::Zero();
  return origin_ + basis(t_s) * solution();
}

PeriodicPortEstimate::Vec9 PeriodicPortEstimate::parameters() const {
  Vec9 x = solution();
  if (count_ > 0) x.head<3>() += origin_;
  return x;
}

PeriodicPortEstimate::Mat9 PeriodicPortEstimate::parameter_covariance() const {
  if (!ok()) return Mat9::Zero();
  const Mat9 inv = A_.ldlt().solve(Mat9::Identity());
  const double r = rms_residual_m();  // ok(): at least 5 lines, so 2N - 9 > 0
  const double s2 = std::max(sigma_perp_ * sigma_perp_, r * r * static_cast<double>(count_) / static_cast<double>(2 * count_ - 9));
  return s2 * inv;
}

Mat3 PeriodicPortEstimate::covariance(double t_s) const {
  const Eigen::Matrix<double, 3, 9> J = basis(t_s);
  return J * parameter_covariance() * J.transpose();
}

double PeriodicPortEstimate::rms_residual_m() const {
  if (count_ == 0 || !ok()) return 0.0;
  const Vec9 x = solution();
  const double J = x.dot(A_ * x) - 2.0 * b_.dot(x) + c_;
  return std::sqrt(std::max(J, 0.0) / static_cast<double>(count_));
}

}  // namespace otsimu::characterisation
