#include "bench/report/plot.hpp"

#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "bench/report/font5x7.hpp"

namespace otsimu::plot {

namespace {

constexpr Color kWhite{255, 255, 255};
constexpr Color kText = Color::rgb(0x222222);
constexpr Color kFrame = Color::rgb(0x333333);
constexpr Color kGrid = Color::rgb(0xdddddd);
constexpr Color kMinorGrid = Color::rgb(0xefefef);
constexpr Color kSpanGrey = Color::rgb(0x888888);
constexpr Color kRefGrey = Color::rgb(0x555555);
constexpr Color kLegendEdge = Color::rgb(0xaaaaaa);

constexpr double kPixelClamp = 1e7;  // pixel coordinates are clamped to +-this (huge data)

struct Pt {
  double x, y;
};

// Integer pixel rectangle [x0, x1) x [y0, y1).
struct Box {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int w() const { return x1 - x0; }
  int h() const { return y1 - y0; }
};

double clamp_px(double v) { return std::clamp(v, -kPixelClamp, kPixelClamp); }

// UTF-8 to code points; malformed bytes become '?'.
std::vector<char32_t> decode_utf8(std::string_view s) {
  std::vector<char32_t> out;
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    int extra = 0;
    char32_t cp = 0;
    if (c < 0x80) {
      cp = c;
    } else if ((c & 0xE0) == 0xC0) {
      cp = c & 0x1F;
      extra = 1;
    } else if ((c & 0xF0) == 0xE0) {
      cp = c & 0x0F;
      extra = 2;
    } else if ((c & 0xF8) == 0xF0) {
      cp = c & 0x07;
      extra = 3;
    } else {
      out.push_back(U'?');
      ++i;
      continue;
    }
    bool ok = i + static_cast<std::size_t>(extra) < s.size();
    for (int k = 1; ok && k <= extra; ++k) {
      const auto cc = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
      ok = (cc & 0xC0) == 0x80;
      cp = (cp << 6) | (cc & 0x3F);
    }
    out.push_back(ok ? cp : U'?');
    i += ok ? static_cast<std::size_t>(extra) + 1 : 1;
  }
  return out;
}

int text_width(std::string_view s, int scale) {
  const auto n = static_cast<int>(decode_utf8(s).size());
  return n == 0 ? 0 : (n * font5x7::kAdvance - 1) * scale;
}
int text_height(int scale) { return font5x7::kGlyphHeight * scale; }

// A float RGB canvas plus one coverage mask. Shapes of one series are rasterised into the mask
// with max() (so overlapping pieces of one polyline do not darken each other) and the mask is
// then composited once with the series' colour and opacity.
class Raster {
 public:
  Raster(int w, int h, Color bg) : w_(w), h_(h), rgb_(3 * static_cast<std::size_t>(w * h)),
                                   mask_(static_cast<std::size_t>(w * h), 0.0f) {
    for (std::size_t i = 0; i < rgb_.size(); i += 3) {
      rgb_[i] = bg.r / 255.0f;
      rgb_[i + 1] = bg.g / 255.0f;
      rgb_[i + 2] = bg.b / 255.0f;
    }
    reset_dirty();
  }

  int width() const { return w_; }
  int height() const { return h_; }

  void cover(int x, int y, float c) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_ || c <= 0.0f) return;
    float& m = mask_[static_cast<std::size_t>(y * w_ + x)];
    m = std::max(m, std::min(c, 1.0f));
    dx0_ = std::min(dx0_, x);
    dy0_ = std::min(dy0_, y);
    dx1_ = std::max(dx1_, x + 1);
    dy1_ = std::max(dy1_, y + 1);
  }

  // A line segment of the given width with round caps, antialiased by distance to the segment.
  void stroke(Pt a, Pt b, double width) {
    const double r = std::max(width, 0.5) / 2.0;
    const double reach = r + 1.0;
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double len2 = dx * dx + dy * dy;
    const double len = std::sqrt(len2);
    const double ux = len > 0 ? dx / len : 1.0, uy = len > 0 ? dy / len : 0.0;
    const int ymin = std::max(0, static_cast<int>(std::floor(std::min(a.y, b.y) - reach)));
    const int ymax = std::min(h_ - 1, static_cast<int>(std::ceil(std::max(a.y, b.y) + reach)));
    const double xlo_all = std::min(a.x, b.x) - reach, xhi_all = std::max(a.x, b.x) + reach;
    for (int py = ymin; py <= ymax; ++py) {
      const double cy = py + 0.5;
      double xlo = xlo_all, xhi = xhi_all;
      // Within the strip |cross(p - a, u)| <= reach the row is an interval in x.
      if (std::abs(uy) > 1e-9) {
        const double base = a.x + (cy - a.y) * ux / uy;
        const double half = reach / std::abs(uy);
        xlo = std::max(xlo, base - half);
        xhi = std::min(xhi, base + half);
      }
      const int x0 = std::max(0, static_cast<int>(std::floor(xlo)));
      const int x1 = std::min(w_ - 1, static_cast<int>(std::ceil(xhi)));
      for (int px = x0; px <= x1; ++px) {
        const double cx = px + 0.5;
        double t = len2 > 0 ? ((cx - a.x) * dx + (cy - a.y) * dy) / len2 : 0.0;
        t = std::clamp(t, 0.0, 1.0);
        const double ex = a.x + t * dx - cx, ey = a.y + t * dy - cy;
        const double d = std::sqrt(ex * ex + ey * ey);
        cover(px, py, static_cast<float>(std::clamp(r + 0.5 - d, 0.0, 1.0)));
      }
    }
  }

  void disc(Pt c, double radius) { stroke(c, c, 2.0 * radius); }

  // Axis-aligned rectangle with fractional (antialiased) edges.
  void rect(double x0, double y0, double x1, double y1) {
    if (x0 > x1) std::swap(x0, x1);
    if (y0 > y1) std::swap(y0, y1);
    x0 = std::max(x0, 0.0);
    y0 = std::max(y0, 0.0);
    x1 = std::min(x1, static_cast<double>(w_));
    y1 = std::min(y1, static_cast<double>(h_));
    if (x0 >= x1 || y0 >= y1) return;
    for (int py = static_cast<int>(std::floor(y0)); py < static_cast<int>(std::ceil(y1)); ++py) {
      const double cy = std::min(y1, py + 1.0) - std::max(y0, static_cast<double>(py));
      for (int px = static_cast<int>(std::floor(x0)); px < static_cast<int>(std::ceil(x1)); ++px) {
        const double cx = std::min(x1, px + 1.0) - std::max(x0, static_cast<double>(px));
        cover(px, py, static_cast<float>(cx * cy));
      }
    }
  }

  // Polygon fill, even-odd rule, antialiased with 4 sub-scanlines per row and exact horizontal
  // coverage of span ends.
  void polygon(const std::vector<Pt>& pts) {
    if (pts.size() < 3) return;
    struct Edge {
      double ymin, ymax, x_at_ymin, slope;  // slope = dx/dy
    };
    std::vector<Edge> edges;
    double ylo = 1e300, yhi = -1e300;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      Pt p = pts[i], q = pts[(i + 1) % pts.size()];
      p = {clamp_px(p.x), clamp_px(p.y)};
      q = {clamp_px(q.x), clamp_px(q.y)};
      if (p.y == q.y) continue;
      if (p.y > q.y) std::swap(p, q);
      edges.push_back({p.y, q.y, p.x, (q.x - p.x) / (q.y - p.y)});
      ylo = std::min(ylo, p.y);
      yhi = std::max(yhi, q.y);
    }
    if (edges.empty()) return;
    std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.ymin < b.ymin; });
    const int row0 = std::max(0, static_cast<int>(std::floor(ylo)));
    const int row1 = std::min(h_ - 1, static_cast<int>(std::ceil(yhi)));
    std::vector<float> acc(static_cast<std::size_t>(w_), 0.0f);
    std::vector<const Edge*> active;
    std::vector<double> xs;
    std::size_t next = 0;
    constexpr int kSub = 4;
    for (int py = row0; py <= row1; ++py) {
      int acc_lo = w_, acc_hi = -1;
      for (int s = 0; s < kSub; ++s) {
        const double y = py + (s + 0.5) / kSub;
        while (next < edges.size() && edges[next].ymin <= y) active.push_back(&edges[next++]);
        active.erase(std::remove_if(active.begin(), active.end(),
                                    [&](const Edge* e) { return e->ymax <= y; }),
                     active.end());
        xs.clear();
        for (const Edge* e : active) {
          if (e->ymin <= y) xs.push_back(e->x_at_ymin + (y - e->ymin) * e->slope);
        }
        std::sort(xs.begin(), xs.end());
        for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
          const double xa = std::max(xs[k], 0.0), xb = std::min(xs[k + 1], static_cast<double>(w_));
          if (xa >= xb) continue;
          const int ia = static_cast<int>(std::floor(xa)), ib = static_cast<int>(std::ceil(xb)) - 1;
          for (int px = ia; px <= ib; ++px) {
            const double c = std::min(xb, px + 1.0) - std::max(xa, static_cast<double>(px));
            acc[static_cast<std::size_t>(px)] += static_cast<float>(c / kSub);
          }
          acc_lo = std::min(acc_lo, ia);
          acc_hi = std::max(acc_hi, ib);
        }
      }
      for (int px = std::max(acc_lo, 0); px <= acc_hi; ++px) {
        cover(px, py, acc[static_cast<std::size_t>(px)]);
        acc[static_cast<std::size_t>(px)] = 0.0f;
      }
    }
  }

  // Blends the mask into the canvas inside `clip` and clears it.
  void composite(Color c, double opacity, const Box& clip) {
    const float a = static_cast<float>(std::clamp(opacity, 0.0, 1.0));
    const float cr = c.r / 255.0f, cg = c.g / 255.0f, cb = c.b / 255.0f;
    for (int y = dy0_; y < dy1_; ++y) {
      for (int x = dx0_; x < dx1_; ++x) {
        float& m = mask_[static_cast<std::size_t>(y * w_ + x)];
        if (m > 0.0f && x >= clip.x0 && x < clip.x1 && y >= clip.y0 && y < clip.y1) {
          const float k = m * a;
          float* p = &rgb_[3 * static_cast<std::size_t>(y * w_ + x)];
          p[0] += (cr - p[0]) * k;
          p[1] += (cg - p[1]) * k;
          p[2] += (cb - p[2]) * k;
        }
        m = 0.0f;
      }
    }
    reset_dirty();
  }

  // Solid pixel rectangle (no mask), for frames, ticks and text.
  void fill(int x0, int y0, int x1, int y1, Color c) {
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    x1 = std::min(x1, w_);
    y1 = std::min(y1, h_);
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        float* p = &rgb_[3 * static_cast<std::size_t>(y * w_ + x)];
        p[0] = c.r / 255.0f;
        p[1] = c.g / 255.0f;
        p[2] = c.b / 255.0f;
      }
    }
  }

  // Bitmap text with its top-left corner at (x, y); `vertical` draws it rotated 90 degrees
  // counter-clockwise (reading bottom to top) with (x, y) its bottom-left corner.
  void text(int x, int y, std::string_view s, int scale, Color c, bool vertical = false) {
    int pen = 0;
    for (const char32_t cp : decode_utf8(s)) {
      const font5x7::Glyph& g = font5x7::glyph(cp);
      for (int row = 0; row < font5x7::kGlyphHeight; ++row) {
        for (int col = 0; col < font5x7::kGlyphWidth; ++col) {
          if (((g[static_cast<std::size_t>(row)] >> (4 - col)) & 1) == 0) continue;
          const int u = (pen + col) * scale, v = row * scale;
          if (vertical) {
            fill(x + v, y - u - scale, x + v + scale, y - u, c);
          } else {
            fill(x + u, y + v, x + u + scale, y + v + scale, c);
          }
        }
      }
      pen += font5x7::kAdvance;
    }
  }

  Image image() const {
    Image img;
    img.width = w_;
    img.height = h_;
    img.rgb.resize(rgb_.size());
    for (std::size_t i = 0; i < rgb_.size(); ++i) {
      img.rgb[i] = static_cast<std::uint8_t>(std::lround(std::clamp(rgb_[i], 0.0f, 1.0f) * 255.0f));
    }
    return img;
  }

 private:
  void reset_dirty() {
    dx0_ = w_;
    dy0_ = h_;
    dx1_ = 0;
    dy1_ = 0;
  }

  int w_, h_;
  std::vector<float> rgb_;
  std::vector<float> mask_;
  int dx0_ = 0, dy0_ = 0, dx1_ = 0, dy1_ = 0;
};

// Liang-Barsky: clips segment a-b to the rectangle; false if nothing is left.
bool clip_segment(Pt& a, Pt& b, double x0, double y0, double x1, double y1) {
  double t0 = 0.0, t1 = 1.0;
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a.x - x0, x1 - a.x, a.y - y0, y1 - a.y};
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

// Strokes a polyline with a dash pattern; the phase carries across vertices.
void stroke_polyline(Raster& r, const std::vector<Pt>& pts, double width, Dash dash,
                     const Box& clip) {
  const double m = width + 2.0;
  double on = 0.0, off = 0.0;
  if (dash == Dash::kDashed) {
    on = std::max(6.0, 4.0 * width);
    off = std::max(4.0, 2.5 * width);
  } else if (dash == Dash::kDotted) {
    on = 0.01;
    off = std::max(3.0, 2.0 * width);
  }
  // Dash state carried across vertices: whether the pen is down and how much of the current
  // dash or gap is left. Each step advances by a whole dash or gap, so the loop terminates.
  bool pen_down = true;
  double left = on;
  auto dash_segment = [&](Pt a, Pt b) {
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    if (length <= 0) return;
    const double ux = (b.x - a.x) / length, uy = (b.y - a.y) / length;
    auto at = [&](double s) { return Pt{a.x + ux * s, a.y + uy * s}; };
    double s = 0.0;
    for (;;) {
      const double rest = length - s;
      if (rest <= left) {
        if (pen_down) r.stroke(at(s), b, width);
        left -= rest;
        return;
      }
      if (pen_down) r.stroke(at(s), at(s + left), width);
      s += left;
      pen_down = !pen_down;
      left = pen_down ? on : off;
    }
  };
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    Pt a = pts[i], b = pts[i + 1];
    const double full = std::hypot(b.x - a.x, b.y - a.y);
    if (!clip_segment(a, b, clip.x0 - m, clip.y0 - m, clip.x1 + m, clip.y1 + m)) {
      // Invisible: keep the phase without walking a possibly huge length dash by dash.
      if (dash != Dash::kSolid && full > 0) {
        const double period = on + off;
        double into = (pen_down ? on - left : on + off - left) + std::fmod(full, period);
        into = std::fmod(into, period);
        pen_down = into < on;
        left = pen_down ? on - into : period - into;
      }
      continue;
    }
    if (dash == Dash::kSolid) {
      r.stroke(a, b, width);
      continue;
    }
    dash_segment(a, b);
  }
}

void draw_marker(Raster& r, Marker marker, Pt c, double size) {
  const double h = size / 2.0;
  switch (marker) {
    case Marker::kNone:
      break;
    case Marker::kCircle:
      r.disc(c, h);
      break;
    case Marker::kSquare:
      r.rect(c.x - h * 0.85, c.y - h * 0.85, c.x + h * 0.85, c.y + h * 0.85);
      break;
    case Marker::kTriangle:
      r.polygon({{c.x, c.y - h * 1.1}, {c.x + h, c.y + h * 0.75}, {c.x - h, c.y + h * 0.75}});
      break;
    case Marker::kDiamond:
      r.polygon({{c.x, c.y - h * 1.15}, {c.x + h * 0.85, c.y}, {c.x, c.y + h * 1.15},
                 {c.x - h * 0.85, c.y}});
      break;
    case Marker::kCross: {
      const double w = std::max(1.5, size / 5.0), k = h * 0.8;
      r.stroke({c.x - k, c.y - k}, {c.x + k, c.y + k}, w);
      r.stroke({c.x - k, c.y + k}, {c.x + k, c.y - k}, w);
      break;
    }
    case Marker::kPlus: {
      const double w = std::max(1.5, size / 5.0);
      r.stroke({c.x - h, c.y}, {c.x + h, c.y}, w);
      r.stroke({c.x, c.y - h}, {c.x, c.y + h}, w);
      break;
    }
  }
}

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

// Label of a decade or 1-2-5 tick on a log axis.
std::string log_label(double v) {
  const int k = static_cast<int>(std::floor(std::log10(v) + 1e-9));
  if (k >= -3 && k <= 4) return format_fixed(v, std::max(0, -k));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.0e", v);
  return tidy_exponent(buf);
}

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
  bool valid(double v) const { return std::isfinite(v) && (!log || v > 0); }
  double t(double v) const { return log ? std::log10(v) : v; }
  double px(double v) const { return clamp_px(p_lo + (t(v) - lo) / (hi - lo) * (p_hi - p_lo)); }
};

std::vector<Tick> linear_ticks(double lo, double hi, int target) {
  std::vector<Tick> out;
  const std::vector<double> vs = nice_ticks(lo, hi, target);
  const double step = vs.size() >= 2 ? vs[1] - vs[0] : std::max(std::abs(hi - lo), 1e-300);
  for (double v : vs) out.push_back({v, tick_label(v, step), true});
  return out;
}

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
          if (lv >= lo - eps && lv <= hi + eps) out.push_back({std::pow(10.0, lv), "", false});
        }
      }
    }
    return out;
  }
  // Less than two decades: 1-2-5 ticks, else plain linear ticks in data units.
  for (int k = static_cast<int>(std::floor(lo)) - 1; k <= static_cast<int>(std::ceil(hi)); ++k) {
    for (const double m : {1.0, 2.0, 5.0}) {
      const double lv = std::log10(m) + k;
      if (lv >= lo - eps && lv <= hi + eps) out.push_back({std::pow(10.0, lv), log_label(m * std::pow(10.0, k)), true});
    }
  }
  if (out.size() >= 2) return out;
  return linear_ticks(std::pow(10.0, lo), std::pow(10.0, hi), 4);
}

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

void check_finite_limits(double lo, double hi, const char* which) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi)) {
    throw std::invalid_argument(std::string("plot: ") + which + " needs finite lo < hi, got [" +
                                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

std::atomic<unsigned> g_unique{0};

}  // namespace

// ---------------------------------------------------------------------------------------------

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

struct Axes::Impl {
  std::vector<Series> series;
  std::string title, xlabel, ylabel;
  std::optional<std::pair<double, double>> xlim, ylim;
  bool log_x = false, log_y = false, grid = true, equal_aspect = false;
  LegendPos legend = LegendPos::kBest;
  std::size_t next_color = 0;

  Color take(const std::optional<Color>& c) { return c ? *c : cycle_color(next_color++); }

  void render(Raster& r, const Box& cell, int ls, int ts) const;
};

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

namespace {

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

}  // namespace

void Axes::Impl::render(Raster& r, const Box& cell, int ls, int ts) const {
  const int cw = font5x7::kAdvance * ls, ch = text_height(ls), tch = text_height(ts);
  constexpr int kTickLen = 5;

  // Limits. Time series (plain lines, bands) fill the x range exactly; scatter plots and lines
  // with markers get a margin so that the end markers are not cut in half.
  std::vector<double> xs, ys;
  bool x_tight = false, x_margin = false;
  for (const Series& s : series) {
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
  auto [xlo, xhi] = auto_limits(xs, log_x, xlim, x_tight && !x_margin ? 0.0 : 0.05);
  auto [ylo, yhi] = auto_limits(ys, log_y, ylim, 0.05);

  // Layout: the y tick labels set the left margin, the x tick labels how many x ticks fit.
  const int top = cell.y0 + (title.empty() ? 12 : tch + 16);
  const int bottom = cell.y1 - (kTickLen + 6 + ch + (xlabel.empty() ? 0 : 10 + ch) + 10);
  std::vector<Tick> xt, yt;
  Box plot;
  auto layout = [&] {
    const int plot_h = std::max(10, bottom - top);
    const int ytarget = std::max(2, plot_h / (ch * 3 + 16));
    yt = log_y ? log_ticks(ylo, yhi, ytarget + 2) : linear_ticks(ylo, yhi, ytarget);
    int ylab_w = 0;
    for (const Tick& t : yt) ylab_w = std::max(ylab_w, text_width(t.label, ls));
    const int left = cell.x0 + 8 + (ylabel.empty() ? 0 : ch + 10) + ylab_w + 6 + kTickLen;
    int right = cell.x1 - 16;
    for (int target = std::max(2, (right - left) / (cw * 7)); target >= 1; --target) {
      xt = log_x ? log_ticks(xlo, xhi, target + 1) : linear_ticks(xlo, xhi, target);
      int labels = 0, widest = 0;
      for (const Tick& t : xt) {
        if (t.label.empty()) continue;
        ++labels;
        widest = std::max(widest, text_width(t.label, ls));
      }
      if (labels * (widest + 3 * cw) <= right - left || target == 1) {
        // The last label is centred on the right edge: keep it inside the cell.
        right = std::min(right, cell.x1 - widest / 2 - 4);
        break;
      }
    }
    plot = {left, top, std::max(left + 10, right), std::max(top + 10, bottom)};
  };
  layout();
  if (equal_aspect && !log_x && !log_y) {
    // Widen one range so that a data unit has the same length in x and y, then lay out again
    // (the tick labels may change the plot width slightly; a second pass settles it).
    for (int pass = 0; pass < 2; ++pass) {
      const double sx = (xhi - xlo) / plot.w(), sy = (yhi - ylo) / plot.h();
      if (sx > sy) {
        const double c = (ylo + yhi) / 2, half = sx * plot.h() / 2;
        ylo = c - half;
        yhi = c + half;
      } else {
        const double c = (xlo + xhi) / 2, half = sy * plot.w() / 2;
        xlo = c - half;
        xhi = c + half;
      }
      layout();
    }
  }
  AxisMap ax{xlo, xhi, log_x, static_cast<double>(plot.x0), static_cast<double>(plot.x1)};
  AxisMap ay{ylo, yhi, log_y, static_cast<double>(plot.y1), static_cast<double>(plot.y0)};
  auto within = [](const AxisMap& m, double v) {
    const double tol = 1e-9 * (m.hi - m.lo);
    return m.valid(v) && m.t(v) >= m.lo - tol && m.t(v) <= m.hi + tol;
  };
  auto in_x = [&](double v) { return within(ax, v); };
  auto in_y = [&](double v) { return within(ay, v); };

  // Spans lie under everything, then the grid, then the series in the order they were added.
  for (const Series& s : series) {
    if (s.kind != Series::Kind::kSpan || !ax.valid(s.x[0]) || !ax.valid(s.x[1])) continue;
    r.rect(ax.px(s.x[0]), plot.y0, ax.px(s.x[1]), plot.y1);
    r.composite(s.color, s.opacity, plot);
  }
  if (grid) {
    for (const Tick& t : xt) {
      if (!in_x(t.value)) continue;
      const int px = static_cast<int>(std::floor(ax.px(t.value)));
      r.fill(px, plot.y0, px + 1, plot.y1, t.major ? kGrid : kMinorGrid);
    }
    for (const Tick& t : yt) {
      if (!in_y(t.value)) continue;
      const int py = static_cast<int>(std::floor(ay.px(t.value)));
      r.fill(plot.x0, py, plot.x1, py + 1, t.major ? kGrid : kMinorGrid);
    }
  }
  for (const Series& s : series) {
    switch (s.kind) {
      case Series::Kind::kSpan:
        break;
      case Series::Kind::kLine: {
        std::vector<Pt> run;
        auto flush = [&] {
          stroke_polyline(r, run, s.width, s.dash, plot);
          run.clear();
        };
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (ax.valid(s.x[i]) && ay.valid(s.y[i])) {
            run.push_back({ax.px(s.x[i]), ay.px(s.y[i])});
            if (s.marker != Marker::kNone) draw_marker(r, s.marker, run.back(), s.marker_size);
          } else {
            flush();
          }
        }
        flush();
        r.composite(s.color, s.opacity, plot);
        break;
      }
      case Series::Kind::kScatter:
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (ax.valid(s.x[i]) && ay.valid(s.y[i])) {
            draw_marker(r, s.marker, {ax.px(s.x[i]), ay.px(s.y[i])}, s.marker_size);
          }
        }
        r.composite(s.color, s.opacity, plot);
        break;
      case Series::Kind::kBand: {
        std::vector<std::size_t> run;
        auto flush = [&] {
          if (run.size() >= 2) {
            std::vector<Pt> poly;
            for (std::size_t i : run) poly.push_back({ax.px(s.x[i]), ay.px(s.y2[i])});
            for (auto it = run.rbegin(); it != run.rend(); ++it) {
              poly.push_back({ax.px(s.x[*it]), ay.px(s.y[*it])});
            }
            r.polygon(poly);
          }
          run.clear();
        };
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (ax.valid(s.x[i]) && ay.valid(s.y[i]) && ay.valid(s.y2[i])) {
            run.push_back(i);
          } else {
            flush();
          }
        }
        flush();
        r.composite(s.color, s.opacity, plot);
        break;
      }
      case Series::Kind::kHLine:
        if (ay.valid(s.y[0])) {
          const double py = ay.px(s.y[0]);
          stroke_polyline(r, {{static_cast<double>(plot.x0), py}, {static_cast<double>(plot.x1), py}},
                          s.width, s.dash, plot);
          r.composite(s.color, s.opacity, plot);
        }
        break;
      case Series::Kind::kVLine:
        if (ax.valid(s.x[0])) {
          const double px = ax.px(s.x[0]);
          stroke_polyline(r, {{px, static_cast<double>(plot.y1)}, {px, static_cast<double>(plot.y0)}},
                          s.width, s.dash, plot);
          r.composite(s.color, s.opacity, plot);
        }
        break;
    }
  }

  // Frame, ticks, labels.
  r.fill(plot.x0 - 1, plot.y0 - 1, plot.x1 + 1, plot.y0, kFrame);
  r.fill(plot.x0 - 1, plot.y1, plot.x1 + 1, plot.y1 + 1, kFrame);
  r.fill(plot.x0 - 1, plot.y0 - 1, plot.x0, plot.y1 + 1, kFrame);
  r.fill(plot.x1, plot.y0 - 1, plot.x1 + 1, plot.y1 + 1, kFrame);
  for (const Tick& t : xt) {
    if (!in_x(t.value)) continue;
    const int px = static_cast<int>(std::floor(ax.px(t.value)));
    const int len = t.major ? kTickLen : kTickLen / 2 + 1;
    r.fill(px, plot.y1 + 1, px + 1, plot.y1 + 1 + len, kFrame);
    if (!t.label.empty()) {
      r.text(px - text_width(t.label, ls) / 2, plot.y1 + 1 + kTickLen + 5, t.label, ls, kText);
    }
  }
  for (const Tick& t : yt) {
    if (!in_y(t.value)) continue;
    const int py = static_cast<int>(std::floor(ay.px(t.value)));
    const int len = t.major ? kTickLen : kTickLen / 2 + 1;
    r.fill(plot.x0 - 1 - len, py, plot.x0 - 1, py + 1, kFrame);
    if (!t.label.empty()) {
      r.text(plot.x0 - 1 - kTickLen - 5 - text_width(t.label, ls), py - ch / 2, t.label, ls, kText);
    }
  }
  if (!xlabel.empty()) {
    r.text((plot.x0 + plot.x1 - text_width(xlabel, ls)) / 2, plot.y1 + 1 + kTickLen + 5 + ch + 10,
           xlabel, ls, kText);
  }
  if (!ylabel.empty()) {
    r.text(cell.x0 + 8, (plot.y0 + plot.y1 + text_width(ylabel, ls)) / 2, ylabel, ls, kText, true);
  }
  if (!title.empty()) {
    r.text((plot.x0 + plot.x1 - text_width(title, ts)) / 2, cell.y0 + 8, title, ts, kText);
  }

  // Legend.
  std::vector<const Series*> entries;
  for (const Series& s : series) {
    if (!s.label.empty()) entries.push_back(&s);
  }
  if (legend == LegendPos::kNone || entries.empty()) return;
  const int swatch = 7 * cw / 2, row_h = std::max(ch, 10) + 8, pad = 8;
  int text_w = 0;
  for (const Series* s : entries) text_w = std::max(text_w, text_width(s->label, ls));
  const int lw = pad + swatch + cw + text_w + pad;
  const int lh = pad + static_cast<int>(entries.size()) * row_h - 8 + pad;
  auto corner = [&](LegendPos pos) {
    const bool at_left = pos == LegendPos::kUpperLeft || pos == LegendPos::kLowerLeft;
    const bool at_top = pos == LegendPos::kUpperLeft || pos == LegendPos::kUpperRight;
    return std::pair{at_left ? plot.x0 + 10 : plot.x1 - 10 - lw,
                     at_top ? plot.y0 + 10 : plot.y1 - 10 - lh};
  };
  LegendPos pos = legend;
  if (pos == LegendPos::kBest) {
    // The corner that hides the least data: count the points and line samples under each box.
    std::array<std::size_t, 4> hidden{};
    const std::array<LegendPos, 4> corners = {LegendPos::kUpperRight, LegendPos::kUpperLeft,
                                              LegendPos::kLowerRight, LegendPos::kLowerLeft};
    auto count = [&](Pt p) {
      for (std::size_t c = 0; c < corners.size(); ++c) {
        const auto [cx, cy] = corner(corners[c]);
        if (p.x >= cx && p.x <= cx + lw && p.y >= cy && p.y <= cy + lh) ++hidden[c];
      }
    };
    for (const Series& s : series) {
      if (s.kind == Series::Kind::kHLine && ay.valid(s.y[0])) {
        for (int x = plot.x0; x < plot.x1; x += 4) count({static_cast<double>(x), ay.px(s.y[0])});
      }
      if (s.kind != Series::Kind::kLine && s.kind != Series::Kind::kScatter &&
          s.kind != Series::Kind::kBand) {
        continue;
      }
      for (const std::vector<double>* yv : {&s.y, &s.y2}) {
        Pt prev{};
        bool have_prev = false;
        for (std::size_t i = 0; i < yv->size(); ++i) {
          if (!ax.valid(s.x[i]) || !ay.valid((*yv)[i])) {
            have_prev = false;
            continue;
          }
          const Pt p{ax.px(s.x[i]), ay.px((*yv)[i])};
          // Sample long line segments every few pixels so a line crossing a box counts.
          const double len = have_prev ? std::hypot(p.x - prev.x, p.y - prev.y) : 0.0;
          const int steps = s.kind == Series::Kind::kScatter
                                ? 1
                                : std::clamp(static_cast<int>(len / 4.0), 1, 256);
          for (int k = 1; k <= steps; ++k) {
            const double u = static_cast<double>(k) / steps;
            count(have_prev ? Pt{prev.x + u * (p.x - prev.x), prev.y + u * (p.y - prev.y)} : p);
          }
          prev = p;
          have_prev = true;
        }
      }
    }
    pos = corners[static_cast<std::size_t>(
        std::min_element(hidden.begin(), hidden.end()) - hidden.begin())];
  }
  const auto [lx, ly] = corner(pos);
  const Box all{0, 0, r.width(), r.height()};
  r.rect(lx, ly, lx + lw, ly + lh);
  r.composite(kWhite, 0.88, all);
  r.fill(lx, ly, lx + lw, ly + 1, kLegendEdge);
  r.fill(lx, ly + lh - 1, lx + lw, ly + lh, kLegendEdge);
  r.fill(lx, ly, lx + 1, ly + lh, kLegendEdge);
  r.fill(lx + lw - 1, ly, lx + lw, ly + lh, kLegendEdge);
  int y = ly + pad;
  for (const Series* s : entries) {
    const double cy = y + (row_h - 8) / 2.0;
    const double sx0 = lx + pad, sx1 = lx + pad + swatch;
    switch (s->kind) {
      case Series::Kind::kLine:
      case Series::Kind::kHLine:
      case Series::Kind::kVLine:
        stroke_polyline(r, {{sx0, cy}, {sx1, cy}}, s->width, s->dash, all);
        if (s->marker != Marker::kNone) draw_marker(r, s->marker, {(sx0 + sx1) / 2, cy}, s->marker_size);
        r.composite(s->color, s->opacity, all);
        break;
      case Series::Kind::kScatter:
        draw_marker(r, s->marker, {(sx0 + sx1) / 2, cy}, s->marker_size);
        r.composite(s->color, s->opacity, all);
        break;
      case Series::Kind::kBand:
      case Series::Kind::kSpan:
        r.rect(sx0, cy - ch / 2.0 - 1, sx1, cy + ch / 2.0 + 1);
        r.composite(s->color, std::max(s->opacity, 0.2), all);
        break;
    }
    r.text(lx + pad + swatch + cw, static_cast<int>(std::lround(cy - ch / 2.0)), s->label, ls,
           kText);
    y += row_h;
  }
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
  label_scale_ = width_px / cols >= 600 ? 2 : 1;
  title_scale_ = label_scale_ + 1;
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

Figure& Figure::font_scale(int labels, int titles) {
  if (labels < 1 || titles < 1 || labels > 8 || titles > 8) {
    throw std::invalid_argument("plot::Figure::font_scale: scales must be in [1, 8], got " +
                                std::to_string(labels) + " and " + std::to_string(titles));
  }
  label_scale_ = labels;
  title_scale_ = titles;
  return *this;
}

Image Figure::render() const {
  Raster r(width_, height_, kWhite);
  int top = 0;
  if (!title_.empty()) {
    const int th = text_height(title_scale_);
    r.text((width_ - text_width(title_, title_scale_)) / 2, 10, title_, title_scale_, kText);
    top = th + 22;
  }
  const int cell_w = width_ / cols_, cell_h = (height_ - top) / rows_;
  for (int i = 0; i < rows_ * cols_; ++i) {
    const int row = i / cols_, col = i % cols_;
    const Box cell{col * cell_w, top + row * cell_h, (col + 1) * cell_w, top + (row + 1) * cell_h};
    axes_[static_cast<std::size_t>(i)].impl_->render(r, cell, label_scale_, title_scale_);
  }
  return r.image();
}

void Figure::save_png(const std::filesystem::path& path) const { write_png(render(), path); }

void write_png(const Image& image, const std::filesystem::path& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != 3 * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height)) {
    throw std::invalid_argument("plot::write_png: image of " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + " px has " +
                                std::to_string(image.rgb.size()) + " bytes");
  }
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const std::filesystem::path tmp =
      dir / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
             std::to_string(g_unique.fetch_add(1)));
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) {
    throw std::runtime_error("cannot write '" + path.string() + "': " + std::strerror(errno));
  }
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  const int ok = png_image_write_to_stdio(&png, f, 0, image.rgb.data(), 0, nullptr);
  const std::string message = png.message;
  png_image_free(&png);
  const bool closed = std::fclose(f) == 0;
  std::error_code ec;
  if (!ok || !closed) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot write '" + path.string() + "': " +
                             (ok ? std::string(std::strerror(errno)) : "libpng: " + message));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignore;
    std::filesystem::remove(tmp, ignore);
    throw std::runtime_error("cannot write '" + path.string() + "': " + ec.message());
  }
}

}  // namespace otsimu::plot
