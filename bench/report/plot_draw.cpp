// One panel of a figure on a cairo context: the margins from the measured text (title, axis
// labels, tick labels), then the series clipped to the plot area, the frame and ticks, the legend.
#include <array>
#include <cmath>
#include <functional>

#include "bench/report/plot_detail.hpp"

namespace otsimu::plot {

using detail::AxisMap;
using detail::Box;
using detail::Pt;
using detail::Series;
using detail::TextBlock;
using detail::Tick;
using detail::Layout;

namespace {

constexpr Color kText = Color::rgb(0x222222);
constexpr Color kGrid = Color::rgb(0xdddddd);
constexpr Color kMinorGrid = Color::rgb(0xefefef);
constexpr Color kLegendEdge = Color::rgb(0xaaaaaa);

// Liang-Barsky: clips segment a-b to the rectangle; false if nothing is left.
bool clip_segment(Pt& a, Pt& b, const Box& r) {
  double t0 = 0.0, t1 = 1.0;
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a.x - r.x0, r.x1 - a.x, a.y - r.y0, r.y1 - a.y};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return false;
  }
  const Pt a0 = a;
  a = {a0.x + t0 * dx, a0.y + t0 * dy};
  b = {a0.x + t1 * dx, a0.y + t1 * dy};
  return true;
}

}  // namespace

void detail::set_stroke(cairo_t* cr, double width, Dash dash) {
  cairo_set_line_width(cr, width);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  if (dash == Dash::kDashed) {
    const std::array<double, 2> d = {std::max(6.0, 4.0 * width), std::max(4.0, 2.5 * width) + width};
    cairo_set_dash(cr, d.data(), 2, 0);
  } else if (dash == Dash::kDotted) {
    const std::array<double, 2> d = {0.0, std::max(3.0, 2.0 * width) + width};
    cairo_set_dash(cr, d.data(), 2, 0);
  } else {
    cairo_set_dash(cr, nullptr, 0, 0);
  }
}

namespace {

// Adds a polyline to the path, each segment clipped to `keep` (pixel coordinates stay in cairo's
// range); a clipped gap starts a new sub-path.
void add_polyline(cairo_t* cr, const std::vector<Pt>& pts, const Box& keep) {
  bool open = false;
  Pt last{};
  if (pts.size() == 1) {
    Pt a = pts[0], b = pts[0];
    if (clip_segment(a, b, keep)) {
      cairo_move_to(cr, a.x, a.y);
      cairo_line_to(cr, a.x, a.y);
    }
  }
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    Pt a = pts[i], b = pts[i + 1];
    if (!clip_segment(a, b, keep)) {
      open = false;
      continue;
    }
    if (!open || a.x != last.x || a.y != last.y) cairo_move_to(cr, a.x, a.y);
    cairo_line_to(cr, b.x, b.y);
    last = b;
    open = true;
  }
}

void add_polygon(cairo_t* cr, const std::vector<Pt>& pts) {
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double x = detail::clamp_px(pts[i].x), y = detail::clamp_px(pts[i].y);
    i == 0 ? cairo_move_to(cr, x, y) : cairo_line_to(cr, x, y);
  }
  cairo_close_path(cr);
}

}  // namespace

void detail::draw_marker(cairo_t* cr, Marker marker, Pt c, double size) {
  const double h = size / 2.0;
  switch (marker) {
    case Marker::kNone:
      return;
    case Marker::kCircle:
      cairo_new_sub_path(cr);
      cairo_arc(cr, c.x, c.y, h, 0, 2 * M_PI);
      cairo_fill(cr);
      return;
    case Marker::kSquare:
      cairo_rectangle(cr, c.x - h * 0.85, c.y - h * 0.85, 1.7 * h, 1.7 * h);
      cairo_fill(cr);
      return;
    case Marker::kTriangle:
      add_polygon(cr, {{c.x, c.y - h * 1.1}, {c.x + h, c.y + h * 0.75}, {c.x - h, c.y + h * 0.75}});
      cairo_fill(cr);
      return;
    case Marker::kDiamond:
      add_polygon(cr, {{c.x, c.y - h * 1.15}, {c.x + h * 0.85, c.y}, {c.x, c.y + h * 1.15}, {c.x - h * 0.85, c.y}});
      cairo_fill(cr);
      return;
    case Marker::kCross:
    case Marker::kPlus: {
      detail::set_stroke(cr, std::max(1.5, size / 5.0), Dash::kSolid);
      const double k = marker == Marker::kCross ? h * 0.8 : h;
      if (marker == Marker::kCross) {
        cairo_move_to(cr, c.x - k, c.y - k);
        cairo_line_to(cr, c.x + k, c.y + k);
        cairo_move_to(cr, c.x - k, c.y + k);
        cairo_line_to(cr, c.x + k, c.y - k);
      } else {
        cairo_move_to(cr, c.x - k, c.y);
        cairo_line_to(cr, c.x + k, c.y);
        cairo_move_to(cr, c.x, c.y - k);
        cairo_line_to(cr, c.x, c.y + k);
      }
      cairo_stroke(cr);
      return;
    }
  }
}

namespace {

// Draws with the series' opacity as a whole (overlapping pieces of one series do not darken each
// other): a group painted once with the alpha.
template <typename F>
void with_opacity(cairo_t* cr, Color c, double opacity, F&& draw) {
  opacity = std::clamp(opacity, 0.0, 1.0);
  if (opacity < 1.0) cairo_push_group(cr);
  detail::set_color(cr, c);
  draw();
  if (opacity < 1.0) {
    cairo_pop_group_to_source(cr);
    cairo_paint_with_alpha(cr, opacity);
  }
}


void draw_series_line(cairo_t* cr, const Series& s, const Layout& L, const Box& keep) {
  with_opacity(cr, s.color, s.opacity, [&] {
    std::vector<Pt> run;
    std::vector<Pt> marks;
    auto flush = [&] {
      add_polyline(cr, run, keep);
      run.clear();
    };
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (L.ax.valid(s.x[i]) && L.ay.valid(s.y[i])) {
        run.push_back({L.ax.px(s.x[i]), L.ay.px(s.y[i])});
        if (s.marker != Marker::kNone) marks.push_back(run.back());
      } else {
        flush();
      }
    }
    flush();
    detail::set_stroke(cr, s.width, s.dash);
    cairo_stroke(cr);
    for (const Pt& p : marks) detail::draw_marker(cr, s.marker, p, s.marker_size);
  });
}

void draw_series_band(cairo_t* cr, const Series& s, const Layout& L) {
  with_opacity(cr, s.color, s.opacity, [&] {
    std::vector<std::size_t> run;
    auto flush = [&] {
      if (run.size() >= 2) {
        std::vector<Pt> poly;
        for (std::size_t i : run) poly.push_back({L.ax.px(s.x[i]), L.ay.px(s.y2[i])});
        for (auto it = run.rbegin(); it != run.rend(); ++it) poly.push_back({L.ax.px(s.x[*it]), L.ay.px(s.y[*it])});
        add_polygon(cr, poly);
      }
      run.clear();
    };
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (L.ax.valid(s.x[i]) && L.ay.valid(s.y[i]) && L.ay.valid(s.y2[i])) {
        run.push_back(i);
      } else {
        flush();
      }
    }
    flush();
    cairo_set_fill_rule(cr, CAIRO_FILL_RULE_EVEN_ODD);
    cairo_fill(cr);
  });
}

}  // namespace

void detail::draw_data(cairo_t* cr, const std::vector<Series>& series, const Layout& L, bool grid) {
  const Box& p = L.plot;
  cairo_save(cr);
  cairo_rectangle(cr, p.x0, p.y0, p.w(), p.h());
  cairo_clip(cr);
  const Box keep{p.x0 - 50, p.y0 - 50, p.x1 + 50, p.y1 + 50};
  for (const Series& s : series) {
    if (s.kind != Series::Kind::kSpan || !L.ax.valid(s.x[0]) || !L.ax.valid(s.x[1])) continue;
    const double a = std::clamp(L.ax.px(s.x[0]), keep.x0, keep.x1), b = std::clamp(L.ax.px(s.x[1]), keep.x0, keep.x1);
    detail::set_color(cr, s.color, std::clamp(s.opacity, 0.0, 1.0));
    cairo_rectangle(cr, std::min(a, b), p.y0, std::abs(b - a), p.h());
    cairo_fill(cr);
  }
  if (grid) {
    cairo_set_line_width(cr, 1.0);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    for (const bool major : {false, true}) {
      for (const Tick& t : L.xt) {
        if (t.major != major || !L.ax.within(t.value)) continue;
        const double x = std::floor(L.ax.px(t.value)) + 0.5;
        cairo_move_to(cr, x, p.y0);
        cairo_line_to(cr, x, p.y1);
      }
      for (const Tick& t : L.yt) {
        if (t.major != major || !L.ay.within(t.value)) continue;
        const double y = std::floor(L.ay.px(t.value)) + 0.5;
        cairo_move_to(cr, p.x0, y);
        cairo_line_to(cr, p.x1, y);
      }
      detail::set_color(cr, major ? kGrid : kMinorGrid);
      cairo_stroke(cr);
    }
  }
  for (const Series& s : series) {
    switch (s.kind) {
      case Series::Kind::kSpan:
        break;
      case Series::Kind::kLine:
        draw_series_line(cr, s, L, keep);
        break;
      case Series::Kind::kScatter:
        with_opacity(cr, s.color, s.opacity, [&] {
          for (std::size_t i = 0; i < s.x.size(); ++i) {
            if (!L.ax.valid(s.x[i]) || !L.ay.valid(s.y[i])) continue;
            const Pt c{L.ax.px(s.x[i]), L.ay.px(s.y[i])};
            if (c.x >= keep.x0 && c.x <= keep.x1 && c.y >= keep.y0 && c.y <= keep.y1) detail::draw_marker(cr, s.marker, c, s.marker_size);
          }
        });
        break;
      case Series::Kind::kBand:
        draw_series_band(cr, s, L);
        break;
      case Series::Kind::kHLine:
      case Series::Kind::kVLine: {
        const bool h = s.kind == Series::Kind::kHLine;
        if (h ? !L.ay.valid(s.y[0]) : !L.ax.valid(s.x[0])) break;
        const double v = h ? s.y[0] : s.x[0];
        // Straight across the plot area, whatever the other axis' scale.
        with_opacity(cr, s.color, s.opacity, [&] {
          const double q = h ? L.ay.px(v) : L.ax.px(v);
          add_polyline(cr, h ? std::vector<Pt>{{p.x0, q}, {p.x1, q}} : std::vector<Pt>{{q, p.y1}, {q, p.y0}}, keep);
          detail::set_stroke(cr, s.width, s.dash);
          cairo_stroke(cr);
        });
        break;
      }
    }
  }
  cairo_restore(cr);
}

}  // namespace otsimu::plot

namespace otsimu::plot {

namespace {

using Corner = std::pair<double, double>;

// The corner among the four that hides the least data: the points and line samples under each
// box of size lw x lh.
LegendPos best_corner(const std::vector<Series>& series, const Layout& L, double lw, double lh,
                      const std::function<Corner(LegendPos)>& corner) {
  std::array<std::size_t, 4> hidden{};
  const std::array<LegendPos, 4> corners = {LegendPos::kUpperRight, LegendPos::kUpperLeft, LegendPos::kLowerRight,
                                            LegendPos::kLowerLeft};
  auto count = [&](Pt p) {
    for (std::size_t c = 0; c < corners.size(); ++c) {
      const auto [cx, cy] = corner(corners[c]);
      if (p.x >= cx && p.x <= cx + lw && p.y >= cy && p.y <= cy + lh) ++hidden[c];
    }
  };
  for (const Series& s : series) {
    if (s.kind == Series::Kind::kHLine && L.ay.valid(s.y[0])) {
      for (double x = L.plot.x0; x < L.plot.x1; x += 4) count({x, L.ay.px(s.y[0])});
    }
    if (s.kind != Series::Kind::kLine && s.kind != Series::Kind::kScatter && s.kind != Series::Kind::kBand) continue;
    for (const std::vector<double>* yv : {&s.y, &s.y2}) {
      Pt prev{};
      bool have_prev = false;
      for (std::size_t i = 0; i < yv->size(); ++i) {
        if (!L.ax.valid(s.x[i]) || !L.ay.valid((*yv)[i])) {
          have_prev = false;
          continue;
        }
        const Pt p{L.ax.px(s.x[i]), L.ay.px((*yv)[i])};
        // Sample long line segments every few pixels so a line crossing a box counts.
        const double len = have_prev ? std::hypot(p.x - prev.x, p.y - prev.y) : 0.0;
        const int steps = s.kind == Series::Kind::kScatter ? 1 : std::clamp(static_cast<int>(len / 4.0), 1, 256);
        for (int k = 1; k <= steps; ++k) {
          const double u = static_cast<double>(k) / steps;
          count(have_prev ? Pt{prev.x + u * (p.x - prev.x), prev.y + u * (p.y - prev.y)} : p);
        }
        prev = p;
        have_prev = true;
      }
    }
  }
  return corners[static_cast<std::size_t>(std::min_element(hidden.begin(), hidden.end()) - hidden.begin())];
}

void draw_swatch(cairo_t* cr, const Series& s, double x0, double x1, double cy, double size) {
  switch (s.kind) {
    case Series::Kind::kLine:
    case Series::Kind::kHLine:
    case Series::Kind::kVLine:
      with_opacity(cr, s.color, s.opacity, [&] {
        cairo_move_to(cr, x0, cy);
        cairo_line_to(cr, x1, cy);
        detail::set_stroke(cr, s.width, s.dash);
        cairo_stroke(cr);
        if (s.marker != Marker::kNone) detail::draw_marker(cr, s.marker, {(x0 + x1) / 2, cy}, s.marker_size);
      });
      break;
    case Series::Kind::kScatter:
      with_opacity(cr, s.color, s.opacity, [&] { detail::draw_marker(cr, s.marker, {(x0 + x1) / 2, cy}, s.marker_size); });
      break;
    case Series::Kind::kBand:
    case Series::Kind::kSpan:
      detail::set_color(cr, s.color, std::max(s.opacity, 0.2));
      cairo_rectangle(cr, x0, cy - size / 2, x1 - x0, size);
      cairo_fill(cr);
      break;
  }
}

}  // namespace

void detail::draw_legend(cairo_t* cr, const std::vector<Series>& series, LegendPos pos, const Layout& L,
                         std::vector<TextBox>* log) {
  std::vector<const Series*> entries;
  for (const Series& s : series) {
    if (!s.label.empty()) entries.push_back(&s);
  }
  if (pos == LegendPos::kNone || entries.empty()) return;
  // The text size: 90 % of the labels', smaller while the box would not fit the plot area.
  double fs = 0.9 * L.label_px, lw = 0, lh = 0, pad = 0, swatch = 0, row_h = 0;
  for (int shrink = 0; shrink < 30; ++shrink, fs *= 0.9) {
    pad = 0.5 * fs;
    swatch = 2.4 * fs;
    row_h = line_height(cr, fs) + 0.25 * fs;
    double text_w = 0;
    for (const Series* s : entries) text_w = std::max(text_w, text_width(cr, s->label, fs));
    lw = pad + swatch + 0.5 * fs + text_w + pad;
    lh = 2 * pad + static_cast<double>(entries.size()) * row_h;
    if (lw <= L.plot.w() - 16 && lh <= L.plot.h() - 16) break;
  }
  const double inset = std::clamp(std::min(L.plot.w() - lw, L.plot.h() - lh) / 2, 0.0, 10.0);
  auto corner = [&](LegendPos p) -> Corner {
    const bool at_left = p == LegendPos::kUpperLeft || p == LegendPos::kLowerLeft;
    const bool at_top = p == LegendPos::kUpperLeft || p == LegendPos::kUpperRight;
    return {at_left ? L.plot.x0 + inset : L.plot.x1 - inset - lw, at_top ? L.plot.y0 + inset : L.plot.y1 - inset - lh};
  };
  if (pos == LegendPos::kBest) pos = best_corner(series, L, lw, lh, corner);
  const auto [lx, ly] = corner(pos);
  set_color(cr, Color{255, 255, 255}, 0.88);
  cairo_rectangle(cr, lx, ly, lw, lh);
  cairo_fill(cr);
  set_color(cr, kLegendEdge);
  cairo_set_line_width(cr, 1.0);
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_rectangle(cr, std::round(lx) + 0.5, std::round(ly) + 0.5, std::round(lw) - 1, std::round(lh) - 1);
  cairo_stroke(cr);
  double y = ly + pad;
  for (const Series* s : entries) {
    const double cy = y + row_h / 2;
    draw_swatch(cr, *s, lx + pad, lx + pad + swatch, cy, 0.8 * fs);
    set_color(cr, kText);
    draw_line(cr, s->label, fs, lx + pad + swatch + 0.5 * fs, cy, 0.0, log);
    y += row_h;
  }
}

}  // namespace otsimu::plot
