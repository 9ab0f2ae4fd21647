#include "bench/report/characterise_report.hpp"

#include <fmt/format.h>
#include <stdlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <system_error>

#include "bench/scenario/archive.hpp"

namespace otsimu::bench {
namespace {

std::string num(double x) { return fmt::format("{:.4g}", x); }

std::string values_text(const std::vector<double>& v) {
  if (v.size() == 1) return num(v[0]);
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

// The comment beside a key: its 1 sigma and unit.
std::string comment(const FittedFigure& f) {
  if (f.sigma.empty() || std::all_of(f.sigma.begin(), f.sigma.end(), [](double x) { return x == 0.0; })) return f.note;
  return "+- " + values_text(f.sigma) + (f.unit.empty() ? "" : " " + f.unit) + " (1 sigma)" +
         (f.note.empty() ? "" : "; " + f.note);
}

// Keeps the lines of `yaml` (block mappings, two spaces per level) whose dotted path is in `keep`
// (with its comment appended) or leads to one that is; drops the rest.
std::string select_keys(const std::string& yaml, const std::map<std::string, std::string>& keep) {
  std::istringstream in(yaml);
  std::vector<std::string> stack;
  std::string out;
  for (std::string line; std::getline(in, line);) {
    const std::size_t indent = line.find_first_not_of(' ');
    const std::size_t colon = line.find(':');
    if (indent == std::string::npos || colon == std::string::npos || line[indent] == '-') continue;
    stack.resize(std::min(stack.size(), indent / 2));
    stack.push_back(line.substr(indent, colon - indent));
    std::string path;
    for (const std::string& k : stack) path += (path.empty() ? "" : ".") + k;
    const auto it = keep.find(path);
    if (it != keep.end()) {
      out += line + (it->second.empty() ? "" : "   # " + it->second) + "\n";
      continue;
    }
    const auto next = keep.lower_bound(path + ".");
    if (next != keep.end() && next->first.rfind(path + ".", 0) == 0) out += line + "\n";
  }
  return out;
}

}  // namespace

std::string characterised_yaml(const Characterisation& c) {
  std::map<std::string, std::string> keep;
  for (const FittedFigure& f : c.figures)
    if (f.written) keep[f.key] = comment(f);
  Characterisation x = c;  // the field lists take non-const structs
  YamlWriteArchive y(6);
  y.VisitMap("imu2", [&](YamlWriteArchive* a) { x.imu2.Serialize(a); });
  y.VisitMap("ots", [&](YamlWriteArchive* a) { x.ots.Serialize(a); });
  y.VisitMap("occlusion", [&](YamlWriteArchive* a) { x.occlusion.Serialize(a, 0.0); });
  y.VisitMap("calibration", [&](YamlWriteArchive* a) { x.calibration.Serialize(a); });
  std::string h = "# Sensor models fitted to " + c.source + " by `otsimu characterise`; `include:` it from a scenario.\n";
  h += fmt::format("# Rest {:.2f} s ({}); R_MI2 given: {}. Uncertainties are 1 sigma.\n", c.rest_s, c.rest_source,
                   c.calibration_source);
  for (const FittedFigure& f : c.figures)
    if (!f.written) h += "# not written: " + f.key + (f.value.empty() ? "" : " = " + values_text(f.value)) + ": " + f.note + "\n";
  if (c.ots_rest_sigma_rad)
    h += fmt::format("# OTS spread at rest: {:.4g} deg per axis over {} frames (the pose model's sigma is the motion fit's)\n",
                     *c.ots_rest_sigma_rad * kDegPerRad, c.ots_rest_frames);
  h += fmt::format("# accelerometer bias along gravity at rest: {:.4g} +- {:.2g} m/s^2 (one pose: the other axes unseen)\n",
                   c.accel_bias_along_gravity_m_s2, c.accel_bias_along_gravity_sigma_m_s2);
  return h + select_keys(y.str(), keep);
}

namespace {

// The two checks of the disagreement's gyro terms: the gyro's own high-frequency noise and its
// g-sensitivity (bench/studies/characterise.hpp).
void add_gyro_checks(Json& j, const Characterisation& c) {
  if (c.gyro_hf_rest.triplets > 0) {
    Json h = Json::object();
    h["rest_density_rad_s_sqrt_hz"] = Json(std::vector<double>{c.gyro_hf_rest.density.begin(), c.gyro_hf_rest.density.end()});
    if (c.gyro_hf_motion.triplets > 0)
      h["motion_density_rad_s_sqrt_hz"] =
          Json(std::vector<double>{c.gyro_hf_motion.density.begin(), c.gyro_hf_motion.density.end()});
    h["white_density_bound_in_motion_rad_s_sqrt_hz"] = c.gyro_hf_bound_density;
    j["gyro_high_frequency_noise"] = h;
  }
  if (c.g_sensitivity) {
    const characterisation::GSensitivityFit& g = *c.g_sensitivity;
    Json x = Json::object();
    x["K_deg_s_per_g_row_major"] = Json(deg_s_per_g_row_major(g.K));
    x["K_sigma_deg_s_per_g_row_major"] = Json(deg_s_per_g_row_major(g.K_sigma));
    x["chunks"] = g.chunks;
    x["chunk_s"] = g.chunk_s;
    x["chunk_bias_sigma_deg_s"] = Json(std::vector<double>{g.residual_sigma_rad_s[0] * kDegPerRad,
                                                           g.residual_sigma_rad_s[1] * kDegPerRad,
                                                           g.residual_sigma_rad_s[2] * kDegPerRad});
    x["significant"] = g.significant;
    j["gyro_g_sensitivity"] = x;
  }
}

}  // namespace

Json characterise_json(const Characterisation& c) {
  Json j = Json::object();
  j["file"] = c.source;
  j["rest_s"] = c.rest_s;
  j["rest_source"] = c.rest_source;
  j["calibration"] = c.calibration_source;
  Json figs = Json::array();
  for (const FittedFigure& f : c.figures) {
    Json x = Json::object();
    x["key"] = f.key;
    x["value"] = f.value.size() == 1 ? Json(f.value[0]) : Json(f.value);
    x["sigma"] = f.sigma.size() == 1 ? Json(f.sigma[0]) : Json(f.sigma);
    x["unit"] = f.unit;
    x["written"] = f.written;
    x["note"] = f.note;
    figs.push_back(x);
  }
  j["figures"] = figs;
  j["allan"] = allan_json(c.allan);
  Json ots = Json::object();
  if (c.ots_rest_sigma_rad) {
    ots["rest_sigma_deg"] = *c.ots_rest_sigma_rad * kDegPerRad;
    ots["rest_frames"] = c.ots_rest_frames;
  }
  ots["still_frame_to_frame_sigma_deg"] = c.ots_still.sigma_rad * kDegPerRad;
  ots["still_differences"] = c.ots_still.n;
  if (c.ots_growth) {
    const characterisation::OtsNoiseGrowth& g = *c.ots_growth;
    std::vector<double> r, s, ss;
    for (std::size_t i = 0; i < g.rate_rad_s.size(); ++i) {
      r.push_back(g.rate_rad_s[i] * kDegPerRad);
      s.push_back(g.sigma_rad[i] * kDegPerRad);
      ss.push_back(g.sigma_sigma_rad[i] * kDegPerRad);
    }
    ots["bins_rate_deg_s"] = Json(r);
    ots["bins_sigma_deg"] = Json(s);
    ots["bins_sigma_sigma_deg"] = Json(ss);
    ots["line_chi2_per_dof"] = g.line.chi2_per_dof;
  }
  ots["native_rate_hz"] = c.ots_rate.rate_hz;
  ots["stamp_jitter_ms"] = c.ots_rate.jitter_s * 1e3;
  j["ots"] = ots;
  if (c.disagreement) {
    const characterisation::DisagreementFit& f = *c.disagreement;
    Json g = Json::object();
    g["lag_s"] = Json(f.lag_s);
    std::vector<double> sd, model;
    for (double v : f.var_rad2) sd.push_back(std::sqrt(v) * kDegPerRad);
    for (double v : f.model_rad2) model.push_back(std::sqrt(v) * kDegPerRad);
    g["residual_sigma_deg"] = Json(sd);
    g["model_sigma_deg"] = Json(model);
    g["independent_intervals"] = Json(f.independent);
    g["ots_white_deg"] = f.ots_white_rad * kDegPerRad;
    g["gyro_white_density_rad_s_sqrt_hz"] = f.gyro_white_density;
    g["gyro_white_density_sigma_rad_s_sqrt_hz"] = f.gyro_white_density_sigma;
    const auto gm = [](const characterisation::GaussMarkovFit& m, double unit) {
      Json x = Json::object();
      x["sigma"] = m.sigma * unit;
      x["sigma_sigma"] = m.sigma_sigma * unit;
      x["tau_s"] = m.tau_s;
      x["tau_range_s"] = Json(std::vector<double>{m.tau_lo_s, m.tau_hi_s});
      x["resolved"] = m.resolved;
      return x;
    };
    g["ots_correlated_deg"] = gm(f.ots_correlated, kDegPerRad);
    g["gyro_bias_deg_s"] = gm(f.gyro_bias, kDegPerRad);
    g["chi2_per_dof"] = f.chi2_per_dof;
    j["disagreement_in_motion"] = g;
  }
  add_gyro_checks(j, c);
  Json d = Json::object();
  d["expected_frames"] = c.dropouts.expected_frames;
  d["seen_frames"] = c.dropouts.seen_frames;
  d["runs"] = c.dropouts.runs;
  d["mean_run_frames"] = c.dropouts.mean_run_frames;
  d["movement"] = c.movement_source;
  j["dropouts"] = d;
  Json oc = Json::object();
  std::vector<double> off, cost;
  for (const auto& [o, r] : c.offset_cost) {
    off.push_back(o * 1e3);
    cost.push_back(r * kDegPerRad);
  }
  oc["offset_ms"] = Json(off);
  oc["rms_residual_deg"] = Json(cost);
  j["time_offset_cost"] = oc;
  j["motion_calibration"] = motion_calibration_json(c.motion);
  j["accel_bias_along_gravity_m_s2"] = c.accel_bias_along_gravity_m_s2;
  j["accel_bias_along_gravity_sigma_m_s2"] = c.accel_bias_along_gravity_sigma_m_s2;
  j["imu_measured_rate_hz"] = c.imu_rate.rate_hz;
  j["imu_stamp_jitter_ms"] = c.imu_rate.jitter_s * 1e3;
  j["warnings"] = Json(c.warnings);
  return j;
}

void check_fragment_loads(const std::string& yaml) {
  std::string tmpl = (std::filesystem::temp_directory_path() / "otsimu-characterise-XXXXXX").string();
  if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("cannot make a temporary folder to check the fragment");
  const std::filesystem::path dir = tmpl;
  struct Remove {
    std::filesystem::path p;
    ~Remove() {
      std::error_code ec;
      std::filesystem::remove_all(p, ec);
    }
  } remove{dir};
  std::ofstream(dir / "characterised.yaml") << yaml;
  std::ofstream(dir / "check.yaml") << "name: characterise_check\ninclude: characterised.yaml\n";
  (void)load_scenario(dir / "check.yaml");
}

namespace {

// One sensor's Allan deviations with the fitted white-noise line (and the random walk's, when fitted).
void allan_panel(plot::Axes& ax, const Characterisation& c, const std::string& sensor) {
  const bool gyro = sensor == "gyro";
  const double u = gyro ? kDegPerRad : 1.0;
  std::size_t ci = 0;
  for (const AllanChannel& ch : c.allan.channels) {
    if (ch.name.rfind(sensor, 0) != 0) continue;
    std::vector<double> tau, adev, white, walk_tau, walk;
    double lowest = std::numeric_limits<double>::infinity();
    for (const auto& p : ch.curve) lowest = std::min(lowest, p.adev * u);
    for (const auto& p : ch.curve) {
      tau.push_back(p.tau_s);
      adev.push_back(p.adev * u);
      white.push_back(ch.fit.white_density / std::sqrt(p.tau_s) * u);
      // The random walk's line only where it is near the curve (it would stretch the axis down).
      const double k = ch.fit.random_walk * std::sqrt(p.tau_s / 3.0) * u;
      if (k >= 0.3 * lowest) {
        walk_tau.push_back(p.tau_s);
        walk.push_back(k);
      }
    }
    const plot::Color col = plot::cycle_color(ci++);
    ax.line(tau, adev, ch.name, plot::LineStyle{col, 2.0});
    ax.line(tau, white, "", plot::LineStyle{col, 1.0, plot::Dash::kDashed});
    if (walk.size() >= 2) ax.line(walk_tau, walk, "", plot::LineStyle{col, 1.0, plot::Dash::kDotted});
  }
  ax.title(fmt::format("{} at rest ({:.0f} s): Allan deviation, N dashed, K dotted", sensor, c.allan.duration_s));
  ax.xlabel("τ [s]").ylabel(gyro ? "σ(τ) [°/s]" : "σ(τ) [m/s²]").loglog().grid();
}

// The gyro-OTS disagreement in motion: the measured structure function with the fitted model, and
// the model's terms one by one (what each error source contributes at each interval).
void disagreement_panels(plot::Axes& ax, plot::Axes& terms, const Characterisation& c) {
  ax.title("gyro vs OTS in motion: disagreement per axis over T").xlabel("T [s]").ylabel("σ [°]").loglog().grid();
  terms.title("its model's terms").xlabel("T [s]").ylabel("σ [°]").loglog().grid();
  if (!c.disagreement) return;
  const characterisation::DisagreementFit& f = *c.disagreement;
  std::vector<double> sd, model;
  for (double v : f.var_rad2) sd.push_back(std::sqrt(v) * kDegPerRad);
  for (double v : f.model_rad2) model.push_back(std::sqrt(v) * kDegPerRad);
  ax.scatter(f.lag_s, sd, "measured (median, robust)");
  ax.line(f.lag_s, model, fmt::format("model (χ²/dof {:.2f})", f.chi2_per_dof));
  using M = characterisation::DisagreementModel;
  const auto& oc = f.ots_correlated;
  const auto& gb = f.gyro_bias;
  const std::array<std::pair<std::string, M>, 4> parts{{
      {fmt::format("OTS white {:.3f}° per frame (√2: both ends)", f.ots_white_rad * kDegPerRad), M{f.ots_white_rad, 0, 1, 0, 0, 1}},
      {fmt::format("OTS correlated {:.3f}°, τ {:.2g} s{}", oc.sigma * kDegPerRad, oc.tau_s, oc.resolved ? "" : " (unresolved)"),
       M{0, oc.sigma, oc.tau_s, 0, 0, 1}},
      {fmt::format("gyro white {:.2e} rad/s/√Hz", f.gyro_white_density), M{0, 0, 1, f.gyro_white_density, 0, 1}},
      {fmt::format("gyro bias {:.3f}°/s, τ {:.2g} s{}", gb.sigma * kDegPerRad, gb.tau_s,
                   c.rest_rules_out_gyro_bias ? " (the rest rules it out)" : gb.resolved ? "" : " (unresolved)"),
       M{0, 0, 1, 0, gb.sigma, gb.tau_s}},
  }};
  std::size_t k = 0;
  for (const auto& [label, m] : parts) {
    std::vector<double> T, y;
    for (double t : f.lag_s)
      if (m(t) > 0) {
        T.push_back(t);
        y.push_back(std::sqrt(m(t)) * kDegPerRad);
      }
    if (T.size() >= 2) terms.line(T, y, label, plot::LineStyle{plot::cycle_color(k), 2.0});
    ++k;
  }
  terms.scatter(f.lag_s, sd, "measured");
}

}  // namespace

void plot_characterise(const Characterisation& c, const std::filesystem::path& path, plot::FigureFormat format) {
  plot::Figure fig(1400, 1500, 3, 2);
  fig.title("otsimu characterise: " + std::filesystem::path(c.source).filename().string());
  allan_panel(fig.axes(0, 0), c, "gyro");
  allan_panel(fig.axes(1, 0), c, "accel");
  {
    plot::Axes& ax = fig.axes(0, 1);
    if (c.ots_growth) {
      const characterisation::OtsNoiseGrowth& g = *c.ots_growth;
      std::vector<double> r, s, lo, hi;
      for (std::size_t i = 0; i < g.rate_rad_s.size(); ++i) {
        r.push_back(g.rate_rad_s[i] * kDegPerRad);
        s.push_back(g.sigma_rad[i] * kDegPerRad);
      }
      ax.scatter(r, s, "speed bins");
      const double rmax = *std::max_element(r.begin(), r.end());
      const std::vector<double> xs{0.0, rmax};
      const std::vector<double> ys{g.sigma0_rad * kDegPerRad, (g.line.a + g.line.b * rmax * kRadPerDeg) * kDegPerRad};
      ax.line(xs, ys, fmt::format("σ0 (1 + c|ω|): σ0 {:.4f}°, c {:.3g} per °/s", g.sigma0_rad * kDegPerRad,
                                  c.ots.motion_noise_per_deg_s));
      if (c.ots_rest_sigma_rad) ax.hline(*c.ots_rest_sigma_rad * kDegPerRad, "at rest", plot::LineStyle{std::nullopt, 1.0, plot::Dash::kDotted});
    }
    ax.title("OTS orientation noise per axis").xlabel("|ω| [°/s]").ylabel("σ [°]").grid();
  }
  {
    plot::Axes& ax = fig.axes(1, 1);
    std::vector<double> off, cost;
    for (const auto& [o, r] : c.offset_cost)
      if (std::isfinite(r)) {
        off.push_back(o * 1e3);
        cost.push_back(r * kDegPerRad);
      }
    if (!off.empty()) ax.line(off, cost, "RMS residual");
    if (c.motion.offset) ax.vline(c.motion.offset->offset_s * 1e3, fmt::format("{:.2f} ms", c.motion.offset->offset_s * 1e3));
    ax.title("IMU-OTS time offset: cost").xlabel("offset [ms] (IMU stamp = OTS stamp + offset)").ylabel("residual [°]").grid();
  }
  disagreement_panels(fig.axes(2, 0), fig.axes(2, 1), c);
  fig.save(path, format);
}

std::string characterise_table(const Characterisation& c) {
  std::string t = fmt::format("{}: rest {:.2f} s, IMU {:.2f} Hz, OTS {:.2f} Hz\n", c.source, c.rest_s, c.imu_rate.rate_hz,
                              c.ots.rate_hz);
  t += fmt::format("  {:<38} {:<34} {:<26} {}\n", "key", "value", "1 sigma", "in fragment");
  for (const FittedFigure& f : c.figures) {
    if (f.value.empty()) {
      t += fmt::format("  {:<38} {:<34} {:<26} {}\n", f.key, f.key == "ots.model" ? "pose" : "-", "", f.written ? "yes" : "no");
      continue;
    }
    t += fmt::format("  {:<38} {:<34} {:<26} {}\n", f.key, values_text(f.value) + (f.unit.empty() ? "" : " " + f.unit),
                     values_text(f.sigma), f.written ? "yes" : "no");
  }
  return t;
}

}  // namespace otsimu::bench
