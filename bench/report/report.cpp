#include "bench/report/report.hpp"

// GCC 12 reports -Wfree-nonheap-object inside std::vector's inlined destructors here, with the
// offset range [1, PTRDIFF_MAX] of an inliner false positive; nothing in this file frees a
// non-heap pointer.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wfree-nonheap-object"
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "bench/eval/metrics.hpp"
#include "bench/report/plot.hpp"

namespace otsimu::bench {
namespace {

Json stats_json(const metrics::Stats& s, bool full = true) {
  Json j = Json::object();
  j["mean"] = s.mean;
  if (full) {
    j["rms"] = s.rms;
    j["median"] = s.median;
  }
  j["p95"] = s.p95;
  return j;
}

template <class F>
std::vector<double> collect(const MonteCarloResult& mc, std::size_t fi, F&& f) {
  std::vector<double> v;
  v.reserve(mc.runs.size());
  for (const RunMetrics& r : mc.runs)
    if (fi < r.filters.size()) v.push_back(f(r.filters[fi]));
  return v;
}

std::string fmt(double x, int prec = 4) {
  if (!std::isfinite(x)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, x);
  return buf;
}


std::string pad(const std::string& s, std::size_t w) { return s.size() >= w ? s : s + std::string(w - s.size(), ' '); }
std::string lpad(const std::string& s, std::size_t w) { return s.size() >= w ? s : std::string(w - s.size(), ' ') + s; }

}  // namespace

TrackingVariantResult tracking_variant_result(const Scenario& s, const VariantSetup& setup, MonteCarloResult mc) {
  TrackingVariantResult v;
  v.scenario = s;
  v.mc = std::move(mc);
  v.floor_deg_s = bias_floor_deg_s(s, setup, s.occlusion.accumulate_s);
  v.physics_s = setup.physics_s;
  v.ots_cov_theta_O = setup.ots_cov_theta_O;
  v.stage_axis_O = setup.tracking.rig.stage_axis_O;
  return v;
}

Json tracking_variant_json(const TrackingVariantResult& v) {
  const Scenario& s = v.scenario;
  const MonteCarloResult& mc = v.mc;
  Json j = Json::object();
  j["label"] = s.label;
  j["swept"] = s.swept;
  j["runs"] = mc.runs.size();
  j["occlusion_window_s"] = Json(std::vector<double>{s.occlusion_start_s() - s.rest_s, s.occlusion_end_s() - s.rest_s});
  j["accumulated_s"] = s.occlusion.accumulate_s;
  j["estimation_floor_deg_s"] = v.floor_deg_s;
  if (auto p = s.paper_value()) j["paper_divergence_rate_deg_s"] = *p;
  std::vector<double> ots_axis, raw_rms, bias_change;
  for (const RunMetrics& r : mc.runs) {
    ots_axis.push_back(r.ots_noise_about_stage_axis_deg);
    raw_rms.push_back(r.rms_visible_raw_deg);
    bias_change.push_back(r.gyro_bias_truth_change_deg_s);
  }
  j["ots_noise_about_stage_axis_deg"] = metrics::summarise(ots_axis).rms;
  j["ots_predicted_noise_about_stage_axis_deg"] =
      std::sqrt(std::max(0.0, v.stage_axis_O.dot(v.ots_cov_theta_O * v.stage_axis_O))) * kDegPerRad;
  j["rms_visible_raw_ots_deg"] = metrics::summarise(raw_rms).rms;
  j["gyro_bias_drift_since_rest_deg_s"] = metrics::summarise(bias_change).mean;
  const std::size_t n = mc.runs.size();
  Json filters = Json::object();
  for (std::size_t fi = 0; fi < s.filters.size(); ++fi) {
    Json f = Json::object();
    const auto rate = collect(mc, fi, [](const FilterRunMetrics& m) { return m.divergence_rate_deg_s; });
    f["divergence_rate_deg_s"] = stats_json(metrics::summarise(rate));
    f["end_rate_deg_s"] = stats_json(metrics::summarise(collect(mc, fi, [](const FilterRunMetrics& m) { return m.end_rate_deg_s; })));
    // The filter's own prediction of |bias error| (RMS over runs), to set beside the measured RMS.
    const auto pred = collect(mc, fi, [](const FilterRunMetrics& m) { return m.predicted_rate_deg_s; });
    f["predicted_divergence_rate_deg_s"] = metrics::summarise(pred).rms;
    f["tip_error_mm"] = stats_json(metrics::summarise(collect(mc, fi, [](const FilterRunMetrics& m) { return m.tip_error_mm; })), false);
    f["end_error_deg"] = stats_json(metrics::summarise(collect(mc, fi, [](const FilterRunMetrics& m) { return m.end_error_deg; })), false);
    f["rms_visible_deg"] = metrics::summarise(collect(mc, fi, [](const FilterRunMetrics& m) { return m.rms_visible_deg * m.rms_visible_deg; })).mean;
    f["rms_visible_deg"] = std::sqrt(f["rms_visible_deg"].get<double>());
    Json nees = Json::object();
    const auto band = metrics::chi_square_mean_band(3, std::max<std::size_t>(n, 1));
    nees["theta_at_occlusion_start"] = metrics::summarise(collect(mc, fi, [](const FilterRunMetrics& m) { return m.nees_theta_start; })).mean;
    nees["theta_at_occlusion_end"] = metrics::summarise(collect(mc, fi, [](const FilterRunMetrics& m) { return m.nees_theta_end; })).mean;
    nees["bias_at_occlusion_start"] = metrics::summarise(collect(mc, fi, [](const FilterRunMetrics& m) { return m.nees_bias_start; })).mean;
    nees["dof"] = 3;
    nees["band95"] = Json(std::vector<double>{band.lower, band.upper});
    f["nees"] = nees;
    Json nis = Json::object();
    double nis_sum = 0;
    std::int64_t nis_count = 0;
    int dof = 0;
    std::int64_t used_in_window = 0, gated = 0, accepted = 0, repairs = 0, out_of_order = 0, dup = 0;
    for (const RunMetrics& r : mc.runs) {
      const FilterRunMetrics& m = r.filters[fi];
      if (m.nis_count > 0) {
        nis_sum += m.nis_mean * static_cast<double>(m.nis_count);
        nis_count += m.nis_count;
        dof = m.nis_dof;
      }
      used_in_window += m.ots_used_in_window;
      gated += m.diagnostics.ots_gated;
      accepted += m.diagnostics.ots_accepted;
      repairs += m.diagnostics.numerical_repairs;
      out_of_order += m.diagnostics.rejected_out_of_order;
      dup += m.diagnostics.rejected_duplicate;
    }
    nis["mean"] = nis_count ? nis_sum / static_cast<double>(nis_count) : std::nan("");
    nis["dof"] = dof;
    nis["updates"] = nis_count;
    if (dof > 0 && nis_count > 0) {
      const auto b = metrics::chi_square_mean_band(dof, static_cast<std::size_t>(nis_count));
      nis["band95"] = Json(std::vector<double>{b.lower, b.upper});
    }
    f["nis"] = nis;
    Json d = Json::object();
    d["ots_accepted"] = accepted;
    d["ots_gated"] = gated;
    d["ots_used_in_occlusion_window"] = used_in_window;
    d["numerical_repairs"] = repairs;
    d["rejected_out_of_order"] = out_of_order;
    d["rejected_duplicate"] = dup;
    f["diagnostics"] = d;
    filters[s.filters[fi].name] = f;
  }
  j["filters"] = filters;
  Json cal = Json::object();
  std::vector<double> mi2, oi1, b1, b2;
  for (const RunMetrics& r : mc.runs) {
    if (!r.calibration.estimated) continue;
    mi2.push_back(r.calibration.q_MI2_error_deg);
    oi1.push_back(r.calibration.q_OI1_error_deg);
    b1.push_back(r.calibration.accel_bias_error_I1.norm() / kStandardGravity);
    b2.push_back(r.calibration.accel_bias_error_I2.norm() / kStandardGravity);
  }
  cal["source"] = s.calibration.source == CalibrationSpec::Source::kEstimated ? "estimated" : "truth";
  if (!mi2.empty()) {
    cal["q_MI2_error_deg"] = stats_json(metrics::summarise(mi2), false);
    cal["q_OI1_error_deg"] = stats_json(metrics::summarise(oi1), false);
    cal["accel_bias_error_I1_g0"] = stats_json(metrics::summarise(b1), false);
    cal["accel_bias_error_I2_g0"] = stats_json(metrics::summarise(b2), false);
  }
  j["calibration"] = cal;
  j["physics_s"] = v.physics_s;
  j["wall_s"] = mc.wall_s;
  j["runs_per_s"] = mc.wall_s > 0 ? static_cast<double>(n) / mc.wall_s : 0.0;
  j["scenario"] = s.effective;
  return j;
}

std::string tracking_runs_csv(const std::vector<TrackingVariantResult>& variants) {
  std::ostringstream os;
  os << "scenario,variant,run,filter,divergence_rate_deg_s,end_rate_deg_s,end_error_deg,tip_error_mm,"
        "rms_visible_deg,predicted_rate_deg_s,nees_theta_start,nees_theta_end,nees_bias_start,nis_mean,"
        "ots_gated,rms_visible_raw_ots_deg,q_MI2_error_deg\n";
  os.precision(9);
  for (const auto& v : variants)
    for (const RunMetrics& r : v.mc.runs)
      for (std::size_t fi = 0; fi < r.filters.size(); ++fi) {
        const FilterRunMetrics& m = r.filters[fi];
        os << v.scenario.name << ',' << '"' << v.scenario.label << '"' << ',' << r.run << ','
           << v.scenario.filters[fi].name << ',' << m.divergence_rate_deg_s << ',' << m.end_rate_deg_s << ','
           << m.end_error_deg << ',' << m.tip_error_mm << ',' << m.rms_visible_deg << ',' << m.predicted_rate_deg_s
           << ',' << m.nees_theta_start << ',' << m.nees_theta_end << ',' << m.nees_bias_start << ','
           << m.nis_mean << ',' << m.diagnostics.ots_gated << ',' << r.rms_visible_raw_deg << ','
           << r.calibration.q_MI2_error_deg << '\n';
      }
  return os.str();
}

std::string tracking_table(const std::vector<TrackingVariantResult>& variants) {
  if (variants.empty()) return "";
  std::ostringstream os;
  const Scenario& s0 = variants.front().scenario;
  os << "\n" << s0.name;
  if (s0.paper) os << "  (paper Table " << s0.paper->table << ": " << s0.paper->what << ")";
  os << "\n";
  const std::vector<std::string> head = {"variant", "filter", "rate mean", "rate rms", "rate p95", "predicted",
                                         "floor", "paper", "tip mm", "vis fused", "vis OTS", "NEES"};
  const std::vector<std::size_t> w = {20, 7, 10, 10, 10, 10, 9, 8, 8, 10, 8, 7};
  for (std::size_t i = 0; i < head.size(); ++i) os << (i < 2 ? pad(head[i], w[i]) : lpad(head[i], w[i])) << ' ';
  os << "\n";
  for (const auto& v : variants) {
    const Json j = tracking_variant_json(v);
    const Json& filters = j.at("filters");
    bool first = true;
    for (const auto& [name, f] : filters.items()) {
      const Json& rate = f.at("divergence_rate_deg_s");
      const auto paper = v.scenario.paper_value();
      os << pad(first ? v.scenario.label : "", w[0]) << ' ' << pad(name, w[1]) << ' '
         << lpad(fmt(rate.at("mean").get<double>()), w[2]) << ' ' << lpad(fmt(rate.at("rms").get<double>()), w[3]) << ' '
         << lpad(fmt(rate.at("p95").get<double>()), w[4]) << ' '
         << lpad(fmt(f.at("predicted_divergence_rate_deg_s").get<double>()), w[5]) << ' '
         << lpad(first ? fmt(v.floor_deg_s) : "", w[6]) << ' '
         << lpad(first && paper ? fmt(*paper) : "", w[7]) << ' '
         << lpad(fmt(f.at("tip_error_mm").at("mean").get<double>(), 3), w[8]) << ' '
         << lpad(fmt(f.at("rms_visible_deg").get<double>(), 3), w[9]) << ' '
         << lpad(first ? fmt(j.at("rms_visible_raw_ots_deg").get<double>(), 3) : "", w[10]) << ' '
         << lpad(fmt(f.at("nees").at("theta_at_occlusion_end").get<double>(), 2), w[11]) << "\n";
      first = false;
    }
  }
  os << "rates in deg/s over the occlusion window (LS slope of the error); predicted = the filter's own\n"
        "sqrt(trace P_bias) at the window's start (RMS over runs); floor = best possible 1-sigma |bias error|\n"
        "after the visible time; tip error at the window's end for a "
     << fmt(s0.instrument_length_mm, 0) << " mm instrument; vis = RMS orientation error while visible [deg];\n"
        "NEES = mean orientation NEES at the window's end (3 dof, 95% band ~[" << fmt(metrics::chi_square_mean_band(3, std::max<std::size_t>(variants.front().mc.runs.size(), 1)).lower, 2)
     << ", " << fmt(metrics::chi_square_mean_band(3, std::max<std::size_t>(variants.front().mc.runs.size(), 1)).upper, 2) << "]).\n";
  return os.str();
}

namespace {

// Mean over the traced runs of filter fi's error and of its 3σ, on the first run's time grid;
// false when no run has a trace of that filter.
bool mean_error_traces(const MonteCarloResult& mc, std::size_t fi, std::vector<double>& mean, std::vector<double>& sig) {
  const std::vector<double>& t = mc.traces.front().t_s;
  mean.assign(t.size(), 0.0);
  sig.assign(t.size(), 0.0);
  std::size_t runs = 0;
  for (const RunTraces& tr : mc.traces) {
    if (tr.error_deg.size() <= fi || tr.error_deg[fi].size() != t.size()) continue;
    for (std::size_t k = 0; k < t.size(); ++k) {
      mean[k] += tr.error_deg[fi][k];
      sig[k] += 3.0 * tr.sigma_deg[fi][k];
    }
    ++runs;
  }
  if (!runs) return false;
  for (std::size_t k = 0; k < t.size(); ++k) {
    mean[k] /= static_cast<double>(runs);
    sig[k] /= static_cast<double>(runs);
  }
  return true;
}

double finite_max(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (const std::vector<double>* v : {&a, &b})
    for (const double x : *v)
      if (std::isfinite(x)) m = std::max(m, x);
  return m;
}

// error_<scenario>_<i>: every filter's mean error and 3σ band through the occlusion. When the
// panel's scale (set by the largest error or band, typically the gyro's) is more than 3 times the
// other filters' largest mean error, a second panel shows the errors on their scale: the eskf's
// and the paper filter's readable beside the gyro's drift.
void plot_error(const TrackingVariantResult& v, std::size_t vi, const std::filesystem::path& dir,
                std::vector<std::filesystem::path>* written, plot::FigureFormat format) {
  const Scenario& s = v.scenario;
  const std::vector<double>& t = v.mc.traces.front().t_s;
  struct Curve {
    std::size_t fi;
    std::vector<double> mean, sig;
    double peak;
  };
  std::vector<Curve> curves;
  for (std::size_t fi = 0; fi < s.filters.size(); ++fi) {
    Curve c{fi, {}, {}, 0.0};
    if (!mean_error_traces(v.mc, fi, c.mean, c.sig)) continue;
    c.peak = finite_max(c.mean, c.sig);
    curves.push_back(std::move(c));
  }
  // The others: every filter but the one with the largest error or band.
  std::size_t top_curve = 0;
  for (std::size_t i = 0; i < curves.size(); ++i)
    if (curves[i].peak > curves[top_curve].peak) top_curve = i;
  double others_top = 0.0;
  std::string others;
  for (std::size_t i = 0; i < curves.size(); ++i) {
    if (i == top_curve) continue;
    others_top = std::max(others_top, finite_max(curves[i].mean, {}));
    others += (others.empty() ? "" : " and ") + s.filters[curves[i].fi].name;
  }
  const bool zoom = curves.size() >= 2 && others_top > 0 && curves[top_curve].peak > 3.0 * 1.2 * others_top;
  plot::Figure fig(1200, zoom ? 1100 : 700, zoom ? 2 : 1, 1);
  const auto traced = std::count_if(v.mc.traces.begin(), v.mc.traces.end(), [](const RunTraces& r) { return !r.t_s.empty(); });
  fig.title(s.name + " – " + s.label + ": orientation error (" +
            (traced == 1 ? std::string("one run") : "mean over " + std::to_string(traced) + " runs") +
            ") and the filter's 3σ");
  for (int panel = 0; panel < (zoom ? 2 : 1); ++panel) {
    plot::Axes& ax = fig.axes(panel, 0);
    if (v.occlusions_s.empty()) {
      ax.vspan(s.occlusion_start_s() - s.rest_s, s.occlusion_end_s() - s.rest_s, "occluded");
    } else {
      for (std::size_t w = 0; w < v.occlusions_s.size(); ++w)
        ax.vspan(v.occlusions_s[w].first, v.occlusions_s[w].second, w == 0 ? "occluded" : "");
    }
    for (const Curve& c : curves) {
      const plot::Color col = plot::cycle_color(c.fi);
      const std::vector<double> zero(t.size(), 0.0);
      ax.band(t, zero, c.sig, s.filters[c.fi].name + " 3σ", plot::FillStyle{col, 0.15});
      ax.line(t, c.mean, s.filters[c.fi].name, plot::LineStyle{col});
    }
    ax.xlabel("time since tracking start [s]").ylabel("orientation error [°]").grid();
    if (zoom) ax.title(panel == 0 ? "all filters" : "zoom: the scale of the " + others + " errors");
    if (panel == 1) ax.ylim(0.0, 1.2 * others_top).legend(plot::LegendPos::kNone);  // the first panel's
  }
  const auto path = dir / ("error_" + s.name + "_" + std::to_string(vi) + plot::figure_extension(format));
  fig.save(path, format);
  if (written) written->push_back(path);
}

}  // namespace

void plot_tracking(const std::vector<TrackingVariantResult>& variants, const std::filesystem::path& dir,
                   std::vector<std::filesystem::path>* written, plot::FigureFormat format) {
  for (std::size_t vi = 0; vi < variants.size(); ++vi) {
    const auto& v = variants[vi];
    if (v.mc.traces.empty() || v.mc.traces.front().t_s.empty()) continue;
    plot_error(v, vi, dir, written, format);
  }
  // Divergence against the swept key, when the variants sweep one number.
  if (variants.size() < 2 || variants.front().scenario.swept.size() != 1) return;
  const std::string key = variants.front().scenario.swept.begin().key();
  plot::Figure fig(1000, 650);
  const Scenario& s0 = variants.front().scenario;
  fig.title(s0.name + ": divergence rate against " + key);
  plot::Axes& ax = fig.axes();
  std::vector<double> xs;
  for (const auto& v : variants) {
    const Json* x = json_find(v.scenario.swept, key);
    xs.push_back(x && x->is_number() ? x->get<double>() : std::nan(""));
  }
  for (std::size_t fi = 0; fi < s0.filters.size(); ++fi) {
    std::vector<double> ys, lo, hi;
    for (const auto& v : variants) {
      const auto st = metrics::summarise(collect(v.mc, fi, [](const FilterRunMetrics& m) { return m.divergence_rate_deg_s; }));
      ys.push_back(st.mean);
      lo.push_back(metrics::percentile(collect(v.mc, fi, [](const FilterRunMetrics& m) { return m.divergence_rate_deg_s; }), 5));
      hi.push_back(st.p95);
    }
    const plot::Color c = plot::cycle_color(fi);
    ax.band(xs, lo, hi, "", plot::FillStyle{c, 0.12});
    ax.line(xs, ys, s0.filters[fi].name + " (mean, 5-95 %)", plot::LineStyle{c, 2.0, plot::Dash::kSolid, plot::Marker::kCircle});
  }
  std::vector<double> floor, paper;
  for (const auto& v : variants) {
    floor.push_back(v.floor_deg_s);
    paper.push_back(v.scenario.paper_value().value_or(std::nan("")));
  }
  ax.line(xs, floor, "estimation floor (1σ)", plot::LineStyle{plot::Color::rgb(0x444444), 1.5, plot::Dash::kDashed});
  if (s0.paper)
    ax.scatter(xs, paper, "paper Table " + s0.paper->table, plot::ScatterStyle{plot::Color::rgb(0x000000), plot::Marker::kSquare, 9});
  ax.xlabel(key).ylabel("divergence rate [°/s]").grid().log_y();
  const auto path = dir / ("divergence_vs_" + s0.name + plot::figure_extension(format));
  fig.save(path, format);
  if (written) written->push_back(path);
}

void plot_consistency(const std::vector<TrackingVariantResult>& variants, const std::filesystem::path& dir,
                      std::vector<std::filesystem::path>* written, plot::FigureFormat format) {
  for (std::size_t vi = 0; vi < variants.size(); ++vi) {
    const auto& v = variants[vi];
    const Scenario& s = v.scenario;
    if (v.mc.traces.empty() || v.mc.traces.front().t_s.size() < 2) continue;
    const std::vector<double>& t = v.mc.traces.front().t_s;
    const double t_occ0 = s.occlusion_start_s() - s.rest_s, t_occ1 = s.occlusion_end_s() - s.rest_s;
    for (std::size_t fi = 0; fi < s.filters.size(); ++fi) {
      // Mean over runs at each trace point of the finite values, and how many there were.
      auto mean_over_runs = [&](auto member, std::vector<double>& mean, std::vector<std::size_t>& count) {
        mean.assign(t.size(), 0.0);
        count.assign(t.size(), 0);
        for (const RunTraces& tr : v.mc.traces) {
          const auto& series = tr.*member;
          if (series.size() <= fi || series[fi].size() != t.size()) continue;
          for (std::size_t k = 0; k < t.size(); ++k)
            if (std::isfinite(series[fi][k])) {
              mean[k] += series[fi][k];
              ++count[k];
            }
        }
        for (std::size_t k = 0; k < t.size(); ++k) mean[k] = count[k] ? mean[k] / static_cast<double>(count[k]) : std::nan("");
      };
      std::vector<double> nees, nis;
      std::vector<std::size_t> nees_n, nis_n;
      mean_over_runs(&RunTraces::nees_theta, nees, nees_n);
      // NIS: the mean of all the runs' updates behind each point, and the band of that many.
      nis.assign(t.size(), 0.0);
      nis_n.assign(t.size(), 0);
      for (const RunTraces& tr : v.mc.traces) {
        if (tr.nis.size() <= fi || tr.nis[fi].size() != t.size() || tr.nis_count.size() <= fi ||
            tr.nis_count[fi].size() != t.size())
          continue;
        for (std::size_t k = 0; k < t.size(); ++k)
          if (tr.nis_count[fi][k] > 0 && std::isfinite(tr.nis[fi][k])) {
            nis[k] += static_cast<double>(tr.nis[fi][k]) * tr.nis_count[fi][k];
            nis_n[k] += static_cast<std::size_t>(tr.nis_count[fi][k]);
          }
      }
      for (std::size_t k = 0; k < t.size(); ++k) nis[k] = nis_n[k] ? nis[k] / static_cast<double>(nis_n[k]) : std::nan("");
      int nis_dof = 0;
      for (const RunTraces& tr : v.mc.traces)
        if (tr.nis_dof.size() > fi && tr.nis_dof[fi] > 0) nis_dof = tr.nis_dof[fi];
      // Band of a mean of n chi2(dof) values, per point (n changes where runs lack a value).
      auto bands = [&](int dof, const std::vector<std::size_t>& n, double per_value, std::vector<double>& lo,
                       std::vector<double>& hi) {
        lo.assign(t.size(), std::nan(""));
        hi.assign(t.size(), std::nan(""));
        if (dof <= 0) return;
        for (std::size_t k = 0; k < t.size(); ++k) {
          if (!n[k]) continue;
          const auto b = metrics::chi_square_mean_band(dof, static_cast<std::size_t>(std::llround(static_cast<double>(n[k]) * per_value)));
          lo[k] = b.lower;
          hi[k] = b.upper;
        }
      };
      std::vector<double> nees_lo, nees_hi, nis_lo, nis_hi;
      bands(3, nees_n, 1.0, nees_lo, nees_hi);
      bands(nis_dof, nis_n, 1.0, nis_lo, nis_hi);

      const std::string& name = s.filters[fi].name;
      plot::Figure fig(1200, 900, 2, 1);
      fig.title(s.name + " – " + s.label + ": " + name + ", mean of " + std::to_string(v.mc.traces.size()) + " runs");
      const plot::Color c = plot::cycle_color(fi);
      const plot::Color grey = plot::Color::rgb(0x555555);
      const plot::Color band_colour = plot::Color::rgb(0x17becf);
      plot::Axes& a = fig.axes(0, 0);
      a.vspan(t_occ0, t_occ1, "occluded");
      a.band(t, nees_lo, nees_hi, "95 % band (mean of 3-dof NEES)", plot::FillStyle{band_colour, 0.25});
      a.line(t, nees, "orientation NEES", plot::LineStyle{c});
      a.hline(3.0, "dof = 3", plot::LineStyle{grey, 1.0, plot::Dash::kDashed});
      a.title("orientation NEES").xlabel("time since tracking start [s]").ylabel("NEES").grid().log_y();
      plot::Axes& b = fig.axes(1, 0);
      b.vspan(t_occ0, t_occ1, "occluded");
      if (nis_dof > 0) {
        b.band(t, nis_lo, nis_hi, "95 % band (mean of " + std::to_string(nis_dof) + "-dof NIS)", plot::FillStyle{band_colour, 0.25});
        b.hline(nis_dof, "dof = " + std::to_string(nis_dof), plot::LineStyle{grey, 1.0, plot::Dash::kDashed});
      }
      b.line(t, nis, "OTS update NIS", plot::LineStyle{c});
      b.title(nis_dof > 0 ? "OTS update NIS (mean of the updates since the previous point)" : "OTS update NIS: none recorded").xlabel("time since tracking start [s]").ylabel("NIS").grid().log_y();
      const auto path = dir / ("consistency_" + s.name + "_" + std::to_string(vi) + "_" + name + plot::figure_extension(format));
      fig.save(path, format);
      if (written) written->push_back(path);
    }
  }
}

Json calibration_json(const CalibrationVariantResult& r) {
  Json j = Json::object();
  const Scenario& s = r.scenario;
  j["label"] = s.label;
  j["runs"] = r.runs.size();
  auto stat = [&](auto f) {
    std::vector<double> v;
    for (const CalibrationOutcome& c : r.runs) v.push_back(f(c));
    return metrics::summarise(v);
  };
  Json t2 = Json::object();
  for (int imu = 1; imu <= 2; ++imu) {
    auto fit = [imu](const CalibrationOutcome& c) -> const calib::SphereFit& { return imu == 1 ? c.sphere_I1 : c.sphere_I2; };
    Json k = Json::object();
    k["rms_before_g0"] = stat([&](const CalibrationOutcome& c) { return fit(c).rms_before_g0; }).mean;
    k["rms_after_g0"] = stat([&](const CalibrationOutcome& c) {
      const auto& e = imu == 1 ? c.ellipsoid_I1 : c.ellipsoid_I2;
      return e ? e->rms_after_g0 : fit(c).rms_after_g0;
    }).mean;
    k["bias_error_g0"] = stats_json(stat([&](const CalibrationOutcome& c) {
      return (imu == 1 ? c.accel_bias_error_I1 : c.accel_bias_error_I2).norm() / kStandardGravity;
    }), false);
    k["bias_sigma_g0"] = stat([&](const CalibrationOutcome& c) {
      return std::sqrt(fit(c).cov_bias.trace()) / kStandardGravity;
    }).mean;
    t2[imu == 1 ? "imu1" : "imu2"] = k;
  }
  if (s.paper && s.paper->table == "2" && s.paper->values.size() == 2)
    t2["paper"] = Json(s.paper->values);
  j["table2"] = t2;
  Json t3 = Json::object();
  Vec3 mean = Vec3::Zero(), rms = Vec3::Zero();
  std::size_t n = 0;
  for (const CalibrationOutcome& c : r.runs)
    if (c.alignment) {
      mean += c.alignment->residual_mean_g0;
      rms += c.alignment->residual_rms_g0.cwiseAbs2();
      ++n;
    }
  if (n) {
    mean /= static_cast<double>(n);
    rms = (rms / static_cast<double>(n)).cwiseSqrt();
  }
  t3["residual_mean_g0"] = Json(std::vector<double>{mean.x(), mean.y(), mean.z()});
  t3["residual_rms_g0"] = Json(std::vector<double>{rms.x(), rms.y(), rms.z()});
  t3["q_MI2_error_deg"] = stats_json(stat([](const CalibrationOutcome& c) { return c.q_MI2_error_deg; }), false);
  t3["q_OI1_error_deg"] = stats_json(stat([](const CalibrationOutcome& c) { return c.q_OI1_error_deg; }), false);
  t3["poses_seen"] = stat([](const CalibrationOutcome& c) { return static_cast<double>(c.poses_seen); }).mean;
  if (!r.runs.empty() && r.runs.front().alignment) {
    const auto& a = *r.runs.front().alignment;
    t3["q_OI1_fully_observable"] = a.q_OI1_fully_observable();
    t3["OI1_observable_dof"] = a.OI1_observable_dof;
  }
  if (s.paper && s.paper->table == "3") t3["paper"] = Json(s.paper->values);
  j["table3"] = t3;
  j["wall_s"] = r.wall_s;
  j["scenario"] = s.effective;
  return j;
}

std::string calibration_table(const CalibrationVariantResult& r) {
  const Json j = calibration_json(r);
  std::ostringstream os;
  const Scenario& s = r.scenario;
  os << "\n" << s.name << "  (" << r.runs.size() << " runs, " << s.calibration.poses << " static poses)\n";
  const Json& t2 = j.at("table2");
  std::vector<double> p2 = s.paper && s.paper->table == "2" ? s.paper->values : std::vector<double>{};
  os << "Table 2  accelerometer RMS error |a| - g0 [g0]     before      after\n";
  for (const char* k : {"imu1", "imu2"})
    os << "  otsimu " << k << "                               " << lpad(fmt(t2.at(k).at("rms_before_g0").get<double>()), 8)
       << "   " << lpad(fmt(t2.at(k).at("rms_after_g0").get<double>()), 8) << "\n";
  if (p2.size() == 2) os << "  paper                                     " << lpad(fmt(p2[0]), 8) << "   " << lpad(fmt(p2[1]), 8) << "\n";
  const Json& t3 = j.at("table3");
  std::vector<double> p3 = s.paper && s.paper->table == "3" ? s.paper->values : std::vector<double>{};
  os << "Table 3  gravity residual after alignment [g0]      x          y          z\n";
  auto row = [&](const std::string& name, const Json& a) {
    os << "  " << pad(name, 42);
    for (std::size_t i = 0; i < 3; ++i) os << lpad(fmt(a.at(i).get<double>()), 9) << "  ";
    os << "\n";
  };
  row("otsimu mean", t3.at("residual_mean_g0"));
  if (p3.size() == 6) row("paper mean", Json(std::vector<double>{p3[0], p3[1], p3[2]}));
  row("otsimu RMS", t3.at("residual_rms_g0"));
  if (p3.size() == 6) row("paper RMS", Json(std::vector<double>{p3[3], p3[4], p3[5]}));
  os << "  R_MI2 error " << fmt(t3.at("q_MI2_error_deg").at("mean").get<double>(), 4) << " deg mean, R_OI1 error "
     << fmt(t3.at("q_OI1_error_deg").at("mean").get<double>(), 4) << " deg mean; marker seen in "
     << fmt(t3.at("poses_seen").get<double>(), 1) << " of " << s.calibration.poses << " poses\n";
  return os.str();
}

void plot_calibration(const CalibrationVariantResult& r, const std::filesystem::path& path, plot::FigureFormat format) {
  if (r.runs.empty()) return;
  const CalibrationOutcome& c = r.runs.front();
  plot::Figure fig(1200, 1000, 2, 2);
  fig.title(r.scenario.name + ": IMU2 specific force of each static pose [g₀] (Figure 4 analogue, run 0)");
  std::vector<double> cx, cy;
  for (int i = 0; i <= 360; ++i) {
    cx.push_back(std::cos(i * kRadPerDeg));
    cy.push_back(std::sin(i * kRadPerDeg));
  }
  for (int col = 0; col < 2; ++col) {
    std::vector<double> x, y, z, idx, dev;
    for (std::size_t i = 0; i < c.pose_means_I2.size(); ++i) {
      Vec3 a = c.pose_means_I2[i];
      if (col == 1) a = c.ellipsoid_I2 ? c.ellipsoid_I2->correct(a) : c.sphere_I2.correct(a);
      a /= kStandardGravity;
      x.push_back(a.x());
      y.push_back(a.y());
      z.push_back(a.z());
      idx.push_back(static_cast<double>(i));
      dev.push_back(a.norm() - 1.0);
    }
    plot::Axes& top = fig.axes(0, col);
    top.line(cx, cy, "unit sphere", plot::LineStyle{plot::Color::rgb(0x888888), 1.5, plot::Dash::kDashed});
    top.scatter(x, y, "x-y", plot::ScatterStyle{plot::cycle_color(0)});
    top.scatter(x, z, "x-z", plot::ScatterStyle{plot::cycle_color(1), plot::Marker::kTriangle});
    top.title(col == 0 ? "(a) before DC bias removal" : "(b) after DC bias removal").xlabel("a_x [g₀]").ylabel("a_y, a_z [g₀]");
    top.xlim(-1.25, 1.25).ylim(-1.25, 1.25).aspect_equal().grid();
    plot::Axes& bot = fig.axes(1, col);
    bot.hline(0.0, "", plot::LineStyle{plot::Color::rgb(0x888888), 1.0, plot::Dash::kDashed});
    bot.scatter(idx, dev, "|a| − 1", plot::ScatterStyle{plot::cycle_color(2), plot::Marker::kCircle});
    bot.title(col == 0 ? "|a| − g₀ before" : "|a| − g₀ after").xlabel("pose").ylabel("[g₀]").ylim(-0.15, 0.15).grid();
  }
  fig.save(path, format);
}

}  // namespace otsimu::bench
