#include "fusion/characterisation/disagreement.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include "fusion/so3.hpp"

namespace otsimu::characterisation {
namespace {

constexpr int kTerms = 4;  // 2 s^2, 2 sigma_c^2, N^2, sigma_b^2
using Vec4 = Eigen::Matrix<double, kTerms, 1>;
using Mat4 = Eigen::Matrix<double, kTerms, kTerms>;

struct Frame {
  TimeNs t;
  Quat q;
};

// The increments' frames in time order, each once.
std::vector<Frame> frames_of(std::span<const calib::OrientationIncrement> inc) {
  std::vector<Frame> f;
  for (const calib::OrientationIncrement& k : inc) {
    if (f.empty() || f.back().t != k.t0_ns) f.push_back({k.t0_ns, k.q0_OM});
    f.push_back({k.t1_ns, k.q1_OM});
  }
  std::sort(f.begin(), f.end(), [](const Frame& x, const Frame& y) { return x.t < y.t; });
  f.erase(std::unique(f.begin(), f.end(), [](const Frame& x, const Frame& y) { return x.t == y.t; }), f.end());
  return f;
}

// x - 1 + e^-x, which loses its digits for small x: there its series x^2/2 - x^3/6 + x^4/24.
double integrated_gm(double x) { return x < 1e-3 ? x * x * (0.5 - x / 6.0 + x * x / 24.0) : x - 1.0 + std::exp(-x); }

// The model's linear terms at T for given correlation times.
Vec4 basis(double T, double tau_c, double tau_b) {
  Vec4 b;
  b << 1.0, -std::expm1(-T / tau_c), T, 2.0 * tau_b * tau_b * integrated_gm(T / tau_b);
  return b;
}

struct Solve {
  Vec4 p = Vec4::Zero();
  Mat4 cov = Mat4::Zero();  // of the free parameters (0 for those held at 0)
  double cost = std::numeric_limits<double>::infinity();
};

// Non-negative weighted least squares by enumeration of the 15 non-empty subsets of the terms (the
// best feasible one): small enough to enumerate, and exact.
Solve nnls(const std::vector<Vec4>& X, const std::vector<double>& y, const std::vector<double>& w, int allowed) {
  Mat4 A = Mat4::Zero();
  Vec4 b = Vec4::Zero();
  for (std::size_t i = 0; i < X.size(); ++i) {
    A += w[i] * X[i] * X[i].transpose();
    b += w[i] * X[i] * y[i];
  }
  Solve best;
  for (int mask = 1; mask < (1 << kTerms); ++mask) {
    if ((mask & ~allowed) != 0) continue;
    std::array<int, kTerms> idx{};
    int k = 0;
    for (int j = 0; j < kTerms; ++j)
      if (mask & (1 << j)) idx[static_cast<std::size_t>(k++)] = j;
    Eigen::MatrixXd As(k, k);
    Eigen::VectorXd bs(k);
    for (int r = 0; r < k; ++r) {
      bs(r) = b(idx[static_cast<std::size_t>(r)]);
      for (int c = 0; c < k; ++c) As(r, c) = A(idx[static_cast<std::size_t>(r)], idx[static_cast<std::size_t>(c)]);
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(As);
    if (!lu.isInvertible()) continue;
    const Eigen::VectorXd s = lu.solve(bs);
    if ((s.array() < 0).any()) continue;
    Vec4 p = Vec4::Zero();
    for (int r = 0; r < k; ++r) p(idx[static_cast<std::size_t>(r)]) = s(r);
    double cost = 0;
    for (std::size_t i = 0; i < X.size(); ++i) cost += w[i] * std::pow(X[i].dot(p) - y[i], 2);
    if (cost < best.cost) {
      best.cost = cost;
      best.p = p;
      best.cov.setZero();
      const Eigen::MatrixXd C = lu.inverse();
      for (int r = 0; r < k; ++r)
        for (int c = 0; c < k; ++c) best.cov(idx[static_cast<std::size_t>(r)], idx[static_cast<std::size_t>(c)]) = C(r, c);
    }
  }
  return best;
}

std::vector<double> log_grid(double lo, double hi, int n) {
  std::vector<double> g;
  for (int k = 0; k < n; ++k) g.push_back(lo * std::pow(hi / lo, k / (n - 1.0)));
  return g;
}

// sqrt of a non-negative coefficient c with variance v, and its 1 sigma (c = 0: the bound sqrt(sqrt v)).
std::pair<double, double> root(double c, double v) {
  const double r = std::sqrt(std::max(c, 0.0));
  return {r, r > 0 ? std::sqrt(v) / (2.0 * r) : std::sqrt(std::sqrt(v))};
}

}  // namespace

double DisagreementModel::operator()(double T) const {
  Vec4 p;
  p << 2.0 * ots_white_rad * ots_white_rad, 2.0 * ots_correlated_rad * ots_correlated_rad,
      gyro_white_density * gyro_white_density, gyro_bias_rad_s * gyro_bias_rad_s;
  // A term of zero sigma has no correlation time to speak of (0 when left out of a fit).
  return basis(T, ots_tau_s > 0 ? ots_tau_s : 1.0, gyro_bias_tau_s > 0 ? gyro_bias_tau_s : 1.0).dot(p);
}

namespace {

// The measured structure function: f.lag_s, var_rad2, independent.
void measure_structure(DisagreementFit& f, const calib::GyroIntegral& gyro,
                       std::span<const calib::OrientationIncrement> inc, double offset_s, const Mat3& G,
                       const Vec3& bias, const DisagreementOptions& o) {
  const TimeNs d = s_to_ns(offset_s);
  const std::vector<Frame> frames = frames_of(inc);
  if (frames.size() < 2) throw std::invalid_argument("no OTS frames to compare the gyro with");
  // The frame period: the median increment; frames sit on its grid (a missing frame is a gap in
  // it, not a break: an interval needs only the frames at its two ends).
  std::vector<double> dts;
  for (const calib::OrientationIncrement& k : inc) dts.push_back(ns_to_s(k.t1_ns - k.t0_ns));
  std::nth_element(dts.begin(), dts.begin() + static_cast<std::ptrdiff_t>(dts.size() / 2), dts.end());
  const double period = dts[dts.size() / 2];
  const double span = ns_to_s(frames.back().t - frames.front().t);
  const double max_lag = std::min(o.max_lag_s, span / 8.0);
  std::vector<long long> slot(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i)
    slot[i] = std::llround(ns_to_s(frames[i].t - frames.front().t) / period);

  for (long long L = 1; static_cast<double>(L) * period <= max_lag * (1 + 1e-9); L *= 2) {
    const long long stride = std::max<long long>(1, L / 4);
    std::vector<double> r2;
    double Tsum = 0;
    std::size_t j = 0;
    long long next = slot.front();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      if (slot[i] < next) continue;  // overlapping intervals every `stride` slots
      next = slot[i] + stride;
      while (j < frames.size() && slot[j] < slot[i] + L) ++j;
      if (j >= frames.size()) break;
      if (slot[j] != slot[i] + L) continue;  // the far end is missing
      Quat dq;
      if (!gyro.rotation(frames[i].t + d, frames[j].t + d, G, bias, dq)) continue;
      r2.push_back(so3::log(dq.conjugate() * (frames[i].q.conjugate() * frames[j].q)).squaredNorm());
      Tsum += ns_to_s(frames[j].t - frames[i].t);
    }
    // Intervals that share no time: those found, times the stride, over the length.
    const double independent = static_cast<double>(r2.size()) * static_cast<double>(stride) / static_cast<double>(L);
    if (r2.size() < o.min_intervals || independent < 3.0) continue;
    auto mid = r2.begin() + static_cast<std::ptrdiff_t>(r2.size() / 2);
    std::nth_element(r2.begin(), mid, r2.end());
    f.lag_s.push_back(Tsum / static_cast<double>(r2.size()));
    f.var_rad2.push_back(*mid / 2.366);
    f.independent.push_back(independent);
  }
  if (f.lag_s.size() < 6) {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "the disagreement of gyro and OTS needs 6 interval lengths (1 to 32 frames), so a motion of at least "
                  "%.0f s; this one has %.1f s",
                  std::ceil(8 * 32 * period), span);
    throw std::invalid_argument(msg);
  }
}

}  // namespace

DisagreementFit fit_disagreement(const calib::GyroIntegral& gyro, std::span<const calib::OrientationIncrement> inc,
                                 double offset_s, const Mat3& G, const Vec3& bias, const DisagreementOptions& o) {
  DisagreementFit f;
  measure_structure(f, gyro, inc, offset_s, G, bias, o);
  // Weights: a variance from n independent Gaussian values has relative sd sqrt(2/n), the median
  // estimator's 1.65 times that (its efficiency 37 %).
  std::vector<double> w;
  for (std::size_t i = 0; i < f.lag_s.size(); ++i)
    w.push_back(f.independent[i] / (2.0 * 1.65 * 1.65 * f.var_rad2[i] * f.var_rad2[i]));
  // The OTS's term must level off inside the measured intervals to be told from the gyro's (for
  // T << tau_c it grows as T, as a white gyro noise does): tau_c at most a fifth of the longest.
  const double max_tc = std::max(2.0 * o.min_ots_tau_s, std::min(o.max_ots_tau_s, f.lag_s.back() / 5.0));
  const auto tc = log_grid(o.min_ots_tau_s, max_tc, o.tau_grid);
  const auto tb = log_grid(o.min_bias_tau_s, o.max_bias_tau_s, o.tau_grid);
  // Nested models, each over its grid: the white terms alone, + the OTS's Gauss-Markov term, + the
  // gyro's, + both. A term joins when it lowers the cost by more than the 95 % point of
  // chi-square(2) (its sigma and tau), scaled by the fullest model's chi-square per degree of
  // freedom when above 1; forward, the larger gain first. Without that a white gyro noise and a
  // bias decorrelating within the intervals fit the same and the least cost picks one by chance.
  constexpr int kWhite = 0b0101, kOts = 0b0010, kGyro = 0b1000;
  struct Class {
    Solve best;
    std::size_t bi = 0, bj = 0;
    std::vector<double> cost;  // over the (tc, tb) grid; terms the class lacks ignore their tau
  };
  const auto run_class = [&](int allowed) {
    Class c;
    const std::size_t ni = (allowed & kOts) ? tc.size() : 1, nj = (allowed & kGyro) ? tb.size() : 1;
    c.cost.assign(tc.size() * tb.size(), std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < ni; ++i)
      for (std::size_t j = 0; j < nj; ++j) {
        std::vector<Vec4> X;
        for (double T : f.lag_s) X.push_back(basis(T, tc[i], tb[j]));
        const Solve sol = nnls(X, f.var_rad2, w, allowed);
        c.cost[i * tb.size() + j] = sol.cost;
        if (sol.cost < c.best.cost) {
          c.best = sol;
          c.bi = i;
          c.bj = j;
        }
      }
    return c;
  };
  const Class white = run_class(kWhite), with_ots = run_class(kWhite | kOts), with_gyro = run_class(kWhite | kGyro),
              both = run_class(kWhite | kOts | kGyro);
  const double dof = std::max(1.0, static_cast<double>(f.lag_s.size()) - 6.0);
  const double scale = std::max(1.0, both.best.cost / dof);
  const double gain = 5.991 * scale;
  const Class* chosen = &white;
  int terms = kWhite;
  const double g_ots = white.best.cost - with_ots.best.cost, g_gyro = white.best.cost - with_gyro.best.cost;
  if (std::max(g_ots, g_gyro) > gain) {
    chosen = g_ots >= g_gyro ? &with_ots : &with_gyro;
    terms |= g_ots >= g_gyro ? kOts : kGyro;
    if (chosen->best.cost - both.best.cost > gain) {
      chosen = &both;
      terms |= kOts | kGyro;
    }
  }
  const Solve& best = chosen->best;
  f.chi2_per_dof = best.cost / std::max(1.0, static_cast<double>(f.lag_s.size()) - 2.0 -
                                                  ((terms & kOts) ? 2.0 : 0.0) - ((terms & kGyro) ? 2.0 : 0.0));
  const Mat4 C = best.cov * std::max(1.0, f.chi2_per_dof);
  auto [s, ss] = root(best.p(0) / 2.0, C(0, 0) / 4.0);
  f.ots_white_rad = s;
  f.ots_white_sigma_rad = ss;
  std::tie(f.gyro_white_density, f.gyro_white_density_sigma) = root(best.p(2), C(2, 2));
  // The correlated terms: sigma, and tau's profile range within the chosen class.
  const auto gm = [&](GaussMarkovFit& g, int term, int bit, double coef_scale, const std::vector<double>& grid,
                      std::size_t at, bool ots) {
    if (!(terms & bit)) return;  // not in the model: sigma 0, unresolved
    std::tie(g.sigma, g.sigma_sigma) = root(best.p(term) * coef_scale, C(term, term) * coef_scale * coef_scale);
    g.tau_s = g.tau_lo_s = g.tau_hi_s = grid[at];
    for (std::size_t i = 0; i < tc.size(); ++i)
      for (std::size_t j = 0; j < tb.size(); ++j)
        if (chosen->cost[i * tb.size() + j] <= best.cost + scale) {
          const double t = ots ? tc[i] : tb[j];
          g.tau_lo_s = std::min(g.tau_lo_s, t);
          g.tau_hi_s = std::max(g.tau_hi_s, t);
        }
    // The OTS's tau must sit inside its grid (at its lower end the term is white noise, at its
    // upper end it has not levelled off); the gyro's may sit at its lower end (a bias
    // decorrelating within that time), not at its upper end (a constant bias: the mean removes it).
    g.resolved = best.p(term) > 2.0 * std::sqrt(C(term, term)) && (!ots || at > 0) && at + 1 < grid.size();
  };
  gm(f.ots_correlated, 1, kOts, 0.5, tc, chosen->bi, true);
  gm(f.gyro_bias, 3, kGyro, 1.0, tb, chosen->bj, false);
  const DisagreementModel m{f.ots_white_rad,        f.ots_correlated.sigma, f.ots_correlated.tau_s,
                            f.gyro_white_density, f.gyro_bias.sigma,      f.gyro_bias.tau_s};
  for (double T : f.lag_s) f.model_rad2.push_back(m(T));
  return f;
}

}  // namespace otsimu::characterisation
