#include "bench/studies/real_rig.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include "bench/eval/metrics.hpp"
#include "fusion/so3.hpp"

namespace otsimu::bench {
namespace {

std::string fmt(const char* f, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

std::vector<const ImuSample*> imu2_in(const sensors::SampleStream& s, TimeNs from, TimeNs to) {
  std::vector<const ImuSample*> out;
  for (const ImuSample& x : s.imu)
    if (x.imu == ImuId::I2 && x.t_ns >= from && x.t_ns <= to) out.push_back(&x);
  return out;
}

bool near_ratio(double r, double target) { return r > 0.8 * target && r < 1.25 * target; }

Json vec_json(const Vec3& v) { return Json(std::vector<double>{v.x(), v.y(), v.z()}); }

}  // namespace

void check_rest_units(const sensors::SampleStream& stream, TimeNs from, TimeNs to, const std::string& source) {
  const auto rest = imu2_in(stream, from, to);
  if (rest.size() < 2) return;
  Vec3 a = Vec3::Zero(), w = Vec3::Zero();
  for (const ImuSample* x : rest) {
    a += x->accel_m_s2;
    w += x->gyro_rad_s;
  }
  a /= static_cast<double>(rest.size());
  w /= static_cast<double>(rest.size());
  const double an = a.norm();
  if (std::abs(an / kStandardGravity - 1.0) > 0.2) {
    // r = g0 / |a|: the factor the declared unit is off by.
    const double r = kStandardGravity / std::max(an, 1e-300);
    std::string likely = "no common unit fits: is the IMU at rest over the start-up rest (--rest)?";
    if (near_ratio(r, kStandardGravity)) likely = "the values look like g0 (1 at rest): declare the accelerometer unit g0";
    else if (near_ratio(r, 1.0 / kStandardGravity)) likely = "the values look like m/s^2 (9.81 at rest), not g0: declare m/s2";
    else if (near_ratio(r, 1e-3 * kStandardGravity)) likely = "the values look like milli-g (1000 at rest): divide by 1000 and declare g0";
    else if (near_ratio(r, 1e-3)) likely = "the values look like mm/s^2 (9807 at rest): convert to m/s^2";
    throw std::invalid_argument(source + ": mean |accel| over the start-up rest is " + fmt("%.4g", an) +
                                " m/s^2 in the declared unit, " + fmt("%.0f", 100.0 * std::abs(an / kStandardGravity - 1.0)) +
                                " % away from g0 = 9.80665: " + likely);
  }
  if (w.norm() > 0.2)
    throw std::invalid_argument(source + ": the gyro reads " + fmt("%.3g", w.norm()) +
                                " rad/s at rest (more than 0.2 rad/s): deg/s data declared as rad/s? (declare the gyro "
                                "unit deg/s), or the start-up rest is not still (--rest)");
}

void check_time_rate(TimeNs spacing_ns, const std::string& source, const std::string& declared_unit) {
  if (spacing_ns <= 0) return;
  const double rate = 1e9 / static_cast<double>(spacing_ns);
  if (rate >= 1.0 && rate <= 1e4) return;
  // Stamps as the file has them, in the declared unit, then the unit that would put them at 1 Hz - 10 kHz.
  const std::vector<std::pair<std::string, double>> units = {{"s", 1e9}, {"ms", 1e6}, {"us", 1e3}, {"ns", 1.0}};
  double declared = 1e9;
  for (const auto& [n, f] : units)
    if (n == declared_unit) declared = f;
  const double in_file = static_cast<double>(spacing_ns) / declared;
  std::string fits;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [n, f] : units) {  // of those that fit, the one nearest 100 Hz
    const double r = 1e9 / (in_file * f);
    if (r >= 1.0 && r <= 1e4 && std::abs(std::log10(r / 100.0)) < best) {
      best = std::abs(std::log10(r / 100.0));
      fits = n + " (" + fmt("%.4g", r) + " Hz)";
    }
  }
  throw std::invalid_argument(source + ": the median time step is " + fmt("%.4g", in_file) + " " + declared_unit +
                              ", a rate of " + fmt("%.4g", rate) + " Hz, outside 1 Hz - 10 kHz: " +
                              (fits.empty() ? std::string("no time unit fits") : "the time column looks like " + fits));
}

void check_gyro_scale(double ratio, const std::string& source) {
  if (!std::isfinite(ratio) || (ratio > 0.5 && ratio < 2.0)) return;
  std::string likely = "no common unit fits (is --ots the same body as --imu?)";
  if (near_ratio(ratio, kDegPerRad)) likely = "rad/s data declared as deg/s: declare the gyro unit rad/s";
  else if (near_ratio(ratio, kRadPerDeg)) likely = "deg/s data declared as rad/s: declare the gyro unit deg/s";
  throw std::invalid_argument(source + ": the OTS turns " + fmt("%.4g", ratio) +
                              " times as far as the gyro says over the visible motion: " + likely);
}

RestDetection detect_startup_rest(const sensors::SampleStream& stream, double block_s, double k, double min_s) {
  std::vector<const ImuSample*> imu;
  for (const ImuSample& x : stream.imu)
    if (x.imu == ImuId::I2) imu.push_back(&x);
  if (imu.size() < 10) throw std::invalid_argument("--rest auto: too few IMU2 samples");
  const TimeNs t0 = imu.front()->t_ns, block = s_to_ns(block_s);
  struct Block {
    TimeNs end;
    double gyro_std, accel_std;
    std::size_t n;
  };
  std::vector<Block> blocks;
  std::size_t i = 0;
  for (TimeNs from = t0; i < imu.size(); from += block) {
    Vec3 sg = Vec3::Zero(), sa = Vec3::Zero(), qg = Vec3::Zero(), qa = Vec3::Zero();
    std::size_t n = 0;
    TimeNs last = from;
    for (; i < imu.size() && imu[i]->t_ns < from + block; ++i, ++n) {
      sg += imu[i]->gyro_rad_s;
      sa += imu[i]->accel_m_s2;
      qg += imu[i]->gyro_rad_s.cwiseAbs2();
      qa += imu[i]->accel_m_s2.cwiseAbs2();
      last = imu[i]->t_ns;
    }
    if (n < 3) {
      if (n == 0) continue;
      break;
    }
    const double dn = static_cast<double>(n);
    const Vec3 vg = (qg - sg.cwiseAbs2() / dn) / (dn - 1), va = (qa - sa.cwiseAbs2() / dn) / (dn - 1);
    blocks.push_back({last, std::sqrt(vg.cwiseMax(0).sum() / 3), std::sqrt(va.cwiseMax(0).sum() / 3), n});
  }
  if (blocks.size() < 4) throw std::invalid_argument("--rest auto: the recording is shorter than 1 s");
  // The noise level: the quietest of the first four blocks (the start itself may hold a bump).
  double g = std::numeric_limits<double>::infinity(), a = g;
  for (std::size_t b = 0; b < 4; ++b) {
    g = std::min(g, blocks[b].gyro_std);
    a = std::min(a, blocks[b].accel_std);
  }
  // Caps: a still MEMS IMU stays well below these; above them the start is not a rest.
  const double g_lim = std::max(k * g, 2e-3), a_lim = std::max(k * a, 5e-3);
  std::size_t first_moving = blocks.size();
  for (std::size_t b = 0; b < blocks.size(); ++b)
    if (blocks[b].gyro_std > g_lim || blocks[b].accel_std > a_lim) {
      first_moving = b;
      break;
    }
  if (g > 0.05 || a > 0.2)
    throw std::invalid_argument("--rest auto: the start of the recording is not still (gyro std " + fmt("%.3g", g) +
                                " rad/s, accelerometer std " + fmt("%.3g", a) +
                                " m/s^2 at the quietest; a still MEMS IMU stays below 0.05 and 0.2): give --rest SECONDS");
  if (first_moving == blocks.size())
    throw std::invalid_argument("--rest auto: the IMU never moves after its start: nothing to track; give --rest SECONDS");
  RestDetection r;
  r.gyro_noise_rad_s = g;
  r.accel_noise_m_s2 = a;
  // One block of margin before the first moving one.
  const std::size_t last_still = first_moving >= 2 ? first_moving - 2 : 0;
  r.end_ns = blocks[last_still].end;
  // A steady turn keeps the IMU's variance low: the rest also ends where the marker, as the OTS
  // sees it, has turned by 0.5 deg from its first frame (one block of margin).
  const OtsSample* first = nullptr;
  for (const OtsSample& o : stream.ots) {
    if (!o.visible || o.t_ns < t0) continue;
    if (o.t_ns > r.end_ns) break;
    if (!first) first = &o;
    else if (so3::angle_between(first->q_OM, o.q_OM) > 0.5 * kRadPerDeg) {
      r.end_ns = std::max(t0, o.t_ns - block);
      break;
    }
  }
  if (ns_to_s(r.end_ns - t0) < min_s)
    throw std::invalid_argument("--rest auto: no still period of at least " + fmt("%.3g", min_s) +
                                " s at the start of the recording (the IMU moves from " +
                                fmt("%.3g", ns_to_s(blocks[std::min(first_moving, blocks.size() - 1)].end - t0)) +
                                " s): give --rest SECONDS");
  return r;
}

ThinnedOts thin_ots(const std::vector<OtsSample>& frames, double rate_hz) {
  if (!(rate_hz > 0)) throw std::invalid_argument("--ots-rate must be > 0");
  ThinnedOts out;
  const double period_ns = 1e9 / rate_hz;
  double next = -std::numeric_limits<double>::infinity();
  for (const OtsSample& f : frames) {
    if (!f.visible) continue;
    const auto t = static_cast<double>(f.t_ns);
    if (t >= next) {
      out.kept.push_back(f);
      // The tracker's clock ticks on: the next frame is due one period after this tick, unless the
      // marker was lost for longer (then the grid restarts at this frame).
      next = (std::isfinite(next) && t < next + period_ns) ? next + period_ns : t + period_ns;
    } else {
      out.reference.push_back(f);
    }
  }
  return out;
}

std::vector<Span> movement_from_gyro(const sensors::SampleStream& stream, const Vec3& bias, double threshold, double smooth_s,
                                     double min_s) {
  std::vector<TimeNs> t;
  std::vector<double> w;
  for (const ImuSample& x : stream.imu)
    if (x.imu == ImuId::I2) {
      t.push_back(x.t_ns);
      w.push_back((x.gyro_rad_s - bias).norm());
    }
  std::vector<Span> spans;
  if (t.size() < 2) return spans;
  // Centred moving average of |omega| over smooth_s.
  const TimeNs half = s_to_ns(smooth_s / 2);
  std::size_t lo = 0, hi = 0;
  double sum = 0;
  bool in = false;
  TimeNs start = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    while (hi < t.size() && t[hi] <= t[i] + half) sum += w[hi++];
    while (t[lo] < t[i] - half) sum -= w[lo++];
    const bool moving = sum / static_cast<double>(hi - lo) > threshold;
    if (moving && !in) start = t[i];
    if (!moving && in && ns_to_s(t[i] - start) >= min_s) spans.emplace_back(start, t[i]);
    in = moving;
  }
  if (in && ns_to_s(t.back() - start) >= min_s) spans.emplace_back(start, t.back());
  return spans;
}

std::vector<Span> place_windows(const std::vector<Span>& movement, TimeNs tracking_start, TimeNs end,
                                const WindowPlacement& p) {
  if (p.count < 1 || !(p.length_s > 0) || !(p.min_visible_s >= 0))
    throw std::invalid_argument("--windows: needs N >= 1, L > 0, V >= 0");
  const TimeNs L = s_to_ns(p.length_s), V = s_to_ns(p.min_visible_s);
  // The movement after the tracking start, clipped to the recording.
  std::vector<Span> mv;
  TimeNs total = 0;
  for (auto [a, b] : movement) {
    a = std::max(a, tracking_start);
    b = std::min(b, end);
    if (b - a >= L) {
      mv.emplace_back(a, b);
      total += b - a;
    }
  }
  // Window i aims at the movement time i/N of the way through (plus half a share), then moves
  // later to satisfy the constraints.
  std::vector<Span> out;
  TimeNs free_from = tracking_start;  // the next window may not start before free_from + V
  for (int i = 0; i < p.count; ++i) {
    const TimeNs aim_moving = static_cast<TimeNs>(static_cast<double>(total) * (i + 0.5) / p.count) - L / 2;
    // The time at which that much movement has passed.
    TimeNs aim = mv.empty() ? end : mv.front().first, acc = 0;
    for (const auto& [a, b] : mv) {
      if (acc + (b - a) >= aim_moving) {
        aim = a + std::max<TimeNs>(0, aim_moving - acc);
        break;
      }
      acc += b - a;
      aim = b;
    }
    TimeNs start = std::max(aim, free_from + V);
    bool placed = false;
    for (const auto& [a, b] : mv) {
      const TimeNs s = std::max(start, a);
      if (s + L <= b) {
        out.emplace_back(s, s + L);
        free_from = s + L;
        placed = true;
        break;
      }
    }
    if (!placed)
      throw std::invalid_argument("--windows: only " + std::to_string(out.size()) + " of " + std::to_string(p.count) +
                                  " windows of " + fmt("%.3g", p.length_s) + " s fit inside the movement (" +
                                  fmt("%.1f", ns_to_s(total)) + " s of it after the rest) with " +
                                  fmt("%.3g", p.min_visible_s) + " s visible before each");
  }
  return out;
}

// Step 1 of the motion calibration, temporal: the offset to apply (given, estimated or 0), with
// the note saying which and why.
double time_offset_step(const calib::GyroIntegral& gyro, const std::vector<calib::OrientationIncrement>& inc,
                        const MotionCalibrationSettings& set, MotionCalibrationResult& r) {
  double offset = 0.0;
  if (set.given_offset_s) {
    offset = *set.given_offset_s;
    r.offset_note = "given (--time-offset)";
  } else if (set.time_offset) {
    r.offset = calib::estimate_time_offset(gyro, inc, set.fit);
    if (r.offset->at_search_limit) {
      r.offset_note = "not applied: the best offset lies at the search limit (no usable motion?)";
    } else if (!(r.offset->sigma_s <= set.max_offset_sigma_s)) {
      r.offset_note = "not applied: too uncertain (sigma " + fmt("%.2f", r.offset->sigma_s * 1e3) + " ms > " +
                      fmt("%.2f", set.max_offset_sigma_s * 1e3) + " ms; too little rotation)";
    } else {
      offset = r.offset->offset_s;
      r.offset_note = "estimated and applied";
    }
  } else {
    r.offset_note = "off";
  }
  return offset;
}

MotionCalibrationResult calibrate_from_motion(sensors::SampleStream& stream, Quat& q_MI2, TimeNs tracking_start,
                                              const MotionCalibrationSettings& set, const std::string& source) {
  MotionCalibrationResult r;
  std::vector<TimeNs> t;
  std::vector<Vec3> w;
  for (const ImuSample& x : stream.imu)
    if (x.imu == ImuId::I2) {
      t.push_back(x.t_ns);
      w.push_back(x.gyro_rad_s);
    }
  std::vector<OtsSample> seen;
  std::vector<TimeNs> ots_t;
  for (const OtsSample& o : stream.ots)
    if (o.visible && o.t_ns >= tracking_start) {
      seen.push_back(o);
      ots_t.push_back(o.t_ns);
    }
  if (t.size() < 2 || seen.size() < 30) {
    r.offset_note = r.map_note = r.ots_noise_note = "too few visible frames after the rest";
    return r;
  }
  std::vector<TimeNs> d;
  for (std::size_t i = 1; i < ots_t.size(); ++i) d.push_back(ots_t[i] - ots_t[i - 1]);
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  const TimeNs median = d[d.size() / 2];
  const auto inc = calib::orientation_increments(seen, median * 3 / 2);
  r.increments = inc.size();
  const calib::GyroIntegral gyro(t, w);
  if (inc.size() < 30) {
    r.offset_note = r.map_note = r.ots_noise_note = "too few consecutive visible frames after the rest";
    return r;
  }

  // 1. Temporal.
  const double offset = time_offset_step(gyro, inc, set, r);
  r.offset_applied_s = offset;

  // 2. Spatial and gyro intrinsics at that offset.
  Mat3 G = q_MI2.toRotationMatrix();
  Vec3 bias = Vec3::Zero();
  Mat3 U = Mat3::Identity();
  {
    r.map = calib::estimate_gyro_map(gyro, inc, offset, set.fit);
    r.r_mi2_change_deg = so3::angle_between(q_MI2, r.map->q_MI2) * kDegPerRad;
    // Units first: how far the OTS turns against how far the gyro says, over the moving increments.
    double sy = 0, sg = 0;
    const TimeNs shift_ns = s_to_ns(offset);
    for (const calib::OrientationIncrement& k : inc) {
      Vec3 g;
      if (k.dtheta_M.norm() < 0.2 * kRadPerDeg || !gyro.integral(k.t0_ns + shift_ns, k.t1_ns + shift_ns, g)) continue;
      sy += k.dtheta_M.squaredNorm();
      sg += g.squaredNorm();
    }
    if (sg > 0 && sy > 0) check_gyro_scale(std::sqrt(sy / sg), source);
    if (!set.gyro_map) {
      r.map_note = "off";
    } else if (!r.map->observable) {
      r.map_note = "not applied: not observable enough (weakest rotation " + fmt("%.3f", r.map->excitation_rad_s) +
                   " rad/s RMS, needs " + fmt("%.3f", set.fit.min_excitation_rad_s) + "; 1 sigma " +
                   fmt("%.3f", r.map->rotation_sigma_rad.maxCoeff() * kDegPerRad) + " deg and " +
                   fmt("%.2f", r.map->scale_sigma.maxCoeff() * 100) + " %, needs " +
                   fmt("%.3f", set.fit.max_rotation_sigma_rad * kDegPerRad) + " deg and " +
                   fmt("%.2f", set.fit.max_scale_sigma * 100) + " %; too little rotation, e.g. a translation-only recording)";
    } else {
      r.map_applied = true;
      r.map_note = "estimated and applied";
      U = r.map->U;
      G = r.map->G;
      bias = r.map->bias;
    }
    if (!r.map_applied && r.map->increments > 0) bias = r.map->bias;  // the fit's bias, in the given frame
  }

  // 3. The OTS noise from the motion residuals (with what will be applied).
  // The gyro's error in motion always; the OTS's noise for the filters unless it was given.
  r.ots_noise = calib::estimate_ots_noise(gyro, inc, offset, G, bias, set.gyro_noise_density, set.fit);
  const calib::OtsNoiseEstimate& n = *r.ots_noise;
  const bool usable = n.increments >= 30 && std::isfinite(n.sigma0_rad) && std::isfinite(n.slope_s) &&
                      std::isfinite(n.gyro_noise_density) && std::isfinite(n.gyro_noise_per_rad_s);
  if (usable) {
    r.gyro_density = n.gyro_noise_density;
    r.gyro_per_rad_s = n.gyro_noise_per_rad_s;
  }
  if (!set.ots_noise) {
    r.ots_noise_note = "given, not estimated";
  } else if (usable) {
    r.ots_sigma_rad = std::max(n.sigma0_rad, set.ots_noise_floor_rad);
    r.ots_sigma_per_rad_s = n.speed_dependent ? n.slope_s : 0.0;
    r.ots_noise_note = n.sigma0_rad < set.ots_noise_floor_rad ? "from motion, raised to the floor" : "from motion";
    if (n.speed_dependent) r.ots_noise_note += ", growing with angular speed (modelled)";
  } else {
    r.ots_noise_note = "not estimated: too few usable increments";
  }

  // Apply: shift the IMU clock onto the OTS clock, correct IMU2's rates, take the mounting.
  const TimeNs shift = s_to_ns(offset);
  if (shift != 0)
    for (ImuSample& x : stream.imu) x.t_ns -= shift;
  if (r.map_applied) {
    for (ImuSample& x : stream.imu)
      if (x.imu == ImuId::I2) x.gyro_rad_s = U * x.gyro_rad_s;
    q_MI2 = r.map->q_MI2;
  }
  return r;
}

Json motion_calibration_json(const MotionCalibrationResult& r) {
  Json j = Json::object();
  j["increments"] = r.increments;
  Json o = Json::object();
  if (r.offset) {
    o["estimate_ms"] = r.offset->offset_s * 1e3;
    o["sigma_ms"] = r.offset->sigma_s * 1e3;
    o["sigma_curvature_ms"] = r.offset->sigma_curvature_s * 1e3;
    o["sigma_segments_ms"] = r.offset->sigma_segments_s * 1e3;
    std::vector<double> seg;
    for (double s : r.offset->segment_offsets_s) seg.push_back(s * 1e3);
    o["segments_ms"] = Json(seg);
    o["rms_residual_deg"] = r.offset->rms_residual_rad * kDegPerRad;
  }
  o["applied_ms"] = r.offset_applied_s * 1e3;
  o["convention"] = "IMU stamp = OTS stamp + offset (positive: the gyro lags)";
  o["note"] = r.offset_note;
  j["time_offset"] = o;
  Json m = Json::object();
  if (r.map) {
    const calib::GyroMapEstimate& g = *r.map;
    m["q_MI2_wxyz"] = Json(std::vector<double>{g.q_MI2.w(), g.q_MI2.x(), g.q_MI2.y(), g.q_MI2.z()});
    m["rotation_sigma_deg"] = vec_json(g.rotation_sigma_rad * kDegPerRad);
    m["r_mi2_change_deg"] = r.r_mi2_change_deg;
    m["scale_error_percent"] = vec_json(g.scale_error() * 100);
    m["scale_sigma_percent"] = vec_json(g.scale_sigma * 100);
    m["nonorthogonality_xy_xz_yz_percent"] = vec_json(g.nonorthogonality() * 100);
    m["nonorthogonality_sigma_percent"] = vec_json(g.nonorthogonality_sigma * 100);
    m["bias_deg_s"] = vec_json(g.bias * kDegPerRad);
    m["excitation_rad_s"] = g.excitation_rad_s;
    m["rms_residual_deg"] = g.rms_residual_rad * kDegPerRad;
  }
  m["applied"] = r.map_applied;
  m["note"] = r.map_note;
  j["gyro_map"] = m;
  Json n = Json::object();
  if (r.ots_noise) {
    const calib::OtsNoiseEstimate& e = *r.ots_noise;
    n["rest_sigma_deg"] = e.rest_sigma_rad * kDegPerRad;
    n["rest_increments"] = e.rest_increments;
    n["moving_increments"] = e.moving_increments;
    n["sigma0_deg"] = e.sigma0_rad * kDegPerRad;
    n["sigma0_sigma_deg"] = e.sigma0_sigma_rad * kDegPerRad;
    n["slope_deg_per_rad_s"] = e.slope_s * kDegPerRad;
    n["slope_sigma_deg_per_rad_s"] = e.slope_sigma_s * kDegPerRad;
    n["speed_dependent"] = e.speed_dependent;
    n["tail_fraction_beyond_9999"] = e.tail_fraction;
    Json bins = Json::array();
    for (const auto& b : e.bins) {
      Json x = Json::object();
      x["rate_deg_s"] = b.rate_rad_s * kDegPerRad;
      x["sigma_deg"] = b.sigma_rad * kDegPerRad;
      x["n"] = b.n;
      x["gyro_density_deg_s_sqrt_hz"] = b.gyro_density * kDegPerRad;
      Json lags = Json::object();
      for (const auto& [lag, sig] : b.lag_sigma_rad) lags[std::to_string(lag)] = sig * kDegPerRad;
      x["residual_sigma_deg_by_lag"] = lags;
      bins.push_back(x);
    }
    n["bins"] = bins;
  }
  n["filters_sigma_deg"] = r.ots_sigma_rad * kDegPerRad;
  if (r.ots_noise) {
    n["gyro_noise_density_deg_s_sqrt_hz"] = r.ots_noise->gyro_noise_density * kDegPerRad;
    n["gyro_noise_per_rad_s_sqrt_s"] = r.ots_noise->gyro_noise_per_rad_s;
  }
  n["filters_slope_deg_per_rad_s"] = r.ots_sigma_per_rad_s * kDegPerRad;
  n["note"] = r.ots_noise_note;
  j["ots_noise"] = n;
  return j;
}

std::string motion_calibration_text(const MotionCalibrationResult& r) {
  std::ostringstream s;
  s << "calibration from the visible motion (" << r.increments << " OTS increments):\n";
  s << "  time offset: ";
  if (r.offset)
    s << fmt("%+.2f", r.offset->offset_s * 1e3) << " +- " << fmt("%.2f", r.offset->sigma_s * 1e3)
      << " ms (gyro lags when > 0); ";
  s << r.offset_note << "\n";
  s << "  R_MI2 and gyro intrinsics: ";
  if (r.map) {
    const auto& g = *r.map;
    s << "mounting " << fmt("%.3f", r.r_mi2_change_deg) << " deg from the given R_MI2 (+- "
      << fmt("%.3f", g.rotation_sigma_rad.maxCoeff() * kDegPerRad) << "), scale error " << fmt("%+.2f", g.scale_error().x() * 100)
      << "/" << fmt("%+.2f", g.scale_error().y() * 100) << "/" << fmt("%+.2f", g.scale_error().z() * 100) << " % (+- "
      << fmt("%.2f", g.scale_sigma.maxCoeff() * 100) << "), non-orthogonality up to "
      << fmt("%.2f", g.nonorthogonality().cwiseAbs().maxCoeff() * 100) << " %; ";
  }
  s << r.map_note << "\n";
  s << "  OTS noise: ";
  if (r.ots_noise)
    s << fmt("%.4f", r.ots_noise->rest_sigma_rad * kDegPerRad) << " deg at rest; in motion "
      << fmt("%.4f", r.ots_noise->sigma0_rad * kDegPerRad) << " deg + "
      << fmt("%.4f", r.ots_noise->slope_s * kDegPerRad) << " deg per rad/s (+- "
      << fmt("%.4f", r.ots_noise->slope_sigma_s * kDegPerRad) << "), " << fmt("%.2f", 100 * r.ots_noise->tail_fraction)
      << " % beyond its 99.99 % point; filters get "
      << fmt("%.4f", r.ots_sigma_rad * kDegPerRad) << " deg + " << fmt("%.4f", r.ots_sigma_per_rad_s * kDegPerRad)
      << " deg per rad/s; ";
  s << r.ots_noise_note << "\n";
  if (r.ots_noise)
    s << "  gyro error in motion: " << fmt("%.4f", r.gyro_density * kDegPerRad) << " deg/s/sqrt(Hz) + "
      << fmt("%.2e", r.gyro_per_rad_s) << " sqrt(s) x |omega| (from the residuals' growth with the interval)\n";
  return s.str();
}

void inject_gyro_faults(sensors::SampleStream& stream, const FaultInjection& f) {
  for (ImuSample& x : stream.imu) {
    if (x.imu != ImuId::I2 || x.t_ns < f.at_ns) continue;
    if (f.bias_step_rad_s) x.gyro_rad_s += *f.bias_step_rad_s;
    if (f.bias_ramp_rad_s2) x.gyro_rad_s += *f.bias_ramp_rad_s2 * ns_to_s(x.t_ns - f.at_ns);
  }
}

std::size_t inject_dropouts(sensors::SampleStream& stream, const FaultInjection& f) {
  std::size_t hidden = 0;
  if (f.dropout_probability > 0) {
    std::mt19937_64 rng(f.seed);
    for (OtsSample& o : stream.ots) {
      if (!o.visible || o.t_ns < f.at_ns) continue;
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
      if (u < f.dropout_probability) {
        o.visible = false;
        ++hidden;
      }
    }
  }
  return hidden;
}

std::size_t inject_faults(sensors::SampleStream& stream, const FaultInjection& f) {
  inject_gyro_faults(stream, f);
  return inject_dropouts(stream, f);
}

Json fault_json(const FaultInjection& f, TimeNs t0, std::size_t hidden) {
  Json j = Json::object();
  j["from_s"] = ns_to_s(f.at_ns - t0);
  if (f.bias_step_rad_s) j["gyro_bias_step_deg_s"] = vec_json(*f.bias_step_rad_s * kDegPerRad);
  if (f.bias_ramp_rad_s2) j["gyro_bias_ramp_deg_s2"] = vec_json(*f.bias_ramp_rad_s2 * kDegPerRad);
  if (f.dropout_probability > 0) {
    j["ots_dropout_probability"] = f.dropout_probability;
    j["ots_frames_hidden"] = hidden;
    j["seed"] = f.seed;
  }
  return j;
}

std::vector<std::pair<std::string, std::vector<std::string>>> health_warnings(const TrackingVariantResult& v) {
  std::vector<std::pair<std::string, std::vector<std::string>>> out;
  const auto& runs = v.mc.runs;
  if (runs.empty()) return out;
  const std::size_t nf = v.scenario.filters.size();
  // Mean visible RMS per filter over the runs, and the raw OTS's.
  const auto mean_of = [&](auto get) {
    double s = 0;
    int n = 0;
    for (const RunMetrics& r : runs) {
      const double x = get(r);
      if (std::isfinite(x)) {
        s += x;
        ++n;
      }
    }
    return n ? s / n : std::numeric_limits<double>::quiet_NaN();
  };
  std::optional<std::size_t> gyro_index;
  for (std::size_t f = 0; f < nf; ++f)
    if (v.scenario.filters[f].name == "gyro") gyro_index = f;
  const double raw = mean_of([](const RunMetrics& r) { return r.rms_visible_raw_deg; });
  const double gyro_rms =
      gyro_index ? mean_of([&](const RunMetrics& r) { return r.filters[*gyro_index].rms_visible_deg; }) : NAN;
  for (std::size_t f = 0; f < nf; ++f) {
    const std::string& name = v.scenario.filters[f].name;
    std::vector<std::string> lines;
    // The filter's runs are the same run for every replay window; take the first run's counters.
    const FilterDiagnostics& d = runs.front().filters[f].diagnostics;
    const std::int64_t given = d.ots_accepted + d.ots_gated;
    if (given > 0 && static_cast<double>(d.ots_gated) > 0.05 * static_cast<double>(given))
      lines.push_back(std::to_string(d.ots_gated) + " of " + std::to_string(given) + " visible OTS frames gated (" +
                      fmt("%.0f", 100.0 * static_cast<double>(d.ots_gated) / static_cast<double>(given)) +
                      " %, limit 5 %): outlier frames, or the filter's OTS or gyro noise is too small for this rig");
    if (d.numerical_repairs > 0)
      lines.push_back(std::to_string(d.numerical_repairs) + " re-initialisations / numerical repairs");
    if (!d.healthy) lines.push_back("a non-finite value was seen");
    double nees = 0;
    std::size_t n = 0;
    for (const RunMetrics& r : runs)
      if (std::isfinite(r.filters[f].nees_theta_end)) {
        nees += r.filters[f].nees_theta_end;
        ++n;
      }
    if (n > 0) {
      nees /= static_cast<double>(n);
      const auto band = metrics::chi_square_mean_band(3, n);
      if (nees > 3.0 * band.upper || nees < band.lower / 3.0)
        lines.push_back("mean NEES at the windows' ends " + fmt("%.3g", nees) + ", more than 3x outside its 95 % band [" +
                        fmt("%.2f", band.lower) + ", " + fmt("%.2f", band.upper) + "]: its covariance is not to be trusted");
    }
    const double rms = mean_of([&](const RunMetrics& r) { return r.filters[f].rms_visible_deg; });
    // (2 % of slack: equal figures are not a warning)
    if (name != "gyro" && std::isfinite(rms) && std::isfinite(gyro_rms) && rms > 1.02 * gyro_rms)
      lines.push_back("visible-phase RMS " + fmt("%.3f", rms) + " deg is worse than gyro-only's " + fmt("%.3f", gyro_rms) +
                      " deg");
    if (std::isfinite(rms) && std::isfinite(raw) && rms > 1.02 * raw)
      lines.push_back("visible-phase RMS " + fmt("%.3f", rms) + " deg is worse than the raw OTS's " + fmt("%.3f", raw) +
                      " deg");
    if (!lines.empty()) out.emplace_back(name, std::move(lines));
  }
  return out;
}

std::string health_text(const TrackingVariantResult& v) {
  std::ostringstream s;
  for (const auto& [name, lines] : health_warnings(v)) {
    s << "warning: " << name << ":\n";
    for (const std::string& l : lines) s << "  - " << l << "\n";
  }
  return s.str();
}

}  // namespace otsimu::bench
