#pragma once
// Charts for reports and paper figures, drawn with cairo in DejaVu Sans: PNG for a glance, PDF
// (selectable, embedded text) or SVG for a paper. Line and scatter series, shaded bands (the
// filter's ±3σ), vertical spans (the occlusion window), reference lines, legends, linear or log
// axes, several panels in a grid, equal-aspect panels for projections, a legend placed in the
// corner that hides the least data. Text is UTF-8 (°, ±, σ, τ, µ, √, ...). The margins are laid
// out from the measured text, so no title, label or tick label is ever cut: a title too wide for
// its panel is wrapped, then shrunk.
//
//   plot::Figure fig(1200, 700);
//   fig.title("Orientation error through occlusion");
//   plot::Axes& ax = fig.axes();
//   ax.vspan(5.0, 15.0, "occluded");
//   ax.band(t, lo, hi, "eskf ±3σ");
//   ax.line(t, err_deg, "eskf");
//   ax.xlabel("time [s]").ylabel("error [°]");
//   fig.save("out/error.pdf", plot::FigureFormat::kPdf);  // a temporary file, then renamed
//
// Sizes are in pixels for PNG and SVG, and in points (1 px = 1 pt) for PDF.
// NaN (or, on a log axis, non-positive) samples break a line and are skipped by scatter.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace otsimu::plot {

struct Color {
  std::uint8_t r = 0, g = 0, b = 0;
  static constexpr Color rgb(std::uint32_t hex) {
    return {static_cast<std::uint8_t>(hex >> 16), static_cast<std::uint8_t>(hex >> 8),
            static_cast<std::uint8_t>(hex)};
  }
  friend constexpr bool operator==(Color a, Color b) = default;
};

// The default colour cycle (Tableau 10, distinguishable in print and for most colour-blind
// readers). Series without an explicit colour take the next one per axes.
Color cycle_color(std::size_t i);

enum class Marker { kNone, kCircle, kSquare, kTriangle, kDiamond, kCross, kPlus };
enum class Dash { kSolid, kDashed, kDotted };
// kBest (the default) picks the corner that hides the fewest data points.
enum class LegendPos { kBest, kUpperRight, kUpperLeft, kLowerRight, kLowerLeft, kNone };

// Styles are plain aggregates: `{color, 2.0, Dash::kDashed}` or designated initialisers in
// member order starting from the first (`{.color = c, .width_px = 3}`); GCC warns about a
// designated list that skips leading members, so set a lone later member after construction.
struct LineStyle {
  std::optional<Color> color;  // default: next colour of the cycle
  double width_px = 2.0;
  Dash dash = Dash::kSolid;
  Marker marker = Marker::kNone;  // markers on every point as well as the line
  double marker_size_px = 7.0;    // marker diameter
  double opacity = 1.0;           // 0..1
};

struct ScatterStyle {
  std::optional<Color> color;
  Marker marker = Marker::kCircle;
  double marker_size_px = 7.0;
  double opacity = 1.0;
};

struct FillStyle {
  std::optional<Color> color;  // band default: next cycle colour; span default: grey
  double opacity = 0.25;
};

class Axes {
 public:
  // Series. xs and ys must have the same length (std::invalid_argument otherwise). An empty
  // label keeps the series out of the legend.
  Axes& line(std::span<const double> xs, std::span<const double> ys, std::string label = "",
             LineStyle style = {});
  Axes& scatter(std::span<const double> xs, std::span<const double> ys, std::string label = "",
                ScatterStyle style = {});
  // Filled area between lo(x) and hi(x) (translucent).
  Axes& band(std::span<const double> xs, std::span<const double> lo, std::span<const double> hi,
             std::string label = "", FillStyle style = {});
  // Vertical shaded span x0..x1 over the full height (x0 > x1 is allowed and swapped).
  Axes& vspan(double x0, double x1, std::string label = "", FillStyle style = {});
  // Horizontal / vertical reference lines across the plot (e.g. the paper's value).
  Axes& hline(double y, std::string label = "", LineStyle style = {});
  Axes& vline(double x, std::string label = "", LineStyle style = {});

  // Decoration.
  Axes& title(std::string text);
  Axes& xlabel(std::string text);
  Axes& ylabel(std::string text);
  // Fixed limits (default: the data range with a small margin; lo < hi required).
  Axes& xlim(double lo, double hi);
  Axes& ylim(double lo, double hi);
  // Logarithmic axes (decade ticks labelled like 1e-3, minor ticks at 2..9).
  Axes& log_x(bool on = true);
  Axes& log_y(bool on = true);
  Axes& loglog() { return log_x().log_y(); }
  // Same length per data unit on both axes (for projections such as the paper's Figure 4); the
  // range of one axis is widened to match. Linear axes only.
  Axes& aspect_equal(bool on = true);
  Axes& grid(bool on = true);
  Axes& legend(LegendPos pos);

  struct Impl;  // plot.cpp

 private:
  friend class Figure;
  friend struct FigureRenderer;
  Axes();
  std::shared_ptr<Impl> impl_;
};

// An RGB image, row-major, top row first.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // 3 * width * height
  Color at(int x, int y) const;
};

enum class FigureFormat { kPng, kPdf, kSvg };
// "png", "pdf" or "svg" (as `--figures` takes them); std::invalid_argument otherwise.
FigureFormat parse_figure_format(std::string_view name);
// ".png", ".pdf", ".svg".
std::string figure_extension(FigureFormat format);

// A text drawn on a figure: its string and its box in figure pixels (x right, y down), the
// font's full line height (ascent + descent) by the advance width, rotated for the y labels.
struct TextBox {
  std::string text;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

class Figure {
 public:
  // A figure of width x height pixels with rows x cols panels (row-major). Sizes must be >= 64 px
  // per panel; throws std::invalid_argument otherwise.
  Figure(int width_px, int height_px, int rows = 1, int cols = 1);

  Figure& title(std::string text);
  Axes& axes(int row = 0, int col = 0);  // throws std::out_of_range
  // Font sizes in pixels: tick labels, axis labels and legends; panel and figure titles.
  // Defaults: 17 and 21 for panels at least 600 px wide, else 13 and 16.
  Figure& font_size(double labels_px, double titles_px);

  Image render() const;
  // Every text of the figure with its box, as render() and save() place it.
  std::vector<TextBox> text_layout() const;
  // Writes the figure atomically: to a temporary file in the same folder, then renamed over
  // `path` (an existing file stays as it was when writing fails). Throws std::runtime_error
  // "cannot write '<path>': <reason>" on failure.
  void save(const std::filesystem::path& path, FigureFormat format) const;
  void save_png(const std::filesystem::path& path) const { save(path, FigureFormat::kPng); }

 private:
  friend struct FigureRenderer;  // plot_draw.cpp
  int width_, height_, rows_, cols_;
  double label_px_, title_px_;
  std::string title_;
  std::vector<Axes> axes_;
};

// The size of a one-line text in the figures' font (DejaVu Sans) at `size_px`: its advance
// width, the font's line height, and how many of its characters the font has no glyph for
// (they would show as boxes).
struct TextMetrics {
  double width = 0, height = 0;
  int missing_glyphs = 0;
};
TextMetrics measure_text(std::string_view utf8, double size_px);
// The font family the figures' text is drawn in ("DejaVu Sans" when fonts-dejavu-core is
// installed; fontconfig's closest match otherwise).
std::string font_family();

// Tick positions a human would choose: steps of 1, 2 or 5 times a power of ten, about `target`
// of them inside [lo, hi]. Exposed for tests.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);
// Label text for a tick value given the tick step (no spurious digits: 0.1 not 0.10000000001).
std::string tick_label(double value, double step);

}  // namespace otsimu::plot
