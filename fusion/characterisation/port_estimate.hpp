#pragma once
// The trocar port as the point closest to every shaft line seen (issue 17): while the OTS sees the
// marker, each pose gives the shaft's line {p_i + lambda d_i} in O (a point on the shaft and its
// unit direction); the port x minimises
//   J(x) = sum_i |(I - d_i d_i^T)(x - p_i)|^2,
// whose normal equations A x = b, A = sum_i (I - d_i d_i^T), b = sum_i (I - d_i d_i^T) p_i, are
// accumulated recursively (about the first line's point, for precision) (one 3x3 and one 3-vector per line: no heap, no history). With isotropic
// perpendicular noise sigma_perp on each line (the OTS's position and orientation error at the port,
// sigma_perp^2 ~ sigma_p^2 + (sigma_theta * lever)^2) the covariance is sigma_perp^2 A^-1. The lines
// must not all be parallel: A's smallest eigenvalue over its largest (condition()) tells how far they
// spread; a set of parallel lines leaves the port free along them (ok() false).
//
// The same least squares as `otsimu pivot` (fusion/characterisation/pivot.hpp), which also solves
// for the tip offset; here the shaft line in the marker frame is known, so only the port is fitted.
#include <cstdint>

#include <Eigen/Core>

#include "fusion/types.hpp"

namespace otsimu::characterisation {

class PortEstimate {
 public:
  // sigma_perp: per-line perpendicular noise, 1 sigma per axis [m]; min_condition: the smallest
  // eigenvalue of A over its largest below which the estimate is not ok() (lines too close to
  // parallel; sin^2 of the spread angle, roughly).
  PortEstimate(double sigma_perp_m = 0.3e-3, double min_condition = 1e-3);

  // One shaft line: a point on it and its direction (normalised here; a zero direction is ignored).
  void add_line(const Vec3& p_O, const Vec3& d_O);
  void reset();

  std::int64_t count() const { return count_; }
  // lambda_min(A) / lambda_max(A) (0 before three non-parallel lines).
  double condition() const;
  bool ok() const { return count_ >= 2 && condition() >= min_condition_; }
  // The least-squares port [m]; the pseudo-inverse's solution while !ok() (zero before any line).
  Vec3 port() const;
  // s^2 A^-1 [m^2], s^2 the larger of sigma_perp^2 and the lines' own residual variance
  // J_min / (2N - 3) (2 components per line, 3 unknowns): a port that moved while the lines were
  // taken (breathing) or a shaft off its model widens it, as the pivot fit's residual does.
  // Pseudo-inverse while !ok(): understated along the free direction.
  Mat3 covariance() const;
  // RMS perpendicular distance of the lines from port() [m], from the accumulated sums.
  double rms_residual_m() const;
  const Mat3& normal_matrix() const { return A_; }

 private:
  double sigma_perp_, min_condition_;
  Mat3 A_ = Mat3::Zero();
  Vec3 b_ = Vec3::Zero();
  Vec3 origin_ = Vec3::Zero();  // the first line's point: A, b and c are about it
  double c_ = 0.0;  // sum_i q_i^T (I - d_i d_i^T) q_i (q_i = p_i - origin), for the residual
  std::int64_t count_ = 0;
};

// The breathing port: the same least squares with the port moving periodically at a known angular
// frequency w (the patient's breathing),
//   c(t) = c0 + a_s sin(w tau) + a_c cos(w tau),   tau = t - t_first (the first line's time),
// nine unknowns x = (c0, a_s, a_c). A line at t adds J^T P J and J^T P q to the normal equations
// A x = b, J = [I, sin(w tau) I, cos(w tau) I], P the projector across the line, q its point
// (about the first line's point, as above). Telling the port's motion from its position needs the
// lines to spread in direction at every phase of the cycle: the instrument pivoting over more than
// a period. The covariance is s^2 A^-1 with s^2 the larger of sigma_perp^2 and the residual
// variance J_min / (2N - 9).
class PeriodicPortEstimate {
 public:
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  using Mat9 = Eigen::Matrix<double, 9, 9>;

  PeriodicPortEstimate(double omega_rad_s = 1.0, double sigma_perp_m = 0.3e-3, double min_condition = 1e-3);

  void add_line(double t_s, const Vec3& p_O, const Vec3& d_O);
  void reset();

  std::int64_t count() const { return count_; }
  // lambda_min(A) / lambda_max(A) of the 9 x 9 normal matrix (0 before 9 unknowns are seen).
  double condition() const;
  bool ok() const { return count_ >= 5 && condition() >= min_condition_; }
  // The port and the covariance of its error at time t [m, m^2]; while !ok(), the first line's
  // point and zero (no solution is attempted: unlike the fixed port's, the 9 x 9 system has no
  // useful pseudo-inverse before the lines spread over the cycle).
  Vec3 port(double t_s) const;
  Mat3 covariance(double t_s) const;
  double rms_residual_m() const;  // RMS perpendicular distance of the lines from c(t)
  // (c0, a_s, a_c) in O and their covariance (zero while !ok()); the phase w (t - t_first) of a time.
  Vec9 parameters() const;
  Mat9 parameter_covariance() const;
  double phase(double t_s) const { return omega_ * (t_s - t_first_); }

 private:
  Eigen::Matrix<double, 3, 9> basis(double t_s) const;
  Vec9 solution() const;  // x (about origin_)

  double omega_, sigma_perp_, min_condition_;
  Mat9 A_ = Mat9::Zero();
  Vec9 b_ = Vec9::Zero();
  double c_ = 0.0;
  Vec3 origin_ = Vec3::Zero();
  double t_first_ = 0.0;
  std::int64_t count_ = 0;
};

}  // namespace otsimu::characterisation
