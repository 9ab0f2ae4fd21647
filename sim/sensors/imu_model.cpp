#include "sim/sensors/imu_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace otsimu::sensors {
namespace {

std::string num(double x) {
  std::ostringstream os;
  os.precision(9);
  os << x;
  return os.str();
}

std::string vec_str(const Vec3& v) {
  // Built by appending: GCC 12 warns falsely (-Wrestrict) on "(" + std::string&&.
  std::string s(1, '(');
  s.append(num(v.x())).append(", ").append(num(v.y())).append(", ").append(num(v.z())).push_back(')');
  return s;
}

// `what` makes the message only when it is needed: a scenario's models are validated once per
// Monte Carlo run, where formatting every message up front cost ~6 % of a run.
template <class Message>
void require(bool ok, const Message& what) {
  if (!ok) throw std::invalid_argument("ImuParams: " + what());
}

// `prefix` + `name` names the figure (prefix: the triad, or empty).
void require_nonneg_finite(double x, std::string_view prefix, std::string_view name) {
  require(std::isfinite(x) && x >= 0.0,
          [&] { return std::string(prefix).append(name) + " must be finite and >= 0; got " + num(x); });
}

void require_nonneg_finite(const Vec3& v, std::string_view prefix, std::string_view name) {
  require(v.allFinite() && (v.array() >= 0.0).all(),
          [&] { return std::string(prefix).append(name) + " must be finite and >= 0 per axis; got " + vec_str(v); });
}

void validate_triad(const TriadErrors& e, std::string_view p) {
  require(e.turn_on_bias.allFinite(),
          [&] { return std::string(p) + ".turn_on_bias must be finite; got " + vec_str(e.turn_on_bias); });
  require_nonneg_finite(e.turn_on_bias_sigma, p, ".turn_on_bias_sigma");
  require_nonneg_finite(e.bias_instability_sigma, p, ".bias_instability_sigma");
  // tau may be infinite (a constant random bias); it must be positive.
  require(!e.bias_instability_tau_s.hasNaN() && (e.bias_instability_tau_s.array() > 0.0).all(), [&] {
    return std::string(p) + ".bias_instability_tau_s must be > 0 per axis; got " + vec_str(e.bias_instability_tau_s);
  });
  require(e.scale_factor.allFinite() && (e.scale_factor.array() > -1.0).all(),
          [&] { return std::string(p) + ".scale_factor must be finite and > -1; got " + vec_str(e.scale_factor); });
  require_nonneg_finite(e.scale_factor_sigma, p, ".scale_factor_sigma");
  require(e.misalignment.allFinite(), [&] { return std::string(p) + ".misalignment must be finite"; });
  require(e.misalignment.diagonal().isZero(0.0), [&] {
    return std::string(p) + ".misalignment must have a zero diagonal (scale errors go in scale_factor); got diagonal " +
           vec_str(e.misalignment.diagonal());
  });
  require_nonneg_finite(e.misalignment_sigma_rad, p, ".misalignment_sigma_rad");
  require(e.nonorthogonality.allFinite(),
          [&] { return std::string(p) + ".nonorthogonality must be finite; got " + vec_str(e.nonorthogonality); });
  require_nonneg_finite(e.quantisation, p, ".quantisation");
  require(!std::isnan(e.range) && e.range > 0.0,
          [&] { return std::string(p) + ".range must be > 0 (infinity = none); got " + num(e.range); });
  const BiasChange& c = e.bias_change;
  require(!std::isnan(c.step_time_s), [&] { return std::string(p) + ".bias_change.step_time_s is NaN"; });
  require(c.step.allFinite(),
          [&] { return std::string(p) + ".bias_change.step must be finite; got " + vec_str(c.step); });
  require(std::isfinite(c.ramp_start_s),
          [&] { return std::string(p) + ".bias_change.ramp_start_s must be finite; got " + num(c.ramp_start_s); });
  require(!std::isnan(c.ramp_end_s) && c.ramp_end_s >= c.ramp_start_s, [&] {
    return std::string(p) + ".bias_change.ramp_end_s must be >= ramp_start_s (" + num(c.ramp_start_s) + "); got " +
           num(c.ramp_end_s);
  });
  require(c.ramp_rate.allFinite(),
          [&] { return std::string(p) + ".bias_change.ramp_rate must be finite; got " + vec_str(c.ramp_rate); });
}

// Draws each off-diagonal entry N(0, sigma^2).
Mat3 draw_misalignment(double sigma, Rng& rng) {
  Mat3 A = Mat3::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (i != j) A(i, j) = sigma * rng.normal();
  return A;
}

template <class Normals>  // Rng or NormalStream
Vec3 draw_vec(const Vec3& sigma, Normals& rng) {
  const double a = rng.normal(), b = rng.normal(), c = rng.normal();
  return Vec3(sigma.x() * a, sigma.y() * b, sigma.z() * c);
}

}  // namespace

Vec3 BiasChange::at(double t_s) const {
  Vec3 b = Vec3::Zero();
  if (t_s >= step_time_s) b += step;
  if (t_s > ramp_start_s) b += ramp_rate * (std::min(t_s, ramp_end_s) - ramp_start_s);
  return b;
}

// Gyro defaults. Ranges and LSB: MPU-9250 at its +-500 deg/s full scale, 16 bit (65.5 LSB per
// deg/s). Turn-on bias: the raw zero-rate-output tolerance is +-5 deg/s; boards of the EBIMU kind
// trim it, and what is left we take as 0.5 deg/s (1 sigma) -- the start-up rest measures it
// anyway. Bias instability: consumer MEMS Allan floors are ~5-20 deg/h; 0.002 deg/s (7.2 deg/h)
// with tau = 300 s changes the bias by ~0.0007 deg/s over 20 s, below the paper's Table 4 rates.
// Scale and misalignment: no gyro figure in the paper; the same class as the accelerometer
// (1 % and 6 mrad, i.e. the datasheet's +-3 % / +-2 % tolerances at about 3 sigma).
Mat3 TriadErrors::fixed_misalignment() const {
  Mat3 m = misalignment;
  m(0, 1) += nonorthogonality[0];
  m(1, 0) += nonorthogonality[0];
  m(0, 2) += nonorthogonality[1];
  m(2, 0) += nonorthogonality[1];
  m(1, 2) += nonorthogonality[2];
  m(2, 1) += nonorthogonality[2];
  return m;
}

TriadErrors ImuParams::default_gyro() {
  TriadErrors e;
  e.turn_on_bias_sigma = Vec3::Constant(0.5 * kRadPerDeg);
  e.bias_instability_sigma = Vec3::Constant(0.002 * kRadPerDeg);
  e.bias_instability_tau_s = Vec3::Constant(300.0);
  e.scale_factor_sigma = Vec3::Constant(0.01);
  e.misalignment_sigma_rad = 0.006;
  e.quantisation = kRadPerDeg / 65.5;
  e.range = 500.0 * kRadPerDeg;
  return e;
}

// Accelerometer defaults, constrained by the paper's Table 2 (RMS of |a| - g0 over 60 static
// poses: 0.0695 g0 before and 0.0091 g0 after DC-bias removal). For poses spread over the sphere
// (u uniform) and small errors, |a| - g0 ~ u.b + g0 (sum_i s_i u_i^2 + sum_{i!=j} A_ij u_i u_j) + n:
//  * before removal the bias term dominates, RMS ~ sqrt(sum sigma_b^2 / 3): the MPU-9250's zero-g
//    tolerances (+-60 mg on x, y, +-80 mg on z) taken as 1 sigma give 0.067 g0 (0.068 g0 with the
//    second-order and residual terms), matching 0.0695 g0;
//  * after removal what is left is E[RMS^2] = 0.6 sigma_s^2 + 0.4 sigma_A^2 + sigma_n^2 (using
//    E[u_i^4] = 1/5, E[u_i^2 u_j^2] = 1/15): with sigma_s = 1 %, sigma_A = 6 mrad and the white
//    noise of a single 100 Hz reading (300 ug/sqrt(Hz) * sqrt(100 Hz) = 0.003 g0) that is
//    sqrt(6.0e-5 + 1.44e-5 + 9.0e-6) = 0.0091 g0, as in Table 2.
// Bias instability 0.5 mg with tau = 300 s (consumer MEMS floors are 0.1-1 mg). Range +-4 g0,
// 16 bit (8192 LSB/g0).
TriadErrors ImuParams::default_accel() {
  TriadErrors e;
  e.turn_on_bias_sigma = Vec3(0.06, 0.06, 0.08) * kStandardGravity;
  e.bias_instability_sigma = Vec3::Constant(0.5e-3 * kStandardGravity);
  e.bias_instability_tau_s = Vec3::Constant(300.0);
  e.scale_factor_sigma = Vec3::Constant(0.01);
  e.misalignment_sigma_rad = 0.006;
  e.quantisation = kStandardGravity / 8192.0;
  e.range = 4.0 * kStandardGravity;
  return e;
}

ImuParams ImuParams::ideal(double rate_hz) {
  ImuParams p;
  p.rate_hz = rate_hz;
  p.gyroscope_noise_density = 0.0;
  p.gyroscope_random_walk = 0.0;
  p.accelerometer_noise_density = 0.0;
  p.accelerometer_random_walk = 0.0;
  p.gyro = TriadErrors{};
  p.accel = TriadErrors{};
  return p;
}

void ImuParams::validate() const {
  require(std::isfinite(rate_hz) && rate_hz > 0.0,
          [&] { return "rate_hz must be finite and > 0; got " + num(rate_hz); });
  require_nonneg_finite(gyroscope_noise_density, "", "gyroscope_noise_density");
  require_nonneg_finite(gyroscope_random_walk, "", "gyroscope_random_walk");
  require_nonneg_finite(accelerometer_noise_density, "", "accelerometer_noise_density");
  require_nonneg_finite(accelerometer_random_walk, "", "accelerometer_random_walk");
  require(std::isfinite(timestamp_jitter_s) && timestamp_jitter_s >= 0.0 && timestamp_jitter_s <= 0.1,
          [&] { return "timestamp_jitter_s must be in [0, 0.1]; got " + num(timestamp_jitter_s); });
  validate_triad(gyro, "gyro");
  validate_triad(accel, "accel");
}

Mat3 ImuTurnOn::gyro_matrix() const {
  return (Vec3::Ones() + gyro_scale).asDiagonal() * (Mat3::Identity() + gyro_misalignment);
}

Mat3 ImuTurnOn::accel_matrix() const {
  return (Vec3::Ones() + accel_scale).asDiagonal() * (Mat3::Identity() + accel_misalignment);
}

ImuModel::ImuModel(const ImuParams& params, ImuId id, Rng rng)
    : params_(params), id_(id), rng_(rng), noise_root_(rng) {
  params_.validate();
  period_ns_ = s_to_ns(1.0 / params_.rate_hz);
  if (period_ns_ <= 0) {
    throw std::invalid_argument("ImuModel: rate_hz = " + num(params_.rate_hz) + " gives a sampling period below 1 ns");
  }
  dt_s_ = ns_to_s(period_ns_);
  gyro_step_ = BiasStep::over(params_.gyroscope_random_walk, params_.gyro, dt_s_);
  accel_step_ = BiasStep::over(params_.accelerometer_random_walk, params_.accel, dt_s_);

  // Turn-on draws, in a fixed order from their own stream.
  Rng draw = rng_.child("turn_on");
  turn_on_.gyro_bias = params_.gyro.turn_on_bias + draw_vec(params_.gyro.turn_on_bias_sigma, draw);
  turn_on_.accel_bias = params_.accel.turn_on_bias + draw_vec(params_.accel.turn_on_bias_sigma, draw);
  turn_on_.gyro_scale = params_.gyro.scale_factor + draw_vec(params_.gyro.scale_factor_sigma, draw);
  turn_on_.accel_scale = params_.accel.scale_factor + draw_vec(params_.accel.scale_factor_sigma, draw);
  turn_on_.gyro_misalignment = params_.gyro.fixed_misalignment() + draw_misalignment(params_.gyro.misalignment_sigma_rad, draw);
  turn_on_.accel_misalignment =
      params_.accel.fixed_misalignment() + draw_misalignment(params_.accel.misalignment_sigma_rad, draw);
  gyro_T_ = turn_on_.gyro_matrix();
  accel_T_ = turn_on_.accel_matrix();
  reset();
}

void ImuModel::set_noise_session(std::string_view session) {
  noise_root_ = session.empty() ? rng_ : rng_.child(session);
  reset();
}

void ImuModel::reset() {
  gyro_noise_ = NormalStream(noise_root_.child("gyro_noise"));
  accel_noise_ = NormalStream(noise_root_.child("accel_noise"));
  gyro_bias_rng_ = NormalStream(noise_root_.child("gyro_bias"));
  accel_bias_rng_ = NormalStream(noise_root_.child("accel_bias"));
  stamp_rng_ = NormalStream(noise_root_.child("stamp"));
  last_stamp_ns_ = 0;
  first_stamp_ = true;
  gyro_rw_.setZero();
  accel_rw_.setZero();
  // Bias instability starts from its stationary distribution (the sensor has been on a while).
  gyro_gm_ = draw_vec(params_.gyro.bias_instability_sigma, gyro_bias_rng_);
  accel_gm_ = draw_vec(params_.accel.bias_instability_sigma, accel_bias_rng_);
  first_ = true;
}

namespace {

double quantise_saturate(double y, const TriadErrors& e) {
  y = std::clamp(y, -e.range, e.range);
  if (e.quantisation > 0.0) {
    y = std::nearbyint(y / e.quantisation) * e.quantisation;
    // Rounding can step one LSB past the range; real converters clip at their last code.
    if (y > e.range) y -= e.quantisation;
    if (y < -e.range) y += e.quantisation;
  }
  return y;
}

}  // namespace

// One step of the bias random walk and the Gauss-Markov bias instability over dt:
//   rw += K sqrt(dt) w,   gm = phi gm + sigma sqrt(1 - phi^2) w,   phi = exp(-dt / tau).
// Exact for any dt (both are linear Gaussian processes), so m intervals are one step of m dt.
ImuModel::BiasStep ImuModel::BiasStep::over(double random_walk, const TriadErrors& e, double dt_s) {
  BiasStep b;
  b.rw_sigma = random_walk * std::sqrt(dt_s);
  for (int i = 0; i < 3; ++i) {
    b.phi[i] = std::exp(-dt_s / e.bias_instability_tau_s[i]);
    b.gm_sigma[i] = e.bias_instability_sigma[i] * std::sqrt(std::max(0.0, 1.0 - b.phi[i] * b.phi[i]));
  }
  return b;
}

// Always draws six normals so that the stream stays aligned whatever the parameters.
void ImuModel::BiasStep::apply(Vec3& rw, Vec3& gm, NormalStream& rng) const {
  for (int i = 0; i < 3; ++i) {
    const double w_rw = rng.normal();
    const double w_gm = rng.normal();
    rw[i] += rw_sigma * w_rw;
    gm[i] = phi[i] * gm[i] + gm_sigma[i] * w_gm;
  }
}

void ImuModel::skip_intervals(std::int64_t intervals) {
  if (intervals <= 0) return;
  const double span_s = dt_s_ * static_cast<double>(intervals);
  BiasStep::over(params_.gyroscope_random_walk, params_.gyro, span_s).apply(gyro_rw_, gyro_gm_, gyro_bias_rng_);
  BiasStep::over(params_.accelerometer_random_walk, params_.accel, span_s).apply(accel_rw_, accel_gm_, accel_bias_rng_);
}

Vec3 ImuModel::apply_triad(const TriadErrors& e, const Mat3& T, const Vec3& bias, double white_sigma, const Vec3& x,
                           NormalStream& noise) const {
  const double n0 = noise.normal(), n1 = noise.normal(), n2 = noise.normal();
  const Vec3 y = T * x + bias + white_sigma * Vec3(n0, n1, n2);
  return Vec3(quantise_saturate(y.x(), e), quantise_saturate(y.y(), e), quantise_saturate(y.z(), e));
}

ImuSample ImuModel::measure(TimeNs t_ns, const Vec3& omega_true, const Vec3& f_true, ImuBiasSample* bias_out) {
  if (!first_) {
    gyro_step_.apply(gyro_rw_, gyro_gm_, gyro_bias_rng_);
    accel_step_.apply(accel_rw_, accel_gm_, accel_bias_rng_);
  }
  first_ = false;
  const double t_s = ns_to_s(t_ns);
  const Vec3 b_g = turn_on_.gyro_bias + gyro_rw_ + gyro_gm_ + params_.gyro.bias_change.at(t_s);
  const Vec3 b_a = turn_on_.accel_bias + accel_rw_ + accel_gm_ + params_.accel.bias_change.at(t_s);
  // Discrete white noise of an averaging sensor: sigma = density / sqrt(dt).
  const double sg = params_.gyroscope_noise_density / std::sqrt(dt_s_);
  const double sa = params_.accelerometer_noise_density / std::sqrt(dt_s_);

  ImuSample s;
  s.t_ns = t_ns;
  if (params_.timestamp_jitter_s > 0.0) {
    s.t_ns += s_to_ns(params_.timestamp_jitter_s * stamp_rng_.normal());
    if (!first_stamp_ && s.t_ns <= last_stamp_ns_) s.t_ns = last_stamp_ns_ + 1;
  }
  first_stamp_ = false;
  last_stamp_ns_ = s.t_ns;
  s.imu = id_;
  s.gyro_rad_s = apply_triad(params_.gyro, gyro_T_, b_g, sg, omega_true, gyro_noise_);
  s.accel_m_s2 = apply_triad(params_.accel, accel_T_, b_a, sa, f_true, accel_noise_);
  if (bias_out != nullptr) {
    bias_out->t_ns = t_ns;
    bias_out->gyro_rad_s = b_g;
    bias_out->accel_m_s2 = b_a;
  }
  return s;
}

ImuInputs ImuModel::inputs(const TruthTrajectory& truth) const {
  ImuInputs in;
  const auto& S = truth.samples;
  if (S.empty()) return in;
  if (truth.dt_ns <= 0) throw std::invalid_argument("ImuModel::simulate: truth dt_ns must be > 0; got " + std::to_string(truth.dt_ns));
  if (S.front().t_ns != 0) {
    throw std::invalid_argument("ImuModel::simulate: truth must start at t = 0; first sample at t_ns = " +
                                std::to_string(S.front().t_ns));
  }
  if (period_ns_ % truth.dt_ns != 0) {
    throw std::invalid_argument("ImuModel::simulate: the IMU period (" + std::to_string(period_ns_) +
                                " ns at rate_hz = " + num(params_.rate_hz) +
                                ") must be a whole number of truth steps (dt_ns = " + std::to_string(truth.dt_ns) + ")");
  }
  const std::size_t n = static_cast<std::size_t>(period_ns_ / truth.dt_ns);
  // Only the last sample is checked per reading; a trajectory built by the simulator or
  // make_axis_rotation is evenly spaced by construction.
  const bool i1 = id_ == ImuId::I1;
  const std::size_t count = (S.size() - 1) / n;
  in.t_ns.reserve(count);
  in.omega.reserve(count);
  in.f.reserve(count);
  const double inv_n = 1.0 / static_cast<double>(n);
  for (std::size_t k = 1; k <= count; ++k) {
    const std::size_t j = k * n;
    const TimeNs expect = static_cast<TimeNs>(j) * truth.dt_ns;
    if (S[j].t_ns != expect) {
      throw std::invalid_argument("ImuModel::simulate: truth is not evenly spaced: samples[" + std::to_string(j) +
                                  "].t_ns = " + std::to_string(S[j].t_ns) + ", expected " + std::to_string(expect));
    }
    Vec3 w, f;
    if (params_.average_over_interval) {
      // Trapezoid over (t_j - n dt, t_j]: exact for truth that is linear between samples.
      const TruthSample& a = S[j - n];
      const TruthSample& b = S[j];
      w = 0.5 * ((i1 ? a.omega_I1_I1 : a.omega_I2_I2) + (i1 ? b.omega_I1_I1 : b.omega_I2_I2));
      f = 0.5 * ((i1 ? a.f_I1_I1 : a.f_I2_I2) + (i1 ? b.f_I1_I1 : b.f_I2_I2));
      for (std::size_t i = j - n + 1; i < j; ++i) {
        w += i1 ? S[i].omega_I1_I1 : S[i].omega_I2_I2;
        f += i1 ? S[i].f_I1_I1 : S[i].f_I2_I2;
      }
      w *= inv_n;
      f *= inv_n;
    } else {
      w = i1 ? S[j].omega_I1_I1 : S[j].omega_I2_I2;
      f = i1 ? S[j].f_I1_I1 : S[j].f_I2_I2;
    }
    in.t_ns.push_back(S[j].t_ns);
    in.omega.push_back(w);
    in.f.push_back(f);
  }
  return in;
}

std::vector<ImuSample> ImuModel::simulate(const TruthTrajectory& truth, std::vector<ImuBiasSample>* bias_out) {
  return simulate(inputs(truth), bias_out);
}

std::vector<ImuSample> ImuModel::simulate(const ImuInputs& in, std::vector<ImuBiasSample>* bias_out) {
  reset();
  std::vector<ImuSample> out;
  if (bias_out != nullptr) bias_out->clear();
  const std::size_t count = in.t_ns.size();
  if (in.omega.size() != count || in.f.size() != count) {
    throw std::invalid_argument("ImuModel::simulate: ImuInputs fields differ in length");
  }
  out.reserve(count);
  if (bias_out != nullptr) bias_out->reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    ImuBiasSample b;
    out.push_back(measure(in.t_ns[k], in.omega[k], in.f[k], bias_out != nullptr ? &b : nullptr));
    if (bias_out != nullptr) bias_out->push_back(b);
  }
  return out;
}

std::vector<ImuSample> ImuModel::simulate_static(const StaticTruth& truth, std::vector<ImuBiasSample>* bias_out) {
  reset();
  std::vector<ImuSample> out;
  if (bias_out != nullptr) bias_out->clear();
  const bool i1 = id_ == ImuId::I1;
  std::int64_t last_k = 0;  // interval index of the previous reading (0: turn-on)
  TimeNs prev_end = 0;
  for (std::size_t p = 0; p < truth.poses.size(); ++p) {
    const StaticPoseTruth& pose = truth.poses[p];
    if (pose.end_ns < pose.start_ns || pose.start_ns < prev_end) {
      throw std::invalid_argument("ImuModel::simulate_static: poses must be in time order and not overlap; pose " +
                                  std::to_string(p) + " is [" + std::to_string(pose.start_ns) + ", " +
                                  std::to_string(pose.end_ns) + ") ns");
    }
    prev_end = pose.end_ns;
    const Vec3& w = i1 ? pose.sample.omega_I1_I1 : pose.sample.omega_I2_I2;
    const Vec3& f = i1 ? pose.sample.f_I1_I1 : pose.sample.f_I2_I2;
    // First k >= 1 with k T >= start.
    std::int64_t k = std::max<std::int64_t>(1, (pose.start_ns + period_ns_ - 1) / period_ns_);
    for (; k * period_ns_ < pose.end_ns; ++k) {
      // The reading at k carries k - 1 interval steps since turn-on, as in simulate(): measure()
      // takes one of them (none for the first reading), the rest of the gap is skipped.
      skip_intervals(k - last_k - 1);
      ImuBiasSample b;
      out.push_back(measure(k * period_ns_, w, f, bias_out != nullptr ? &b : nullptr));
      if (bias_out != nullptr) bias_out->push_back(b);
      last_k = k;
    }
  }
  return out;
}

}  // namespace otsimu::sensors
