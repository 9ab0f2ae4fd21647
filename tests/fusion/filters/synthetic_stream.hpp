#pragma once
// Synthetic sample streams for the filter tests, independent of MuJoCo and of sim/sensors: the
// marker turns about the vertical through the marker origin, angle(t) = A sin(2 pi t / T), in
// front of a still OTS; IMU2 sits at the marker origin (no lever arm), IMU1 on the OTS.
//   gyro_I2  = (I + diag(s)) * (mean rate over the sample interval) + b(t) + n,
//              n ~ N(0, sigma_g^2 / dt), b a random walk (sigma_bw sqrt(dt) per step) plus an
//              optional step; the mean rate is exact because the axis is fixed
//   accel    = specific force (+g0 up) in the IMU frame + bias + N(0, sigma_a^2 / dt)
//   OTS      = Exp(v) R_OM_true, v ~ N(0, sigma_ots^2 I) in O, at 20 Hz; visible == false inside the
//              occlusion windows; optional outliers (a fixed rotation instead of the noise)
// Every stream is reproducible from its seed (own generator, no std::normal_distribution).
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "fusion/filter.hpp"
#include "fusion/filters/config.hpp"
#include "fusion/so3.hpp"
#include "fusion/types.hpp"

namespace otsimu::testing {

// splitmix64-seeded xoshiro256**, Box-Muller normals.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    for (auto& s : s_) {
      seed += 0x9E3779B97F4A7C15ull;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      s = z ^ (z >> 31);
    }
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * kPi * u2);
    have_spare_ = true;
    return r * std::cos(2.0 * kPi * u2);
  }
  Vec3 normal3() {
    const double x = normal(), y = normal(), z = normal();
    return Vec3(x, y, z);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  bool have_spare_ = false;
  double spare_ = 0.0;
};

struct Window {
  double start_s;  // relative to the stream start
  double end_s;
};

struct Outlier {
  double t_s;          // relative to the stream start (rounded to the OTS frame at or after it)
  Vec3 rotation_rad;   // the frame reports Exp(rotation) R_OM_true
};

struct SyntheticOptions {
  std::uint64_t seed = 1;
  TimeNs t0_ns = 1'000'000'000;  // first IMU sample
  double duration_s = 30.0;
  TimeNs imu_dt_ns = 10'000'000;  // 100 Hz
  TimeNs ots_dt_ns = 50'000'000;  // 20 Hz
  double amplitude_deg = 10.0;
  double period_s = 5.0;
  // Geometry: the OTS pitched down 25 deg and turned (gravity is along no O axis); the marker,
  // IMU1 and IMU2 at generic orientations.
  Quat q_WO = Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ()) * Eigen::AngleAxisd(-1.2, Vec3::UnitX()));
  Quat q_OM0 = Quat(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
  Quat q_MI2 = Quat(Eigen::AngleAxisd(0.5, Vec3(-1, 1, 0.5).normalized()));
  Quat q_OI1 = Quat(Eigen::AngleAxisd(-0.7, Vec3(0.2, 1, -0.4).normalized()));
  Vec3 p_OM_O = Vec3(0.05, -0.02, -1.1);
  // IMU2 gyro.
  double gyro_noise_density = 0.005 * kRadPerDeg;  // [rad/s/sqrt(Hz)]
  double gyro_random_walk = 2.0e-6;                // [rad/s^2/sqrt(Hz)]
  Vec3 gyro_bias_I2 = Vec3(0.3, -0.2, 0.25) * kRadPerDeg;  // at the start [rad/s]
  Vec3 gyro_bias_step_I2 = Vec3::Zero();                   // added from bias_step_s on
  double bias_step_s = 0.0;
  Vec3 gyro_scale_error_I2 = Vec3::Zero();
  Vec3 gyro_bias_I1 = Vec3(-0.1, 0.2, 0.05) * kRadPerDeg;
  // Accelerometers.
  double accel_noise_density = 2.0e-3;  // [m/s^2/sqrt(Hz)]
  Vec3 accel_bias_I1 = Vec3(0.05, -0.03, 0.08);
  Vec3 accel_bias_I2 = Vec3(-0.04, 0.06, 0.02);
  // OTS.
  double ots_sigma_rad = 0.12 * kRadPerDeg;
  double ots_position_sigma_m = 0.25e-3;
  TimeNs ots_latency_ns = 0;
  std::vector<Window> occlusions;
  std::vector<Outlier> outliers;
  bool imu1_first = true;  // order of the two IMU samples at one instant
};

inline Vec3 vertical_O(const SyntheticOptions& o) { return o.q_WO.conjugate() * Vec3::UnitZ(); }

inline double stage_angle(const SyntheticOptions& o, double t_rel_s) {
  return o.amplitude_deg * kRadPerDeg * std::sin(2.0 * kPi * t_rel_s / o.period_s);
}

inline Quat true_q_OM(const SyntheticOptions& o, TimeNs t_ns) {
  const double t = ns_to_s(t_ns - o.t0_ns);
  return (so3::exp_quat(vertical_O(o) * stage_angle(o, t)) * o.q_OM0).normalized();
}

// The fixed direction of the marker's angular velocity in I2 axes (omega_I2 = angle' * this).
inline Vec3 rate_axis_I2(const SyntheticOptions& o) {
  return o.q_MI2.conjugate() * (o.q_OM0.conjugate() * vertical_O(o));
}

// What a perfect calibration would hand the filters (the start-up bias plus a chosen error).
inline FusionCalibration calibration_for(const SyntheticOptions& o, const Vec3& gyro_bias_error = Vec3::Zero()) {
  FusionCalibration c;
  c.q_MI2 = o.q_MI2;
  c.q_OI1 = o.q_OI1;
  c.accel_bias_I1 = o.accel_bias_I1;
  c.accel_bias_I2 = o.accel_bias_I2;
  c.gyro_bias_I2 = o.gyro_bias_I2 + gyro_bias_error;
  c.p_MT_M = Vec3(0.0, 0.0, 0.3);
  return c;
}

// Filter settings that match the stream's true noise figures.
inline FilterConfig matching_config(const SyntheticOptions& o) {
  FilterConfig c;
  c.noise.gyroscope_noise_density = o.gyro_noise_density;
  c.noise.gyroscope_random_walk = o.gyro_random_walk;
  c.noise.accelerometer_noise_density = o.accel_noise_density;
  c.noise.ots_orientation_sigma_rad = o.ots_sigma_rad;
  c.noise.ots_position_sigma_m = o.ots_position_sigma_m;
  return c;
}

inline bool occluded_at(const SyntheticOptions& o, double t_rel_s) {
  for (const Window& w : o.occlusions)
    if (t_rel_s >= w.start_s && t_rel_s < w.end_s) return true;
  return false;
}

struct Event {
  bool is_imu = true;
  ImuSample imu;
  OtsSample ots;
  // Truth at the sample's time (IMU: t_ns; OTS: its exposure time).
  Quat q_OM_true = Quat::Identity();
  Vec3 gyro_bias_I2_true = Vec3::Zero();
};

// Calls on_event(const Event&) for every sample, in arrival order. IMU samples arrive at their
// time; an OTS frame at t + latency, after the IMU samples of that instant.
template <class OnEvent>
void generate(const SyntheticOptions& o, OnEvent&& on_event) {
  Rng rng_g2(o.seed * 7919 + 1), rng_b2(o.seed * 7919 + 2), rng_g1(o.seed * 7919 + 3), rng_a(o.seed * 7919 + 4),
      rng_ots(o.seed * 7919 + 5);
  const double dt = ns_to_s(o.imu_dt_ns);
  const double sg = o.gyro_noise_density / std::sqrt(dt);
  const double sa = o.accel_noise_density / std::sqrt(dt);
  const double sbw = o.gyro_random_walk * std::sqrt(dt);
  const Vec3 f_O = o.q_WO.conjugate() * Vec3(0, 0, kStandardGravity);  // specific force at rest, in O
  const Vec3 axis_I2 = rate_axis_I2(o);
  const Mat3 S = (Vec3::Ones() + o.gyro_scale_error_I2).asDiagonal();
  const TimeNs end_ns = o.t0_ns + s_to_ns(o.duration_s);

  Vec3 bias_rw = o.gyro_bias_I2;
  TimeNs next_ots_ns = o.t0_ns;  // exposure time of the next OTS frame to generate
  std::vector<Event> waiting;    // OTS frames generated but not yet arrived
  waiting.reserve(64);
  std::vector<bool> outlier_used(o.outliers.size(), false);

  for (TimeNs t = o.t0_ns; t <= end_ns; t += o.imu_dt_ns) {
    const double t_rel = ns_to_s(t - o.t0_ns);
    bias_rw += sbw * rng_b2.normal3();
    const Vec3 bias = bias_rw + (t_rel >= o.bias_step_s ? o.gyro_bias_step_I2 : Vec3::Zero());
    const double mean_rate = (stage_angle(o, t_rel) - stage_angle(o, t_rel - dt)) / dt;
    const Quat q_OM = true_q_OM(o, t);
    const Quat q_OI2 = q_OM * o.q_MI2;

    Event e2;
    e2.imu.t_ns = t;
    e2.imu.imu = ImuId::I2;
    e2.imu.gyro_rad_s = S * (axis_I2 * mean_rate) + bias + sg * rng_g2.normal3();
    e2.imu.accel_m_s2 = q_OI2.conjugate() * f_O + o.accel_bias_I2 + sa * rng_a.normal3();
    e2.q_OM_true = q_OM;
    e2.gyro_bias_I2_true = bias;
    Event e1 = e2;
    e1.imu.imu = ImuId::I1;
    e1.imu.gyro_rad_s = o.gyro_bias_I1 + sg * rng_g1.normal3();
    e1.imu.accel_m_s2 = o.q_OI1.conjugate() * f_O + o.accel_bias_I1 + sa * rng_a.normal3();
    if (o.imu1_first) {
      on_event(e1);
      on_event(e2);
    } else {
      on_event(e2);
      on_event(e1);
    }

    // Expose the OTS frames up to now; deliver those that have arrived.
    while (next_ots_ns <= t) {
      Event f;
      f.is_imu = false;
      f.ots.t_ns = next_ots_ns;
      f.ots.arrival_ns = next_ots_ns + o.ots_latency_ns;
      const double tf = ns_to_s(next_ots_ns - o.t0_ns);
      f.q_OM_true = true_q_OM(o, next_ots_ns);
      f.gyro_bias_I2_true = bias;
      Vec3 v = o.ots_sigma_rad * rng_ots.normal3();
      const Vec3 dp = o.ots_position_sigma_m * rng_ots.normal3();
      for (std::size_t i = 0; i < o.outliers.size(); ++i) {
        if (!outlier_used[i] && tf >= o.outliers[i].t_s) {
          outlier_used[i] = true;
          v = o.outliers[i].rotation_rad;
        }
      }
      f.ots.visible = !occluded_at(o, tf);
      f.ots.spheres_seen = f.ots.visible ? 4 : 0;
      f.ots.q_OM = (so3::exp_quat(v) * f.q_OM_true).normalized();
      f.ots.p_OM_O = o.p_OM_O + dp;
      waiting.push_back(f);
      next_ots_ns += o.ots_dt_ns;
    }
    std::size_t delivered = 0;
    while (delivered < waiting.size() && waiting[delivered].ots.arrival_ns <= t) on_event(waiting[delivered++]);
    waiting.erase(waiting.begin(), waiting.begin() + static_cast<std::ptrdiff_t>(delivered));
  }
}

// Feeds one event to a filter.
inline void feed(Filter& f, const Event& e) {
  if (e.is_imu)
    f.predict(e.imu);
  else
    f.update(e.ots);
}

// |Log(R_true^T R_est)| [rad], the metric of docs/DESIGN.md section 6.
inline double orientation_error(const Quat& q_true, const Quat& q_est) { return so3::angle_between(q_true, q_est); }

// Slope of the least-squares line through (t, e) [units of e per s].
inline double ls_slope(const std::vector<std::pair<double, double>>& te) {
  double st = 0, se = 0;
  for (const auto& [t, e] : te) {
    st += t;
    se += e;
  }
  const double n = static_cast<double>(te.size());
  const double mt = st / n, me = se / n;
  double num = 0, den = 0;
  for (const auto& [t, e] : te) {
    num += (t - mt) * (e - me);
    den += (t - mt) * (t - mt);
  }
  return num / den;
}

}  // namespace otsimu::testing
