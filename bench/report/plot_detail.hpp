#pragma once
// Internals of plot.hpp shared by its sources (not for callers): the series an Axes holds, ticks,
// the data-to-pixel map, and the text helpers over cairo.
//   plot.cpp         the API, limits and ticks (no drawing)
//   plot_text.cpp    the font, text measurement, wrapping and shrinking, drawing text
//   plot_draw.cpp    one panel: layout from the measured text, series, frame, ticks, legend
//   plot_figure.cpp  the figure on a PNG, PDF or SVG surface, and the atomic save
#include <cairo.h>

#include <algorithm>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "bench/report/plot.hpp"

namespace otsimu::plot::detail {

// Pixel coordinates are clamped to +-this: cairo's fixed-point coordinates hold about +-8e6.
constexpr double kPixelClamp = 1e6;
inline double clamp_px(double v) { return std::clamp(v, -kPixelClamp, kPixelClamp); }

struct Pt {
  double x, y;
};

// Rectangle [x0, x1) x [y0, y1) in figure pixels.
struct Box {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double w() const { return x1 - x0; }
  double h() const { return y1 - y0; }
};

struct Series {
  enum class Kind { kLine, kScatter, kBand, kSpan, kHLine, kVLine } kind;
  std::vector<double> x, y, y2;
  std::string label;
  Color color;
  double width = 2.0;
  Dash dash = Dash::kSolid;
  Marker marker = Marker::kNone;
  double marker_size = 7.0;
  double opacity = 1.0;
};

struct Tick {
  double value;  // in data units
  std::string label;
  bool major;
};

// An axis after layout: limits in transformed units (log10 for log axes) and their pixel ends.
struct AxisMap {
  double lo = 0, hi = 1;
  bool log = false;
  double p_lo = 0, p_hi = 1;  // pixel coordinates of lo and hi
  bool valid(double v) const;
  double t(double v) const;
  double px(double v) const;
  // Inside the limits (with a little tolerance).
  bool within(double v) const;
};

std::vector<Tick> linear_ticks(double lo, double hi, int target);
// Ticks of a log axis whose limits are lo..hi in log10 units.
std::vector<Tick> log_ticks(double lo, double hi, int max_labels);
// Limits in transformed units from the data (or the fixed limits), with a margin.
std::pair<double, double> auto_limits(const std::vector<double>& values, bool log,
                                      const std::optional<std::pair<double, double>>& fixed,
                                      double margin);

// ---- text (plot_text.cpp) -------------------------------------------------------------------

// Sets the figures' font (DejaVu Sans, unhinted metrics so that PNG, PDF and SVG lay out alike)
// at size_px on the context.
void set_font(cairo_t* cr, double size_px);
double text_width(cairo_t* cr, std::string_view s, double size_px);
// The font's line height (ascent + descent) and ascent at size_px.
double line_height(cairo_t* cr, double size_px);
double ascent(cairo_t* cr, double size_px);

// A text laid out in at most a few lines of one size, each no wider than the width it was fit to.
struct TextBlock {
  std::vector<std::string> lines;
  double size_px = 0;
  double width = 0, height = 0;  // the block's box
  bool empty() const { return lines.empty(); }
};
// Fits `text` into max_width: one line if it fits, else wrapped at spaces into up to max_lines
// lines, else shrunk until it fits. Never cuts. Empty text gives an empty block.
TextBlock fit_text(cairo_t* cr, const std::string& text, double size_px, double max_width, int max_lines);

// Draws a block. Horizontal: (x, y) is the anchor at the block's top, `align` 0 = left edge,
// 0.5 = centre, 1 = right edge. Rotated (reading bottom to top): (x, y) is the left edge and the
// vertical centre of the block. Each line's box goes to `log` when given.
void draw_block(cairo_t* cr, const TextBlock& b, double x, double y, double align, bool rotated,
                std::vector<TextBox>* log);
// One line of text of size_px with its box's left edge at x + (-align * width) and its vertical
// centre at cy.
void draw_line(cairo_t* cr, const std::string& s, double size_px, double x, double cy, double align,
               std::vector<TextBox>* log);

void set_color(cairo_t* cr, Color c, double alpha = 1.0);

// ---- drawing (plot_draw.cpp) ----------------------------------------------------------------

// A panel after layout (plot_layout.cpp): plot area, axis maps, ticks, and the text blocks of
// the margins.
struct Layout {
  Box plot;
  AxisMap ax, ay;
  std::vector<Tick> xt, yt;
  TextBlock title, xlabel, ylabel;
  double label_px = 12, pad = 6;
};

// Line width, round caps and joins, the dash pattern.
void set_stroke(cairo_t* cr, double width, Dash dash);
// A filled (or, for the cross and plus, stroked) marker of diameter `size` at c.
void draw_marker(cairo_t* cr, Marker marker, Pt c, double size);
// Spans under everything, then the grid, then the series in the order they were added; all
// clipped to the plot area.
void draw_data(cairo_t* cr, const std::vector<Series>& series, const Layout& layout, bool grid);
// The legend of the labelled series in a corner of the plot area (kBest: the one hiding the
// fewest data points), its text shrunk when the box would not fit the plot area.
void draw_legend(cairo_t* cr, const std::vector<Series>& series, LegendPos pos, const Layout& layout,
                 std::vector<TextBox>* log);

}  // namespace otsimu::plot::detail

namespace otsimu::plot {

struct Axes::Impl {
  std::vector<detail::Series> series;
  std::string title, xlabel, ylabel;
  std::optional<std::pair<double, double>> xlim, ylim;
  bool log_x = false, log_y = false, grid = true, equal_aspect = false;
  LegendPos legend = LegendPos::kBest;
  std::size_t next_color = 0;

  Color take(const std::optional<Color>& c) { return c ? *c : cycle_color(next_color++); }

  // Draws the panel into `cell` (plot_draw.cpp); the texts' boxes go to `log` when given.
  void render(cairo_t* cr, const detail::Box& cell, double label_px, double title_px,
              std::vector<TextBox>* log) const;
};

}  // namespace otsimu::plot
