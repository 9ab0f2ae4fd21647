// One panel's layout from its measured text, its frame, ticks and labels, and its legend.
// Every margin is the size of what it holds: the title (wrapped or shrunk to the panel's width),
// the y tick labels' widest, the rotated y label, the x tick labels and the x label, so that no
// text reaches past the panel.
#include <algorithm>
#include <array>
#include <cmath>

#include "bench/report/plot_detail.hpp"

namespace otsimu::plot {

using detail::AxisMap;
using detail::Box;
using detail::Layout;
using detail::Series;
using detail::TextBlock;
using detail::Tick;

namespace {

constexpr Color kText = Color::rgb(0x222222);
constexpr Color kFrame = Color::rgb(0x333333);
constexpr double kTickLen = 5.0, kTickGap = 4.0;

struct Limits {
  double xlo, xhi, ylo, yhi;
};

// Time series (plain lines, bands) fill the x range exactly; scatter plots and lines with markers
// get a margin so that the end markers are not cut in half.
Limits data_limits(const Axes::Impl& a) {
  std::vector<double> xs, ys;
  bool x_tight = false, x_margin = false;
  for (const Series& s : a.series) {
    switch (s.kind) {
      case Series::Kind::kLine:
      case Series::Kind::kBand:
      case Series::Kind::kScatter:
        (s.kind == Series::Kind::kScatter || s.marker != Marker::kNone ? x_margin : x_tight) = true;
        xs.insert(xs.end(), s.x.begin(), s.x.end());
        ys.insert(ys.end(), s.y.begin(), s.y.end());
        ys.insert(ys.end(), s.y2.begin(), s.y2.end());
        break;
      case Series::Kind::kSpan:
      case Series::Kind::kVLine:
        xs.insert(xs.end(), s.x.begin(), s.x.end());
        break;
      case Series::Kind::kHLine:
        ys.insert(ys.end(), s.y.begin(), s.y.end());
        break;
    }
  }
  const auto [xlo, xhi] = detail::auto_limits(xs, a.log_x, a.xlim, x_tight && !x_margin ? 0.0 : 0.05);
  const auto [ylo, yhi] = detail::auto_limits(ys, a.log_y, a.ylim, 0.05);
  return {xlo, xhi, ylo, yhi};
}

double widest_label(cairo_t* cr, const std::vector<Tick>& ticks, double size, int* labelled = nullptr) {
  double w = 0;
  int n = 0;
  for (const Tick& t : ticks) {
    if (t.label.empty()) continue;
    ++n;
    w = std::max(w, detail::text_width(cr, t.label, size));
  }
  if (labelled) *labelled = n;
  return w;
}

// The plot area and ticks for limits `l`: the y tick labels set the left margin, the x tick
// labels how many x ticks fit and the right margin (the last label is centred on the edge).
void place(cairo_t* cr, const Axes::Impl& a, const Box& cell, const Limits& l, Layout& L) {
  const double ls = L.label_px, pad = L.pad, lh = detail::line_height(cr, ls);
  const double top = cell.y0 + pad + (L.title.empty() ? 0 : L.title.height + pad) + lh / 2;
  const double bottom =
      cell.y1 - pad - (L.xlabel.empty() ? 0 : L.xlabel.height + pad / 2) - lh - kTickGap - kTickLen;
  const double plot_h = std::max(10.0, bottom - top);
  L.ylabel = detail::fit_text(cr, a.ylabel, ls, plot_h, 2);
  const int ytarget = std::max(2, static_cast<int>(plot_h / (lh * 2.5)));
  L.yt = a.log_y ? detail::log_ticks(l.ylo, l.yhi, ytarget + 2) : detail::linear_ticks(l.ylo, l.yhi, ytarget);
  double left = cell.x0 + pad + (L.ylabel.empty() ? 0 : L.ylabel.height + pad) + widest_label(cr, L.yt, ls) +
                kTickGap + kTickLen;
  const double right0 = cell.x1 - pad;
  double right = right0;
  for (int target = std::max(2, static_cast<int>((right - left) / (ls * 4.5))); target >= 1; --target) {
    L.xt = a.log_x ? detail::log_ticks(l.xlo, l.xhi, target + 1) : detail::linear_ticks(l.xlo, l.xhi, target);
    int labels = 0;
    const double widest = widest_label(cr, L.xt, ls, &labels);
    if (labels * (widest + 1.5 * ls) <= right0 - left || target == 1) {
      right = std::min(right0, cell.x1 - pad - widest / 2);
      left = std::max(left, cell.x0 + pad + widest / 2);
      break;
    }
  }
  L.plot = {std::round(left), std::round(top), std::round(std::max(left + 10, right)),
            std::round(std::max(top + 10, bottom))};
}

Layout layout(cairo_t* cr, const Axes::Impl& a, const Box& cell, double ls, double ts) {
  Layout L;
  L.label_px = ls;
  L.pad = 0.5 * ls;
  L.title = detail::fit_text(cr, a.title, ts, cell.w() - 2 * L.pad, 2);
  L.xlabel = detail::fit_text(cr, a.xlabel, ls, cell.w() - 2 * L.pad, 2);
  Limits l = data_limits(a);
  place(cr, a, cell, l, L);
  if (a.equal_aspect && !a.log_x && !a.log_y) {
    // Widen one range so that a data unit has the same length in x and y, then lay out again
    // (the tick labels may change the plot width slightly; a second pass settles it).
    for (int pass = 0; pass < 2; ++pass) {
      const double sx = (l.xhi - l.xlo) / L.plot.w(), sy = (l.yhi - l.ylo) / L.plot.h();
      if (sx > sy) {
        const double c = (l.ylo + l.yhi) / 2, half = sx * L.plot.h() / 2;
        l.ylo = c - half;
        l.yhi = c + half;
      } else {
        const double c = (l.xlo + l.xhi) / 2, half = sy * L.plot.w() / 2;
        l.xlo = c - half;
        l.xhi = c + half;
      }
      place(cr, a, cell, l, L);
    }
  }
  L.ax = {l.xlo, l.xhi, a.log_x, L.plot.x0, L.plot.x1};
  L.ay = {l.ylo, l.yhi, a.log_y, L.plot.y1, L.plot.y0};
  return L;
}

// Tick labels along one axis: the major ticks' first, then the minor ones where they overlap
// none already placed (with a gap of `gap`). `at` gives a tick's pixel position, `extent` the
// half-length of its label along the axis, `draw` draws it.
template <typename At, typename Extent, typename Draw>
void place_labels(const std::vector<Tick>& ticks, const AxisMap& m, double gap, At at, Extent extent, Draw draw) {
  std::vector<std::pair<double, double>> taken;
  for (const bool major : {true, false}) {
    for (const Tick& t : ticks) {
      if (t.major != major || t.label.empty() || !m.within(t.value)) continue;
      const double c = at(t), h = extent(t);
      const bool free = std::none_of(taken.begin(), taken.end(), [&](const std::pair<double, double>& r) {
        return c + h + gap > r.first && c - h - gap < r.second;
      });
      if (!free) continue;
      draw(t, c);
      taken.emplace_back(c - h, c + h);
    }
  }
}

// Frame, ticks, tick labels (a label that would overlap another is left out), the axis labels
// and the title.
void draw_axes(cairo_t* cr, const Layout& L, const Box& cell, std::vector<TextBox>* log) {
  const Box& p = L.plot;
  const double ls = L.label_px, lh = detail::line_height(cr, ls);
  detail::set_color(cr, kFrame);
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, p.x0 - 0.5, p.y0 - 0.5, p.w() + 1, p.h() + 1);
  cairo_stroke(cr);
  const auto xpx = [&](const Tick& t) { return std::floor(L.ax.px(t.value)) + 0.5; };
  const auto ypx = [&](const Tick& t) { return std::floor(L.ay.px(t.value)) + 0.5; };
  for (const Tick& t : L.xt) {
    if (!L.ax.within(t.value)) continue;
    cairo_move_to(cr, xpx(t), p.y1 + 0.5);
    cairo_line_to(cr, xpx(t), p.y1 + 0.5 + (t.major ? kTickLen : kTickLen / 2 + 1));
  }
  for (const Tick& t : L.yt) {
    if (!L.ay.within(t.value)) continue;
    cairo_move_to(cr, p.x0 - 0.5, ypx(t));
    cairo_line_to(cr, p.x0 - 0.5 - (t.major ? kTickLen : kTickLen / 2 + 1), ypx(t));
  }
  cairo_stroke(cr);
  detail::set_color(cr, kText);
  place_labels(
      L.xt, L.ax, ls / 2, xpx, [&](const Tick& t) { return detail::text_width(cr, t.label, ls) / 2; },
      [&](const Tick& t, double x) { detail::draw_line(cr, t.label, ls, x, p.y1 + kTickLen + kTickGap + lh / 2, 0.5, log); });
  place_labels(
      L.yt, L.ay, 0.0, ypx, [&](const Tick&) { return lh / 2; },
      [&](const Tick& t, double y) { detail::draw_line(cr, t.label, ls, p.x0 - kTickLen - kTickGap, y, 1.0, log); });
  detail::set_color(cr, kText);
  if (!L.xlabel.empty()) {
    const double half = L.xlabel.width / 2;
    const double cx = std::clamp((p.x0 + p.x1) / 2, cell.x0 + L.pad + half, cell.x1 - L.pad - half);
    detail::draw_block(cr, L.xlabel, cx, p.y1 + kTickLen + kTickGap + lh + L.pad / 2, 0.5, false, log);
  }
  if (!L.ylabel.empty()) detail::draw_block(cr, L.ylabel, cell.x0 + L.pad, (p.y0 + p.y1) / 2, 0.5, true, log);
  if (!L.title.empty()) {
    const double half = L.title.width / 2;
    const double cx = std::clamp((p.x0 + p.x1) / 2, cell.x0 + L.pad + half, cell.x1 - L.pad - half);
    detail::draw_block(cr, L.title, cx, cell.y0 + L.pad, 0.5, false, log);
  }
}

}  // namespace

void Axes::Impl::render(cairo_t* cr, const Box& cell, double label_px, double title_px,
                        std::vector<TextBox>* log) const {
  const Layout L = layout(cr, *this, cell, label_px, title_px);
  detail::draw_data(cr, series, L, grid);
  draw_axes(cr, L, cell, log);
  detail::draw_legend(cr, series, legend, L, log);
}

}  // namespace otsimu::plot
