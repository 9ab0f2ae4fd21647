#include "fusion/calibration/motion_calibration.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "fusion/so3.hpp"

namespace otsimu::calib {
namespace {

using Mat4 = Eigen::Matrix4d;
using Mat43 = Eigen::Matrix<double, 4, 3>;
using Vec4 = Eigen::Vector4d;

TimeNs offset_ns(double s) { return s_to_ns(s); }

// The normal equations of y_k = G g_k + c dt_k for one trial offset.
struct Normal {
  Mat4 A = Mat4::Zero();
  Mat43 B = Mat43::Zero();
  Vec3 yy = Vec3::Zero();  // per-axis sum of y^2
  std::size_t n = 0;

  void add(const Vec3& g, double dt, const Vec3& y) {
    const Vec4 x(g.x(), g.y(), g.z(), dt);
    A.selfadjointView<Eigen::Lower>().rankUpdate(x);
    B.noalias() += x * y.transpose();
    yy += y.cwiseAbs2();
    ++n;
  }
  // Theta (4x3): rows 0-2 = G^T, row 3 = c^T. Per-axis residual sums of squares in ssr.
  bool solve(Mat43& theta, Vec3& ssr) const {
    if (n < 8) return false;
    const Mat4 full = A.selfadjointView<Eigen::Lower>();
    const Eigen::LDLT<Mat4> ldlt(full);
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-14)) return false;
    theta = ldlt.solve(B);
    for (int i = 0; i < 3; ++i) ssr(i) = std::max(0.0, yy(i) - B.col(i).dot(theta.col(i)));
    return true;
  }
};

Normal normal_at(const GyroIntegral& gyro, std::span<const OrientationIncrement> inc, double offset_s) {
  Normal ne;
  const TimeNs d = offset_ns(offset_s);
  Vec3 g;
  for (const OrientationIncrement& k : inc) {
    if (!gyro.integral(k.t0_ns + d, k.t1_ns + d, g)) continue;
    ne.add(g, ns_to_s(k.t1_ns - k.t0_ns), k.dtheta_M);
  }
  return ne;
}

// SSR per increment used (comparable across offsets that drop a few increments at the edges).
double ssr_at(const GyroIntegral& gyro, std::span<const OrientationIncrement> inc, double offset_s, std::size_t* n = nullptr) {
  const Normal ne = normal_at(gyro, inc, offset_s);
  Mat43 theta;
  Vec3 ssr;
  if (!ne.solve(theta, ssr)) return std::numeric_limits<double>::infinity();
  if (n) *n = ne.n;
  return ssr.sum() / static_cast<double>(ne.n);
}

struct GridMin {
  double x = 0, f = std::numeric_limits<double>::infinity();
  std::size_t index = 0;
};

// Minimum of f over [lo, hi] in steps of `step`, refined by a parabola through the three grid
// points around it; `curvature` gets f'' there (0 when the parabola is not convex).
template <class F>
GridMin grid_minimum(F&& f, double lo, double hi, double step, double* curvature = nullptr, bool* at_edge = nullptr) {
  const int n = std::max(3, static_cast<int>(std::floor((hi - lo) / step + 0.5)) + 1);
  std::vector<double> xs(static_cast<std::size_t>(n)), fs(static_cast<std::size_t>(n));
  GridMin best;
  for (int i = 0; i < n; ++i) {
    xs[static_cast<std::size_t>(i)] = lo + step * i;
    fs[static_cast<std::size_t>(i)] = f(xs[static_cast<std::size_t>(i)]);
    if (fs[static_cast<std::size_t>(i)] < best.f) {
      best.f = fs[static_cast<std::size_t>(i)];
      best.x = xs[static_cast<std::size_t>(i)];
      best.index = static_cast<std::size_t>(i);
    }
  }
  if (at_edge) *at_edge = best.index == 0 || best.index + 1 == static_cast<std::size_t>(n);
  if (curvature) *curvature = 0.0;
  if (best.index > 0 && best.index + 1 < static_cast<std::size_t>(n)) {
    const double fm = fs[best.index - 1], f0 = fs[best.index], fp = fs[best.index + 1];
    const double c2 = (fp - 2 * f0 + fm) / (step * step);  // f''
    if (c2 > 0 && std::isfinite(c2)) {
      const double shift = -(fp - fm) / (2 * step) / c2;
      best.x += std::clamp(shift, -step, step);
      best.f = f0 - 0.5 * c2 * shift * shift;
      if (curvature) *curvature = c2;
    }
  }
  return best;
}

}  // namespace

std::vector<OrientationIncrement> orientation_increments(std::span<const OtsSample> frames, TimeNs max_gap_ns,
                                                         std::span<const std::pair<TimeNs, TimeNs>> spans) {
  const auto inside = [&](TimeNs t) {
    if (spans.empty()) return true;
    for (const auto& [a, b] : spans)
      if (t >= a && t <= b) return true;
    return false;
  };
  std::vector<OrientationIncrement> out;
  const OtsSample* prev = nullptr;
  for (const OtsSample& f : frames) {
    if (!f.visible) continue;
    if (prev && f.t_ns > prev->t_ns && f.t_ns - prev->t_ns <= max_gap_ns && inside(prev->t_ns) && inside(f.t_ns)) {
      OrientationIncrement k;
      k.t0_ns = prev->t_ns;
      k.t1_ns = f.t_ns;
      k.q0_OM = prev->q_OM;
      k.q1_OM = f.q_OM;
      k.dtheta_M = so3::log(prev->q_OM.conjugate() * f.q_OM);
      out.push_back(k);
    }
    prev = &f;
  }
  return out;
}

GyroIntegral::GyroIntegral(std::vector<TimeNs> t_ns, std::vector<Vec3> rate) : t_(std::move(t_ns)), rate_(std::move(rate)) {
  if (t_.size() != rate_.size() || t_.size() < 2) throw std::invalid_argument("GyroIntegral: needs >= 2 samples, one rate each");
  cum_.resize(t_.size());
  cum_[0] = Vec3::Zero();
  for (std::size_t i = 1; i < t_.size(); ++i) {
    if (!(t_[i] > t_[i - 1])) throw std::invalid_argument("GyroIntegral: timestamps must increase");
    cum_[i] = cum_[i - 1] + rate_[i] * ns_to_s(t_[i] - t_[i - 1]);
  }
}

Vec3 GyroIntegral::cumulative(TimeNs t) const {
  // First sample at or after t: the piece (t_[i-1], t_[i]] holds rate_[i].
  const auto it = std::lower_bound(t_.begin(), t_.end(), t);
  const auto i = static_cast<std::size_t>(it - t_.begin());
  if (i == 0) return cum_[0];
  return cum_[i - 1] + rate_[i] * ns_to_s(t - t_[i - 1]);
}

bool GyroIntegral::integral(TimeNs a, TimeNs b, Vec3& out) const {
  if (a < t_.front() || b > t_.back() || b < a) return false;
  out = cumulative(b) - cumulative(a);
  return true;
}

bool GyroIntegral::rotation(TimeNs a, TimeNs b, const Mat3& G, const Vec3& bias, Quat& out) const {
  if (a < t_.front() || b > t_.back() || b < a) return false;
  out = Quat::Identity();
  auto i = static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), a) - t_.begin());
  TimeNs from = a;
  while (from < b && i < t_.size()) {
    const TimeNs to = std::min(t_[i], b);
    out = out * so3::exp_quat(G * (rate_[i] - bias) * ns_to_s(to - from));
    from = to;
    ++i;
  }
  out.normalize();
  return true;
}

void polar_decomposition(const Mat3& G, Mat3& R, Mat3& U) {
  const Eigen::JacobiSVD<Mat3> svd(G, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 W = svd.matrixU();
  Mat3 V = svd.matrixV();
  Vec3 s = svd.singularValues();
  if ((W * V.transpose()).determinant() < 0) {  // keep R proper: flip the weakest direction
    W.col(2) = -W.col(2);
    s(2) = -s(2);
  }
  R = W * V.transpose();
  U = V * s.asDiagonal() * V.transpose();
}

TimeOffsetEstimate estimate_time_offset(const GyroIntegral& gyro, std::span<const OrientationIncrement> inc,
                                        const MotionCalibrationOptions& o) {
  if (inc.size() < 20) throw std::invalid_argument("time offset: fewer than 20 OTS increments with gyro data");
  TimeOffsetEstimate e;
  const auto f = [&](double d) { return ssr_at(gyro, inc, d); };
  bool edge = false;
  const GridMin coarse = grid_minimum(f, -o.max_offset_s, o.max_offset_s, o.coarse_step_s, nullptr, &edge);
  e.at_search_limit = edge;
  double curvature = 0.0;
  const GridMin fine =
      grid_minimum(f, coarse.x - 2 * o.coarse_step_s, coarse.x + 2 * o.coarse_step_s, o.fine_step_s, &curvature);
  e.offset_s = fine.x;
  std::size_t n = 0;
  const double per = ssr_at(gyro, inc, e.offset_s, &n);
  e.increments = n;
  e.rms_residual_rad = std::sqrt(per / 3.0);
  // f = SSR / n; the residual variance per component sigma^2 = SSR / (3n - 12); var(delta) =
  // 2 sigma^2 / SSR'' = 2 sigma^2 / (n f'').
  if (curvature > 0 && n > 4) {
    const double sigma2 = per * static_cast<double>(n) / (3.0 * static_cast<double>(n) - 12.0);
    e.sigma_curvature_s = std::sqrt(2.0 * sigma2 / (static_cast<double>(n) * curvature));
  } else {
    e.sigma_curvature_s = std::numeric_limits<double>::infinity();
  }
  // The same search on contiguous segments: their spread is the honest figure when the residuals
  // are correlated (motion blur, jitter) or the model misses something.
  const int S = std::max(2, o.segments);
  const std::size_t per_seg = inc.size() / static_cast<std::size_t>(S);
  if (per_seg >= 20) {
    for (int s = 0; s < S; ++s) {
      const auto seg = inc.subspan(static_cast<std::size_t>(s) * per_seg, per_seg);
      const auto fs = [&](double d) { return ssr_at(gyro, seg, d); };
      const GridMin m = grid_minimum(fs, e.offset_s - 3 * o.coarse_step_s, e.offset_s + 3 * o.coarse_step_s, o.fine_step_s * 4);
      e.segment_offsets_s.push_back(m.x);
    }
    const double mean =
        std::accumulate(e.segment_offsets_s.begin(), e.segment_offsets_s.end(), 0.0) / static_cast<double>(S);
    double var = 0;
    for (double x : e.segment_offsets_s) var += (x - mean) * (x - mean);
    var /= static_cast<double>(S - 1);
    e.sigma_segments_s = std::sqrt(var / static_cast<double>(S));
  }
  e.sigma_s = std::max(e.sigma_curvature_s, e.sigma_segments_s);
  return e;
}

GyroMapEstimate estimate_gyro_map(const GyroIntegral& gyro, std::span<const OrientationIncrement> inc, double offset_s,
                                  const MotionCalibrationOptions& o) {
  const Normal ne = normal_at(gyro, inc, offset_s);
  GyroMapEstimate e;
  e.increments = ne.n;
  Mat43 theta;
  Vec3 ssr;
  if (!ne.solve(theta, ssr)) return e;  // not observable
  e.G = theta.topRows<3>().transpose();
  const Vec3 c = theta.row(3).transpose();
  Mat3 R;
  polar_decomposition(e.G, R, e.U);
  e.q_MI2 = Quat(R).normalized();
  if (std::abs(e.G.determinant()) > 1e-9) e.bias = -e.G.inverse() * c;
  e.rms_residual_rad = std::sqrt(ssr.sum() / (3.0 * static_cast<double>(ne.n)));

  // Excitation: the weakest direction of the rotation the increments hold, as an RMS rate.
  double dt2 = 0.0;
  Mat3 gg = Mat3::Zero();
  {
    const Mat4 full = ne.A.selfadjointView<Eigen::Lower>();
    gg = full.topLeftCorner<3, 3>();
    dt2 = full(3, 3);
    // Remove what the bias column explains (a constant rate is not rotation information).
    gg -= full.topRightCorner<3, 1>() * full.bottomLeftCorner<1, 3>() / std::max(dt2, 1e-300);
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(gg);
  e.excitation_rad_s = std::sqrt(std::max(0.0, eig.eigenvalues()(0)) / std::max(dt2, 1e-300));

  // Uncertainty: row i of theta has covariance sigma_i^2 A^-1 (sigma_i^2 = SSR_i / (n - 4)), rows
  // independent. Outputs o = (phi, diag U, offdiag U) from dN = R^T dG: phi = vee(skew dN),
  // dU = sym(dN) (U ~ I).
  const Mat4 Ainv = Mat4(ne.A.selfadjointView<Eigen::Lower>()).inverse();
  Eigen::Matrix<double, 9, 9> cov = Eigen::Matrix<double, 9, 9>::Zero();
  for (int i = 0; i < 3; ++i) {
    const double s2 = ssr(i) / std::max(1.0, static_cast<double>(ne.n) - 4.0);
    Eigen::Matrix<double, 9, 3> J;
    for (int j = 0; j < 3; ++j) {
      Mat3 dG = Mat3::Zero();
      dG(i, j) = 1.0;
      const Mat3 dN = R.transpose() * dG;
      const Vec3 phi = so3::vee(0.5 * (dN - dN.transpose()));
      const Mat3 sym = 0.5 * (dN + dN.transpose());
      J.col(j) << phi, sym(0, 0), sym(1, 1), sym(2, 2), sym(0, 1), sym(0, 2), sym(1, 2);
    }
    cov += J * (s2 * Ainv.topLeftCorner<3, 3>()) * J.transpose();
  }
  const Eigen::Matrix<double, 9, 1> sd = cov.diagonal().cwiseMax(0.0).cwiseSqrt();
  e.rotation_sigma_rad = sd.segment<3>(0);
  e.scale_sigma = sd.segment<3>(3);
  e.nonorthogonality_sigma = sd.segment<3>(6);
  const Eigen::JacobiSVD<Mat3> svd(e.G);
  const double worst = (svd.singularValues().array() - 1.0).abs().maxCoeff();
  e.observable = e.excitation_rad_s >= o.min_excitation_rad_s && worst <= o.max_scale_error &&
                 e.rotation_sigma_rad.maxCoeff() <= o.max_rotation_sigma_rad && e.scale_sigma.maxCoeff() <= o.max_scale_sigma;
  return e;
}

namespace {

// Per increment: the speed, and the residual over it and over it and the next L - 1 contiguous
// ones (lags L = 1, 2, 4, 8, 16: 50-800 ms at 20 Hz). Per axis, E r^2 = 2 sigma_ots^2 + q L dt:
// the OTS noise enters once per end, the gyro's error (white noise and what grows with the
// rate) with the interval's length. A tracker's error is often correlated over tens of ms too,
// which also grows with short lags and then stops: q is taken from the two longest lags with
// enough data, where that has settled, and what the filters meet over one frame interval
// beyond q dt is the OTS's.
constexpr std::array<int, 5> kLags = {1, 2, 4, 8, 16};

struct ResidualPoint {
  double rate, dt;
  std::array<double, 5> r;  // |r|^2 per lag; NaN where the increments are not contiguous
};

// The increments' residual points against the gyro (shifted by d, mapped by G, less the bias);
// `sum_r2` gets the sum of the one-interval |r|^2.
std::vector<ResidualPoint> residual_points(const GyroIntegral& gyro, std::span<const OrientationIncrement> inc, TimeNs d,
                                           const Mat3& G, const Vec3& bias, double& sum_r2) {
  std::vector<ResidualPoint> pts;
  sum_r2 = 0.0;
  const auto residual2 = [&](TimeNs t0, TimeNs t1, const Quat& q0, const Quat& q1, double* rate) {
    Quat dq;
    if (!gyro.rotation(t0 + d, t1 + d, G, bias, dq)) return std::numeric_limits<double>::quiet_NaN();
    if (rate) *rate = so3::log(dq).norm() / ns_to_s(t1 - t0);
    return so3::log(dq.conjugate() * (q0.conjugate() * q1)).squaredNorm();
  };
  for (std::size_t i = 0; i < inc.size(); ++i) {
    const OrientationIncrement& k = inc[i];
    ResidualPoint p{};
    p.dt = ns_to_s(k.t1_ns - k.t0_ns);
    p.r.fill(std::numeric_limits<double>::quiet_NaN());
    p.r[0] = residual2(k.t0_ns, k.t1_ns, k.q0_OM, k.q1_OM, &p.rate);
    if (!std::isfinite(p.r[0])) continue;
    std::size_t last = i;  // increments i..last are contiguous
    for (std::size_t li = 1; li < kLags.size(); ++li) {
      const std::size_t want = i + static_cast<std::size_t>(kLags[li]) - 1;
      while (last < want && last + 1 < inc.size() && inc[last + 1].t0_ns == inc[last].t1_ns) ++last;
      if (last < want) break;
      p.r[li] = residual2(k.t0_ns, inc[want].t1_ns, k.q0_OM, inc[want].q1_OM, nullptr);
    }
    sum_r2 += p.r[0];
    pts.push_back(p);
  }
  return pts;
}

// Robust per-axis variance of a set of |r|^2 (3 axes): the median of a chi2(3) is 2.366 times
// the per-axis variance, and a real tracker's outlier frames (a few %) leave the median alone.
double robust_var(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid / 2.366;
}

struct LagSplit {
  double ots, gyro_q, dt;  // sigma_ots^2 per axis, gyro variance rate per axis [rad^2/s]
  std::array<double, 5> m;  // per-axis residual variance per lag (NaN: too few)
};

// The residual variance of points [lo, hi) split into the OTS's share and the gyro's growth.
LagSplit split_lags(const std::vector<ResidualPoint>& pts, std::size_t lo, std::size_t hi, double gyro_noise_density) {
  LagSplit sp{};
  sp.m.fill(std::numeric_limits<double>::quiet_NaN());
  double dt = 0;
  for (std::size_t i = lo; i < hi; ++i) dt += pts[i].dt;
  sp.dt = dt / static_cast<double>(hi - lo);
  int top = -1;
  for (std::size_t li = 0; li < kLags.size(); ++li) {
    std::vector<double> v;
    for (std::size_t i = lo; i < hi; ++i)
      if (std::isfinite(pts[i].r[li])) v.push_back(pts[i].r[li]);
    if (v.size() >= 10) {
      sp.m[li] = robust_var(v);
      top = static_cast<int>(li);
    }
  }
  if (top >= 1) {
    const auto a = static_cast<std::size_t>(top - 1), b = static_cast<std::size_t>(top);
    sp.gyro_q = std::max(0.0, (sp.m[b] - sp.m[a]) / (static_cast<double>(kLags[b] - kLags[a]) * sp.dt));
    // The OTS's share: what one interval holds beyond the long-lag gyro growth, or what the two
    // shortest lags extrapolate to at zero length (m1 = 2 s^2 + q dt, m2 = 2 s^2 + 2 q dt),
    // whichever is larger. A gyro error growing faster than a random walk (an unmodelled scale
    // error) makes both too small, the first by more; the larger is the safer figure.
    sp.ots = std::max({0.0, (sp.m[0] - sp.gyro_q * sp.dt) / 2.0, (2.0 * sp.m[0] - sp.m[1]) / 2.0});
  } else {  // one lag: all but the gyro's white noise is the OTS's
    sp.gyro_q = gyro_noise_density * gyro_noise_density;
    sp.ots = std::max(0.0, (sp.m[0] - sp.gyro_q * sp.dt) / 2.0);
  }
  return sp;
}

}  // namespace

OtsNoiseEstimate estimate_ots_noise(const GyroIntegral& gyro, std::span<const OrientationIncrement> inc, double offset_s,
                                    const Mat3& G, const Vec3& bias, double gyro_noise_density,
                                    const MotionCalibrationOptions& o) {
  OtsNoiseEstimate e;
  const TimeNs d = offset_ns(offset_s);
  double sum_r2 = 0.0;
  std::vector<ResidualPoint> pts = residual_points(gyro, inc, d, G, bias, sum_r2);
  e.increments = pts.size();
  if (pts.size() < 30) return e;
  e.rms_residual_rad = std::sqrt(sum_r2 / (3.0 * static_cast<double>(pts.size())));
  std::sort(pts.begin(), pts.end(), [](const ResidualPoint& a, const ResidualPoint& b) { return a.rate < b.rate; });
  // At rest (below min_moving_rate) the OTS is often far better than in motion, and a line
  // through both would be pulled down to the rest figure by its many precise points: the rest is
  // reported apart and the lines are fitted to the moving increments only.
  const auto first_moving = static_cast<std::size_t>(
      std::lower_bound(pts.begin(), pts.end(), o.min_moving_rate_rad_s, [](const ResidualPoint& p, double r) { return p.rate < r; }) -
      pts.begin());
  if (first_moving >= 10) {
    const LagSplit rest = split_lags(pts, 0, first_moving, gyro_noise_density);
    e.rest_sigma_rad = std::sqrt(rest.ots);
    e.rest_increments = first_moving;
  }
  const std::size_t moving = pts.size() - first_moving;
  e.moving_increments = moving;
  if (moving < 30) {  // no motion to speak of: the rest figure is all there is
    e.sigma0_rad = e.rest_sigma_rad;
    return e;
  }
  // Quantile bins by speed, then straight lines in omega^2 through the bins' figures, weighted by
  // their counts: sigma_ots^2 = sigma0^2 + k^2 w^2 and q = q0 + kappa^2 w^2.
  const int nb = std::max(2, o.speed_bins);
  const std::size_t per = moving / static_cast<std::size_t>(nb);
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bo = Eigen::Vector2d::Zero(), bg = Eigen::Vector2d::Zero();
  std::vector<std::pair<double, double>> ots_pts;  // (w^2, sigma^2) for the residual spread
  for (int bi = 0; bi < nb; ++bi) {
    const std::size_t lo = first_moving + static_cast<std::size_t>(bi) * per;
    const std::size_t hi = bi + 1 == nb ? pts.size() : lo + per;
    double w2 = 0;
    for (std::size_t i = lo; i < hi; ++i) w2 += pts[i].rate * pts[i].rate;
    const double n = static_cast<double>(hi - lo);
    w2 /= n;
    const LagSplit sp = split_lags(pts, lo, hi, gyro_noise_density);
    OtsNoiseEstimate::Bin bin{std::sqrt(w2), std::sqrt(sp.ots), hi - lo, std::sqrt(sp.gyro_q), {}};
    for (std::size_t li = 0; li < kLags.size(); ++li)
      if (std::isfinite(sp.m[li])) bin.lag_sigma_rad.emplace_back(kLags[li], std::sqrt(sp.m[li]));
    e.bins.push_back(bin);
    const Eigen::Vector2d x(1.0, w2);
    A += n * x * x.transpose();
    bo += n * x * sp.ots;
    bg += n * x * sp.gyro_q;
    ots_pts.emplace_back(w2, sp.ots);
  }
  const Eigen::Matrix2d C = A.inverse();
  const Eigen::Vector2d po = C * bo, pg = C * bg;
  // Uncertainty of the OTS line from the scatter of the bins about it.
  double ss = 0;
  for (const auto& [w2, v] : ots_pts) ss += std::pow(v - po(0) - po(1) * w2, 2);
  const double s2 = ss / std::max(1.0, static_cast<double>(nb) - 2.0);
  const Eigen::Matrix2d Cp = C * s2 * static_cast<double>(moving) / static_cast<double>(nb);
  e.sigma0_rad = std::sqrt(std::max(po(0), 0.0));
  e.sigma0_sigma_rad = e.sigma0_rad > 0 ? std::sqrt(Cp(0, 0)) / (2.0 * e.sigma0_rad) : std::sqrt(std::sqrt(Cp(0, 0)));
  const double k2 = po(1);
  e.speed_dependent = k2 > 3.0 * std::sqrt(Cp(1, 1));
  e.slope_s = std::sqrt(std::max(k2, 0.0));
  e.slope_sigma_s = e.slope_s > 0 ? std::sqrt(Cp(1, 1)) / (2.0 * e.slope_s) : std::sqrt(std::sqrt(Cp(1, 1)));
  e.gyro_noise_density = std::sqrt(std::max(pg(0), 0.0));
  e.gyro_noise_per_rad_s = std::sqrt(std::max(pg(1), 0.0));
  // Tails: how often an increment's residual is beyond what the fitted model allows
  // (|r|^2 / (2 sigma^2 + q dt) > the 99.99 % point of chi2(3), 21.1), 1e-4 for Gaussian noise.
  std::size_t beyond = 0;
  for (std::size_t i = first_moving; i < pts.size(); ++i) {
    const double w2 = pts[i].rate * pts[i].rate;
    const double v = 2.0 * (e.sigma0_rad * e.sigma0_rad + std::max(k2, 0.0) * w2) +
                     (std::max(pg(0), 0.0) + std::max(pg(1), 0.0) * w2) * pts[i].dt;
    if (v > 0 && pts[i].r[0] / v > 21.108) ++beyond;
  }
  e.tail_fraction = static_cast<double>(beyond) / static_cast<double>(moving);
  return e;
}

}  // namespace otsimu::calib
