#include "fusion/calibration/static_detection.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace otsimu::calib {
namespace {

std::string vec_str(const Vec3& v) {
  std::ostringstream s;
  s.precision(10);
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

// Prefix sums of (x - x0) and (x - x0)^2 per axis; x0 (the first sample) keeps the sums small so
// that raw counts near 32768 do not lose the variance to cancellation.
struct PrefixMoments {
  std::vector<Vec3> s1, s2;
  explicit PrefixMoments(const std::vector<Vec3>& x) : s1(x.size() + 1, Vec3::Zero()), s2(x.size() + 1, Vec3::Zero()) {
    const Vec3 x0 = x.empty() ? Vec3::Zero() : x.front();
    for (std::size_t i = 0; i < x.size(); ++i) {
      const Vec3 d = x[i] - x0;
      s1[i + 1] = s1[i] + d;
      s2[i + 1] = s2[i] + d.cwiseProduct(d);
    }
  }
  // Per-axis sample variance over [a, b).
  Vec3 variance(std::size_t a, std::size_t b) const {
    const double n = static_cast<double>(b - a);
    const Vec3 sum = s1[b] - s1[a];
    const Vec3 sq = s2[b] - s2[a];
    return ((sq - sum.cwiseProduct(sum) / n) / (n - 1.0)).cwiseMax(0.0);
  }
  Vec3 mean_offset(std::size_t a, std::size_t b) const { return (s1[b] - s1[a]) / static_cast<double>(b - a); }
};

bool saturated(const Vec3& v, double lo, double hi) { return (v.array() <= lo).any() || (v.array() >= hi).any(); }

void validate(const RawImuStream& s, const StaticDetectorOptions& o) {
  std::ostringstream msg;
  if (o.window_samples < 3 || o.window_samples % 2 == 0)
    msg << "detect_static_intervals: window_samples must be odd and >= 3, got " << o.window_samples;
  else if (!(o.init_rest_s > 0.0) || !std::isfinite(o.init_rest_s))
    msg << "detect_static_intervals: init_rest_s must be > 0, got " << o.init_rest_s;
  else if (!(o.threshold_multiplier > 0.0) || !std::isfinite(o.threshold_multiplier))
    msg << "detect_static_intervals: threshold_multiplier must be > 0, got " << o.threshold_multiplier;
  else if (!(o.gyro_max_rate > 0.0))
    msg << "detect_static_intervals: gyro_max_rate must be > 0 (infinite: unused), got " << o.gyro_max_rate;
  else if (o.min_interval_samples < 2)
    msg << "detect_static_intervals: min_interval_samples must be >= 2, got " << o.min_interval_samples;
  else if (s.t_ns.size() != s.accel.size() || (!s.gyro.empty() && s.gyro.size() != s.accel.size()))
    msg << "detect_static_intervals: stream sizes differ: " << s.t_ns.size() << " timestamps, " << s.accel.size()
        << " accel, " << s.gyro.size() << " gyro samples (gyro may be empty)";
  else if (std::isfinite(o.gyro_max_rate) && s.gyro.empty())
    msg << "detect_static_intervals: gyro_max_rate = " << o.gyro_max_rate << " needs gyro samples, the stream has none";
  else if (s.accel.size() < o.window_samples)
    msg << "detect_static_intervals: stream has " << s.accel.size() << " samples, fewer than the window ("
        << o.window_samples << ")";
  if (!msg.str().empty()) throw std::invalid_argument(msg.str());
  for (std::size_t i = 0; i < s.accel.size(); ++i) {
    if (i > 0 && s.t_ns[i] <= s.t_ns[i - 1]) {
      msg << "detect_static_intervals: timestamps must increase strictly; sample " << i << " has t = " << s.t_ns[i]
          << " ns after " << s.t_ns[i - 1] << " ns";
      throw std::invalid_argument(msg.str());
    }
    if (!s.accel[i].allFinite() || (!s.gyro.empty() && !s.gyro[i].allFinite())) {
      msg << "detect_static_intervals: sample " << i << " (t = " << ns_to_s(s.t_ns[i]) << " s) is not finite: accel "
          << vec_str(s.accel[i]);
      if (!s.gyro.empty()) msg << ", gyro " << vec_str(s.gyro[i]);
      throw std::invalid_argument(msg.str());
    }
  }
}

}  // namespace

RawImuStream raw_stream_from_samples(std::span<const ImuSample> samples, ImuId imu) {
  RawImuStream out;
  for (const ImuSample& s : samples) {
    if (s.imu != imu) continue;
    out.t_ns.push_back(s.t_ns);
    out.accel.push_back(s.accel_m_s2);
    out.gyro.push_back(s.gyro_rad_s);
  }
  return out;
}

namespace {

// The declared rest must really be one: a window inside it far noisier than the typical one
// means the instrument moved before Tinit was over.
void check_initial_rest(const RawImuStream& stream, const std::vector<double>& var_norm, std::size_t h,
                        std::size_t n_init, double var_init, const StaticDetectorOptions& o) {
  const TimeNs t0 = stream.t_ns.front();
  std::ostringstream msg;
  std::vector<double> inside(var_norm.begin() + static_cast<std::ptrdiff_t>(h),
                             var_norm.begin() + static_cast<std::ptrdiff_t>(n_init - h));
  const auto max_it = std::max_element(inside.begin(), inside.end());
  const std::size_t i_max = h + static_cast<std::size_t>(max_it - inside.begin());
  const double v_max = *max_it;
  std::nth_element(inside.begin(), inside.begin() + static_cast<std::ptrdiff_t>(inside.size() / 2), inside.end());
  const double median = inside[inside.size() / 2];
  const double reference = median > 0.0 ? median : var_init;
  if (v_max > o.threshold_multiplier * reference) {
    msg << "detect_static_intervals: the initial rest is not at rest: the window at t = "
        << ns_to_s(stream.t_ns[i_max] - t0) << " s has variance norm " << v_max
        << ", more than threshold_multiplier (" << o.threshold_multiplier << ") times the median window's " << median
        << "; the rest is shorter than init_rest_s = " << o.init_rest_s << " s";
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

StaticDetection detect_static_intervals(const RawImuStream& stream, const StaticDetectorOptions& o) {
  validate(stream, o);
  const std::size_t n = stream.accel.size();
  const bool has_gyro = !stream.gyro.empty();
  const bool use_gyro = std::isfinite(o.gyro_max_rate);
  const std::size_t w = o.window_samples;
  const std::size_t h = w / 2;
  const TimeNs t0 = stream.t_ns.front();
  const TimeNs t_init_end = t0 + s_to_ns(o.init_rest_s);
  std::ostringstream msg;

  if (stream.t_ns.back() < t_init_end) {
    msg << "detect_static_intervals: the stream lasts " << ns_to_s(stream.t_ns.back() - t0)
        << " s, shorter than the initial rest init_rest_s = " << o.init_rest_s << " s";
    throw std::invalid_argument(msg.str());
  }
  StaticDetection out;
  while (out.init_samples < n && stream.t_ns[out.init_samples] <= t_init_end) ++out.init_samples;
  const std::size_t n_init = out.init_samples;
  if (n_init < w) {
    msg << "detect_static_intervals: the initial rest (" << o.init_rest_s << " s) holds " << n_init
        << " samples, fewer than the window (" << w << "): the rest is too short to detect";
    throw std::invalid_argument(msg.str());
  }

  const PrefixMoments acc(stream.accel);
  const PrefixMoments gyr(has_gyro ? stream.gyro : std::vector<Vec3>{});
  out.init_accel_variance = acc.variance(0, n_init);
  if (has_gyro) {
    out.init_gyro_variance = gyr.variance(0, n_init);
    out.init_gyro_mean = stream.gyro.front() + gyr.mean_offset(0, n_init);
  }
  const double var_init = out.init_accel_variance.norm();
  if (!(var_init > 0.0)) {
    msg << "detect_static_intervals: the accelerometer variance over the initial rest is zero (noise-free or "
           "stuck data, mean "
        << vec_str(stream.accel.front() + acc.mean_offset(0, n_init)) << "): a relative threshold is meaningless";
    throw std::invalid_argument(msg.str());
  }
  out.threshold = o.threshold_multiplier * var_init;
  // Window variance norm for every centre with a full window; others count as moving.
  std::vector<double> var_norm(n, HUGE_VAL);
  for (std::size_t i = h; i + h < n; ++i) var_norm[i] = acc.variance(i - h, i + h + 1).norm();

  auto sample_saturated = [&](std::size_t i) {
    return saturated(stream.accel[i], o.accel_saturation_min, o.accel_saturation_max) ||
           (has_gyro && saturated(stream.gyro[i], o.gyro_saturation_min, o.gyro_saturation_max));
  };
  auto saturation_error = [&](std::size_t i, const char* where) {
    msg << "detect_static_intervals: saturated sample " << i << " (t = " << ns_to_s(stream.t_ns[i] - t0) << " s) "
        << where << ": accel " << vec_str(stream.accel[i]);
    if (has_gyro) msg << ", gyro " << vec_str(stream.gyro[i]);
    msg << "; accel limits (" << o.accel_saturation_min << ", " << o.accel_saturation_max << "), gyro limits ("
        << o.gyro_saturation_min << ", " << o.gyro_saturation_max << ")";
    throw std::invalid_argument(msg.str());
  };

  for (std::size_t i = 0; i < n_init; ++i)
    if (sample_saturated(i)) saturation_error(i, "in the initial rest");

  check_initial_rest(stream, var_norm, h, n_init, var_init, o);

  auto is_static = [&](std::size_t i) {
    if (!(var_norm[i] < out.threshold)) return false;
    if (use_gyro &&
        !((stream.gyro.front() + gyr.mean_offset(i - h, i + h + 1) - out.init_gyro_mean).norm() < o.gyro_max_rate))
      return false;
    return true;
  };
  std::vector<bool> in_interval(n, false);
  std::size_t i = h;
  while (i + h < n) {
    if (!is_static(i)) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + h < n && is_static(j)) ++j;
    if (j - i < o.min_interval_samples) {
      ++out.short_runs_rejected;
    } else {
      StaticInterval iv;
      iv.begin = i;
      iv.end = j;
      iv.samples = j - i;
      iv.t_begin_ns = stream.t_ns[i];
      iv.t_end_ns = stream.t_ns[j - 1];
      iv.mean_accel = stream.accel.front() + acc.mean_offset(i, j);
      iv.accel_std = acc.variance(i, j).cwiseSqrt();
      if (has_gyro) {
        iv.mean_gyro = stream.gyro.front() + gyr.mean_offset(i, j);
        iv.gyro_std = gyr.variance(i, j).cwiseSqrt();
      }
      for (std::size_t k = i; k < j; ++k) {
        if (sample_saturated(k)) saturation_error(k, "in a static interval");
        in_interval[k] = true;
      }
      out.intervals.push_back(iv);
    }
    i = j;
  }
  for (std::size_t k = 0; k < n; ++k)
    if (!in_interval[k] && sample_saturated(k)) ++out.saturated_samples;
  return out;
}

StaticInterval summarize_span(const RawImuStream& stream, TimeNs t_begin_ns, TimeNs t_end_ns) {
  std::ostringstream msg;
  if (stream.t_ns.size() != stream.accel.size() ||
      (!stream.gyro.empty() && stream.gyro.size() != stream.accel.size())) {
    msg << "summarize_span: stream sizes differ: " << stream.t_ns.size() << " timestamps, " << stream.accel.size()
        << " accel, " << stream.gyro.size() << " gyro samples";
    throw std::invalid_argument(msg.str());
  }
  const auto first = std::lower_bound(stream.t_ns.begin(), stream.t_ns.end(), t_begin_ns);
  const auto last = std::upper_bound(stream.t_ns.begin(), stream.t_ns.end(), t_end_ns);
  StaticInterval iv;
  iv.begin = static_cast<std::size_t>(first - stream.t_ns.begin());
  iv.end = std::max(iv.begin, static_cast<std::size_t>(last - stream.t_ns.begin()));
  iv.samples = iv.end - iv.begin;
  if (iv.samples < 2) {
    msg << "summarize_span: only " << iv.samples << " samples in [" << ns_to_s(t_begin_ns) << ", " << ns_to_s(t_end_ns)
        << "] s (stream spans [" << (stream.t_ns.empty() ? 0.0 : ns_to_s(stream.t_ns.front())) << ", "
        << (stream.t_ns.empty() ? 0.0 : ns_to_s(stream.t_ns.back())) << "] s); need 2";
    throw std::invalid_argument(msg.str());
  }
  iv.t_begin_ns = stream.t_ns[iv.begin];
  iv.t_end_ns = stream.t_ns[iv.end - 1];
  auto summarize = [&](const std::vector<Vec3>& x, Vec3& mean, Vec3& sd) {
    Vec3 sum = Vec3::Zero();
    for (std::size_t k = iv.begin; k < iv.end; ++k) sum += x[k];
    mean = sum / static_cast<double>(iv.samples);
    Vec3 sq = Vec3::Zero();
    for (std::size_t k = iv.begin; k < iv.end; ++k) sq += (x[k] - mean).cwiseAbs2();
    sd = (sq / static_cast<double>(iv.samples - 1)).cwiseSqrt();
  };
  summarize(stream.accel, iv.mean_accel, iv.accel_std);
  if (!stream.gyro.empty()) summarize(stream.gyro, iv.mean_gyro, iv.gyro_std);
  return iv;
}

GyroBias gyro_bias_at_rest(std::span<const Vec3> gyro) {
  const std::size_t n = gyro.size();
  if (n < 2) {
    std::ostringstream msg;
    msg << "gyro_bias_at_rest: need at least 2 samples, got " << n;
    throw std::invalid_argument(msg.str());
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!gyro[i].allFinite()) {
      std::ostringstream msg;
      msg << "gyro_bias_at_rest: sample " << i << " is not finite: " << vec_str(gyro[i]);
      throw std::invalid_argument(msg.str());
    }
  }
  // Two passes (mean, then scatter about it) so large offsets (raw counts) keep their precision.
  GyroBias out;
  out.samples = n;
  Vec3 sum = Vec3::Zero();
  for (const Vec3& g : gyro) sum += g;
  out.bias = sum / static_cast<double>(n);
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& g : gyro) scatter += (g - out.bias) * (g - out.bias).transpose();
  const Mat3 sample_cov = scatter / static_cast<double>(n - 1);
  out.sample_std = sample_cov.diagonal().cwiseSqrt();
  out.covariance = sample_cov / static_cast<double>(n);
  out.std_error = out.covariance.diagonal().cwiseSqrt();
  return out;
}

GyroBias gyro_bias_at_rest(const RawImuStream& stream, const StaticInterval& interval) {
  if (stream.gyro.empty() || interval.end > stream.gyro.size() || interval.begin >= interval.end) {
    std::ostringstream msg;
    msg << "gyro_bias_at_rest: interval [" << interval.begin << ", " << interval.end << ") does not fit a stream of "
        << stream.gyro.size() << " gyro samples";
    throw std::invalid_argument(msg.str());
  }
  return gyro_bias_at_rest(std::span<const Vec3>(stream.gyro.data() + interval.begin, interval.end - interval.begin));
}

}  // namespace otsimu::calib
