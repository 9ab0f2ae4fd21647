#include "bench/report/twin_report.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace otsimu::bench {
namespace {

// Relative error that a twin's ratio may have and still count as a prediction (issue 13's target).
constexpr double kRatioTolerance = 0.30;

Json number_or_null(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

}  // namespace

Json twin_variant_json(const TwinVariantResult& v) {
  Json j = Json::object();
  j["label"] = v.label;
  j["draws"] = v.draws;
  if (v.interrupted) j["interrupted"] = true;
  Json filters = Json::array();
  for (const TwinFilterComparison& c : v.filters) {
    Json f = Json::object();
    f["filter"] = c.filter;
    f["real_end_error_deg"] = number_or_null(c.real_deg);
    f["twin_end_error_deg"] = {{"p05", number_or_null(c.twin_low_deg)},
                               {"median", number_or_null(c.twin_median_deg)},
                               {"p95", number_or_null(c.twin_high_deg)}};
    f["real_in_band"] = c.real_in_band();
    Json draws = Json::array();
    for (const double x : c.twin_deg) draws.push_back(number_or_null(x));
    f["draws_deg"] = std::move(draws);
    filters.push_back(std::move(f));
  }
  j["filters"] = std::move(filters);
  Json ratios = Json::array();
  for (const TwinRatio& r : v.ratios) {
    ratios.push_back({{"ratio", r.numerator + "/" + r.denominator},
                      {"real", number_or_null(r.real)},
                      {"twin_median", number_or_null(r.twin_median)},
                      {"relative_error", number_or_null(r.relative_error())},
                      {"within_30_percent", std::abs(r.relative_error()) <= kRatioTolerance}});
  }
  j["ratios"] = std::move(ratios);
  j["physics_s"] = v.physics_s;
  j["wall_s"] = v.wall_s;
  return j;
}

std::string twin_table(const std::vector<TwinVariantResult>& variants) {
  std::string t = fmt::format("{:<28} {:<7} {:>9} {:>9} {:>9} {:>9}  {}\n", "twin variant", "filter", "real",
                              "twin 5%", "median", "95%", "real in band");
  for (const TwinVariantResult& v : variants) {
    bool first = true;
    for (const TwinFilterComparison& c : v.filters) {
      t += fmt::format("{:<28} {:<7} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f}  {}\n", first ? v.label : "", c.filter,
                       c.real_deg, c.twin_low_deg, c.twin_median_deg, c.twin_high_deg,
                       c.real_in_band() ? "yes" : (c.real_deg < c.twin_low_deg ? "no (below)" : "no (above)"));
      first = false;
    }
    for (const TwinRatio& r : v.ratios)
      t += fmt::format("{:<28} {:<7} {:>9.3f} {:>9} {:>9.3f} {:>9}  twin {:+.0f} % ({})\n", "", r.numerator + "/" + r.denominator,
                       r.real, "", r.twin_median, "", 100.0 * r.relative_error(),
                       std::abs(r.relative_error()) <= kRatioTolerance ? "within 30 %" : "off by more than 30 %");
  }
  t += "end-of-window orientation error [deg], mean over the replay's windows: the real recording's, and the\n"
       "twin's 5 % / median / 95 % over its draws (each replayed with the real one's rest, windows and filters);\n"
       "ratio rows: the real ratio and the twin's median of the per-draw ratios.\n";
  return t;
}

void plot_twin(const std::vector<TwinVariantResult>& variants, const std::filesystem::path& path,
               plot::FigureFormat format) {
  if (variants.empty() || variants.front().filters.empty()) return;
  const int panels = static_cast<int>(variants.front().filters.size());
  plot::Figure fig(std::max(640, 460 * panels), 520, 1, panels);
  fig.title("Twin against the real recording: where the real end error falls among the twin's draws");
  for (int p = 0; p < panels; ++p) {
    plot::Axes& ax = fig.axes(0, p);
    const TwinFilterComparison& first = variants.front().filters[static_cast<std::size_t>(p)];
    ax.title(first.filter).xlabel("end-of-window error, mean over the windows [°]").ylabel("fraction of twin draws ≤ x").grid();
    ax.ylim(0.0, 1.0);
    // The twin's empirical distribution per variant, as a staircase.
    for (std::size_t v = 0; v < variants.size(); ++v) {
      if (static_cast<std::size_t>(p) >= variants[v].filters.size()) continue;
      std::vector<double> x;
      for (const double d : variants[v].filters[static_cast<std::size_t>(p)].twin_deg)
        if (std::isfinite(d)) x.push_back(d);
      std::sort(x.begin(), x.end());
      std::vector<double> xs, ys;
      for (std::size_t k = 0; k < x.size(); ++k) {
        xs.push_back(x[k]);
        ys.push_back(static_cast<double>(k) / static_cast<double>(x.size()));
        xs.push_back(x[k]);
        ys.push_back(static_cast<double>(k + 1) / static_cast<double>(x.size()));
      }
      ax.line(xs, ys, variants[v].label, {plot::cycle_color(v), 2.0});
    }
    const plot::LineStyle band{plot::Color::rgb(0x888888), 1.0, plot::Dash::kDotted};
    ax.hline(kTwinBandLow, "5 % and 95 %", band);
    ax.hline(kTwinBandHigh, "", band);
    ax.vline(first.real_deg, "real recording", {plot::Color::rgb(0x222222), 2.5, plot::Dash::kDashed});
  }
  fig.save(path, format);
}

}  // namespace otsimu::bench
