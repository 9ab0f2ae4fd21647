#include "bench/studies/characterise.hpp"

#include <fmt/format.h>
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <system_error>

#include "fusion/calibration/static_detection.hpp"
#include "fusion/so3.hpp"

namespace otsimu::bench {
namespace {

namespace ch = characterisation;

// A Gauss-Markov bias of steady-state sigma s and correlation time T has its largest Allan
// deviation 0.6174 s at tau = 1.8926 T (IEEE Std 952's exponentially correlated noise).
constexpr double kGmPeakAdev = 0.6174;
constexpr double kGmPeakTau = 1.8926;

FittedFigure& add(Characterisation& c, std::string key, std::vector<double> value, std::vector<double> sigma,
                  std::string unit, bool written, std::string note = "") {
  c.figures.push_back({std::move(key), std::move(value), std::move(sigma), std::move(unit), written, std::move(note)});
  return c.figures.back();
}

std::vector<double> v3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

void warn(Characterisation& c, const std::string& s) { c.warnings.push_back(s); }

// A written value beyond its key's range is an error: the fragment would not load.
void require_range(double v, double lo, double hi, const std::string& key, const std::string& why) {
  if (!(v >= lo && v <= hi))
    throw std::invalid_argument(fmt::format("the fitted {} = {:.6g} is outside the key's range [{:g}, {:g}]: {}", key, v, lo,
                                            hi, why));
}

// The channels of one sensor ("gyro" / "accel") of the Allan study, with their uncertainties.
struct SensorNoise {
  double n = 0, n_sigma = 0, k = 0, k_sigma = 0;
  bool k_resolved = true, b_interior = true;
  double b_adev_min = 0, b_tau = 0;
  double b_excess = 0;  // the floor's Allan deviation beyond N and K's there (largest axis)
  Vec3 n_axis = Vec3::Zero();
};
SensorNoise sensor_noise(const Characterisation& c, const std::string& sensor) {
  SensorNoise s;
  double n2 = 0, k2 = 0, dn = 0, dk = 0, kbound2 = 0;
  int axis = 0;
  for (std::size_t i = 0; i < c.allan.channels.size(); ++i) {
    const AllanChannel& ac = c.allan.channels[i];
    if (ac.name.rfind(sensor, 0) != 0) continue;
    const ch::AllanFitUncertainty& u = c.allan_sigma[i];
    s.n_axis[axis++] = ac.fit.white_density;
    n2 += ac.fit.white_density * ac.fit.white_density;
    k2 += ac.fit.random_walk * ac.fit.random_walk;
    dn += std::pow(ac.fit.white_density * u.white_density_sigma, 2);
    dk += std::pow(ac.fit.random_walk * u.random_walk_sigma, 2);
    kbound2 += u.random_walk_sigma * u.random_walk_sigma;
    s.k_resolved = s.k_resolved && u.random_walk_resolved;
    s.b_interior = s.b_interior && !ac.bias_instability_upper_bound;
    const double adev_min = ac.bias_instability * 0.664, tau = ac.tau_at_min_s;
    const double nk2 = std::pow(ac.fit.white_density, 2) / tau + std::pow(ac.fit.random_walk, 2) * tau / 3.0;
    const double excess = adev_min * adev_min > 1.5 * nk2 ? std::sqrt(adev_min * adev_min - nk2) : 0.0;
    if (excess > s.b_excess) {
      s.b_excess = excess;
      s.b_tau = tau;
    }
    s.b_adev_min = std::max(s.b_adev_min, adev_min);
  }
  // The RMS over the axes (the model has one density for all three): d rms = sqrt(sum (x_i dx_i)^2) / (3 rms).
  s.n = std::sqrt(n2 / 3.0);
  s.k = std::sqrt(k2 / 3.0);
  s.n_sigma = s.n > 0 ? std::sqrt(dn) / (3.0 * s.n) : 0.0;
  // K = 0 on every axis: the RMS of the axes' 1-sigma bounds.
  s.k_sigma = s.k > 0 ? std::max(std::sqrt(dk) / (3.0 * s.k), 0.0) : std::sqrt(kbound2 / 3.0);
  return s;
}

// The Allan study of IMU2 over the rest and the noise keys.
void fit_imu_noise(Characterisation& c, const std::vector<Vec3>& gyro, const std::vector<Vec3>& accel, std::size_t b,
                   std::size_t e) {
  c.allan.file = c.source;
  c.allan.rate_hz = c.imu_rate.rate_hz;
  c.allan.samples = e - b;
  c.allan.duration_s = static_cast<double>(e - b) / c.imu_rate.rate_hz;
  try {
    c.allan.channels = allan_channels(gyro, accel, b, e, c.imu_rate.rate_hz);
  } catch (const std::invalid_argument& x) {
    throw std::invalid_argument(std::string("the Allan deviation over the start-up rest: ") + x.what());
  }
  for (const AllanChannel& ac : c.allan.channels) c.allan_sigma.push_back(ch::allan_fit_uncertainty(ac.curve, ac.fit));
  const double rest = c.allan.duration_s;
  for (const bool is_gyro : {true, false}) {
    const SensorNoise s = sensor_noise(c, is_gyro ? "gyro" : "accel");
    const std::string kind = is_gyro ? "gyroscope" : "accelerometer";
    const std::string du = is_gyro ? "rad/s/sqrt(Hz)" : "m/s^2/sqrt(Hz)", ku = is_gyro ? "rad/s^2/sqrt(Hz)" : "m/s^3/sqrt(Hz)";
    const double cap = is_gyro ? 0.05 : 1.0;  // 2.9 deg/s/sqrt(Hz), 0.1 g0/sqrt(Hz): no IMU is this noisy at rest
    if (!(s.n > 0) || s.n > cap)
      throw std::invalid_argument(fmt::format("the {} white noise over the rest is {:.4g} {}, beyond any IMU at rest "
                                              "(at most {:g}): the rest is not still, or the units are wrong",
                                              kind, s.n, du, cap));
    (is_gyro ? c.imu2.gyroscope_noise_density : c.imu2.accelerometer_noise_density) = s.n;
    add(c, "imu2." + kind + "_noise_density", {s.n}, {s.n_sigma}, du, true, "RMS of the three axes");
    if (s.k_resolved) {
      (is_gyro ? c.imu2.gyroscope_random_walk : c.imu2.accelerometer_random_walk) = s.k;
      add(c, "imu2." + kind + "_random_walk", {s.k}, {s.k_sigma}, ku, true, "RMS of the three axes");
    } else {
      const std::string why = fmt::format("not resolved in {:.1f} s of rest (below about {:.3g} {}); the scenario's "
                                          "default stays",
                                          rest, std::max(s.k, 0.0) + 2 * s.k_sigma, ku);
      add(c, "imu2." + kind + "_random_walk", {s.k}, {s.k_sigma}, ku, false, why);
      warn(c, kind + "_random_walk " + why);
    }
    if (!is_gyro) continue;
    if (s.b_interior && s.b_excess > 0) {
      const double sigma = s.b_excess / kGmPeakAdev, tau = s.b_tau / kGmPeakTau;
      c.imu2.gyro.bias_instability_sigma = Vec3::Constant(sigma);
      c.imu2.gyro.bias_instability_tau_s = Vec3::Constant(tau);
      add(c, "imu2.gyro.bias_instability_deg_s", {sigma * kDegPerRad}, {sigma * kDegPerRad * 0.5}, "deg/s", true,
          "the Allan floor beyond N and K as a Gauss-Markov bias (largest axis; sigma a factor-2 guess)");
      add(c, "imu2.gyro.bias_instability_tau_s", {tau}, {tau * 0.5}, "s", true, "tau at the minimum / 1.89");
    } else {
      const std::string why = !s.b_interior ? fmt::format("not seen in {:.1f} s of rest (the Allan curve falls to its "
                                                          "end); the scenario's default stays",
                                                          rest)
                                            : "the curve's floor is N and K's crossing, nothing beyond them; the "
                                              "scenario's default stays";
      add(c, "imu2.gyro.bias_instability_deg_s", {s.b_adev_min / kGmPeakAdev * kDegPerRad}, {0.0}, "deg/s", false, why);
    }
  }
}

// The mean rate at rest (turn-on bias), and the accelerometer's bias along gravity.
void fit_rest_bias(Characterisation& c, const std::vector<Vec3>& gyro, const std::vector<Vec3>& accel, std::size_t b,
                   std::size_t e) {
  const std::span<const Vec3> g(gyro.data() + b, e - b);
  const Vec3 bias = calib::gyro_bias_at_rest(g).bias;
  const double T = c.allan.duration_s;
  Vec3 sigma = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    const AllanChannel& ac = c.allan.channels[static_cast<std::size_t>(i)];
    sigma[i] = std::hypot(ac.fit.white_density / std::sqrt(T), ac.fit.random_walk * std::sqrt(T / 3.0));
  }
  c.imu2.gyro.turn_on_bias = bias;
  c.imu2.gyro.turn_on_bias_sigma = Vec3::Zero();
  c.rest_bias_sigma_rad_s = sigma;
  add(c, "imu2.gyro.turn_on_bias_deg_s", v3(bias * kDegPerRad), v3(sigma * kDegPerRad), "deg/s", true, "mean over the rest");
  add(c, "imu2.gyro.turn_on_bias_sigma_deg_s", {0.0}, {0.0}, "deg/s", true, "the bias is measured, not drawn");
  Vec3 f = Vec3::Zero();
  for (std::size_t i = b; i < e; ++i) f += accel[i];
  f /= static_cast<double>(e - b);
  c.accel_bias_along_gravity_m_s2 = f.norm() - kStandardGravity;
  c.accel_bias_along_gravity_sigma_m_s2 = c.imu2.accelerometer_noise_density / std::sqrt(T);
}

// The OTS noise: sigma(w) = sigma0 (1 + c |w|) through the rest and the motion's speed bins.
void fit_ots_growth(Characterisation& c) {
  const MotionCalibrationResult& m = c.motion;
  if (!m.ots_noise) {
    warn(c, "the OTS noise in motion was not estimated: " + m.ots_noise_note);
    return;
  }
  try {
    c.ots_growth = ch::fit_ots_noise_growth(m.ots_noise->bins, c.ots_still);
  } catch (const std::invalid_argument& x) {
    warn(c, std::string("the OTS noise's growth with speed was not fitted: ") + x.what());
    return;
  }
  const ch::OtsNoiseGrowth& g = *c.ots_growth;
  if (!(g.sigma0_rad > 0))
    throw std::invalid_argument(fmt::format("the OTS noise line through the speed bins meets zero speed at {:.4g} deg: "
                                            "no positive noise at rest fits the pose model",
                                            g.sigma0_rad * kDegPerRad));
  c.ots.model = OtsSpec::Model::kPose;
  c.ots.orientation_noise_deg = g.sigma0_rad * kDegPerRad;
  add(c, "ots.model", {}, {}, "", true, "pose: the noise on the reported orientation, per axis");
  add(c, "ots.orientation_noise_deg", {c.ots.orientation_noise_deg}, {g.sigma0_sigma_rad * kDegPerRad}, "deg", true,
      c.ots_still.n >= 10 ? "sigma0 of the line through the rest and the speed bins" : "sigma0 of the line through the speed bins");
  // Per rad/s -> per deg/s (the runner's conversion, inverted).
  double per_deg = g.growth_per_rad_s * kRadPerDeg;
  const double per_deg_sigma = g.growth_sigma_per_rad_s * kRadPerDeg;
  if (per_deg < 0) {
    warn(c, fmt::format("the OTS noise falls with speed ({:.3g} +- {:.3g} per deg/s): written as 0", per_deg, per_deg_sigma));
    per_deg = 0;
  }
  require_range(per_deg, 0, 10, "ots.motion_noise_per_deg_s", "the OTS noise's growth with speed");
  c.ots.motion_noise_per_deg_s = per_deg;
  add(c, "ots.motion_noise_per_deg_s", {per_deg}, {per_deg_sigma}, "per deg/s", true,
      "sigma(w) = orientation_noise_deg (1 + this |w| [deg/s])");
}

// A figure the motion fits better than the rest: the rest's entry stays as a comment.
void supersede(Characterisation& c, const std::string& key, const std::string& why) {
  for (FittedFigure& f : c.figures)
    if (f.key == key && f.written) {
      f.written = false;
      f.note = "the rest's figure, " + why;
    }
}

// The bias in motion against the rest's (after fit_disagreement's structure function).
void fit_bias_step(Characterisation& c, const calib::GyroIntegral& gyro, std::span<const calib::OrientationIncrement> inc,
                   const CharacteriseSettings& set) {
  const MotionCalibrationResult& m = c.motion;
  const ch::DisagreementFit& f = *c.disagreement;
  // The bias in motion against the rest's: a change since start-up (the paper's motivation) the
  // gyro-only filter keeps and the fusion filters learn. Its 1 sigma per axis: the rest's, and the
  // motion mean's, the larger of two: from the disagreement at the longest interval T_L,
  // sqrt(D(T_L)) / T_L over the T_motion / T_L independent intervals the motion holds; and from the
  // scatter of the gyro map's bias refitted on five contiguous parts of the motion (a bias that
  // depends on the motion, e.g. on the rate, scatters there and is no step).
  if (m.map && !f.lag_s.empty()) {
    const double TL = f.lag_s.back(), Tm = ns_to_s(inc.back().t1_ns - inc.front().t0_ns);
    const double from_d = std::sqrt(f.var_rad2.back()) / TL / std::sqrt(std::max(1.0, Tm / TL));
    constexpr int kParts = 5;
    std::vector<Vec3> part_bias;
    for (int k = 0; k < kParts; ++k) {
      const std::size_t lo = inc.size() * static_cast<std::size_t>(k) / kParts;
      const std::size_t hi = inc.size() * static_cast<std::size_t>(k + 1) / kParts;
      try {
        part_bias.push_back(calib::estimate_gyro_map(gyro, inc.subspan(lo, hi - lo), c.imu2.clock_offset_s, set.motion.fit).bias);
      } catch (const std::exception&) {
      }
    }
    Vec3 from_parts = Vec3::Constant(std::numeric_limits<double>::infinity());
    if (part_bias.size() >= 3) {
      Vec3 mean = Vec3::Zero(), var = Vec3::Zero();
      for (const Vec3& b : part_bias) mean += b;
      mean /= static_cast<double>(part_bias.size());
      for (const Vec3& b : part_bias) var += (b - mean).cwiseAbs2();
      const double n = static_cast<double>(part_bias.size());
      from_parts = (var / (n - 1.0) / n).cwiseSqrt();
    }
    const Vec3 step = m.map->bias - c.imu2.gyro.turn_on_bias;
    // Written when the change is beyond the 99 % point of chi-square(3) (11.34) over its axes.
    Vec3 sigma;
    double chi2 = 0;
    for (int i = 0; i < 3; ++i) {
      sigma[i] = std::hypot(c.rest_bias_sigma_rad_s[i], std::max(from_d, from_parts[i]));
      chi2 += std::pow(step[i] / sigma[i], 2);
    }
    const bool beyond = chi2 > 11.345;
    if (beyond) {
      c.imu2.gyro.bias_change.step = step;
      c.imu2.gyro.bias_change.step_time_s = c.rest_s;
      add(c, "imu2.gyro.bias_step_deg_s", v3(step * kDegPerRad), v3(sigma * kDegPerRad), "deg/s", true,
          fmt::format("the bias in motion (the motion calibration's) less the rest's; chi-square {:.1f} over 3 axes", chi2));
      add(c, "imu2.gyro.bias_step_time_s", {c.rest_s}, {}, "s", true, "at the rest's end");
    } else {
      add(c, "imu2.gyro.bias_step_deg_s", v3(step * kDegPerRad), v3(sigma * kDegPerRad), "deg/s", false,
          fmt::format("the bias in motion less the rest's: chi-square {:.1f} over 3 axes, within the 99 % point of none "
                      "(1 sigma [{:.3g}, {:.3g}, {:.3g}] deg/s)",
                      chi2, sigma[0] * kDegPerRad, sigma[1] * kDegPerRad, sigma[2] * kDegPerRad));
    }
  }
}

// The gyro and the OTS in motion (disagreement.hpp): the structure function of their disagreement
// over 1 frame to tens of seconds, with the gyro map the filters would get applied (the motion
// calibration's G, observable enough to apply or not: the twin's sensor carries the same).
void fit_disagreement(Characterisation& c, const calib::GyroIntegral& gyro,
                      std::span<const calib::OrientationIncrement> inc, const CharacteriseSettings& set) {
  const MotionCalibrationResult& m = c.motion;
  const Mat3 G = m.map ? m.map->G : set.q_MI2.toRotationMatrix();
  const Vec3 bias = m.map ? m.map->bias : c.imu2.gyro.turn_on_bias;
  try {
    c.disagreement = ch::fit_disagreement(gyro, inc, c.imu2.clock_offset_s, G, bias, set.disagreement);
  } catch (const std::invalid_argument& x) {
    warn(c, std::string("the gyro and the OTS in motion were not fitted: ") + x.what());
    return;
  }
  const ch::DisagreementFit& f = *c.disagreement;
  fit_bias_step(c, gyro, inc, set);
  // The gyro's white noise: the motion's where it is clearly above the rest's (what the windows see).
  const double rest_n = c.imu2.gyroscope_noise_density;
  if (f.gyro_white_density > rest_n + 2.0 * f.gyro_white_density_sigma) {
    supersede(c, "imu2.gyroscope_noise_density", "below the motion's (the disagreement's white gyro term)");
    c.imu2.gyroscope_noise_density = f.gyro_white_density;
    // The gyro's own samples say whether that is its white noise: an error they do not show at
    // the sampling rate decorrelates within seconds (white at the windows' scale, which is what
    // the twin needs) but is not the sensor's noise floor.
    const double bound = c.gyro_hf_bound_density;
    const std::string what =
        bound > 0 && f.gyro_white_density > bound + 2.0 * f.gyro_white_density_sigma
            ? fmt::format("; more than the gyro's white noise, which its own samples in motion put at most {:.3g}x "
                          "the rest's (second differences): an in-motion error that decorrelates within seconds",
                          bound / rest_n)
            : "";
    add(c, "imu2.gyroscope_noise_density", {f.gyro_white_density}, {f.gyro_white_density_sigma}, "rad/s/sqrt(Hz)", true,
        fmt::format("in motion: the disagreement's white gyro term, {:.3g}x the rest's{}", f.gyro_white_density / rest_n,
                    what));
  } else {
    add(c, "imu2.gyroscope_noise_density (in motion)", {f.gyro_white_density}, {f.gyro_white_density_sigma},
        "rad/s/sqrt(Hz)", false, "the disagreement's white gyro term: not above the rest's, which stays");
  }
  const auto range = [](const ch::GaussMarkovFit& g) {
    return fmt::format("1 sigma range {:.3g}..{:.3g} s", g.tau_lo_s, g.tau_hi_s);
  };
  const ch::GaussMarkovFit& b = f.gyro_bias;
  // The disagreement cannot tell which sensor errs; the rest can for the gyro: a Gauss-Markov bias
  // of (sigma, tau) has the Allan deviation of IEEE Std 952's exponentially correlated noise,
  // AVAR(T) = (q tau^2 / T) (1 - (tau / 2T) (3 - 4 e^(-T/tau) + e^(-2T/tau))), q = 2 sigma^2 / tau.
  // Where it exceeds twice the rest's (largest axis, T >= 1 s) the gyro at rest had no such bias:
  // the growth is the motion's (a slow OTS wander, or a g-sensitivity), and a filter tuned for a
  // wandering bias would follow it. It is then left out.
  double rest_excess = 0.0, at_T = 0.0;
  if (b.resolved)
    for (const AllanChannel& ac : c.allan.channels) {
      if (ac.name.rfind("gyro", 0) != 0) continue;
      for (const ch::AllanPoint& pt : ac.curve) {
        if (pt.tau_s < 1.0) continue;
        const double T = pt.tau_s, tau = b.tau_s, q = 2.0 * b.sigma * b.sigma / tau;
        const double avar = q * tau * tau / T * (1.0 - tau / (2.0 * T) * (3.0 - 4.0 * std::exp(-T / tau) + std::exp(-2.0 * T / tau)));
        const double ratio = std::sqrt(std::max(avar, 0.0)) / pt.adev;
        if (ratio > rest_excess) {
          rest_excess = ratio;
          at_T = T;
        }
      }
    }
  const bool rest_allows = rest_excess <= 2.0;
  c.rest_rules_out_gyro_bias = b.resolved && !rest_allows;
  if (b.resolved && rest_allows) {
    const std::string why = "superseded by the motion's (the disagreement's Gauss-Markov gyro term)";
    supersede(c, "imu2.gyro.bias_instability_deg_s", why);
    supersede(c, "imu2.gyro.bias_instability_tau_s", why);
    require_range(b.sigma * kDegPerRad, 0, 100, "imu2.gyro.bias_instability_deg_s", "the gyro's bias in motion");
    c.imu2.gyro.bias_instability_sigma = Vec3::Constant(b.sigma);
    c.imu2.gyro.bias_instability_tau_s = Vec3::Constant(b.tau_s);
    add(c, "imu2.gyro.bias_instability_deg_s", {b.sigma * kDegPerRad}, {b.sigma_sigma * kDegPerRad}, "deg/s", true,
        "a Gauss-Markov bias in motion (the gyro-OTS disagreement)");
    add(c, "imu2.gyro.bias_instability_tau_s", {b.tau_s}, {}, "s", true, "its correlation time, " + range(b));
  } else {
    add(c, "imu2.gyro.bias_instability_deg_s (in motion)", {b.sigma * kDegPerRad}, {b.sigma_sigma * kDegPerRad}, "deg/s",
        false,
        !b.resolved ? fmt::format("not resolved in motion (tau {:.3g} s, {})", b.tau_s, range(b))
                    : fmt::format("tau {:.3g} s: the rest's gyro contradicts it (its Allan deviation would be {:.1f}x the "
                                  "rest's at {:.3g} s): the disagreement's growth is not the gyro's bias",
                                  b.tau_s, rest_excess, at_T));
  }
  const ch::GaussMarkovFit& o = f.ots_correlated;
  if (o.resolved) {
    require_range(o.sigma * kDegPerRad, 0, 10, "ots.correlated_noise_deg", "the OTS's correlated error in motion");
    c.ots.correlated_noise_deg = o.sigma * kDegPerRad;
    c.ots.correlated_noise_tau_s = o.tau_s;
    add(c, "ots.correlated_noise_deg", {c.ots.correlated_noise_deg}, {o.sigma_sigma * kDegPerRad}, "deg", true,
        "a Gauss-Markov orientation error in motion (the gyro-OTS disagreement levels off)");
    add(c, "ots.correlated_noise_tau_s", {o.tau_s}, {}, "s", true, "its correlation time, " + range(o));
  } else {
    add(c, "ots.correlated_noise_deg", {o.sigma * kDegPerRad}, {o.sigma_sigma * kDegPerRad}, "deg", false,
        fmt::format("not resolved in motion (tau {:.3g} s, {})", o.tau_s, range(o)));
  }
}

// A gyro bias that follows the specific force (deg/s per g), reported with its sigmas: the IMU
// model has no such term, so a significant one is a warning that the twin lacks it.
void fit_g_sensitivity(Characterisation& c, const calib::GyroIntegral& gyro, std::span<const calib::OrientationIncrement> inc,
                       std::span<const TimeNs> t, std::span<const Vec3> accel, const CharacteriseSettings& set) {
  const Mat3 G = c.motion.map ? c.motion.map->G : set.q_MI2.toRotationMatrix();
  try {
    c.g_sensitivity = ch::fit_g_sensitivity(gyro, inc, t, accel, c.imu2.clock_offset_s, G);
  } catch (const std::invalid_argument& x) {
    add(c, "imu2.gyro.g_sensitivity_deg_s_per_g (in motion)", {}, {}, "deg/s/g", false,
        std::string("not measured: ") + x.what());
    return;
  }
  const ch::GSensitivityFit& g = *c.g_sensitivity;
  const std::vector<double> v = deg_s_per_g_row_major(g.K), s = deg_s_per_g_row_major(g.K_sigma);
  const double largest = g.K.cwiseAbs().maxCoeff() * kDegPerRad * kStandardGravity;
  const double largest_z = (g.K.array().abs() / g.K_sigma.array()).maxCoeff();
  add(c, "imu2.gyro.g_sensitivity_deg_s_per_g (in motion)", v, s, "deg/s/g", false,
      fmt::format("K of bias = c + K f over {} chunks of {:g} s (rows: gyro axes, columns: force axes; the force's spread "
                  "{:.2f} / {:.2f} / {:.2f} m/s^2); the largest entry {:.1f} of its sigmas, {}; the IMU model has no "
                  "such term",
                  g.chunks, g.chunk_s, g.force_spread_m_s2[0], g.force_spread_m_s2[1], g.force_spread_m_s2[2], largest_z,
                  g.significant ? "significant" : "none beyond 3.5"));
  if (g.significant)
    warn(c, fmt::format("the gyro's bias follows the specific force (g-sensitivity up to {:.3g} deg/s/g, beyond 3.5 "
                        "sigma; on a fast-turning marker the centripetal force follows the rate, so an error of the "
                        "rate looks the same): the simulator's IMU has no such term, so the twin lacks it",
                        largest));
}

// The gyro's high-frequency noise at rest and during the movement, and the bound it sets on the
// white density in motion (Characterisation::gyro_hf_bound_density).
void fit_gyro_high_frequency(Characterisation& c, std::span<const TimeNs> t, std::span<const Vec3> gyro, TimeNs t0,
                             TimeNs rest_end, std::span<const Span> movement) {
  const std::vector<Span> rest{{t0, rest_end}};
  std::vector<Span> moving;
  for (const Span& s : movement)
    if (s.second > rest_end) moving.emplace_back(std::max(s.first, rest_end), s.second);
  c.gyro_hf_rest = ch::gyro_high_frequency_noise(t, gyro, rest);
  if (!moving.empty()) c.gyro_hf_motion = ch::gyro_high_frequency_noise(t, gyro, moving);
  if (c.gyro_hf_rest.triplets > 0 && c.gyro_hf_motion.triplets > 0 && c.gyro_hf_rest.density.mean() > 0)
    c.gyro_hf_bound_density = c.imu2.gyroscope_noise_density *
                              std::max(1.0, c.gyro_hf_motion.density.maxCoeff() / c.gyro_hf_rest.density.mean());
}

// Offset, mounting, gyro scale and the OTS noise's growth, from the motion after the rest.
// t, gyro, accel: IMU2's readings (all of them) from `stream`.
void fit_motion(Characterisation& c, const Recording& rec, const sensors::SampleStream& stream, TimeNs rest_end,
                const std::vector<TimeNs>& t, const std::vector<Vec3>& gyro, const std::vector<Vec3>& accel,
                const CharacteriseSettings& set) {
  std::vector<OtsSample> still;
  for (const OtsSample& o : stream.ots)
    if (o.visible && o.t_ns >= rec.t0_ns && o.t_ns <= rest_end) still.push_back(o);
  c.ots_still = ch::still_frame_noise(still, static_cast<TimeNs>(1.5e9 / c.ots.rate_hz));
  sensors::SampleStream copy = stream;
  Quat q = set.q_MI2;
  MotionCalibrationSettings ms = set.motion;
  ms.gyro_noise_density = c.imu2.gyroscope_noise_density;
  c.motion = calibrate_from_motion(copy, q, rest_end, ms, c.source);
  const MotionCalibrationResult& m = c.motion;

  // 1. The offset, and the cost curve around it (the same increments as the calibration). The
  // motion calibration finds a minimum on noise too (a still marker: a sharp one, anywhere), so
  // the offset needs the marker to turn: an RMS rate (less the rest's bias) above min_excitation.
  double sq = 0;
  std::size_t nq = 0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] > rest_end) {
      sq += (gyro[k] - c.imu2.gyro.turn_on_bias).squaredNorm();
      ++nq;
    }
  c.rms_rate_rad_s = nq > 0 ? std::sqrt(sq / static_cast<double>(nq)) : 0.0;
  const bool turning = c.rms_rate_rad_s >= ms.fit.min_excitation_rad_s;
  if (turning && m.offset && !m.offset->at_search_limit && m.offset->sigma_s <= ms.max_offset_sigma_s) {
    c.imu2.clock_offset_s = m.offset->offset_s;
    require_range(m.offset->offset_s * 1e3, -1000, 1000, "imu2.clock_offset_ms", "the recording's clocks");
    add(c, "imu2.clock_offset_ms", {m.offset->offset_s * 1e3}, {m.offset->sigma_s * 1e3}, "ms", true,
        "IMU stamp = OTS stamp + offset; a reading averages the interval ending at its stamp");
  } else {
    const std::string why = !turning ? fmt::format("the marker hardly turns after the rest ({:.3f} rad/s RMS, needs {:.3f})",
                                                   c.rms_rate_rad_s, ms.fit.min_excitation_rad_s)
                            : !m.offset ? m.offset_note
                            : m.offset->at_search_limit
                                ? fmt::format("at the search limit of +-{:g} ms: not observable", ms.fit.max_offset_s * 1e3)
                                : fmt::format("1 sigma {:.2f} ms, above {:.2f} ms: not observable enough",
                                              m.offset->sigma_s * 1e3, ms.max_offset_sigma_s * 1e3);
    add(c, "imu2.clock_offset_ms", {m.offset ? m.offset->offset_s * 1e3 : 0.0},
        {m.offset ? m.offset->sigma_s * 1e3 : 0.0}, "ms", false, why + "; left out");
    warn(c, "imu2.clock_offset_ms " + why + "; left out of the fragment");
  }
  {
    std::vector<OtsSample> seen;
    for (const OtsSample& o : stream.ots)
      if (o.visible && o.t_ns >= rest_end) seen.push_back(o);
    if (t.size() >= 2 && seen.size() >= 30) {
      std::vector<TimeNs> ts;
      for (const OtsSample& o : seen) ts.push_back(o.t_ns);
      const double period_ns = 1e9 / ch::stream_rate(ts).rate_hz;
      const auto inc = calib::orientation_increments(seen, static_cast<TimeNs>(1.5 * period_ns));
      const double centre = m.offset ? m.offset->offset_s : 0.0;
      std::vector<double> grid;
      for (int i = 0; i < set.offset_curve_points; ++i)
        grid.push_back(centre + set.offset_curve_half_width_s * (2.0 * i / (set.offset_curve_points - 1) - 1.0));
      const calib::GyroIntegral integral(t, gyro);
      c.offset_cost = ch::time_offset_cost(integral, inc, grid, ms.fit);
      fit_disagreement(c, integral, inc, set);
      fit_g_sensitivity(c, integral, inc, t, accel, set);
    }
  }

  // 2. Mounting, scale and non-orthogonality: the motion calibration's estimates, written whenever
  // the marker turned enough to make them (its excitation threshold), with no per-run draw (they
  // are measured). When the replays cannot apply them (known too poorly to correct) the twin's
  // sensor still has them, as the real one does, and its filters are not told of them either; left
  // out, the scenario's defaults would draw the paper's EBIMU errors (1 % scale, 0.34 deg
  // misalignment) instead of this rig's.
  if (m.map && (m.map->observable || m.map->excitation_rad_s >= ms.fit.min_excitation_rad_s)) {
    const calib::GyroMapEstimate& g = *m.map;
    const std::string how = g.observable ? "" : "; the replays do not apply it (" + m.map_note + ")";
    if (!g.observable)
      warn(c, "calibration.mounting_error_deg and the gyro's scale and non-orthogonality are written though the "
              "replays cannot correct them (" + m.map_note + "): the twin's sensor carries them as the real one does");
    const Vec3 e = so3::log((g.q_MI2 * set.q_MI2.conjugate()).normalized()) * kDegPerRad;
    if (!(e.norm() <= 45.0))
      throw std::invalid_argument(fmt::format("the recording's R_MI2 is {:.1f} deg from the given one ({}): beyond "
                                              "calibration.mounting_error_deg's 45 deg; wrong --calibration?",
                                              e.norm(), c.calibration_source));
    c.calibration.mounting_error_deg = e;
    add(c, "calibration.mounting_error_deg", v3(e), v3(g.rotation_sigma_rad * kDegPerRad), "deg", true,
        "Log(R_MI2 estimated * R_MI2 given^T), marker frame" + how);
    const Mat3 T = g.U.inverse();
    const Vec3 s = T.diagonal() - Vec3::Ones();
    for (int i = 0; i < 3; ++i) require_range(s[i], -0.5, 0.5, "imu2.gyro.scale_factor", "the gyro's scale");
    c.imu2.gyro.scale_factor = s;
    c.imu2.gyro.scale_factor_sigma = Vec3::Zero();
    add(c, "imu2.gyro.scale_factor", v3(s), v3(g.scale_sigma), "", true, "diag(U^-1) - 1" + how);
    add(c, "imu2.gyro.scale_factor_sigma", {0.0}, {0.0}, "", true, "the scale is measured, not drawn");
    const Vec3 nonorthogonality(T(0, 1), T(0, 2), T(1, 2));
    for (int i = 0; i < 3; ++i)
      require_range(nonorthogonality[i], -0.5, 0.5, "imu2.gyro.nonorthogonality", "the gyro's non-orthogonality");
    c.imu2.gyro.nonorthogonality = nonorthogonality;
    c.imu2.gyro.misalignment_sigma_rad = 0.0;
    add(c, "imu2.gyro.nonorthogonality", v3(nonorthogonality), v3(g.nonorthogonality_sigma), "", true,
        "U^-1's off-diagonal xy, xz, yz (the symmetric part; the mounting holds the rest)" + how);
    add(c, "imu2.gyro.misalignment_sigma_deg", {0.0}, {0.0}, "deg", true, "measured, not drawn");
  } else {
    const std::string why = m.map ? m.map_note : "no motion calibration: " + m.map_note;
    for (const char* key : {"calibration.mounting_error_deg", "imu2.gyro.scale_factor"})
      add(c, key, {}, {}, "", false, why);
    warn(c, "calibration.mounting_error_deg and imu2.gyro.scale_factor left out: " + why);
  }

  fit_ots_growth(c);
}

}  // namespace

Characterisation characterise(const Recording& rec, const CharacteriseSettings& set, const std::string& source) {
  Characterisation c;
  c.source = source;
  c.calibration_source = set.calibration_source;
  sensors::SampleStream stream = rec.stream;
  if (set.ots_rate_hz) stream.ots = thin_ots(rec.stream.ots, *set.ots_rate_hz).kept;

  // The rest.
  TimeNs rest_end = 0;
  if (set.rest_s) {
    rest_end = rec.t0_ns + s_to_ns(*set.rest_s);
    c.rest_source = "--rest";
  } else {
    rest_end = detect_startup_rest(stream).end_ns;
    c.rest_source = "found in the data (gyro and accelerometer still)";
  }
  c.rest_s = ns_to_s(rest_end - rec.t0_ns);
  check_rest_units(stream, rec.t0_ns, rest_end, source);

  // IMU2: rate, then the rest's noise and bias.
  std::vector<TimeNs> t;
  std::vector<Vec3> gyro, accel;
  for (const ImuSample& x : stream.imu)
    if (x.imu == ImuId::I2) {
      t.push_back(x.t_ns);
      gyro.push_back(x.gyro_rad_s);
      accel.push_back(x.accel_m_s2);
    }
  c.imu_rate = ch::stream_rate(t);
  require_range(c.imu_rate.rate_hz, 1e-9, 10000, "imu2.rate_hz", "the IMU's stamps");
  // The simulated IMU samples the testbed's truth: its period must be a whole number of steps.
  const double steps = 1.0 / (c.imu_rate.rate_hz * set.truth_step_s);
  // The nearer in Hz of the two whole step counts around it (285.714 Hz, 3.5 steps: 250 Hz).
  const double lo = std::max(1.0, std::floor(steps)), hi = std::max(1.0, std::ceil(steps));
  const double rate_of_lo = 1.0 / (lo * set.truth_step_s), rate_of_hi = 1.0 / (hi * set.truth_step_s);
  const double whole = std::abs(steps - std::round(steps)) <= 1e-6 * steps ? std::round(steps)
                       : std::abs(rate_of_lo - c.imu_rate.rate_hz) < std::abs(rate_of_hi - c.imu_rate.rate_hz) ? lo
                                                                                                          : hi;
  c.imu2.rate_hz = 1.0 / (whole * set.truth_step_s);
  if (std::abs(steps - whole) <= 1e-6 * steps) {
    c.imu2.rate_hz = c.imu_rate.rate_hz;
    add(c, "imu2.rate_hz", {c.imu_rate.rate_hz}, {c.imu_rate.sigma_hz}, "Hz", true, "from the stamps");
  } else {
    const std::string why = fmt::format("the recording's {:.6g} Hz is not a whole number of the simulator's {:g} ms truth "
                                        "steps: written as the nearest rate it samples, {:.6g} Hz",
                                        c.imu_rate.rate_hz, set.truth_step_s * 1e3, c.imu2.rate_hz);
    add(c, "imu2.rate_hz", {c.imu2.rate_hz}, {c.imu_rate.sigma_hz}, "Hz", true, why);
    warn(c, "imu2.rate_hz: " + why);
  }
  const std::size_t b = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), rec.t0_ns) - t.begin());
  const std::size_t e = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), rest_end) - t.begin());
  if (e < b + 1000)
    throw std::invalid_argument(fmt::format("the start-up rest ({:.2f} s) holds {} IMU2 samples: the Allan deviation "
                                            "needs at least 1000 (a longer still start, or --rest S)",
                                            c.rest_s, e - b));
  fit_imu_noise(c, gyro, accel, b, e);
  fit_rest_bias(c, gyro, accel, b, e);

  // The OTS: rate, spread at rest, drop-outs during movement.
  std::vector<TimeNs> ts;
  for (const OtsSample& o : stream.ots)
    if (o.visible) ts.push_back(o.t_ns);
  const ch::RateEstimate native = ch::stream_rate(ts);
  c.ots_rate = native;
  c.ots.rate_hz = set.ots_rate_hz ? *set.ots_rate_hz : native.rate_hz;
  require_range(c.ots.rate_hz, 1, 1000, "ots.rate_hz", "the OTS stamps");
  add(c, "ots.rate_hz", {c.ots.rate_hz}, {set.ots_rate_hz ? 0.0 : native.sigma_hz}, "Hz", true,
      set.ots_rate_hz ? "--ots-rate (the stream thinned to it)" : "from the stamps");
  if (const auto cov = ots_orientation_cov_at_rest(stream, rec.t0_ns, rest_end)) {
    c.ots_rest_sigma_rad = std::sqrt(cov->trace() / 3.0);
    c.ots_rest_frames = static_cast<std::size_t>(std::count_if(stream.ots.begin(), stream.ots.end(), [&](const OtsSample& o) {
      return o.visible && o.t_ns >= rec.t0_ns && o.t_ns < rest_end;
    }));
  }
  std::vector<Span> movement = rec.movement;
  c.movement_source = "the recording's movement column";
  if (movement.empty()) {
    movement = movement_from_gyro(stream, c.imu2.gyro.turn_on_bias);
    c.movement_source = "gyro rate above 0.1 rad/s";
  }
  c.dropouts = ch::estimate_dropouts(ts, movement, c.ots.rate_hz);
  if (c.dropouts.expected_frames < 100) {
    warn(c, "occlusion.dropout_probability left out: less than 100 frames' worth of movement");
    add(c, "occlusion.dropout_probability", {c.dropouts.probability}, {c.dropouts.sigma}, "", false, "too little movement");
  } else {
    c.occlusion.dropout_probability = c.dropouts.probability;
    add(c, "occlusion.dropout_probability", {c.dropouts.probability}, {c.dropouts.sigma}, "", true,
        fmt::format("frames missing during movement ({}), in {} runs of {:.1f} frames on average", c.movement_source,
                    c.dropouts.runs, c.dropouts.mean_run_frames));
    if (c.dropouts.mean_run_frames > 3)
      warn(c, fmt::format("the recording's drop-outs come in runs of {:.1f} frames on average; the simulator drops "
                          "frames one by one (occlusion.dropout_probability)",
                          c.dropouts.mean_run_frames));
  }

  fit_gyro_high_frequency(c, t, gyro, rec.t0_ns, rest_end, movement);
  fit_motion(c, rec, stream, rest_end, t, gyro, accel, set);
  if (c.ots_growth && c.ots_growth->line.chi2_per_dof > 4)
    warn(c, fmt::format("the OTS noise's line sigma0 (1 + c |w|) fits its points poorly (chi-square per degree of "
                        "freedom {:.1f}; the rest's frame-to-frame noise {:.4f} deg): see plots/characterise",
                        c.ots_growth->line.chi2_per_dof, c.ots_still.sigma_rad * kDegPerRad));
  return c;
}

std::vector<double> deg_s_per_g_row_major(const Mat3& K_rad_s_per_m_s2) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) v.push_back(K_rad_s_per_m_s2(r, k) * kDegPerRad * kStandardGravity);
  return v;
}

}  // namespace otsimu::bench
