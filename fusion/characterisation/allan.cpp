#include "fusion/characterisation/allan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace otsimu::characterisation {
namespace {

void check_rates(std::span<const double> rate, double tau0_s, const char* fn) {
  if (!(tau0_s > 0.0) || !std::isfinite(tau0_s)) {
    throw std::invalid_argument(std::string(fn) + ": tau0_s must be finite and > 0; got " + std::to_string(tau0_s));
  }
  for (std::size_t i = 0; i < rate.size(); ++i) {
    if (!std::isfinite(rate[i])) {
      throw std::invalid_argument(std::string(fn) + ": rate[" + std::to_string(i) + "] is not finite");
    }
  }
}

// Phase series of the mean-removed rates (the Allan variance ignores a constant rate, and
// removing it keeps the running sum small so second differences keep their digits).
std::vector<double> phase_of(std::span<const double> rate, double tau0_s) {
  double mean = 0.0;
  for (const double y : rate) mean += y;
  mean /= static_cast<double>(rate.size());
  std::vector<double> x(rate.size() + 1);
  x[0] = 0.0;
  for (std::size_t i = 0; i < rate.size(); ++i) x[i + 1] = x[i] + (rate[i] - mean) * tau0_s;
  return x;
}

double adev_from_phase(const std::vector<double>& x, double tau0_s, std::int64_t m) {
  const std::size_t n_phase = x.size();
  const std::size_t mm = static_cast<std::size_t>(m);
  const std::size_t terms = n_phase - 2 * mm;
  double ss = 0.0;
  for (std::size_t j = 0; j < terms; ++j) {
    const double d = x[j + 2 * mm] - 2.0 * x[j + mm] + x[j];
    ss += d * d;
  }
  const double tau = static_cast<double>(m) * tau0_s;
  return std::sqrt(ss / (2.0 * tau * tau * static_cast<double>(terms)));
}

}  // namespace

double allan_deviation(std::span<const double> rate, std::int64_t m) {
  check_rates(rate, 1.0, "allan_deviation");
  const auto n = static_cast<std::int64_t>(rate.size());
  if (m < 1 || n / m < 2) {
    throw std::invalid_argument("allan_deviation: need 1 <= m <= N/2; got m = " + std::to_string(m) +
                                ", N = " + std::to_string(n));
  }
  const std::int64_t clusters = n / m;
  const std::size_t mm = static_cast<std::size_t>(m);
  double prev = 0.0, ss = 0.0;
  for (std::int64_t k = 0; k < clusters; ++k) {
    double sum = 0.0;
    for (std::size_t i = 0; i < mm; ++i) sum += rate[static_cast<std::size_t>(k) * mm + i];
    const double a = sum / static_cast<double>(m);
    if (k > 0) ss += (a - prev) * (a - prev);
    prev = a;
  }
  return std::sqrt(ss / (2.0 * static_cast<double>(clusters - 1)));
}

double overlapping_adev(std::span<const double> rate, double tau0_s, std::int64_t m) {
  check_rates(rate, tau0_s, "overlapping_adev");
  const auto n = static_cast<std::int64_t>(rate.size());
  if (m < 1 || 2 * m > n) {
    throw std::invalid_argument("overlapping_adev: need 1 <= m <= N/2; got m = " + std::to_string(m) +
                                ", N = " + std::to_string(n));
  }
  return adev_from_phase(phase_of(rate, tau0_s), tau0_s, m);
}

std::vector<std::int64_t> log_spaced_cluster_sizes(std::int64_t max_m, int points_per_decade) {
  if (points_per_decade < 1) {
    throw std::invalid_argument("log_spaced_cluster_sizes: points_per_decade must be >= 1; got " +
                                std::to_string(points_per_decade));
  }
  std::vector<std::int64_t> ms;
  for (int k = 0;; ++k) {
    const double v = std::pow(10.0, static_cast<double>(k) / points_per_decade);
    const auto m = static_cast<std::int64_t>(std::llround(v));
    if (m > max_m) break;
    if (ms.empty() || m != ms.back()) ms.push_back(m);
  }
  return ms;
}

std::vector<AllanPoint> overlapping_adev_curve(std::span<const double> rate, double tau0_s,
                                               const AllanOptions& options) {
  check_rates(rate, tau0_s, "overlapping_adev_curve");
  const auto n = static_cast<std::int64_t>(rate.size());
  if (n < 2) throw std::invalid_argument("overlapping_adev_curve: need >= 2 samples; got " + std::to_string(n));
  if (!(options.max_cluster_fraction > 0.0) || !(options.max_cluster_fraction <= 0.5)) {
    throw std::invalid_argument("overlapping_adev_curve: max_cluster_fraction must be in (0, 0.5]; got " +
                                std::to_string(options.max_cluster_fraction));
  }
  const std::int64_t max_m =
      std::max<std::int64_t>(1, std::min<std::int64_t>(n / 2, static_cast<std::int64_t>(options.max_cluster_fraction * static_cast<double>(n))));
  const std::vector<double> x = phase_of(rate, tau0_s);
  std::vector<AllanPoint> curve;
  for (const std::int64_t m : log_spaced_cluster_sizes(max_m, options.points_per_decade)) {
    AllanPoint p;
    p.m = m;
    p.tau_s = static_cast<double>(m) * tau0_s;
    p.adev = adev_from_phase(x, tau0_s, m);
    p.terms = n - 2 * m + 1;
    const double clusters = static_cast<double>(n) / static_cast<double>(m);
    p.rel_error = clusters > 1.0 ? 1.0 / std::sqrt(2.0 * (clusters - 1.0)) : std::numeric_limits<double>::infinity();
    curve.push_back(p);
  }
  return curve;
}

AllanNoiseFit fit_allan_noise(std::span<const AllanPoint> curve, const AllanFitOptions& options) {
  // Basis of sigma^2(tau): Q^2 * 3/tau^2, N^2 * 1/tau, B^2 * 2ln2/pi, K^2 * tau/3.
  const bool enabled[4] = {options.fit_quantisation, options.fit_white, options.fit_bias_instability,
                           options.fit_random_walk};
  const auto basis = [](int k, double tau) {
    switch (k) {
      case 0: return 3.0 / (tau * tau);
      case 1: return 1.0 / tau;
      case 2: return 2.0 * std::log(2.0) / 3.14159265358979323846;
      default: return tau / 3.0;
    }
  };
  std::vector<const AllanPoint*> pts;
  for (const AllanPoint& p : curve) {
    if (p.tau_s >= options.min_tau_s && p.tau_s <= options.max_tau_s && p.rel_error <= options.max_rel_error &&
        p.adev > 0.0 && std::isfinite(p.adev)) {
      pts.push_back(&p);
    }
  }
  const int n_enabled = static_cast<int>(std::count(std::begin(enabled), std::end(enabled), true));
  if (n_enabled == 0) throw std::invalid_argument("fit_allan_noise: no term enabled");
  if (static_cast<int>(pts.size()) < n_enabled) {
    const bool all_zero = !curve.empty() && std::all_of(curve.begin(), curve.end(), [](const AllanPoint& p) {
      return p.adev == 0.0;
    });
    if (all_zero)
      throw std::invalid_argument("fit_allan_noise: the data are constant (every Allan deviation is 0): "
                                  "a stuck or coarsely quantised sensor, or the wrong column?");
    throw std::invalid_argument("fit_allan_noise: " + std::to_string(pts.size()) + " usable points for " +
                                std::to_string(n_enabled) + " terms (points need tau in the fit range, "
                                "enough clusters and a deviation > 0)");
  }

  // Try every subset of the enabled terms; keep the best one whose coefficients are all >= 0.
  double best_cost = std::numeric_limits<double>::infinity();
  double best_coef[4] = {0, 0, 0, 0};
  for (int mask = 1; mask < 16; ++mask) {
    int idx[4];
    int k = 0;
    bool ok = true;
    for (int t = 0; t < 4; ++t) {
      if (!(mask & (1 << t))) continue;
      if (!enabled[t]) ok = false;
      idx[k++] = t;
    }
    if (!ok) continue;
    Eigen::MatrixXd A(static_cast<Eigen::Index>(pts.size()), k);
    Eigen::VectorXd b(static_cast<Eigen::Index>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double var = pts[i]->adev * pts[i]->adev;
      // Row scaled by 1 / (sigma^2 * rel_error): a relative-error least squares.
      const double w = 1.0 / (var * std::max(pts[i]->rel_error, 1e-12));
      for (int j = 0; j < k; ++j) A(static_cast<Eigen::Index>(i), j) = basis(idx[j], pts[i]->tau_s) * w;
      b(static_cast<Eigen::Index>(i)) = var * w;
    }
    const Eigen::VectorXd c = (A.transpose() * A).ldlt().solve(A.transpose() * b);
    if (!c.allFinite() || (c.array() < 0.0).any()) continue;
    const double cost = (A * c - b).squaredNorm();
    if (cost < best_cost) {
      best_cost = cost;
      for (double& v : best_coef) v = 0.0;
      for (int j = 0; j < k; ++j) best_coef[idx[j]] = c(j);
    }
  }
  AllanNoiseFit fit;
  fit.quantisation = std::sqrt(best_coef[0]);
  fit.white_density = std::sqrt(best_coef[1]);
  fit.bias_instability = std::sqrt(best_coef[2]);
  fit.random_walk = std::sqrt(best_coef[3]);
  fit.points_used = static_cast<int>(pts.size());
  return fit;
}

}  // namespace otsimu::characterisation
