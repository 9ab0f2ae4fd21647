#include "sim/recorded_motion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <numeric>
#include <string>

namespace otsimu::sim {
namespace {

constexpr int kBand = 3;  // a cubic B-spline couples each control point with 3 on either side

// The uniform cubic B-spline basis on one segment at s in [0, 1], and its first two derivatives
// with respect to s.
struct Basis {
  std::array<double, 4> b{}, d1{}, d2{};
};
Basis basis(double s) {
  Basis r;
  const double s2 = s * s, s3 = s2 * s, u = 1.0 - s;
  r.b = {u * u * u / 6.0, (3.0 * s3 - 6.0 * s2 + 4.0) / 6.0, (-3.0 * s3 + 3.0 * s2 + 3.0 * s + 1.0) / 6.0, s3 / 6.0};
  r.d1 = {-0.5 * u * u, 0.5 * (3.0 * s2 - 4.0 * s), 0.5 * (-3.0 * s2 + 2.0 * s + 1.0), 0.5 * s2};
  r.d2 = {u, 3.0 * s - 2.0, 1.0 - 3.0 * s, s};
  return r;
}

// A symmetric positive definite band matrix (lower band only: a[i][k] = A(i, i - k)) with
// several right-hand sides, solved in place by Cholesky.
struct BandSystem {
  std::vector<std::array<double, kBand + 1>> a;
  Eigen::MatrixXd rhs;

  BandSystem(std::size_t n, int columns) : a(n, std::array<double, kBand + 1>{}), rhs(Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), columns)) {}
  void add(std::size_t i, std::size_t j, double v) {  // A(i, j) += v for |i - j| <= kBand (both halves)
    if (i >= j) a[i][i - j] += v;
    else a[j][j - i] += v;
  }
  // Returns false when the matrix is not positive definite.
  bool solve() {
    const std::size_t n = a.size();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j0 = i >= kBand ? i - kBand : 0;
      for (std::size_t j = j0; j <= i; ++j) {
        double s = a[i][i - j];
        for (std::size_t p = std::max(j0, j >= kBand ? j - kBand : 0); p < j; ++p) s -= a[i][i - p] * a[j][j - p];
        if (i == j) {
          if (!(s > 0)) return false;
          a[i][0] = std::sqrt(s);
        } else {
          a[i][i - j] = s / a[j][0];
        }
      }
    }
    const auto row = [](std::size_t i) { return static_cast<Eigen::Index>(i); };
    for (std::size_t i = 0; i < n; ++i) {  // L y = b
      for (std::size_t p = i >= kBand ? i - kBand : 0; p < i; ++p) rhs.row(row(i)) -= a[i][i - p] * rhs.row(row(p));
      rhs.row(row(i)) /= a[i][0];
    }
    for (std::size_t i = n; i-- > 0;) {  // L^T x = y
      for (std::size_t q = i + 1; q < std::min(n, i + kBand + 1); ++q) rhs.row(row(i)) -= a[q][q - i] * rhs.row(row(q));
      rhs.row(row(i)) /= a[i][0];
    }
    return true;
  }
};

// Least squares of `columns` components on the frames `use`, plus the second-difference penalty.
template <typename Value>
Eigen::MatrixXd fit(const std::vector<double>& u, const std::vector<Value>& y, const std::vector<bool>& use,
                    std::size_t segments, double penalty, const char* what) {
  constexpr int kCols = Value::RowsAtCompileTime;
  const std::size_t n = segments + 3;
  BandSystem sys(n, kCols);
  double trace = 0.0;
  for (std::size_t f = 0; f < u.size(); ++f) {
    if (!use[f]) continue;
    const std::size_t i = std::min(static_cast<std::size_t>(std::max(0.0, std::floor(u[f]))), segments - 1);
    const Basis b = basis(u[f] - static_cast<double>(i));
    for (int p = 0; p < 4; ++p) {
      for (int q = 0; q <= p; ++q) sys.add(i + static_cast<std::size_t>(p), i + static_cast<std::size_t>(q), b.b[p] * b.b[q]);
      sys.rhs.row(static_cast<Eigen::Index>(i) + p) += b.b[p] * y[f].transpose();
      trace += b.b[p] * b.b[p];
    }
  }
  const double lambda = penalty * trace / static_cast<double>(n);
  constexpr std::array<double, 3> d = {1.0, -2.0, 1.0};
  for (std::size_t r = 0; r + 2 < n; ++r)
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q <= p; ++q) sys.add(r + static_cast<std::size_t>(p), r + static_cast<std::size_t>(q), lambda * d[p] * d[q]);
  if (!sys.solve())
    throw std::invalid_argument(std::string("RecordedMotion: the ") + what +
                                " fit is singular (too few frames for the knots; a larger knot_s helps)");
  return sys.rhs;
}

using Vec4 = Eigen::Vector4d;
Vec4 wxyz(const Quat& q) { return Vec4(q.w(), q.x(), q.y(), q.z()); }
// Vector part of the quaternion product a* (x) b, both [w x y z].
Vec3 vec_conj_product(const Vec4& a, const Vec4& b) {
  const Vec3 av = a.tail<3>(), bv = b.tail<3>();
  return a[0] * bv - b[0] * av - av.cross(bv);
}

}  // namespace

void RecordedMotionOptions::validate() const {
  if (!(knot_s >= 1e-3 && knot_s <= 10.0))
    throw std::invalid_argument("RecordedMotionOptions: knot_s must be in [0.001, 10] s; got " + std::to_string(knot_s));
  if (!(penalty > 0 && penalty <= 1e3))
    throw std::invalid_argument("RecordedMotionOptions: penalty must be in (0, 1000]; got " + std::to_string(penalty));
}

RecordedMotion::RecordedMotion(const PoseSeries& s, const RecordedMotionOptions& o) {
  o.validate();
  const std::size_t nf = s.t_ns.size();
  if (s.q_OM.size() != nf || (!s.p_OM_O.empty() && s.p_OM_O.size() != nf))
    throw std::invalid_argument("RecordedMotion: " + std::to_string(nf) + " times, " + std::to_string(s.q_OM.size()) +
                                " orientations and " + std::to_string(s.p_OM_O.size()) + " positions");
  for (std::size_t f = 1; f < nf; ++f)
    if (s.t_ns[f] <= s.t_ns[f - 1])
      throw std::invalid_argument("RecordedMotion: frame times must increase; frame " + std::to_string(f) + " at " +
                                  std::to_string(s.t_ns[f]) + " ns after " + std::to_string(s.t_ns[f - 1]) + " ns");
  // Hemisphere-aligned unit quaternions; the frames that carry data.
  std::vector<Vec4> q(nf, Vec4::Zero());
  std::vector<bool> use_q(nf, false), use_p(nf, false);
  std::size_t nq = 0;
  const Vec4* previous = nullptr;
  for (std::size_t f = 0; f < nf; ++f) {
    const Vec4 v = wxyz(s.q_OM[f]);
    if (!v.allFinite() || !(v.norm() > 0.5)) continue;
    q[f] = v.normalized();
    if (previous && previous->dot(q[f]) < 0) q[f] = -q[f];
    previous = &q[f];
    use_q[f] = true;
    ++nq;
    if (!s.p_OM_O.empty()) use_p[f] = s.p_OM_O[f].allFinite();
  }
  if (nq < 4)
    throw std::invalid_argument("RecordedMotion: " + std::to_string(nq) + " frame(s) with a finite orientation; at least 4 are needed");
  std::size_t first = 0, last = nf - 1;
  while (!use_q[first]) ++first;
  while (!use_q[last]) --last;
  t_begin_ns_ = s.t_ns[first];
  t_end_ns_ = s.t_ns[last];
  const double span_s = ns_to_s(t_end_ns_ - t_begin_ns_);
  if (span_s < o.knot_s)
    throw std::invalid_argument("RecordedMotion: the frames span " + std::to_string(span_s) +
                                " s, less than one knot interval (knot_s = " + std::to_string(o.knot_s) + " s)");
  segments_ = static_cast<std::size_t>(std::max(1.0, std::round(span_s / o.knot_s)));
  h_s_ = span_s / static_cast<double>(segments_);
  std::vector<double> u(nf);
  for (std::size_t f = 0; f < nf; ++f) u[f] = ns_to_s(s.t_ns[f] - t_begin_ns_) / h_s_;

  const Eigen::MatrixXd cq = fit(u, q, use_q, segments_, o.penalty, "orientation");
  quat_ctrl_.resize(segments_ + 3);
  for (std::size_t j = 0; j < quat_ctrl_.size(); ++j) quat_ctrl_[j] = cq.row(static_cast<Eigen::Index>(j)).transpose();
  const std::size_t np = static_cast<std::size_t>(std::count(use_p.begin(), use_p.end(), true));
  if (np >= 4) {
    const Eigen::MatrixXd cp = fit(u, s.p_OM_O, use_p, segments_, o.penalty, "position");
    pos_ctrl_.resize(segments_ + 3);
    for (std::size_t j = 0; j < pos_ctrl_.size(); ++j) pos_ctrl_[j] = cp.row(static_cast<Eigen::Index>(j)).transpose();
  }
  double sq = 0.0, sp = 0.0;
  for (std::size_t f = 0; f < nf; ++f) {
    if (!use_q[f]) continue;
    const MotionState m = evaluate(s.t_ns[f]);
    const double c = std::min(1.0, std::abs(wxyz(m.q_OM).dot(q[f])));
    sq += std::pow(2.0 * std::acos(c), 2);
    if (use_p[f] && has_position()) sp += (m.p_O - s.p_OM_O[f]).squaredNorm();
  }
  rms_q_rad_ = std::sqrt(sq / static_cast<double>(nq));
  rms_p_m_ = np > 0 && has_position() ? std::sqrt(sp / static_cast<double>(np)) : 0.0;
}

MotionState RecordedMotion::evaluate(TimeNs t_ns) const {
  const bool outside = t_ns < t_begin_ns_ || t_ns > t_end_ns_;
  const TimeNs t = std::clamp(t_ns, t_begin_ns_, t_end_ns_);
  const double u = ns_to_s(t - t_begin_ns_) / h_s_;
  const std::size_t i = std::min(static_cast<std::size_t>(std::max(0.0, std::floor(u))), segments_ - 1);
  const Basis b = basis(u - static_cast<double>(i));
  const double inv_h = 1.0 / h_s_, inv_h2 = inv_h * inv_h;
  Vec4 p = Vec4::Zero(), dp = Vec4::Zero(), ddp = Vec4::Zero();
  for (std::size_t k = 0; k < 4; ++k) {
    const Vec4& c = quat_ctrl_[i + k];
    p += b.b[k] * c;
    dp += b.d1[k] * c;
    ddp += b.d2[k] * c;
  }
  dp *= inv_h;
  ddp *= inv_h2;
  MotionState m;
  const double n = p.norm();
  const Vec4 q = p / n;
  const double n1 = q.dot(dp);
  const Vec4 q1 = (dp - q * n1) / n;
  const double n2 = q1.dot(dp) + q.dot(ddp);
  const Vec4 q2 = (ddp - 2.0 * q1 * n1 - q * n2) / n;
  m.q_OM = Quat(q[0], q[1], q[2], q[3]);
  if (!outside) {
    m.omega_M = 2.0 * vec_conj_product(q, q1);
    m.alpha_M = 2.0 * vec_conj_product(q, q2);
  }
  if (!pos_ctrl_.empty()) {
    for (std::size_t k = 0; k < 4; ++k) {
      const Vec3& c = pos_ctrl_[i + k];
      m.p_O += b.b[k] * c;
      if (!outside) {
        m.v_O += b.d1[k] * inv_h * c;
        m.a_O += b.d2[k] * inv_h2 * c;
      }
    }
  }
  return m;
}

TimeNs recorded_truth_step_ns(const std::vector<TimeNs>& periods, TimeNs max_dt) {
  if (periods.empty()) throw std::invalid_argument("recorded_truth_step_ns: no sampling period given");
  if (max_dt <= 0) throw std::invalid_argument("recorded_truth_step_ns: max_dt_ns must be > 0");
  TimeNs g = 0;
  for (const TimeNs p : periods) {
    if (p <= 0) throw std::invalid_argument("recorded_truth_step_ns: a sampling period is " + std::to_string(p) + " ns");
    g = std::gcd(g, p);
  }
  if (g <= max_dt) return g;
  // The largest divisor <= max_dt: g / (the smallest divisor >= g / max_dt).
  for (TimeNs q = (g + max_dt - 1) / max_dt; q <= g; ++q)
    if (g % q == 0) return g / q;
  return 1;
}

}  // namespace otsimu::sim
