#include "bench/report/trocar_report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "fusion/filters/chi2.hpp"

namespace otsimu::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double rms(const std::vector<double>& v) {
  double s = 0.0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x * x, ++n;
  return n ? std::sqrt(s / static_cast<double>(n)) : kNaN;
}
double mean(const std::vector<double>& v) {
  double s = 0.0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / static_cast<double>(n) : kNaN;
}
double p95(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double n = static_cast<double>(v.size());
  return v[static_cast<std::size_t>(std::max(0.0, std::ceil(0.95 * n) - 1.0))];
}
Json num(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

Json method_summary(const TrocarStudy& st, int m) {
  std::vector<double> end, sig_end, nees_end, all, nees_all, orient;
  for (const TrocarRun& r : st.runs) {
    const TrocarTrace& t = r.methods[m];
    if (t.err_m.empty()) continue;
    end.push_back(t.err_m.back() * 1e3);
    sig_end.push_back(t.sigma_m.back() * 1e3);
    nees_end.push_back(t.nees.back());
    for (double e : t.err_m) all.push_back(e * 1e3);
    for (double e : t.nees) nees_all.push_back(e);
    orient.push_back(t.orientation_err_end_deg);
  }
  const double n = static_cast<double>(end.size());
  Json j = Json::object();
  j["tip_end_rms_mm"] = num(rms(end));
  j["tip_end_p95_mm"] = num(p95(end));
  j["tip_window_rms_mm"] = num(rms(all));
  j["tip_window_p95_mm"] = num(p95(all));
  j["predicted_end_sigma_mm"] = num(rms(sig_end));
  j["nees_end_mean"] = num(mean(nees_end));
  j["nees_window_mean"] = num(mean(nees_all));
  if (n > 0 && std::isfinite(mean(nees_end))) {
    const double lo = chi2_quantile(0.025, static_cast<int>(3 * n)) / n, hi = chi2_quantile(0.975, static_cast<int>(3 * n)) / n;
    j["nees_band_95"] = Json::array({lo, hi});
    j["nees_end_in_band"] = mean(nees_end) >= lo && mean(nees_end) <= hi;
  }
  j["orientation_end_rms_deg"] = num(rms(orient));
  return j;
}

}  // namespace

Json trocar_summary(const TrocarStudy& st, const std::string& source, const Json& effective) {
  Json j = Json::object();
  j["scenario"] = source;
  j["runs"] = st.runs.size();
  j["visible_s"] = st.scenario.visible_s;
  j["occluded_s"] = st.scenario.occluded_s;
  const bool hand = st.scenario.occluder == TrocarScenario::Occluder::kHand;
  j["occluder"] = hand ? "hand" : "scheduled";
  Json methods = Json::object();
  for (int m = 0; m < kTrocarMethods; ++m) methods[kTrocarMethodNames[m]] = method_summary(st, m);
  j["methods"] = methods;
  std::vector<double> port, port_sigma, port_nees, depth;
  double window_frames = 0, window_hidden = 0, outside_hidden = 0;
  for (const TrocarRun& r : st.runs) {
    window_frames += r.window_frames;
    window_hidden += r.window_hidden;
    outside_hidden += r.outside_hidden;
    port.push_back(r.port_err_m * 1e3);
    port_sigma.push_back(r.port_sigma_m * 1e3);
    port_nees.push_back(r.port_nees);
    depth.push_back(r.depth_change_m * 1e3);
  }
  j["port_error_rms_mm"] = num(rms(port));
  j["port_error_max_mm"] = num(port.empty() ? kNaN : *std::max_element(port.begin(), port.end()));
  j["port_predicted_sigma_mm"] = num(rms(port_sigma));
  j["port_nees"] = num(mean(port_nees));
  j["depth_change_over_window_mm"] = num(mean(depth));
  // How the window was hidden: all of it when scheduled; by line of sight with the hand.
  const double n_runs = std::max<double>(1.0, static_cast<double>(st.runs.size()));
  j["window_hidden_fraction"] = num(window_frames > 0 ? window_hidden / window_frames : kNaN);
  j["hidden_frames_outside_window"] = outside_hidden / n_runs;
  const Json& c = methods["constrained"];
  Json t = Json::object();
  const double end = c["tip_end_rms_mm"].is_number() ? c["tip_end_rms_mm"].get<double>() : kNaN;
  t["tip_end_rms_mm"] = {{"target", st.scenario.target_end_rms_mm}, {"measured", num(end)},
                         {"met", std::isfinite(end) && end <= st.scenario.target_end_rms_mm}};
  t["nees_in_band"] = {{"met", c.value("nees_end_in_band", false)}};
  const double pe = rms(port);
  t["port_error_rms_mm"] = {{"target", st.scenario.target_port_mm}, {"measured", num(pe)},
                            {"met", std::isfinite(pe) && pe <= st.scenario.target_port_mm}};
  j["targets"] = t;
  j["effective"] = effective;
  return j;
}

std::string trocar_table(const Json& s) {
  std::ostringstream os;
  os << fmt::format("trocar: {} runs, {:.1f} s visible then {:.1f} s occluded ({})\n", s["runs"].get<int>(),
                    s["visible_s"].get<double>(), s["occluded_s"].get<double>(),
                    s.value("occluder", "scheduled") == "hand" ? "by the surgeon's hand, line of sight" : "scheduled");
  if (s.value("occluder", "scheduled") == "hand")
    os << fmt::format("line of sight: {} % of the window's OTS frames hidden, {:.1f} hidden frames per run outside it\n",
                      s["window_hidden_fraction"].is_number()
                          ? fmt::format("{:.1f}", 100.0 * s["window_hidden_fraction"].get<double>())
                          : std::string("-"),
                      s["hidden_frames_outside_window"].get<double>());
  os << fmt::format("{:<20} {:>10} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9}\n", "method", "end RMS", "end p95",
                    "win RMS", "win p95", "pred 1s", "NEES end", "orient");
  os << fmt::format("{:<20} {:>10} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9}\n", "", "[mm]", "[mm]", "[mm]", "[mm]",
                    "[mm]", "(3 dof)", "[deg]");
  const auto f = [](const Json& v, const char* spec) {
    return v.is_number() ? fmt::format(fmt::runtime(spec), v.get<double>()) : std::string("-");
  };
  for (int m = 0; m < kTrocarMethods; ++m) {
    const Json& j = s["methods"][kTrocarMethodNames[m]];
    os << fmt::format("{:<20} {:>10} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9}\n", kTrocarMethodNames[m],
                      f(j["tip_end_rms_mm"], "{:.3f}"), f(j["tip_end_p95_mm"], "{:.3f}"), f(j["tip_window_rms_mm"], "{:.3f}"),
                      f(j["tip_window_p95_mm"], "{:.3f}"), f(j["predicted_end_sigma_mm"], "{:.3f}"),
                      f(j["nees_end_mean"], "{:.2f}"), f(j["orientation_end_rms_deg"], "{:.3f}"));
  }
  const Json& c = s["methods"]["constrained"];
  if (c.contains("nees_band_95"))
    os << fmt::format("NEES band (95 %, mean of {} chi2(3)): [{:.2f}, {:.2f}]\n", s["runs"].get<int>(),
                      c["nees_band_95"][0].get<double>(), c["nees_band_95"][1].get<double>());
  os << fmt::format("port when the marker is first hidden: error RMS {} mm (max {} mm), predicted 1 sigma {} mm, NEES {}\n",
                    f(s["port_error_rms_mm"], "{:.3f}"), f(s["port_error_max_mm"], "{:.3f}"),
                    f(s["port_predicted_sigma_mm"], "{:.3f}"), f(s["port_nees"], "{:.2f}"));
  os << fmt::format("depth change over the window (what depth_frozen misses): {} mm mean\n",
                    f(s["depth_change_over_window_mm"], "{:.1f}"));
  const Json& t = s["targets"];
  os << fmt::format("targets: tip end RMS <= {} mm: {}; NEES in band: {}; port <= {} mm: {}\n",
                    t["tip_end_rms_mm"]["target"].get<double>(), t["tip_end_rms_mm"]["met"].get<bool>() ? "met" : "NOT met",
                    t["nees_in_band"]["met"].get<bool>() ? "met" : "NOT met", t["port_error_rms_mm"]["target"].get<double>(),
                    t["port_error_rms_mm"]["met"].get<bool>() ? "met" : "NOT met");
  return os.str();
}

std::string trocar_runs_csv(const TrocarStudy& st) {
  std::ostringstream os;
  os << "run,method,tip_end_mm,tip_window_rms_mm,predicted_end_sigma_mm,nees_end,orientation_end_deg,port_error_mm,"
        "depth_change_mm\n";
  for (const TrocarRun& r : st.runs)
    for (int m = 0; m < kTrocarMethods; ++m) {
      const TrocarTrace& t = r.methods[m];
      if (t.err_m.empty()) continue;
      std::vector<double> mm;
      for (double e : t.err_m) mm.push_back(e * 1e3);
      const auto g = [](double x) { return std::isfinite(x) ? fmt::format("{:.6g}", x) : std::string(); };
      os << r.run << ',' << kTrocarMethodNames[m] << ',' << g(mm.back()) << ',' << g(rms(mm)) << ','
         << g(t.sigma_m.back() * 1e3) << ',' << g(t.nees.back()) << ',' << g(t.orientation_err_end_deg) << ','
         << g(r.port_err_m * 1e3) << ',' << g(r.depth_change_m * 1e3) << '\n';
    }
  return os.str();
}

void trocar_plot(const TrocarStudy& st, const std::filesystem::path& path, plot::FigureFormat format) {
  plot::Figure fig(1200, 700);
  fig.title("Tip error through occlusion, RMS over runs (trocar port constraint)");
  plot::Axes& ax = fig.axes();
  const std::size_t n = st.t_s.size();
  for (int m = 0; m < kTrocarMethods; ++m) {
    std::vector<double> err(n), sig(n);
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<double> e, s;
      for (const TrocarRun& r : st.runs) {
        e.push_back(r.methods[m].err_m[k] * 1e3);
        s.push_back(r.methods[m].sigma_m[k] * 1e3);
      }
      err[k] = rms(e);
      sig[k] = rms(s);
    }
    const plot::Color c = plot::cycle_color(static_cast<std::size_t>(m));
    ax.line(st.t_s, err, std::string(kTrocarMethodNames[m]) + " (measured)", {c, 2.0});
    if (m < 2) ax.line(st.t_s, sig, std::string(kTrocarMethodNames[m]) + " (predicted 1σ)", {c, 1.5, plot::Dash::kDashed});
  }
  ax.hline(st.scenario.target_end_rms_mm, "target", {plot::Color::rgb(0x444444), 1.0, plot::Dash::kDotted});
  ax.log_y();
  ax.xlabel("time since the marker was hidden [s]").ylabel("tip position error [mm]");
  fig.save(path, format);
}

Json pivot_replay_json(const PivotReplay& r) {
  Json j = Json::object();
  j["source"] = r.source;
  j["poses"] = r.poses;
  j["hidden_poses"] = r.hidden_poses;
  j["windows"] = r.windows;
  j["visible_s"] = r.visible_s;
  j["hidden_s"] = r.hidden_s;
  j["full_pivot_rms_residual_mm"] = r.full_rms_residual_m * 1e3;
  j["visible_pivot_rms_residual_mm"] = r.visible_rms_residual_m * 1e3;
  j["constraint_only_tip_rms_per_component_mm"] = r.hidden_rms_component_m * 1e3;
  j["constraint_only_tip_rms_3d_mm"] = r.hidden_rms_3d_m * 1e3;
  j["constraint_only_tip_p95_3d_mm"] = r.hidden_p95_3d_m * 1e3;
  j["constraint_only_tip_max_3d_mm"] = r.hidden_max_3d_m * 1e3;
  j["tip_offset_mm"] = Json::array({r.p_MT_M.x() * 1e3, r.p_MT_M.y() * 1e3, r.p_MT_M.z() * 1e3});
  j["pivot_point_mm"] = Json::array({r.p_OP_O.x() * 1e3, r.p_OP_O.y() * 1e3, r.p_OP_O.z() * 1e3});
  return j;
}

std::string pivot_replay_text(const PivotReplay& r) {
  return fmt::format(
      "pivot replay: {}\n  {} poses, {} hidden in {} windows of {:.1f} s (every {:.1f} s)\n"
      "  pivot fit of the visible poses: RMS residual {:.3f} mm per component (whole recording: {:.3f} mm)\n"
      "  constraint-only tip in the windows (tip held at the port): RMS {:.3f} mm per component, {:.3f} mm 3-d,"
      " p95 {:.3f} mm, max {:.3f} mm\n",
      r.source, r.poses, r.hidden_poses, r.windows, r.hidden_s, r.hidden_s + r.visible_s, r.visible_rms_residual_m * 1e3,
      r.full_rms_residual_m * 1e3, r.hidden_rms_component_m * 1e3, r.hidden_rms_3d_m * 1e3, r.hidden_p95_3d_m * 1e3,
      r.hidden_max_3d_m * 1e3);
}

}  // namespace otsimu::bench
