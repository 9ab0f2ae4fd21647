// The figure on a cairo surface: PNG (an image surface), PDF (text embedded as DejaVu subsets,
// selectable) or SVG (text as glyph outlines, as cairo 1.16 writes it, with the figure's title
// as the document's <title>); written to a temporary file in the target's folder, then renamed.
#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "bench/report/plot_detail.hpp"

#if !CAIRO_HAS_PDF_SURFACE || !CAIRO_HAS_SVG_SURFACE || !CAIRO_HAS_PNG_FUNCTIONS
#error "otsimu's figures need cairo with the PDF and SVG surfaces and PNG output (libcairo2-dev)"
#endif

namespace otsimu::plot {

namespace {

std::atomic<unsigned> g_unique{0};

using SurfacePtr = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using ContextPtr = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

SurfacePtr own(cairo_surface_t* s) { return {s, &cairo_surface_destroy}; }

// What the stream callbacks write to: a whole file in memory (the SVG gets its <title> before it
// goes to disk).
cairo_status_t append(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Inserts <title> as the first child of the <svg> element.
void add_svg_title(std::string& svg, const std::string& title) {
  const std::size_t root = svg.find("<svg");
  const std::size_t close = root == std::string::npos ? root : svg.find('>', root);
  if (close == std::string::npos || title.empty()) return;
  svg.insert(close + 1, "\n<title>" + xml_escape(title) + "</title>");
}

void check(cairo_status_t status, const std::filesystem::path& path) {
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("cannot write '" + path.string() + "': cairo: " + cairo_status_to_string(status));
  }
}

// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
void write_atomically(const std::string& bytes, const std::filesystem::path& path) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  std::string name = ".";  // (appended, not "." + ...: GCC 12 warns -Wrestrict about that)
  name += path.filename().string();
  name += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_unique.fetch_add(1));
  const std::filesystem::path tmp = dir / name;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw std::runtime_error("cannot write '" + path.string() + "': " + std::strerror(errno));
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  std::error_code ec;
  if (!written || !closed) {
    const int e = !written ? write_errno : errno;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot write '" + path.string() + "': " + std::strerror(e));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignore;
    std::filesystem::remove(tmp, ignore);
    throw std::runtime_error("cannot write '" + path.string() + "': " + ec.message());
  }
}

}  // namespace

// Draws a Figure on any cairo context, logging the texts' boxes when asked.
struct FigureRenderer {
  static void draw(const Figure& f, cairo_t* cr, std::vector<TextBox>* log) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    double top = 0;
    const double pad = 0.5 * f.label_px_;
    if (!f.title_.empty()) {
      // The figure's title a little larger than the panels', wrapped or shrunk to the width.
      const detail::TextBlock t = detail::fit_text(cr, f.title_, 1.1 * f.title_px_, f.width_ - 2 * pad, 2);
      detail::set_color(cr, Color::rgb(0x222222));
      detail::draw_block(cr, t, f.width_ / 2.0, pad, 0.5, false, log);
      top = pad + t.height + 0.5 * pad;
    }
    const double cell_w = static_cast<double>(f.width_) / f.cols_, cell_h = (f.height_ - top) / f.rows_;
    for (int i = 0; i < f.rows_ * f.cols_; ++i) {
      const int row = i / f.cols_, col = i % f.cols_;
      const detail::Box cell{std::round(col * cell_w), std::round(top + row * cell_h), std::round((col + 1) * cell_w),
                             std::round(top + (row + 1) * cell_h)};
      f.axes_[static_cast<std::size_t>(i)].impl_->render(cr, cell, f.label_px_, f.title_px_, log);
    }
  }

  static SurfacePtr image(const Figure& f, std::vector<TextBox>* log) {
    SurfacePtr s = own(cairo_image_surface_create(CAIRO_FORMAT_RGB24, f.width_, f.height_));
    ContextPtr cr(cairo_create(s.get()), &cairo_destroy);
    draw(f, cr.get(), log);
    cairo_surface_flush(s.get());
    return s;
  }
};

Image Figure::render() const {
  const SurfacePtr s = FigureRenderer::image(*this, nullptr);
  Image img;
  img.width = width_;
  img.height = height_;
  img.rgb.resize(3 * static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
  const unsigned char* data = cairo_image_surface_get_data(s.get());
  const int stride = cairo_image_surface_get_stride(s.get());
  for (int y = 0; y < height_; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y) * stride);
    for (int x = 0; x < width_; ++x) {
      const std::uint32_t px = row[x];  // xRGB in native byte order
      std::uint8_t* out = &img.rgb[3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                                        static_cast<std::size_t>(x))];
      out[0] = static_cast<std::uint8_t>(px >> 16);
      out[1] = static_cast<std::uint8_t>(px >> 8);
      out[2] = static_cast<std::uint8_t>(px);
    }
  }
  return img;
}

std::vector<TextBox> Figure::text_layout() const {
  std::vector<TextBox> log;
  const SurfacePtr s = own(cairo_recording_surface_create(CAIRO_CONTENT_COLOR, nullptr));
  ContextPtr cr(cairo_create(s.get()), &cairo_destroy);
  FigureRenderer::draw(*this, cr.get(), &log);
  return log;
}

void Figure::save(const std::filesystem::path& path, FigureFormat format) const {
  std::string bytes;
  if (format == FigureFormat::kPng) {
    const SurfacePtr s = FigureRenderer::image(*this, nullptr);
    check(cairo_surface_write_to_png_stream(s.get(), append, &bytes), path);
  } else {
    SurfacePtr s = own(format == FigureFormat::kPdf
                           ? cairo_pdf_surface_create_for_stream(append, &bytes, width_, height_)
                           : cairo_svg_surface_create_for_stream(append, &bytes, width_, height_));
    check(cairo_surface_status(s.get()), path);
    if (format == FigureFormat::kSvg) cairo_svg_surface_set_document_unit(s.get(), CAIRO_SVG_UNIT_PX);
    if (format == FigureFormat::kPdf) {
      cairo_pdf_surface_set_metadata(s.get(), CAIRO_PDF_METADATA_TITLE, title_.c_str());
      cairo_pdf_surface_set_metadata(s.get(), CAIRO_PDF_METADATA_CREATOR, "otsimu");
    }
    {
      ContextPtr cr(cairo_create(s.get()), &cairo_destroy);
      FigureRenderer::draw(*this, cr.get(), nullptr);
      check(cairo_status(cr.get()), path);
    }
    cairo_surface_finish(s.get());
    check(cairo_surface_status(s.get()), path);
    if (format == FigureFormat::kSvg) add_svg_title(bytes, title_);
  }
  write_atomically(bytes, path);
}

}  // namespace otsimu::plot
