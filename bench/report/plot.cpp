#include "bench/report/plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <utility>

#include "bench/report/plot_detail.hpp"

namespace otsimu::plot {

namespace {

constexpr Color kSpanGrey = Color::rgb(0x888888);
constexpr Color kRefGrey = Color::rgb(0x555555);

std::string tidy_exponent(const std::string& s) {
  const std::size_t e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mant = s.substr(0, e), ex = s.substr(e + 1);
  bool neg = false;
  if (!ex.empty() && (ex[0] == '+' || ex[0] == '-')) {
    neg = ex[0] == '-';
    ex.erase(0, 1);
  }
  while (ex.size() > 1 && ex[0] == '0') ex.erase(0, 1);
  return mant + "e" + (neg ? "-" : "") + ex;
}

std::string format_fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 12), v);
  std::string s = buf;
  if (s == "-0" || s.find_first_not_of("-0.") == std::string::npos) s = s[0] == '-' ? s.substr(1) : s;
  return s;
}

// Label of a decade or 1-2-5 tick on a log axis: plain numbers from 0.001 to 10000, else (or
// with `powers`) powers of ten with a superscript exponent (10⁻⁵, 2×10⁶).
std::string log_label(double v, bool powers = false) {
  const int k = static_cast<int>(std::floor(std::log10(v) + 1e-9));
  if (!powers && k >= -3 && k <= 4) return format_fixed(v, std::max(0, -k));
  static constexpr std::array<const char*, 10> kSup = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
  std::string exponent = k < 0 ? "⁻" : "";
  for (const char d : std::to_string(std::abs(k))) exponent += kSup[static_cast<std::size_t>(d - '0')];
  const long m = std::lround(v / std::pow(10.0, k));
  return (m == 1 ? std::string() : std::to_string(m) + "×") + "10" + exponent;
}

void check_finite_limits(double lo, double hi, const char* which) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi)) {
    throw std::invalid_argument(std::string("plot: ") + which + " needs finite lo < hi, got [" +
                                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

}  // namespace

namespace detail {

bool AxisMap::valid(double v) const { return std::isfinite(v) && (!log || v > 0); }
double AxisMap::t(double v) const { return log ? std::log10(v) : v; }
double AxisMap::px(double v) const { return clamp_px(p_lo + (t(v) - lo) / (hi - lo) * (p_hi - p_lo)); }
bool AxisMap::within(double v) const {
  const double tol = 1e-9 * (hi - lo);
  return valid(v) && t(v) >= lo - tol && t(v) <= hi + tol;
}

std::vector<Tick> linear_ticks(double lo, double hi, int target) {
  std::vector<Tick> out;
  const std::vector<double> vs = nice_ticks(lo, hi, target);
  const double step = vs.size() >= 2 ? vs[1] - vs[0] : std::max(std::abs(hi - lo), 1e-300);
  for (double v : vs) {
    // Drawn with a real minus sign (U+2212), as wide as the digits, not a hyphen.
    std::string label;
    for (const char c : tick_label(v, step)) label += c == '-' ? std::string("−") : std::string(1, c);
    out.push_back({v, label, true});
  }
  return out;
}

namespace {

// One style per log axis: powers of ten on every label when any labelled value needs one.
std::vector<Tick> one_label_style(std::vector<Tick> ticks) {
  const bool powers = std::any_of(ticks.begin(), ticks.end(), [](const Tick& t) {
    const double k = std::floor(std::log10(t.value) + 1e-9);
    return !t.label.empty() && (k < -3 || k > 4);
  });
  if (powers) {
    for (Tick& t : ticks)
      if (!t.label.empty()) t.label = log_label(t.value, true);
  }
  return ticks;
}

}  // namespace

// Ticks of a log axis whose limits are lo..hi in log10 units.
std::vector<Tick> log_ticks(double lo, double hi, int max_labels) {
  std::vector<Tick> out;
  const double eps = 1e-9;
  const int k0 = static_cast<int>(std::ceil(lo - eps)), k1 = static_cast<int>(std::floor(hi + eps));
  const int decades = k1 - k0 + 1;
  if (decades >= 2) {
    const int every = std::max(1, (decades + max_labels - 1) / std::max(1, max_labels));
    for (int k = k0; k <= k1; ++k) {
      const double v = std::pow(10.0, k);
      out.push_back({v, (k - k0) % every == 0 ? log_label(v) : "", true});
    }
    if (hi - lo <= 8.0) {
      for (int k = static_cast<int>(std::floor(lo)); k <= static_cast<int>(std::ceil(hi)); ++k) {
        for (int m = 2; m <= 9; ++m) {
          const double lv = std::log10(m) + k;
          // Two decades or less with room for labels: 2 and 5 are labelled too.
          const bool label = decades <= 2 && hi - lo <= 2.5 && max_labels >= 5 && (m == 2 || m == 5);
          if (lv >= lo - eps && lv <= hi + eps)
            out.push_back({std::pow(10.0, lv), label ? log_label(m * std::pow(10.0, k)) : "", false});
        }
      }
    }
    return one_label_style(std::move(out));
  }
  // Less than two decades: 1-2-5 ticks; with fewer than three of them inside, 1, 2, ..., 9 times
  // the powers of ten; with fewer than two of those, plain linear ticks in data units.
  for (const std::vector<double>& mantissas : {std::vector<double>{1, 2, 5}, std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9}}) {
    out.clear();
    for (int k = static_cast<int>(std::floor(lo)) - 1; k <= static_cast<int>(std::ceil(hi)); ++k) {
      for (const double m : mantissas) {
        const double lv = std::log10(m) + k;
        if (lv >= lo - eps && lv <= hi + eps) out.push_back({std::pow(10.0, lv), log_label(m * std::pow(10.0, k)), true});
      }
    }
    if (out.size() >= 3) return one_label_style(std::move(out));
  }
  if (out.size() >= 2) return one_label_style(std::move(out));
  return linear_ticks(std::pow(10.0, lo), std::pow(10.0, hi), 4);
}

// Limits in transformed units from the data (or the fixed limits), with a margin.
std::pair<double, double> auto_limits(const std::vector<double>& values, bool log,
                                      const std::optional<std::pair<double, double>>& fixed,
                                      double margin) {
  if (fixed) {
    if (log && fixed->first <= 0) {
      throw std::invalid_argument("plot: log axis limits must be > 0, got [" +
                                  std::to_string(fixed->first) + ", " +
                                  std::to_string(fixed->second) + "]");
    }
    return log ? std::pair{std::log10(fixed->first), std::log10(fixed->second)} : *fixed;
  }
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) {
    if (!std::isfinite(v) || (log && v <= 0)) continue;
    const double t = log ? std::log10(v) : v;
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  if (!(lo <= hi)) return {0.0, 1.0};
  if (lo == hi) {
    const double pad = log ? 0.5 : (lo == 0 ? 1.0 : std::abs(lo) * 0.1);
    return {lo - pad, hi + pad};
  }
  const double pad = (hi - lo) * margin;
  return {lo - pad, hi + pad};
}

}  // namespace detail

using detail::Series;

Color cycle_color(std::size_t i) {
  static constexpr std::array<std::uint32_t, 10> kTab10 = {
      0x1f77b4, 0xff7f0e, 0x2ca02c, 0xd62728, 0x9467bd,
      0x8c564b, 0xe377c2, 0x7f7f7f, 0xbcbd22, 0x17becf};
  return Color::rgb(kTab10[i % kTab10.size()]);
}

Color Image::at(int x, int y) const {
  if (x < 0 || y < 0 || x >= width || y >= height) {
    throw std::out_of_range("Image::at(" + std::to_string(x) + ", " + std::to_string(y) +
                            ") outside " + std::to_string(width) + "x" + std::to_string(height));
  }
  const std::size_t i = 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                             static_cast<std::size_t>(x));
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(std::isfinite(lo) && std::isfinite(hi))) return {};
  if (lo > hi) std::swap(lo, hi);
  if (lo == hi) return {lo};
  target = std::max(target, 1);
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10.0 * mag;
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * mag >= raw * (1 - 1e-9)) {
      step = m * mag;
      break;
    }
  }
  std::vector<double> out;
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first;; k += 1.0) {
    double v = k * step;
    if (v > hi + step * 1e-9) break;
    if (std::abs(v) < step * 1e-9) v = 0.0;  // no "-0" or "1e-17"
    out.push_back(v);
    if (out.size() > 1000) break;
  }
  return out;
}

std::string tick_label(double value, double step) {
  step = std::abs(step);
  if (!(step > 0) || !std::isfinite(step)) step = std::max(std::abs(value), 1.0);
  if (std::abs(value) < step * 1e-9) return "0";
  // step = m * 10^k with m in {1, 2, 5} (a 2.5 needs one more digit).
  int k = static_cast<int>(std::floor(std::log10(step) + 1e-9));
  const double m = step / std::pow(10.0, k);
  if (std::abs(m - std::round(m)) > 1e-6) --k;
  const double a = std::abs(value);
  if (a >= 1e6 || (step < 1e-4 && a < 1e-3)) {
    const int e = static_cast<int>(std::floor(std::log10(a) + 1e-12));
    const int sig = std::clamp(e - k + 1, 1, 15);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*e", sig - 1, value);
    return tidy_exponent(buf);
  }
  return format_fixed(value, std::max(0, -k));
}

// ---------------------------------------------------------------------------------------------
// Axes

Axes::Axes() : impl_(std::make_shared<Impl>()) {}

namespace {
void check_same_size(std::size_t a, std::size_t b, const char* what) {
  if (a != b) {
    throw std::invalid_argument(std::string("plot: ") + what + " have different lengths: " +
                                std::to_string(a) + " and " + std::to_string(b));
  }
}
}  // namespace

Axes& Axes::line(std::span<const double> xs, std::span<const double> ys, std::string label,
                 LineStyle style) {
  check_same_size(xs.size(), ys.size(), "line xs and ys");
  Series s{Series::Kind::kLine, {xs.begin(), xs.end()}, {ys.begin(), ys.end()}, {},
           std::move(label), impl_->take(style.color)};
  s.width = style.width_px;
  s.dash = style.dash;
  s.marker = style.marker;
  s.marker_size = style.marker_size_px;
  s.opacity = style.opacity;
  impl_->series.push_back(std::move(s));
  return *this;
}

Axes& Axes::scatter(std::span<const double> xs, std::span<const double> ys, std::string label,
                    ScatterStyle style) {
  check_same_size(xs.size(), ys.size(), "scatter xs and ys");
  Series s{Series::Kind::kScatter, {xs.begin(), xs.end()}, {ys.begin(), ys.end()}, {},
           std::move(label), impl_->take(style.color)};
  s.marker = style.marker == Marker::kNone ? Marker::kCircle : style.marker;
  s.marker_size = style.marker_size_px;
  s.opacity = style.opacity;
  impl_->series.push_back(std::move(s));
  return *this;
}

Axes& Axes::band(std::span<const double> xs, std::span<const double> lo,
                 std::span<const double> hi, std::string label, FillStyle style) {
  check_same_size(xs.size(), lo.size(), "band xs and lo");
  check_same_size(xs.size(), hi.size(), "band xs and hi");
  Series s{Series::Kind::kBand, {xs.begin(), xs.end()}, {lo.begin(), lo.end()},
           {hi.begin(), hi.end()}, std::move(label), impl_->take(style.color)};
  s.opacity = style.opacity;
  impl_->series.push_back(std::move(s));
  return *this;
}

Axes& Axes::vspan(double x0, double x1, std::string label, FillStyle style) {
  if (!(std::isfinite(x0) && std::isfinite(x1))) {
    throw std::invalid_argument("plot: vspan needs finite ends, got [" + std::to_string(x0) +
                                ", " + std::to_string(x1) + "]");
  }
  Series s{Series::Kind::kSpan, {std::min(x0, x1), std::max(x0, x1)}, {}, {}, std::move(label),
           style.color.value_or(kSpanGrey)};
  s.opacity = style.opacity;
  impl_->series.push_back(std::move(s));
  return *this;
}

Axes& Axes::hline(double y, std::string label, LineStyle style) {
  Series s{Series::Kind::kHLine, {}, {y}, {}, std::move(label), style.color.value_or(kRefGrey)};
  s.width = style.width_px;
  s.dash = style.dash;
  s.opacity = style.opacity;
  impl_->series.push_back(std::move(s));
  return *this;
}

Axes& Axes::vline(double x, std::string label, LineStyle style) {
  Series s{Series::Kind::kVLine, {x}, {}, {}, std::move(label), style.color.value_or(kRefGrey)};
  s.width = style.width_px;
  s.dash = style.dash;
  s.opacity = style.opacity;
  impl_->series.push_back(std::move(s));
  return *this;
}

Axes& Axes::title(std::string text) {
  impl_->title = std::move(text);
  return *this;
}
Axes& Axes::xlabel(std::string text) {
  impl_->xlabel = std::move(text);
  return *this;
}
Axes& Axes::ylabel(std::string text) {
  impl_->ylabel = std::move(text);
  return *this;
}
Axes& Axes::xlim(double lo, double hi) {
  check_finite_limits(lo, hi, "xlim");
  impl_->xlim = {lo, hi};
  return *this;
}
Axes& Axes::ylim(double lo, double hi) {
  check_finite_limits(lo, hi, "ylim");
  impl_->ylim = {lo, hi};
  return *this;
}
Axes& Axes::log_x(bool on) {
  impl_->log_x = on;
  return *this;
}
Axes& Axes::log_y(bool on) {
  impl_->log_y = on;
  return *this;
}
Axes& Axes::aspect_equal(bool on) {
  impl_->equal_aspect = on;
  return *this;
}
Axes& Axes::grid(bool on) {
  impl_->grid = on;
  return *this;
}
Axes& Axes::legend(LegendPos pos) {
  impl_->legend = pos;
  return *this;
}

// ---------------------------------------------------------------------------------------------
// Figure

Figure::Figure(int width_px, int height_px, int rows, int cols)
    : width_(width_px), height_(height_px), rows_(rows), cols_(cols) {
  if (rows < 1 || cols < 1 || width_px > 16384 || height_px > 16384 || width_px / std::max(cols, 1) < 64 ||
      height_px / std::max(rows, 1) < 64) {
    throw std::invalid_argument("plot::Figure: need rows, cols >= 1, at most 16384 px and >= 64 px "
                                "per panel; got " + std::to_string(width_px) + "x" +
                                std::to_string(height_px) + " px with " + std::to_string(rows) +
                                "x" + std::to_string(cols) + " panels");
  }
  label_px_ = width_px / cols >= 600 ? 17.0 : 13.0;
  title_px_ = width_px / cols >= 600 ? 21.0 : 16.0;
  for (int i = 0; i < rows * cols; ++i) axes_.push_back(Axes());
}

Figure& Figure::title(std::string text) {
  title_ = std::move(text);
  return *this;
}

Axes& Figure::axes(int row, int col) {
  if (row < 0 || col < 0 || row >= rows_ || col >= cols_) {
    throw std::out_of_range("plot::Figure::axes(" + std::to_string(row) + ", " +
                            std::to_string(col) + ") outside a " + std::to_string(rows_) + "x" +
                            std::to_string(cols_) + " grid");
  }
  return axes_[static_cast<std::size_t>(row * cols_ + col)];
}

Figure& Figure::font_size(double labels_px, double titles_px) {
  if (!(labels_px >= 4 && titles_px >= 4 && labels_px <= 200 && titles_px <= 200)) {
    throw std::invalid_argument("plot::Figure::font_size: sizes must be in [4, 200] px, got " +
                                std::to_string(labels_px) + " and " + std::to_string(titles_px));
  }
  label_px_ = labels_px;
  title_px_ = titles_px;
  return *this;
}

FigureFormat parse_figure_format(std::string_view name) {
  if (name == "png") return FigureFormat::kPng;
  if (name == "pdf") return FigureFormat::kPdf;
  if (name == "svg") return FigureFormat::kSvg;
  throw std::invalid_argument("plot: figure format must be png, pdf or svg, got '" + std::string(name) + "'");
}

std::string figure_extension(FigureFormat format) {
  switch (format) {
    case FigureFormat::kPng:
      return ".png";
    case FigureFormat::kPdf:
      return ".pdf";
    case FigureFormat::kSvg:
      return ".svg";
  }
  return ".png";
}

}  // namespace otsimu::plot
