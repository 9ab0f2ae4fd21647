#include "bench/studies/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "bench/eval/metrics.hpp"
#include "bench/report/plot.hpp"

namespace otsimu::bench {
namespace {

struct KeyPoint {
  Json value;
  std::vector<std::size_t> variants;
};

std::vector<std::string> swept_keys(const std::vector<TrackingVariantResult>& variants) {
  // The keys every variant sweeps (a key only some variants set has its default elsewhere).
  std::vector<std::string> keys;
  for (const auto& [k, val] : variants.front().scenario.swept.items())
    if (std::all_of(variants.begin(), variants.end(), [&](const TrackingVariantResult& v) { return json_find(v.scenario.swept, k) != nullptr; }))
      keys.push_back(k);
  return keys;
}

// The key's distinct values (numbers ascending, else first-seen order) and who has each.
std::vector<KeyPoint> key_points(const std::vector<TrackingVariantResult>& variants, const std::string& key) {
  std::vector<KeyPoint> pts;
  for (std::size_t i = 0; i < variants.size(); ++i) {
    const Json* x = json_find(variants[i].scenario.swept, key);
    if (!x) continue;
    auto it = std::find_if(pts.begin(), pts.end(), [&](const KeyPoint& p) { return p.value == *x; });
    if (it == pts.end()) {
      pts.push_back({*x, {}});
      it = pts.end() - 1;
    }
    it->variants.push_back(i);
  }
  if (std::all_of(pts.begin(), pts.end(), [](const KeyPoint& p) { return p.value.is_number(); }))
    std::stable_sort(pts.begin(), pts.end(),
                     [](const KeyPoint& a, const KeyPoint& b) { return a.value.get<double>() < b.value.get<double>(); });
  return pts;
}

struct FilterFigures {
  double rate_mean = 0, rate_p95 = 0, tip_mean = 0;
};

FilterFigures figures(const std::vector<TrackingVariantResult>& variants, const KeyPoint& p, std::size_t fi) {
  FilterFigures f;
  std::size_t n = 0;
  for (std::size_t vi : p.variants) {
    std::vector<double> rate, tip;
    for (const RunMetrics& r : variants[vi].mc.runs) {
      if (fi >= r.filters.size()) continue;
      rate.push_back(r.filters[fi].divergence_rate_deg_s);
      tip.push_back(r.filters[fi].tip_error_mm);
    }
    if (rate.empty()) continue;
    const auto sr = metrics::summarise(rate);
    f.rate_mean += sr.mean;
    f.rate_p95 += sr.p95;
    f.tip_mean += metrics::summarise(tip).mean;
    ++n;
  }
  if (n) {
    f.rate_mean /= static_cast<double>(n);
    f.rate_p95 /= static_cast<double>(n);
    f.tip_mean /= static_cast<double>(n);
  }
  return f;
}

// Numbers as their shortest text ("5", not nlohmann's "5.0"), as in the file names and tables.
std::string value_text(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  return v.is_number_float() ? json_number(v.get<double>()) : json_compact(v);
}

std::string safe(const std::string& s) {
  std::string o = s;
  for (char& c : o)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) c = '_';
  return o;
}

}  // namespace

Json sweep_json(const std::vector<TrackingVariantResult>& variants) {
  Json out = Json::object();
  if (variants.size() < 2) return out;
  const Scenario& s0 = variants.front().scenario;
  for (const std::string& key : swept_keys(variants)) {
    Json arr = Json::array();
    for (const KeyPoint& p : key_points(variants, key)) {
      Json e = Json::object();
      e["value"] = p.value;
      e["variants"] = p.variants.size();
      Json fj = Json::object();
      for (std::size_t fi = 0; fi < s0.filters.size(); ++fi) {
        const FilterFigures f = figures(variants, p, fi);
        Json x = Json::object();
        Json rate = Json::object();
        rate["mean"] = f.rate_mean;
        rate["p95"] = f.rate_p95;
        x["divergence_rate_deg_s"] = rate;
        Json tip = Json::object();
        tip["mean"] = f.tip_mean;
        x["tip_error_mm"] = tip;
        fj[s0.filters[fi].name] = x;
      }
      e["filters"] = fj;
      arr.push_back(e);
    }
    out[key] = arr;
  }
  return out;
}

std::string sweep_table(const std::vector<TrackingVariantResult>& variants) {
  if (variants.size() < 2) return "";
  std::ostringstream os;
  const Scenario& s0 = variants.front().scenario;
  for (const std::string& key : swept_keys(variants)) {
    const auto pts = key_points(variants, key);
    os << "\n" << s0.name << ": against " << key << " (mean over the variants with that value)\n";
    char buf[256];
    std::snprintf(buf, sizeof buf, "%-24s %-7s %9s %10s %10s %9s\n", key.c_str(), "filter", "variants", "rate mean",
                  "rate p95", "tip mm");
    os << buf;
    for (const KeyPoint& p : pts) {
      for (std::size_t fi = 0; fi < s0.filters.size(); ++fi) {
        const FilterFigures f = figures(variants, p, fi);
        std::snprintf(buf, sizeof buf, "%-24s %-7s %9s %10.4f %10.4f %9.3f\n", fi == 0 ? value_text(p.value).c_str() : "",
                      s0.filters[fi].name.c_str(), fi == 0 ? std::to_string(p.variants.size()).c_str() : "", f.rate_mean,
                      f.rate_p95, f.tip_mean);
        os << buf;
      }
    }
  }
  return os.str();
}

void plot_sweep(const std::vector<TrackingVariantResult>& variants, const std::filesystem::path& dir,
                std::vector<std::filesystem::path>* written, plot::FigureFormat format) {
  if (variants.size() < 2) return;
  const Scenario& s0 = variants.front().scenario;
  for (const std::string& key : swept_keys(variants)) {
    const auto pts = key_points(variants, key);
    const bool numeric = std::all_of(pts.begin(), pts.end(), [](const KeyPoint& p) { return p.value.is_number(); });
    std::vector<double> xs;
    for (std::size_t i = 0; i < pts.size(); ++i) xs.push_back(numeric ? pts[i].value.get<double>() : static_cast<double>(i));
    plot::Figure fig(1000, 900, 2, 1);
    fig.title(s0.name + ": sweep against " + key);
    plot::Axes& top = fig.axes(0, 0);
    plot::Axes& bottom = fig.axes(1, 0);
    for (std::size_t fi = 0; fi < s0.filters.size(); ++fi) {
      std::vector<double> rate, p95, tip;
      for (const KeyPoint& p : pts) {
        const FilterFigures f = figures(variants, p, fi);
        rate.push_back(f.rate_mean);
        p95.push_back(f.rate_p95);
        tip.push_back(f.tip_mean);
      }
      const plot::Color c = plot::cycle_color(fi);
      top.line(xs, rate, s0.filters[fi].name + " mean", plot::LineStyle{c, 2.0, plot::Dash::kSolid, plot::Marker::kCircle});
      top.line(xs, p95, s0.filters[fi].name + " p95", plot::LineStyle{c, 1.0, plot::Dash::kDashed});
      bottom.line(xs, tip, s0.filters[fi].name, plot::LineStyle{c, 2.0, plot::Dash::kSolid, plot::Marker::kCircle});
    }
    const std::string xl = numeric ? key : key + " (value index)";
    top.xlabel(xl).ylabel("divergence rate [°/s]").grid();
    bottom.xlabel(xl).ylabel("tip error at window end [mm]").grid();
    const auto path = dir / ("sweep_" + safe(s0.name) + "_" + safe(key) + plot::figure_extension(format));
    fig.save(path, format);
    if (written) written->push_back(path);
  }
}

}  // namespace otsimu::bench
