// Text of the figures: DejaVu Sans through cairo's text API (fontconfig finds the file), measured
// before anything is placed so that the layout leaves room for every string.
#include <cairo.h>
#include <fontconfig/fontconfig.h>

#include <cmath>
#include <memory>
#include <sstream>

#include "bench/report/plot_detail.hpp"

// Under LeakSanitizer: fontconfig keeps its configuration and pattern caches for the life of the
// process and never frees them (652 bytes in 7 blocks per process, all inside libfontconfig), and
// cairo 1.16's SVG backend loses 8 small blocks of its own on a run that writes SVG figures (PNG
// and PDF runs leak nothing: `otsimu bench tests/cli/data/sweep_small.yaml --figures F` under ASan).
// They are the libraries', not ours (every cairo object here is owned by a unique_ptr): suppressed
// by LSan's own hook, so every executable that draws text carries it and needs no environment.
#if defined(__SANITIZE_ADDRESS__)
#define OTSIMU_LSAN_HOOK 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OTSIMU_LSAN_HOOK 1
#endif
#endif
#ifdef OTSIMU_LSAN_HOOK
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig.so\nleak:libcairo.so\n"; }
#endif

namespace otsimu::plot {
namespace detail {

namespace {

constexpr const char* kFontFamily = "DejaVu Sans";

std::vector<std::string> words_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// Greedy wrap at spaces into lines no wider than max_width (a word wider than that is a line of
// its own, which then does not fit).
std::vector<std::string> wrap(cairo_t* cr, const std::string& text, double size_px, double max_width) {
  std::vector<std::string> lines;
  std::string cur;
  for (const std::string& w : words_of(text)) {
    const std::string joined = cur.empty() ? w : cur + " " + w;
    if (cur.empty() || text_width(cr, joined, size_px) <= max_width) {
      cur = joined;
    } else {
      lines.push_back(cur);
      cur = w;
    }
  }
  if (!cur.empty()) lines.push_back(cur);
  return lines;
}

TextBlock make_block(cairo_t* cr, std::vector<std::string> lines, double size_px) {
  TextBlock b;
  b.size_px = size_px;
  for (const std::string& l : lines) b.width = std::max(b.width, text_width(cr, l, size_px));
  b.height = line_height(cr, size_px) * static_cast<double>(lines.size());
  b.lines = std::move(lines);
  return b;
}

}  // namespace

void set_font(cairo_t* cr, double size_px) {
  cairo_select_font_face(cr, kFontFamily, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size_px);
  cairo_font_options_t* o = cairo_font_options_create();
  cairo_font_options_set_hint_metrics(o, CAIRO_HINT_METRICS_OFF);
  cairo_font_options_set_hint_style(o, CAIRO_HINT_STYLE_SLIGHT);
  cairo_font_options_set_antialias(o, CAIRO_ANTIALIAS_GRAY);
  cairo_set_font_options(cr, o);
  cairo_font_options_destroy(o);
}

double text_width(cairo_t* cr, std::string_view s, double size_px) {
  if (s.empty()) return 0.0;
  set_font(cr, size_px);
  const std::string z(s);
  cairo_text_extents_t e;
  cairo_text_extents(cr, z.c_str(), &e);
  return e.x_advance;
}

double line_height(cairo_t* cr, double size_px) {
  set_font(cr, size_px);
  cairo_font_extents_t e;
  cairo_font_extents(cr, &e);
  return e.ascent + e.descent;
}

double ascent(cairo_t* cr, double size_px) {
  set_font(cr, size_px);
  cairo_font_extents_t e;
  cairo_font_extents(cr, &e);
  return e.ascent;
}

TextBlock fit_text(cairo_t* cr, const std::string& text, double size_px, double max_width, int max_lines) {
  if (words_of(text).empty()) return {};
  max_width = std::max(max_width, 8.0);
  if (text_width(cr, text, size_px) <= max_width) return make_block(cr, {text}, size_px);
  // Wrapped at the given size, then smaller (down to 60 %), each time into at most max_lines.
  for (double size = size_px; size >= 0.6 * size_px; size *= 0.95) {
    std::vector<std::string> lines = wrap(cr, text, size, max_width);
    bool fits = static_cast<int>(lines.size()) <= max_lines;
    for (const std::string& l : lines) fits = fits && text_width(cr, l, size) <= max_width;
    if (fits) return make_block(cr, std::move(lines), size);
  }
  // Still too wide: the best wrap into max_lines lines at 60 %, shrunk until its widest line fits.
  const double size = 0.6 * size_px;
  std::vector<std::string> lines = wrap(cr, text, size, max_width);
  while (static_cast<int>(lines.size()) > std::max(max_lines, 1)) {
    // Too many lines: join the last two (the shrink below makes the result fit).
    lines[lines.size() - 2] += " " + lines.back();
    lines.pop_back();
  }
  double widest = 0;
  for (const std::string& l : lines) widest = std::max(widest, text_width(cr, l, size));
  return make_block(cr, std::move(lines), size * std::min(1.0, max_width / widest) * 0.999);
}

void set_color(cairo_t* cr, Color c, double alpha) {
  cairo_set_source_rgba(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0, alpha);
}

void draw_line(cairo_t* cr, const std::string& s, double size_px, double x, double cy, double align,
               std::vector<TextBox>* log) {
  if (s.empty()) return;
  const double w = text_width(cr, s, size_px), h = line_height(cr, size_px), a = ascent(cr, size_px);
  const double x0 = x - align * w, y0 = cy - h / 2;
  set_font(cr, size_px);
  cairo_move_to(cr, x0, y0 + a);
  cairo_show_text(cr, s.c_str());
  cairo_new_path(cr);
  if (log) log->push_back({s, x0, y0, x0 + w, y0 + h});
}

void draw_block(cairo_t* cr, const TextBlock& b, double x, double y, double align, bool rotated,
                std::vector<TextBox>* log) {
  if (b.empty()) return;
  const double lh = line_height(cr, b.size_px), a = ascent(cr, b.size_px);
  set_font(cr, b.size_px);
  for (std::size_t i = 0; i < b.lines.size(); ++i) {
    const std::string& s = b.lines[i];
    const double w = text_width(cr, s, b.size_px);
    if (!rotated) {
      const double x0 = x - align * w, y0 = y + lh * static_cast<double>(i);
      cairo_move_to(cr, x0, y0 + a);
      cairo_show_text(cr, s.c_str());
      cairo_new_path(cr);
      if (log) log->push_back({s, x0, y0, x0 + w, y0 + lh});
      continue;
    }
    // Rotated a quarter turn counter-clockwise: line i's top is at x + i * lh, centred on y.
    const double left = x + lh * static_cast<double>(i);
    cairo_save(cr);
    cairo_translate(cr, left + a, y + w / 2);
    cairo_rotate(cr, -M_PI / 2);
    cairo_move_to(cr, 0, 0);
    cairo_show_text(cr, s.c_str());
    cairo_new_path(cr);
    cairo_restore(cr);
    if (log) log->push_back({s, left, y - w / 2, left + lh, y + w / 2});
  }
}

}  // namespace detail

TextMetrics measure_text(std::string_view utf8, double size_px) {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1), &cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surface.get()), &cairo_destroy);
  TextMetrics m;
  m.width = detail::text_width(cr.get(), utf8, size_px);
  m.height = detail::line_height(cr.get(), size_px);
  const std::string z(utf8);
  cairo_glyph_t* glyphs = nullptr;
  int n = 0;
  if (cairo_scaled_font_text_to_glyphs(cairo_get_scaled_font(cr.get()), 0, 0, z.c_str(), static_cast<int>(z.size()),
                                       &glyphs, &n, nullptr, nullptr, nullptr) == CAIRO_STATUS_SUCCESS) {
    for (int i = 0; i < n; ++i) m.missing_glyphs += glyphs[i].index == 0 ? 1 : 0;
    cairo_glyph_free(glyphs);
  }
  return m;
}

std::string font_family() {
  FcPattern* pattern = FcNameParse(reinterpret_cast<const FcChar8*>(detail::kFontFamily));
  if (pattern == nullptr) return "";
  FcConfigSubstitute(nullptr, pattern, FcMatchPattern);
  FcDefaultSubstitute(pattern);
  FcResult result = FcResultNoMatch;
  FcPattern* match = FcFontMatch(nullptr, pattern, &result);
  std::string family;
  FcChar8* name = nullptr;
  if (match != nullptr && FcPatternGetString(match, FC_FAMILY, 0, &name) == FcResultMatch) {
    family = reinterpret_cast<const char*>(name);
  }
  if (match != nullptr) FcPatternDestroy(match);
  FcPatternDestroy(pattern);
  return family;
}

}  // namespace otsimu::plot
