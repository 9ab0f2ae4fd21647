#include "fusion/filters/filters.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "fusion/filters/eskf.hpp"
#include "fusion/filters/gyro_filter.hpp"
#include "fusion/filters/paper_filter.hpp"

namespace otsimu {
namespace {

[[noreturn]] void bad(const char* field, double value, const char* rule) {
  std::ostringstream msg;
  msg << "FilterConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(msg.str());
}

void require(bool ok, const char* field, double value, const char* rule) {
  if (!ok) bad(field, value, rule);
}

}  // namespace

void FilterConfig::validate() const {
  noise.validate();
  const double sb = initial_gyro_bias_sigma_rad_s;
  require(std::isfinite(sb) && sb > 0.0, "initial_gyro_bias_sigma_rad_s", sb, "finite and > 0");

  const EskfOptions& e = eskf;
  require(std::isfinite(e.initial_gyro_scale_sigma) && e.initial_gyro_scale_sigma > 0.0,
          "eskf.initial_gyro_scale_sigma", e.initial_gyro_scale_sigma, "finite and > 0");
  require(e.gate_probability > 0.0 && e.gate_probability <= 1.0, "eskf.gate_probability", e.gate_probability,
          "in (0, 1]");
  require(e.robust_probability >= 0.0 && e.robust_probability < 1.0, "eskf.robust_probability", e.robust_probability,
          "in [0, 1)");
  require(std::isfinite(e.initial_gyro_misalignment_sigma_rad) && e.initial_gyro_misalignment_sigma_rad > 0.0,
          "eskf.initial_gyro_misalignment_sigma_rad", e.initial_gyro_misalignment_sigma_rad, "finite and > 0");
  require(e.adaptive_window >= 1, "eskf.adaptive_window", e.adaptive_window, ">= 1");
  require(e.adaptive_floor > 0.0 && std::isfinite(e.adaptive_floor), "eskf.adaptive_floor", e.adaptive_floor, "finite and > 0");
  require(e.max_consecutive_gated >= 1, "eskf.max_consecutive_gated", e.max_consecutive_gated, ">= 1");
  require(e.history_capacity >= 2 && e.history_capacity <= 100000, "eskf.history_capacity", e.history_capacity,
          "in [2, 100000]");
  require(e.pending_capacity >= 1 && e.pending_capacity <= 1000, "eskf.pending_capacity", e.pending_capacity,
          "in [1, 1000]");
  const TiltOptions& t = e.tilt;
  require(std::isfinite(t.min_interval_s) && t.min_interval_s >= 0.0, "eskf.tilt.min_interval_s", t.min_interval_s,
          "finite and >= 0");
  require(std::isfinite(t.misalignment_sigma_rad) && t.misalignment_sigma_rad >= 0.0,
          "eskf.tilt.misalignment_sigma_rad", t.misalignment_sigma_rad, "finite and >= 0");
  require(t.max_norm_deviation_g0 > 0.0, "eskf.tilt.max_norm_deviation_g0", t.max_norm_deviation_g0, "> 0");
  require(t.max_rate_rad_s > 0.0, "eskf.tilt.max_rate_rad_s", t.max_rate_rad_s, "> 0");
  require(std::isfinite(t.rate_scale_rad_s) && t.rate_scale_rad_s > 0.0, "eskf.tilt.rate_scale_rad_s",
          t.rate_scale_rad_s, "finite and > 0");
  require(std::isfinite(t.norm_scale_g0) && t.norm_scale_g0 > 0.0, "eskf.tilt.norm_scale_g0", t.norm_scale_g0,
          "finite and > 0");
  if (t.enabled && t.misalignment_sigma_rad == 0.0 && noise.accelerometer_noise_density == 0.0)
    bad("eskf.tilt.misalignment_sigma_rad", 0.0, "> 0 when the accelerometer noise density is 0 (tilt R would be 0)");

  const PaperOptions& p = paper;
  require(std::isfinite(p.bias_min_window_s) && p.bias_min_window_s >= 0.0, "paper.bias_min_window_s",
          p.bias_min_window_s, "finite and >= 0");
  require(std::isfinite(p.bias_max_window_s) && p.bias_max_window_s > 0.0, "paper.bias_max_window_s",
          p.bias_max_window_s, "finite and > 0");
  require(p.pitch_limit_deg > 0.0 && p.pitch_limit_deg < 90.0, "paper.pitch_limit_deg", p.pitch_limit_deg,
          "in (0, 90)");
}

std::unique_ptr<Filter> make_filter(std::string_view name, const FilterConfig& config,
                                    const FusionCalibration& calibration) {
  if (name == "paper") return std::make_unique<PaperFilter>(config, calibration);
  if (name == "eskf") {
    if (config.eskf.estimate_gyro_misalignment) return std::make_unique<EskfIntrinsicsFilter>(config, calibration);
    if (config.eskf.estimate_gyro_scale) return std::make_unique<EskfScaleFilter>(config, calibration);
    return std::make_unique<EskfFilter>(config, calibration);
  }
  if (name == "gyro") return std::make_unique<GyroFilter>(config, calibration);
  std::string known;
  for (std::string_view n : kFilterNames) {
    if (!known.empty()) known += ", ";
    known += '"';
    known += n;
    known += '"';
  }
  throw std::invalid_argument("make_filter: unknown filter name \"" + std::string(name) + "\"; known: " + known);
}

}  // namespace otsimu
