#include "sim/sensors/occlusion.hpp"

#include <bit>
#include <cmath>
#include <sstream>
#include <stdexcept>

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
  if (!ok) throw std::invalid_argument("OcclusionParams: " + what());
}

bool is_probability(double p) { return std::isfinite(p) && p >= 0.0 && p <= 1.0; }

constexpr std::pair<OtsHidden, std::string_view> kNames[] = {
    {OtsHidden::scheduled, "scheduled"},
    {OtsHidden::dropout, "dropout"},
    {OtsHidden::out_of_volume, "out_of_volume"},
    {OtsHidden::line_of_sight, "line_of_sight"},
};

}  // namespace

std::string to_string(OtsHidden reason) {
  if (reason == OtsHidden::visible) return "visible";
  std::string s;
  for (const auto& [flag, name] : kNames) {
    if (!has(reason, flag)) continue;
    if (!s.empty()) s += '|';
    s += name;
  }
  return s;
}

bool parse_ots_hidden(std::string_view text, OtsHidden& out) {
  if (text == "visible") {
    out = OtsHidden::visible;
    return true;
  }
  OtsHidden r = OtsHidden::visible;
  while (true) {
    const std::size_t bar = text.find('|');
    const std::string_view word = text.substr(0, bar);
    bool found = false;
    for (const auto& [flag, name] : kNames) {
      if (word == name) {
        r |= flag;
        found = true;
      }
    }
    if (!found) return false;
    if (bar == std::string_view::npos) break;
    text.remove_prefix(bar + 1);
  }
  out = r;
  return true;
}

double DropoutParams::expected_drop_fraction() const {
  double pi = 0.0;
  if (burst_start_probability > 0.0) pi = burst_start_probability / (burst_start_probability + 1.0 / burst_mean_frames);
  return 1.0 - (1.0 - frame_probability) * (1.0 - pi);
}

bool MeasurementVolume::contains(const Vec3& p_O) const {
  if (!enabled) return true;
  const double z = p_O.z();
  if (!(z >= near_m && z <= far_m)) return false;
  return std::abs(p_O.x()) <= z * std::tan(half_angle_x_rad) && std::abs(p_O.y()) <= z * std::tan(half_angle_y_rad);
}

void OcclusionParams::validate() const {
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const OcclusionWindow& w = windows[i];
    require(std::isfinite(w.start_s) && std::isfinite(w.end_s) && w.end_s >= w.start_s, [&] {
      return "windows[" + std::to_string(i) + "] must have finite start_s <= end_s; got [" + num(w.start_s) + ", " +
             num(w.end_s) + ")";
    });
  }
  require(is_probability(dropout.frame_probability),
          [&] { return "dropout.frame_probability must be in [0, 1]; got " + num(dropout.frame_probability); });
  require(is_probability(dropout.burst_start_probability), [&] {
    return "dropout.burst_start_probability must be in [0, 1]; got " + num(dropout.burst_start_probability);
  });
  require(std::isfinite(dropout.burst_mean_frames) && dropout.burst_mean_frames >= 1.0,
          [&] { return "dropout.burst_mean_frames must be finite and >= 1; got " + num(dropout.burst_mean_frames); });
  if (volume.enabled) {
    require(std::isfinite(volume.near_m) && std::isfinite(volume.far_m) && volume.near_m >= 0.0 &&
                volume.far_m > volume.near_m,
            [&] {
              return "volume needs 0 <= near_m < far_m; got near_m = " + num(volume.near_m) +
                     ", far_m = " + num(volume.far_m);
            });
    require(volume.half_angle_x_rad > 0.0 && volume.half_angle_x_rad < kPi / 2,
            [&] { return "volume.half_angle_x_rad must be in (0, pi/2); got " + num(volume.half_angle_x_rad); });
    require(volume.half_angle_y_rad > 0.0 && volume.half_angle_y_rad < kPi / 2,
            [&] { return "volume.half_angle_y_rad must be in (0, pi/2); got " + num(volume.half_angle_y_rad); });
  }
}

OcclusionModel::OcclusionModel(const OcclusionParams& params, Rng rng) : params_(params), rng_(rng) {
  params_.validate();
  for (const OcclusionWindow& w : params_.windows) windows_ns_.emplace_back(s_to_ns(w.start_s), s_to_ns(w.end_s));
  reset();
}

void OcclusionModel::reset() {
  run_rng_ = rng_;
  run_rng_.reset();
  in_burst_ = false;
}

bool OcclusionModel::in_window(TimeNs t_ns) const {
  for (const auto& [a, b] : windows_ns_)
    if (t_ns >= a && t_ns < b) return true;
  return false;
}

OcclusionModel::Decision OcclusionModel::decide(TimeNs t_ns, const Vec3* sphere_centres_O, int sphere_count,
                                                std::uint8_t los_mask) {
  Decision d;
  // Drop-outs: two draws per frame whatever happens, so the stream stays aligned.
  const double u_frame = run_rng_.uniform();
  const double u_burst = run_rng_.uniform();
  const DropoutParams& dp = params_.dropout;
  if (in_burst_) {
    if (u_burst < 1.0 / dp.burst_mean_frames) in_burst_ = false;
  } else if (u_burst < dp.burst_start_probability) {
    in_burst_ = true;
  }
  if (in_window(t_ns)) d.reason |= OtsHidden::scheduled;
  if (u_frame < dp.frame_probability || in_burst_) d.reason |= OtsHidden::dropout;

  const std::uint8_t all = static_cast<std::uint8_t>((1u << sphere_count) - 1u);
  std::uint8_t in_volume = 0;
  for (int i = 0; i < sphere_count; ++i)
    if (params_.volume.contains(sphere_centres_O[i])) in_volume = static_cast<std::uint8_t>(in_volume | (1u << i));
  const std::uint8_t los = static_cast<std::uint8_t>(los_mask & all);
  d.seen_mask = static_cast<std::uint8_t>(los & in_volume);
  if (std::popcount(d.seen_mask) < 3) {
    const bool los_short = std::popcount(los) < 3;
    const bool vol_short = std::popcount(in_volume) < 3;
    if (los_short) d.reason |= OtsHidden::line_of_sight;
    if (vol_short) d.reason |= OtsHidden::out_of_volume;
    // Each alone leaves >= 3 spheres, together fewer: both share the blame.
    if (!los_short && !vol_short) d.reason |= OtsHidden::line_of_sight | OtsHidden::out_of_volume;
  }
  return d;
}

}  // namespace otsimu::sensors
