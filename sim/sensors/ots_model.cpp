#include "sim/sensors/ots_model.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "fusion/so3.hpp"

namespace otsimu::sensors {
namespace {

std::string num(double x) {
  std::ostringstream os;
  os.precision(9);
  os << x;
  return os.str();
}

// `what` makes the message only when it is needed: a scenario's models are validated once per
// Monte Carlo run, where formatting every message up front cost ~6 % of a run.
template <class Message>
void require(bool ok, const Message& what) {
  if (!ok) throw std::invalid_argument("OtsParams: " + what());
}

void require_nonneg(double x, std::string_view name) {
  require(std::isfinite(x) && x >= 0.0, [&] { return std::string(name) + " must be finite and >= 0; got " + num(x); });
}

// Keeps the reported quaternion in the truth's hemisphere so that streams are continuous.
Quat same_hemisphere(const Quat& q, const Quat& ref) {
  return q.dot(ref) < 0.0 ? Quat(-q.w(), -q.x(), -q.y(), -q.z()) : q;
}

const OtsParams& validated(const OtsParams& p) {
  p.validate();
  return p;
}

}  // namespace

void OtsParams::validate() const {
  require(std::isfinite(rate_hz) && rate_hz > 0.0,
          [&] { return "rate_hz must be finite and > 0; got " + num(rate_hz); });
  require(std::isfinite(phase_s), [&] { return "phase_s must be finite; got " + num(phase_s); });
  require_nonneg(fle_lateral_sigma_m, "fle_lateral_sigma_m");
  require_nonneg(fle_axial_sigma_m, "fle_axial_sigma_m");
  require_nonneg(pose_orientation_sigma_deg, "pose_orientation_sigma_deg");
  require_nonneg(pose_position_sigma_mm, "pose_position_sigma_mm");
  require_nonneg(latency_s, "latency_s");
  require_nonneg(arrival_jitter_s, "arrival_jitter_s");
  require_nonneg(timestamp_jitter_s, "timestamp_jitter_s");
  require_nonneg(motion_noise_per_rad_s, "motion_noise_per_rad_s");
  require_nonneg(correlated_sigma_rad, "correlated_sigma_rad");
  require(std::isfinite(correlated_tau_s) && correlated_tau_s > 0.0,
          [&] { return "correlated_tau_s must be finite and > 0; got " + num(correlated_tau_s); });
  require(outlier_probability >= 0.0 && outlier_probability <= 1.0,
          [&] { return "outlier_probability must be in [0, 1]; got " + num(outlier_probability); });
  require(three_sphere_probability >= 0.0 && three_sphere_probability <= 1.0,
          [&] { return "three_sphere_probability must be in [0, 1]; got " + num(three_sphere_probability); });
  occlusion.validate();
}

RigidFit fit_rigid(std::span<const Vec3> model_M, std::span<const Vec3> measured_O) {
  RigidFit fit;
  const std::size_t n = model_M.size();
  if (n < 3 || measured_O.size() != n) return fit;
  Vec3 m_bar = Vec3::Zero(), x_bar = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    m_bar += model_M[i];
    x_bar += measured_O[i];
  }
  m_bar /= static_cast<double>(n);
  x_bar /= static_cast<double>(n);
  Mat3 H = Mat3::Zero();
  Mat3 S_model = Mat3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 dm = model_M[i] - m_bar;
    H += dm * (measured_O[i] - x_bar).transpose();
    S_model += dm * dm.transpose();
  }
  // Collinear (or coincident) model points leave the rotation about their line undetermined.
  const Eigen::SelfAdjointEigenSolver<Mat3> es(S_model, Eigen::EigenvaluesOnly);
  const Vec3 lambda = es.eigenvalues();  // ascending
  if (!(lambda(2) > 0.0) || lambda(1) < 1e-6 * lambda(2)) return fit;

  const Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3 U = svd.matrixU();
  const Mat3 V = svd.matrixV();
  // Proper rotation: flip the axis of the smallest singular value when V U^T is a reflection
  // (always a risk for planar markers such as NDI's, where that singular value is ~0).
  Vec3 d(1.0, 1.0, (V * U.transpose()).determinant() < 0.0 ? -1.0 : 1.0);
  const Mat3 R = V * d.asDiagonal() * U.transpose();
  fit.q = Quat(R).normalized();
  fit.t = x_bar - R * m_bar;
  double ss = 0.0;
  for (std::size_t i = 0; i < n; ++i) ss += (measured_O[i] - (R * model_M[i] + fit.t)).squaredNorm();
  fit.rms_m = std::sqrt(ss / static_cast<double>(n));
  fit.ok = true;
  return fit;
}

OtsCovariance predicted_covariance(const OtsParams& params, const RigGeometry& rig, const Quat& q_OM,
                                   const Vec3& /*p_OM_O*/, std::uint8_t seen_mask) {
  OtsCovariance cov;
  if (params.mode == OtsNoiseMode::pose) {
    const double st = params.pose_orientation_sigma_deg * kRadPerDeg;
    const double sp = params.pose_position_sigma_mm * 1e-3;
    cov.theta_O = st * st * Mat3::Identity();
    cov.p_O = sp * sp * Mat3::Identity();
    return cov;
  }
  std::array<Vec3, 4> r{};
  int n = 0;
  for (int i = 0; i < 4; ++i)
    if (seen_mask & (1u << i)) r[static_cast<std::size_t>(n++)] = rig.sphere_centres_M[static_cast<std::size_t>(i)];
  if (n < 3) {
    throw std::invalid_argument("predicted_covariance: need >= 3 spheres in seen_mask; got mask " +
                                std::to_string(seen_mask) + " (" + std::to_string(n) + " spheres)");
  }
  const Mat3 R = q_OM.normalized().toRotationMatrix();
  Vec3 r_bar = Vec3::Zero();
  for (int i = 0; i < n; ++i) r_bar += r[static_cast<std::size_t>(i)];
  r_bar /= n;
  std::array<Vec3, 4> s{};
  Mat3 M = Mat3::Zero();
  for (int i = 0; i < n; ++i) {
    s[static_cast<std::size_t>(i)] = R * (r[static_cast<std::size_t>(i)] - r_bar);
    const Vec3& si = s[static_cast<std::size_t>(i)];
    M += si.squaredNorm() * Mat3::Identity() - si * si.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> es(M, Eigen::EigenvaluesOnly);
  if (!(es.eigenvalues()(0) > 1e-9 * es.eigenvalues()(2))) {
    throw std::invalid_argument("predicted_covariance: the seen spheres (mask " + std::to_string(seen_mask) +
                                ") are collinear; the rotation about their line is unobservable");
  }
  const Mat3 M_inv = M.inverse();
  const Vec3 fle(params.fle_lateral_sigma_m, params.fle_lateral_sigma_m, params.fle_axial_sigma_m);
  const Mat3 Sigma_F = fle.cwiseAbs2().asDiagonal();
  const Vec3 c = R * r_bar;
  const Mat3 C = so3::hat(c);
  // dtheta = sum_i G_i e_i and dp = sum_i P_i e_i with G_i = M^-1 [s_i]x, P_i = I/N + [c]x G_i.
  for (int i = 0; i < n; ++i) {
    const Mat3 G = M_inv * so3::hat(s[static_cast<std::size_t>(i)]);
    const Mat3 P = Mat3::Identity() / n + C * G;
    cov.theta_O += G * Sigma_F * G.transpose();
    cov.p_O += P * Sigma_F * P.transpose();
    cov.theta_p += G * Sigma_F * P.transpose();
  }
  return cov;
}

TruthSample truth_at(const TruthTrajectory& truth, TimeNs t_ns) {
  const auto& S = truth.samples;
  if (S.empty()) throw std::invalid_argument("truth_at: empty trajectory");
  if (t_ns <= S.front().t_ns) return S.front();
  if (t_ns >= S.back().t_ns) return S.back();
  const TimeNs off = t_ns - S.front().t_ns;
  const std::size_t k = static_cast<std::size_t>(off / truth.dt_ns);
  const TimeNs rem = off % truth.dt_ns;
  if (rem == 0) return S[k];
  const TruthSample& a = S[k];
  const TruthSample& b = S[k + 1];
  const double u = static_cast<double>(rem) / static_cast<double>(truth.dt_ns);
  TruthSample s = u < 0.5 ? a : b;  // discrete fields (mask) from the nearer sample
  s.t_ns = t_ns;
  s.q_OM = a.q_OM.slerp(u, b.q_OM);
  s.q_OI1 = a.q_OI1.slerp(u, b.q_OI1);
  s.q_OI2 = a.q_OI2.slerp(u, b.q_OI2);
  s.p_OM_O = (1 - u) * a.p_OM_O + u * b.p_OM_O;
  s.p_OT_O = (1 - u) * a.p_OT_O + u * b.p_OT_O;
  s.omega_I1_I1 = (1 - u) * a.omega_I1_I1 + u * b.omega_I1_I1;
  s.omega_I2_I2 = (1 - u) * a.omega_I2_I2 + u * b.omega_I2_I2;
  s.f_I1_I1 = (1 - u) * a.f_I1_I1 + u * b.f_I1_I1;
  s.f_I2_I2 = (1 - u) * a.f_I2_I2 + u * b.f_I2_I2;
  s.stage_angle_rad = (1 - u) * a.stage_angle_rad + u * b.stage_angle_rad;
  return s;
}

OtsModel::OtsModel(const OtsParams& params, Rng rng)
    : params_(validated(params)), rng_(rng), occlusion_(params_.occlusion, rng.child("dropout")) {
  reset();
}

void OtsModel::reset() {
  noise_ = rng_.child("noise");
  timing_ = rng_.child("timing");
  outliers_ = rng_.child("outliers");
  correlated_ = rng_.child("correlated");
  correlated_error_.setZero();
  any_exposure_ = false;
  occlusion_.reset();
  last_arrival_ns_ = 0;
  any_arrival_ = false;
}

OtsModel::Frame OtsModel::measure(const TruthSample& at, const RigGeometry& rig) {
  Frame f;
  const Mat3 R = at.q_OM.normalized().toRotationMatrix();
  std::array<Vec3, 4> x_true{};
  for (std::size_t i = 0; i < 4; ++i) x_true[i] = at.p_OM_O + R * rig.sphere_centres_M[i];

  // Fixed draws per frame: 12 noise normals, 2 timing normals.
  std::array<double, 12> w{};
  for (double& v : w) v = noise_.normal();
  const double w_stamp = timing_.normal();
  const double w_arrival = timing_.normal();
  const double u_outlier = outliers_.uniform();
  const double u_three = outliers_.uniform();
  const double u_pick = outliers_.uniform();
  // The correlated error, stepped to this exposure: e_k = phi e_k-1 + sigma sqrt(1 - phi^2) w_k,
  // phi = exp(-dt / tau), drawn from its steady state at the first exposure.
  if (params_.correlated_sigma_rad > 0) {
    const Vec3 wc(correlated_.normal(), correlated_.normal(), correlated_.normal());
    const double phi =
        any_exposure_ ? std::exp(-ns_to_s(std::max<TimeNs>(at.t_ns - last_exposure_ns_, 0)) / params_.correlated_tau_s) : 0.0;
    correlated_error_ = phi * correlated_error_ + params_.correlated_sigma_rad * std::sqrt(1.0 - phi * phi) * wc;
  }
  last_exposure_ns_ = at.t_ns;
  any_exposure_ = true;
  // Motion blur: the marker's angular speed at the exposure (IMU2 rides on the marker body).
  const double blur = 1.0 + params_.motion_noise_per_rad_s * at.omega_I2_I2.norm();

  const OcclusionModel::Decision d = occlusion_.decide(at.t_ns, x_true.data(), 4, at.sphere_visible_mask);
  f.reason = d.reason;
  OtsSample& s = f.sample;
  s.spheres_seen = static_cast<std::uint8_t>(std::popcount(d.seen_mask));
  if (has(d.reason, OtsHidden::scheduled) || has(d.reason, OtsHidden::dropout)) s.spheres_seen = 0;

  if (f.reason == OtsHidden::visible) {
    if (params_.mode == OtsNoiseMode::fiducial) {
      std::array<Vec3, 4> model{}, measured{};
      std::size_t n = 0;
      const bool all_four = d.seen_mask == 0xF;
      // A sphere left out of a three-sphere pose; the pair of a wrong correspondence.
      const int left_out = all_four && u_three < params_.three_sphere_probability ? static_cast<int>(u_pick * 4.0) : -1;
      const bool swap = all_four && left_out < 0 && u_outlier < params_.outlier_probability;
      for (std::size_t i = 0; i < 4; ++i) {
        if (!(d.seen_mask & (1u << i)) || static_cast<int>(i) == left_out) continue;
        const Vec3 e(params_.fle_lateral_sigma_m * blur * w[3 * i], params_.fle_lateral_sigma_m * blur * w[3 * i + 1],
                     params_.fle_axial_sigma_m * blur * w[3 * i + 2]);
        model[n] = rig.sphere_centres_M[i];
        measured[n] = x_true[i] + e;
        ++n;
      }
      if (left_out >= 0) s.spheres_seen = 3;
      if (swap) {
        // Spheres a and b (a != b) matched to each other's model points.
        const auto a = static_cast<std::size_t>(u_pick * 4.0);
        const std::size_t b = (a + 1 + static_cast<std::size_t>(u_pick * 12.0) % 3) % 4;
        std::swap(measured[a], measured[b]);
        f.outlier = true;
      }
      const RigidFit fit = fit_rigid(std::span<const Vec3>(model.data(), n), std::span<const Vec3>(measured.data(), n));
      if (fit.ok) {
        s.q_OM = same_hemisphere(fit.q, at.q_OM);
        s.p_OM_O = fit.t;
        f.fit_rms_m = fit.rms_m;
      } else {
        f.reason |= OtsHidden::line_of_sight;  // the seen spheres do not fix a pose
      }
    } else {
      const double st = params_.pose_orientation_sigma_deg * kRadPerDeg * blur;
      const double sp = params_.pose_position_sigma_mm * 1e-3 * blur;
      s.q_OM = same_hemisphere((so3::exp_quat(st * Vec3(w[0], w[1], w[2])) * at.q_OM).normalized(), at.q_OM);
      s.p_OM_O = at.p_OM_O + sp * Vec3(w[3], w[4], w[5]);
    }
  }
  s.visible = f.reason == OtsHidden::visible;
  if (s.visible && params_.correlated_sigma_rad > 0)
    s.q_OM = same_hemisphere((so3::exp_quat(correlated_error_) * s.q_OM).normalized(), at.q_OM);
  if (!s.visible) {
    s.q_OM = Quat::Identity();
    s.p_OM_O = Vec3::Zero();
  }

  s.t_ns = at.t_ns + s_to_ns(params_.timestamp_jitter_s * w_stamp);
  const double delay_s = std::max(0.0, params_.latency_s + params_.arrival_jitter_s * w_arrival);
  TimeNs arrival = at.t_ns + s_to_ns(delay_s);
  arrival = std::max(arrival, s.t_ns);
  if (any_arrival_) arrival = std::max(arrival, last_arrival_ns_);
  s.arrival_ns = arrival;
  last_arrival_ns_ = arrival;
  any_arrival_ = true;
  return f;
}

TimeNs OtsModel::exposure_ns(double k) const { return s_to_ns(params_.phase_s + k / params_.rate_hz); }

double OtsModel::first_exposure_index(TimeNs t_ns) const {
  double k = std::ceil((ns_to_s(t_ns) - params_.phase_s) * params_.rate_hz - 1e-9);
  while (exposure_ns(k) < t_ns) k += 1.0;
  return k;
}

std::vector<OtsSample> OtsModel::simulate(const TruthTrajectory& truth, std::vector<OtsHidden>* reasons) {
  reset();
  std::vector<OtsSample> out;
  if (reasons != nullptr) reasons->clear();
  if (truth.samples.empty()) return out;
  if (truth.dt_ns <= 0) throw std::invalid_argument("OtsModel::simulate: truth dt_ns must be > 0; got " + std::to_string(truth.dt_ns));
  const TimeNs t_first = truth.samples.front().t_ns;
  const TimeNs t_last = truth.samples.back().t_ns;
  double k = first_exposure_index(t_first);
  const std::size_t expected = static_cast<std::size_t>(std::max(0.0, ns_to_s(t_last - t_first) * params_.rate_hz)) + 2;
  out.reserve(expected);
  if (reasons != nullptr) reasons->reserve(expected);
  for (TimeNs t = exposure_ns(k); t <= t_last; k += 1.0, t = exposure_ns(k)) {
    const Frame f = measure(truth_at(truth, t), truth.rig);
    out.push_back(f.sample);
    if (reasons != nullptr) reasons->push_back(f.reason);
  }
  return out;
}

std::vector<OtsSample> OtsModel::simulate_static(const StaticTruth& truth, std::vector<OtsHidden>* reasons) {
  reset();
  std::vector<OtsSample> out;
  if (reasons != nullptr) reasons->clear();
  for (const StaticPoseTruth& pose : truth.poses) {
    double k = first_exposure_index(pose.start_ns);
    TruthSample at = pose.sample;
    for (TimeNs t = exposure_ns(k); t < pose.end_ns; k += 1.0, t = exposure_ns(k)) {
      at.t_ns = t;
      const Frame f = measure(at, truth.rig);
      out.push_back(f.sample);
      if (reasons != nullptr) reasons->push_back(f.reason);
    }
  }
  return out;
}

}  // namespace otsimu::sensors
