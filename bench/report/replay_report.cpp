#include "bench/report/replay_report.hpp"

#include <fmt/format.h>

#include <cmath>

#include "bench/report/report.hpp"
#include "bench/studies/real_rig.hpp"

namespace otsimu::bench {

Json replay_summary_json(const Recording& rec, const ReplaySettings& set, const ReplayResult& result,
                         const ReplayCalibration& cal, const ReplaySources& sources) {
  Json summary = Json::object();
  summary["command"] = "replay";
  Json rj = replay_inputs_json(rec, result, cal);
  rj["ots_noise_deg"] = std::sqrt(result.ots_cov_theta_O.trace() / 3.0) * kDegPerRad;
  rj["ots_noise_per_rad_s_deg"] = result.ots_sigma_per_rad_s * kDegPerRad;
  rj["ots_noise_source"] = sources.ots_noise;
  rj["rest_source"] = sources.rest;
  if (!sources.movement.empty()) rj["windows_placed_by"] = sources.movement;
  if (set.ots_rate_hz) {
    rj["ots_rate_hz"] = *set.ots_rate_hz;
    rj["ots_thinned_out"] = result.ots_thinned_out;
  }
  if (result.motion) rj["motion_calibration"] = motion_calibration_json(*result.motion);
  if (set.faults.any()) rj["faults"] = fault_json(set.faults, rec.t0_ns, result.faults_hidden);
  summary["replay"] = rj;
  Json sj = Json::object();
  sj["name"] = result.variant.scenario.name;
  sj["file"] = sources.file;
  sj["experiment"] = "tracking";
  Json vj = tracking_variant_json(result.variant);
  vj.erase("paper_divergence_rate_deg_s");
  vj.erase("ots_noise_about_stage_axis_deg");           // needs the stage axis: simulations only
  vj.erase("ots_predicted_noise_about_stage_axis_deg");
  vj.erase("gyro_bias_drift_since_rest_deg_s");         // needs the true bias
  if (!rec.truth && !set.ots_rate_hz) vj.erase("rms_visible_raw_ots_deg");  // the OTS against itself
  vj["calibration"] = rj.at("calibration");
  Json health_json = Json::object();
  for (const auto& [name, lines] : health_warnings(result.variant)) health_json[name] = Json(lines);
  vj["health_warnings"] = health_json;
  Json variants = Json::array();
  variants.push_back(vj);
  sj["variants"] = variants;
  Json scenarios = Json::array();
  scenarios.push_back(sj);
  summary["scenarios"] = scenarios;
  return summary;
}

std::string replay_text(const Recording& rec, const ReplaySettings& set, const ReplayResult& result,
                        const ReplaySources& sources) {
  std::string t = fmt::format("reference: {}; {} of {} visible OTS frames withheld in {} window(s)", result.reference,
                              result.ots_withheld, result.ots_visible_recorded, set.occlude_s.size());
  if (!sources.movement.empty()) {
    t += fmt::format(" (placed by {}:", sources.movement);
    for (const auto& [a, b] : set.occlude_s) t += fmt::format(" {:.1f}-{:.1f}", a, b);
    t += " s)";
  }
  t += fmt::format("; rest {:.2f} s ({}); OTS noise {:.4f} deg", set.rest_s, sources.rest,
                   std::sqrt(result.ots_cov_theta_O.trace() / 3.0) * kDegPerRad);
  if (result.ots_sigma_per_rad_s > 0) t += fmt::format(" + {:.4f} deg per rad/s", result.ots_sigma_per_rad_s * kDegPerRad);
  t += fmt::format(" ({})\n", sources.ots_noise);
  if (set.faults.any()) t += fmt::format("faults injected from {:.2f} s\n", ns_to_s(set.faults.at_ns - rec.t0_ns));
  const std::string health = health_text(result.variant);
  t += health.empty() ? "health: no warnings\n" : health;
  return t;
}

}  // namespace otsimu::bench
