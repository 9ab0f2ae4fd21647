#include "fusion/characterisation/characterise.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "fusion/so3.hpp"

namespace otsimu::characterisation {
namespace {

// The basis of fit_allan_noise (allan.cpp): Q^2 3/tau^2, N^2 1/tau, B^2 2 ln2/pi, K^2 tau/3.
double allan_basis(int k, double tau) {
  switch (k) {
    case 0: return 3.0 / (tau * tau);
    case 1: return 1.0 / tau;
    case 2: return 2.0 * std::log(2.0) / 3.14159265358979323846;
    default: return tau / 3.0;
  }
}

// The median estimator's variance relative to the sample variance's, on Gaussian data (1 / 0.37).
constexpr double kMedianInflation = 1.65;

}  // namespace

LineFit fit_line(std::span<const double> x, std::span<const double> y, std::span<const double> s) {
  if (x.size() != y.size() || x.size() != s.size()) throw std::invalid_argument("fit_line: x, y and s differ in length");
  if (x.size() < 2) throw std::invalid_argument("fit_line: needs at least 2 points, got " + std::to_string(x.size()));
  double S = 0, Sx = 0, Sy = 0, Sxx = 0, Sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(s[i] > 0) || !std::isfinite(s[i]) || !std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw std::invalid_argument("fit_line: point " + std::to_string(i) + " is not finite or has sigma <= 0");
    const double w = 1.0 / (s[i] * s[i]);
    S += w;
    Sx += w * x[i];
    Sy += w * y[i];
    Sxx += w * x[i] * x[i];
    Sxy += w * x[i] * y[i];
  }
  const double det = S * Sxx - Sx * Sx;
  if (!(det > 1e-12 * S * Sxx)) throw std::invalid_argument("fit_line: every point is at the same x");
  LineFit f;
  f.points = x.size();
  f.a = (Sxx * Sy - Sx * Sxy) / det;
  f.b = (S * Sxy - Sx * Sy) / det;
  double chi2 = 0;
  for (std::size_t i = 0; i < x.size(); ++i) chi2 += std::pow((y[i] - f.a - f.b * x[i]) / s[i], 2);
  f.chi2_per_dof = x.size() > 2 ? chi2 / static_cast<double>(x.size() - 2) : 0.0;
  const double scale = std::max(1.0, f.chi2_per_dof);
  f.sigma_a = std::sqrt(Sxx / det * scale);
  f.sigma_b = std::sqrt(S / det * scale);
  f.cov_ab = -Sx / det * scale;
  return f;
}

AllanFitUncertainty allan_fit_uncertainty(std::span<const AllanPoint> curve, const AllanNoiseFit& fit,
                                          const AllanFitOptions& options) {
  // The terms as fit_allan_noise solved them: those it kept (> 0), plus the one asked about when 0.
  const double coef[4] = {fit.quantisation * fit.quantisation, fit.white_density * fit.white_density,
                          fit.bias_instability * fit.bias_instability, fit.random_walk * fit.random_walk};
  std::vector<const AllanPoint*> pts;
  for (const AllanPoint& p : curve)
    if (p.tau_s >= options.min_tau_s && p.tau_s <= options.max_tau_s && p.rel_error <= options.max_rel_error &&
        p.adev > 0.0 && std::isfinite(p.adev))
      pts.push_back(&p);
  const auto sigma_of = [&](int term) {
    std::vector<int> idx;
    for (int t = 0; t < 4; ++t)
      if (coef[t] > 0 || t == term) idx.push_back(t);
    const auto k = static_cast<Eigen::Index>(idx.size());
    if (static_cast<Eigen::Index>(pts.size()) <= k) return std::numeric_limits<double>::quiet_NaN();
    Eigen::MatrixXd A(static_cast<Eigen::Index>(pts.size()), k);
    Eigen::VectorXd r(static_cast<Eigen::Index>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double var = pts[i]->adev * pts[i]->adev;
      // The fit's rows (allan.cpp), scaled by 1 / (sigma^2 rel_error): sigma^2's relative error is
      // 2 rel_error, so a row's residual has a variance of about 4, which the chi-square scale takes.
      const double w = 1.0 / (var * std::max(pts[i]->rel_error, 1e-12));
      double model = 0;
      for (Eigen::Index j = 0; j < k; ++j) {
        A(static_cast<Eigen::Index>(i), j) = allan_basis(idx[static_cast<std::size_t>(j)], pts[i]->tau_s) * w;
        model += coef[idx[static_cast<std::size_t>(j)]] * allan_basis(idx[static_cast<std::size_t>(j)], pts[i]->tau_s);
      }
      r(static_cast<Eigen::Index>(i)) = (var - model) * w;
    }
    const Eigen::MatrixXd N = A.transpose() * A;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(N);
    if (ldlt.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
    const Eigen::MatrixXd cov = ldlt.solve(Eigen::MatrixXd::Identity(k, k));
    const double dof = static_cast<double>(pts.size()) - static_cast<double>(k);
    const double scale = std::max(1.0, r.squaredNorm() / dof) * 2.0;  // x2: overlapping neighbours
    const auto j = static_cast<Eigen::Index>(std::find(idx.begin(), idx.end(), term) - idx.begin());
    const double sigma_c = std::sqrt(std::max(0.0, cov(j, j) * scale));
    // sigma(sqrt(c)) = sigma(c) / (2 sqrt(c)); at c = 0 the bound sqrt(sigma(c)).
    return coef[term] > 0 ? std::min(sigma_c / (2.0 * std::sqrt(coef[term])), std::sqrt(sigma_c)) : std::sqrt(sigma_c);
  };
  AllanFitUncertainty u;
  u.white_density_sigma = sigma_of(1);
  u.random_walk_sigma = sigma_of(3);
  u.random_walk_resolved = fit.random_walk > 0 && std::isfinite(u.random_walk_sigma) &&
                           fit.random_walk > 2.0 * u.random_walk_sigma;
  return u;
}

StillNoise still_frame_noise(std::span<const OtsSample> frames, TimeNs max_gap_ns) {
  std::vector<double> d2;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const OtsSample& a = frames[i - 1];
    const OtsSample& b = frames[i];
    if (!a.visible || !b.visible || b.t_ns - a.t_ns > max_gap_ns) continue;
    d2.push_back(so3::log((a.q_OM.conjugate() * b.q_OM).normalized()).squaredNorm());
  }
  StillNoise s;
  s.n = d2.size();
  if (d2.size() < 10) return s;
  auto mid = d2.begin() + static_cast<std::ptrdiff_t>(d2.size() / 2);
  std::nth_element(d2.begin(), mid, d2.end());
  s.sigma_rad = std::sqrt(*mid / 2.366 / 2.0);
  return s;
}

OtsNoiseGrowth fit_ots_noise_growth(std::span<const calib::OtsNoiseEstimate::Bin> bins, StillNoise rest) {
  OtsNoiseGrowth g;
  std::vector<calib::OtsNoiseEstimate::Bin> all(bins.begin(), bins.end());
  if (rest.n >= 10 && rest.sigma_rad > 0) {
    calib::OtsNoiseEstimate::Bin r;
    r.rate_rad_s = 0.0;
    r.sigma_rad = rest.sigma_rad;
    r.n = rest.n;
    all.insert(all.begin(), r);
  }
  for (const calib::OtsNoiseEstimate::Bin& b : all) {
    if (b.n < 10 || !(b.sigma_rad > 0) || !std::isfinite(b.sigma_rad) || !std::isfinite(b.rate_rad_s)) continue;
    g.rate_rad_s.push_back(b.rate_rad_s);
    g.sigma_rad.push_back(b.sigma_rad);
    g.sigma_sigma_rad.push_back(kMedianInflation * b.sigma_rad / std::sqrt(2.0 * static_cast<double>(b.n)));
  }
  if (g.rate_rad_s.size() < 2)
    throw std::invalid_argument("too few speed bins with an OTS noise figure (" + std::to_string(g.rate_rad_s.size()) +
                                " of at least 10 increments; need 2)");
  g.line = fit_line(g.rate_rad_s, g.sigma_rad, g.sigma_sigma_rad);
  const LineFit& l = g.line;
  g.sigma0_rad = l.a;
  g.sigma0_sigma_rad = l.sigma_a;
  if (l.a > 0) {
    g.growth_per_rad_s = l.b / l.a;
    // c = b / a: dc = db / a - b da / a^2.
    const double var = l.sigma_b * l.sigma_b / (l.a * l.a) + l.b * l.b * l.sigma_a * l.sigma_a / std::pow(l.a, 4) -
                       2.0 * l.b * l.cov_ab / std::pow(l.a, 3);
    g.growth_sigma_per_rad_s = std::sqrt(std::max(0.0, var));
  } else {
    g.growth_per_rad_s = std::numeric_limits<double>::infinity();
    g.growth_sigma_per_rad_s = std::numeric_limits<double>::infinity();
  }
  return g;
}

std::vector<std::pair<double, double>> time_offset_cost(const calib::GyroIntegral& gyro,
                                                        std::span<const calib::OrientationIncrement> increments,
                                                        std::span<const double> offsets_s,
                                                        const calib::MotionCalibrationOptions& options) {
  std::vector<std::pair<double, double>> out;
  out.reserve(offsets_s.size());
  for (double d : offsets_s) {
    const calib::GyroMapEstimate e = calib::estimate_gyro_map(gyro, increments, d, options);
    out.emplace_back(d, e.increments > 0 ? e.rms_residual_rad : std::numeric_limits<double>::quiet_NaN());
  }
  return out;
}

RateEstimate stream_rate(std::span<const TimeNs> t) {
  if (t.size() < 3) throw std::invalid_argument("stream_rate: needs at least 3 stamps, got " + std::to_string(t.size()));
  std::vector<TimeNs> d(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) d[i - 1] = t[i] - t[i - 1];
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  const double period = static_cast<double>(d[d.size() / 2]);
  if (!(period > 0)) throw std::invalid_argument("stream_rate: the median stamp spacing is 0");
  // Frame indices from the median period, then the least-squares period.
  double Sk = 0, St = 0, Skk = 0, Skt = 0;
  const auto n = static_cast<double>(t.size());
  std::vector<double> k(t.size()), y(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    k[i] = std::round(static_cast<double>(t[i] - t[0]) / period);
    y[i] = static_cast<double>(t[i] - t[0]) * 1e-9;
    Sk += k[i];
    St += y[i];
    Skk += k[i] * k[i];
    Skt += k[i] * y[i];
  }
  const double det = n * Skk - Sk * Sk;
  const double T = (n * Skt - Sk * St) / det;
  const double c = (St - T * Sk) / n;
  double ss = 0;
  for (std::size_t i = 0; i < t.size(); ++i) ss += std::pow(y[i] - c - T * k[i], 2);
  RateEstimate r;
  r.samples = t.size();
  r.jitter_s = std::sqrt(ss / n);
  const double sigma_T = std::sqrt(ss / std::max(1.0, n - 2.0) * n / det);
  r.rate_hz = 1.0 / T;
  r.sigma_hz = sigma_T / (T * T);
  return r;
}

DropoutEstimate estimate_dropouts(std::span<const TimeNs> t, std::span<const std::pair<TimeNs, TimeNs>> spans,
                                  double rate_hz) {
  DropoutEstimate e;
  const double period_ns = 1e9 / rate_hz;
  std::size_t missing_in_runs = 0;
  for (const auto& [a, b] : spans) {
    if (b <= a) continue;
    e.expected_frames += static_cast<double>(b - a) * 1e-9 * rate_hz;
    const auto lo = std::lower_bound(t.begin(), t.end(), a);
    const auto hi = std::upper_bound(t.begin(), t.end(), b);
    e.seen_frames += static_cast<std::size_t>(hi - lo);
    for (auto it = lo; it != hi && it + 1 != hi; ++it) {
      const double gap = static_cast<double>(*(it + 1) - *it) / period_ns;
      if (gap > 1.5) {
        ++e.runs;
        missing_in_runs += static_cast<std::size_t>(std::lround(gap) - 1);
      }
    }
  }
  if (!(e.expected_frames > 0)) return e;
  e.probability = std::clamp(1.0 - static_cast<double>(e.seen_frames) / e.expected_frames, 0.0, 1.0);
  e.mean_run_frames = e.runs > 0 ? static_cast<double>(missing_in_runs) / static_cast<double>(e.runs) : 1.0;
  const double p = e.probability;
  // With no drop-out seen, the 1-sigma bound of a rate never seen in `expected` trials.
  e.sigma = p > 0 ? std::sqrt(p * (1 - p) * std::max(1.0, e.mean_run_frames) / e.expected_frames)
                  : 1.0 / e.expected_frames;
  return e;
}

HighFrequencyNoise gyro_high_frequency_noise(std::span<const TimeNs> t_ns, std::span<const Vec3> rate,
                                             std::span<const std::pair<TimeNs, TimeNs>> spans) {
  if (t_ns.size() != rate.size())
    throw std::invalid_argument("gyro_high_frequency_noise: stamps and rates differ in length");
  const auto inside = [&](TimeNs t) {
    if (spans.empty()) return true;
    return std::any_of(spans.begin(), spans.end(), [t](const auto& s) { return t >= s.first && t <= s.second; });
  };
  Vec3 sum_abs = Vec3::Zero();
  double sum_dt = 0.0;
  HighFrequencyNoise h;
  for (std::size_t k = 1; k + 1 < t_ns.size(); ++k) {
    const double h0 = ns_to_s(t_ns[k] - t_ns[k - 1]), h1 = ns_to_s(t_ns[k + 1] - t_ns[k]);
    if (!(h0 > 0.0) || !(h1 > 0.0) || std::abs(h1 - h0) > 0.1 * std::min(h0, h1)) continue;
    if (!inside(t_ns[k - 1]) || !inside(t_ns[k + 1])) continue;
    sum_abs += (rate[k + 1] - 2.0 * rate[k] + rate[k - 1]).cwiseAbs();
    sum_dt += 0.5 * (h0 + h1);
    ++h.triplets;
  }
  if (h.triplets < 100) return HighFrequencyNoise{};
  const double n = static_cast<double>(h.triplets);
  // sigma = E|d| / (sqrt(2 / pi) sqrt(6)); density = sigma sqrt(mean dt).
  h.density = sum_abs / n / (std::sqrt(2.0 / kPi) * std::sqrt(6.0)) * std::sqrt(sum_dt / n);
  return h;
}

GSensitivityFit fit_g_sensitivity(const calib::GyroIntegral& gyro, std::span<const calib::OrientationIncrement> inc,
                                  std::span<const TimeNs> accel_t_ns, std::span<const Vec3> accel, double offset_s,
                                  const Mat3& G, double chunk_s) {
  if (accel_t_ns.size() != accel.size()) throw std::invalid_argument("fit_g_sensitivity: stamps and samples differ in length");
  const TimeNs d = s_to_ns(offset_s), chunk = s_to_ns(chunk_s);
  const Mat3 Ginv = G.inverse();
  // The chunks' biases and mean specific forces.
  std::vector<Vec3> b, f;
  std::size_t i = 0;
  while (i < inc.size()) {
    const TimeNs end = inc[i].t0_ns + chunk;
    Vec3 num = Vec3::Zero();
    double den = 0.0;
    const TimeNs from = inc[i].t0_ns;
    TimeNs to = from;
    const std::size_t first = i;
    for (; i < inc.size() && inc[i].t1_ns <= end; ++i) {
      Vec3 g;
      if (!gyro.integral(inc[i].t0_ns + d, inc[i].t1_ns + d, g)) continue;
      const double dt = ns_to_s(inc[i].t1_ns - inc[i].t0_ns);
      num += dt * (g - Ginv * inc[i].dtheta_M);
      den += dt * dt;
      to = inc[i].t1_ns;
    }
    if (i == first) ++i;  // an increment longer than a chunk
    if (!(den > 0.0) || ns_to_s(to - from) < 0.5 * chunk_s) continue;
    const auto lo = std::lower_bound(accel_t_ns.begin(), accel_t_ns.end(), from + d);
    const auto hi = std::upper_bound(accel_t_ns.begin(), accel_t_ns.end(), to + d);
    if (hi - lo < 2) continue;
    Vec3 mean = Vec3::Zero();
    for (auto k = lo; k != hi; ++k) mean += accel[static_cast<std::size_t>(k - accel_t_ns.begin())];
    b.push_back(num / den);
    f.push_back(mean / static_cast<double>(hi - lo));
  }
  GSensitivityFit out;
  out.chunks = b.size();
  out.chunk_s = chunk_s;
  if (b.size() < kMinGSensitivityChunks) {
    char msg[160];
    std::snprintf(msg, sizeof msg, "the g-sensitivity needs %zu chunks of %g s of motion, got %zu", kMinGSensitivityChunks,
                  chunk_s, b.size());
    throw std::invalid_argument(msg);
  }
  const double n = static_cast<double>(b.size());
  Vec3 fm = Vec3::Zero();
  for (const Vec3& x : f) fm += x;
  fm /= n;
  Mat3 S = Mat3::Zero();  // scatter of the centred forces
  for (const Vec3& x : f) S += (x - fm) * (x - fm).transpose();
  out.force_spread_m_s2 = (S.diagonal() / (n - 1.0)).cwiseSqrt();
  // Each axis of the force must vary (here 0.01 m/s^2, about 1 mg) for K's column to be seen;
  // the centred problem b - mean(b) = K (f - mean(f)) then has the normal matrix S.
  const Eigen::FullPivLU<Mat3> lu(S);
  if (!(out.force_spread_m_s2.minCoeff() > 0.01) || !lu.isInvertible())
    throw std::invalid_argument("the specific force hardly changes over the motion: the g-sensitivity is not observable");
  const Mat3 Sinv = lu.inverse();
  Vec3 bm = Vec3::Zero();
  for (const Vec3& x : b) bm += x;
  bm /= n;
  Mat3 Sfb = Mat3::Zero();  // sum (f - fm) (b - bm)^T
  for (std::size_t j = 0; j < b.size(); ++j) Sfb += (f[j] - fm) * (b[j] - bm).transpose();
  out.K = (Sinv * Sfb).transpose();
  Vec3 rss = Vec3::Zero();
  for (std::size_t j = 0; j < b.size(); ++j) rss += (b[j] - bm - out.K * (f[j] - fm)).cwiseAbs2();
  out.residual_sigma_rad_s = (rss / (n - 4.0)).cwiseSqrt();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      out.K_sigma(r, c) = out.residual_sigma_rad_s[r] * std::sqrt(Sinv(c, c));
      if (std::abs(out.K(r, c)) > 3.5 * out.K_sigma(r, c)) out.significant = true;
    }
  return out;
}

}  // namespace otsimu::characterisation
