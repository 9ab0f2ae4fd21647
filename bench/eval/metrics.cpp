#include "bench/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "fusion/filters/chi2.hpp"
#include "fusion/so3.hpp"

namespace otsimu::metrics {

double orientation_error_rad(const Quat& q_true, const Quat& q_est) {
  return so3::angle_between(q_true, q_est);
}

double tip_error_m(const Quat& q_true, const Quat& q_est, const Vec3& tip_dir_M, double length_m) {
  const Vec3 l = tip_dir_M.normalized() * length_m;
  return (q_true * l - q_est * l).norm();
}

double least_squares_slope(std::span<const double> t_s, std::span<const double> e) {
  if (t_s.size() != e.size()) throw std::invalid_argument("least_squares_slope: size mismatch");
  const std::size_t n = t_s.size();
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  double mt = 0, me = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mt += t_s[i];
    me += e[i];
  }
  mt /= static_cast<double>(n);
  me /= static_cast<double>(n);
  double stt = 0, ste = 0;
  for (std::size_t i = 0; i < n; ++i) {
    stt += (t_s[i] - mt) * (t_s[i] - mt);
    ste += (t_s[i] - mt) * (e[i] - me);
  }
  if (stt <= 0) return std::numeric_limits<double>::quiet_NaN();
  return ste / stt;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return v[lo] + frac * (v[hi] - v[lo]);
}

Stats summarise(std::vector<double> v) {
  Stats s;
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  s.count = v.size();
  if (v.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.mean = s.rms = s.median = s.p95 = s.min = s.max = s.stddev = nan;
    return s;
  }
  double sum = 0, sq = 0;
  for (double x : v) {
    sum += x;
    sq += x * x;
  }
  const double n = static_cast<double>(v.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sq / n);
  double var = 0;
  for (double x : v) var += (x - s.mean) * (x - s.mean);
  s.stddev = v.size() > 1 ? std::sqrt(var / (n - 1)) : 0.0;
  s.median = percentile(v, 50);
  s.p95 = percentile(v, 95);
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}

double chi_square_quantile(int dof, double probability) {
  if (dof <= 0) throw std::invalid_argument("chi_square_quantile: dof must be > 0");
  if (!(probability > 0 && probability < 1))
    throw std::invalid_argument("chi_square_quantile: probability must be in (0, 1)");
  // One home for the distribution: the filters' gate uses the same function.
  return chi2_quantile(probability, dof);
}

Band chi_square_mean_band(int dof, std::size_t count, double probability) {
  if (count == 0) throw std::invalid_argument("chi_square_mean_band: count must be > 0");
  const int total = dof * static_cast<int>(count);
  const double tail = 0.5 * (1.0 - probability);
  const double n = static_cast<double>(count);
  return {chi_square_quantile(total, tail) / n, chi_square_quantile(total, 1.0 - tail) / n};
}

double bias_estimation_floor(double ots_sigma_rad, double ots_period_s, double gyro_noise_density,
                             double duration_s, double gyro_random_walk) {
  if (!(ots_sigma_rad > 0) || !(ots_period_s > 0) || !(duration_s > 0))
    throw std::invalid_argument("bias_estimation_floor: sigma, period and duration must be > 0");
  // State x = [angle; bias], angle_k+1 = angle_k + dt * bias + w_k (gyro white noise, variance
  // q dt), bias a random walk; OTS measures the angle with variance r. With no prior, the first two
  // frames determine the state exactly: angle = z1, bias = (z1 - z0) / dt, whose error covariance
  // follows from the noises. From there the ordinary Kalman recursion is the optimal linear filter.
  using M2 = Eigen::Matrix2d;
  const double dt = ots_period_s;
  const double q = gyro_noise_density * gyro_noise_density * dt;
  const double qb = gyro_random_walk * gyro_random_walk * dt;
  const double r = ots_sigma_rad * ots_sigma_rad;
  M2 F;
  F << 1, dt, 0, 1;
  M2 Q;
  Q << q + qb * dt * dt / 3.0, qb * dt / 2.0, qb * dt / 2.0, qb;
  M2 P;
  P << r, r / dt, r / dt, (q + 2.0 * r) / (dt * dt);
  const long frames = std::lround(duration_s / dt) + 1;
  for (long k = 2; k < frames; ++k) {
    P = F * P * F.transpose() + Q;
    // Eq. (3)-(4) analogue with H = [1 0]: scalar innovation.
    const double s = P(0, 0) + r;
    const Eigen::Vector2d K = P.col(0) / s;
    P = P - K * P.row(0);
    P = 0.5 * (P + P.transpose()).eval();
  }
  return std::sqrt(P(1, 1));
}

}  // namespace otsimu::metrics
