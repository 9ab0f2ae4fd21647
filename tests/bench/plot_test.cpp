#include <catch2/catch.hpp>

#include <cairo.h>
#include <sys/resource.h>

#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bench/report/plot.hpp"
#include "tests/support/temp_dir.hpp"

using otsimu::testing::TempDir;

using namespace otsimu;
namespace fs = std::filesystem;

namespace {

// Decodes a PNG with cairo into 8-bit RGB.
plot::Image read_png(const fs::path& path) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  REQUIRE(cairo_surface_status(s) == CAIRO_STATUS_SUCCESS);
  plot::Image img;
  img.width = cairo_image_surface_get_width(s);
  img.height = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      std::uint32_t px = 0;
      std::memcpy(&px, data + y * stride + 4 * x, 4);
      img.rgb.push_back(static_cast<std::uint8_t>(px >> 16));
      img.rgb.push_back(static_cast<std::uint8_t>(px >> 8));
      img.rgb.push_back(static_cast<std::uint8_t>(px));
    }
  }
  cairo_surface_destroy(s);
  return img;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs a shell command and returns its stdout ("" when it fails).
std::string run(const std::string& command) {
  std::string out;
  if (FILE* p = ::popen(command.c_str(), "r")) {
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    if (::pclose(p) != 0) out.clear();
  }
  return out;
}

bool have(const char* tool) { return std::system((std::string("command -v ") + tool + " >/dev/null 2>&1").c_str()) == 0; }

bool near(plot::Color c, plot::Color want, int tol) {
  return std::abs(c.r - want.r) <= tol && std::abs(c.g - want.g) <= tol && std::abs(c.b - want.b) <= tol;
}

struct Found {
  int count = 0;
  int xmin = 1 << 30, xmax = -1, ymin = 1 << 30, ymax = -1;
  double ymean() const { return count ? (ymin + ymax) / 2.0 : -1; }
};

Found find(const plot::Image& img, plot::Color want, int tol) {
  Found f;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      if (!near(img.at(x, y), want, tol)) continue;
      ++f.count;
      f.xmin = std::min(f.xmin, x);
      f.xmax = std::max(f.xmax, x);
      f.ymin = std::min(f.ymin, y);
      f.ymax = std::max(f.ymax, y);
    }
  }
  return f;
}

constexpr plot::Color kRed{255, 0, 0};
constexpr plot::Color kBlue{0, 0, 255};
constexpr plot::Color kWhite{255, 255, 255};

// A figure with every kind of text: a long title, panel titles, unicode labels, a legend.
plot::Figure busy_figure(int w, int h) {
  plot::Figure fig(w, h, 2, 1);
  fig.title("Orientation error through the occlusion window, mean over 100 runs, and the filter's 3σ band");
  std::vector<double> t, e, s;
  for (int i = 0; i <= 100; ++i) {
    t.push_back(0.3 * i);
    e.push_back(0.01 * i * i);
    s.push_back(0.02 * i * i + 1);
  }
  for (int panel = 0; panel < 2; ++panel) {
    plot::Axes& ax = fig.axes(panel, 0);
    ax.vspan(5, 15, "occluded");
    ax.band(t, std::vector<double>(t.size(), 0.0), s, "eskf 3σ");
    ax.line(t, e, "eskf");
    ax.title(panel == 0 ? "all filters" : "zoom on eskf, paper (gyro off the scale)");
    ax.xlabel("time since tracking start [s]").ylabel("orientation error [°]");
    if (panel == 1) ax.ylim(1e-2, 300).log_y();
  }
  return fig;
}

}  // namespace

TEST_CASE("A PNG of the requested size is written with the series where they belong", "[plot]") {
  TempDir dir;
  const int w = 800, h = 500;
  plot::Figure fig(w, h);
  fig.title("Orientation error through occlusion");
  plot::Axes& ax = fig.axes();
  // A horizontal red line at y = 0.75 and a band 0.1..0.3, on fixed limits 0..1.
  const std::vector<double> t = {0, 0.25, 0.5, 0.75, 1.0};
  ax.line(t, std::vector<double>(5, 0.75), "estimate", {.color = kRed, .width_px = 3});
  ax.band(t, std::vector<double>(5, 0.1), std::vector<double>(5, 0.3), "±3σ", {.color = kBlue, .opacity = 1.0});
  ax.xlim(0, 1).ylim(0, 1).xlabel("time [s]").ylabel("error [°]");
  const fs::path png = dir.path / "fig.png";
  fig.save(png, plot::FigureFormat::kPng);

  const plot::Image img = read_png(png);
  REQUIRE(img.width == w);
  REQUIRE(img.height == h);
  // Only the PNG is left in the folder (the temporary file was renamed).
  CHECK(dir.entries() == std::vector<std::string>{"fig.png"});
  // The red line spans most of the width (its legend swatch is red too).
  const Found red = find(img, kRed, 40);
  REQUIRE(red.count > 0);
  CHECK(red.xmax - red.xmin > w / 2);
  // The opaque band covers 0.2 of the plot height over the full plot width, lower on the page
  // than the line (y grows downwards in the image, up on the axis).
  const Found blue = find(img, kBlue, 40);
  REQUIRE(blue.count > 0);
  CHECK(blue.count > (w / 2) * static_cast<int>(0.2 * h / 2));
  CHECK(blue.ymax > red.ymax);
  // White background in the corners, and dark text and frame.
  CHECK(img.at(0, 0) == kWhite);
  CHECK(find(img, plot::Color{34, 34, 34}, 30).count > 100);
  // The file is what render() gives.
  CHECK(img.rgb == fig.render().rgb);
}

TEST_CASE("Data map linearly onto the plot area", "[plot]") {
  // Two red horizontal lines at y = 0.25 and y = 0.75 and a blue one at 0.5: in pixels the blue
  // one must sit halfway between the red ones.
  plot::Figure fig(600, 400);
  plot::Axes& ax = fig.axes();
  const std::vector<double> x = {0, 1};
  ax.line(x, std::vector<double>{0.25, 0.25}, "", {.color = kRed});
  ax.line(x, std::vector<double>{0.75, 0.75}, "", {.color = kRed});
  ax.line(x, std::vector<double>{0.5, 0.5}, "", {.color = kBlue});
  ax.ylim(0, 1).legend(plot::LegendPos::kNone);
  const plot::Image img = fig.render();
  const Found red = find(img, kRed, 10), blue = find(img, kBlue, 10);
  REQUIRE(red.count > 0);
  REQUIRE(blue.count > 0);
  CHECK(std::abs((red.ymin + red.ymax) / 2.0 - blue.ymean()) <= 1.0);
  CHECK(red.ymax - red.ymin > 50);
}

TEST_CASE("Log axes, spans, scatter, gaps and subplots render", "[plot]") {
  plot::Figure fig(1000, 450, 1, 2);
  std::vector<double> tau, adev;
  for (int i = 0; i <= 40; ++i) {
    tau.push_back(std::pow(10.0, -2 + 0.1 * i));
    adev.push_back(1e-3 / std::sqrt(tau.back()));
  }
  adev[10] = std::nan("");  // a gap
  fig.axes(0, 0).line(tau, adev, "allan", {.color = kRed}).loglog().title("Allan deviation");
  plot::LineStyle dashed;
  dashed.dash = plot::Dash::kDashed;
  fig.axes(0, 1)
      .vspan(5, 15, "occluded")
      .scatter(std::vector<double>{0, 10, 20}, std::vector<double>{1, 2, 3}, "runs",
               {.color = kBlue, .marker = plot::Marker::kSquare, .marker_size_px = 9})
      .hline(2.5, "paper", dashed);
  const plot::Image img = fig.render();
  // Red only in the left panel, blue only in the right one.
  const Found red = find(img, kRed, 20), blue = find(img, kBlue, 20);
  REQUIRE(red.count > 0);
  REQUIRE(blue.count > 0);
  CHECK(red.xmax < 500);
  CHECK(blue.xmin >= 500);
  // On log-log axes a power law is a straight line from top left to bottom right.
  CHECK(red.ymax - red.ymin > 200);
  // Decade labels of the log axes: 0.01 .. 100 in plain numbers, 10⁻⁴ .. with superscripts.
  std::vector<std::string> texts;
  for (const plot::TextBox& b : fig.text_layout()) texts.push_back(b.text);
  CHECK(std::find(texts.begin(), texts.end(), "0.01") != texts.end());
  CHECK(std::find(texts.begin(), texts.end(), "10⁻⁴") != texts.end());
}

TEST_CASE("Dash patterns and equal aspect and legend placement", "[plot]") {
  // A horizontal line of width 2 at three dash styles, each alone on a plot, counted by its
  // strongly red pixels: dashes 8 px on and 7 px off with round caps adding 2, about 2/3 of the
  // solid count; dots (round caps of diameter 2 every 6 px) well under half of it.
  auto count_red = [](plot::Dash dash) {
    plot::Figure fig(600, 300);
    plot::LineStyle style;
    style.color = kRed;
    style.dash = dash;
    fig.axes().hline(0.5, "", style).ylim(0, 1).xlim(0, 1);
    return find(fig.render(), kRed, 100).count;
  };
  const int solid = count_red(plot::Dash::kSolid);
  const int dashed = count_red(plot::Dash::kDashed);
  const int dotted = count_red(plot::Dash::kDotted);
  REQUIRE(solid > 0);
  CHECK(dashed > 0.5 * solid);
  CHECK(dashed < 0.85 * solid);
  CHECK(dotted > 0);
  CHECK(dotted < 0.5 * solid);

  // Equal aspect: the diagonal from (0, 0) to (1, 1) on a wide figure spans a square.
  plot::Figure fig(900, 400);
  fig.axes().line(std::vector<double>{0, 1}, std::vector<double>{0, 1}, "", {.color = kRed}).aspect_equal();
  const Found red = find(fig.render(), kRed, 10);
  REQUIRE(red.count > 0);
  CHECK(std::abs((red.xmax - red.xmin) - (red.ymax - red.ymin)) <= 3);
  CHECK(red.xmax - red.xmin < 450);  // narrower than the plot: the x range was widened

  // The best legend corner avoids the data: the diagonal crosses the lower-left and upper-right
  // corners, so the legend goes to the upper left, the first free corner.
  plot::Figure wide(900, 400);
  wide.axes().line(std::vector<double>{0, 1}, std::vector<double>{0, 1}, "diagonal");
  const std::vector<plot::TextBox> boxes = wide.text_layout();
  const auto entry = std::find_if(boxes.begin(), boxes.end(), [](const plot::TextBox& b) { return b.text == "diagonal"; });
  REQUIRE(entry != boxes.end());
  CHECK(entry->x1 < 450);
  CHECK(entry->y1 < 200);
}

TEST_CASE("Every text lies inside the figure and none overlaps another", "[plot]") {
  for (const auto& [w, h] : {std::pair{1200, 1000}, std::pair{500, 420}, std::pair{300, 260}}) {
    INFO(w << " x " << h);
    const plot::Figure fig = busy_figure(w, h);
    const std::vector<plot::TextBox> boxes = fig.text_layout();
    REQUIRE(boxes.size() > 10);
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      const plot::TextBox& a = boxes[i];
      INFO("'" << a.text << "' at [" << a.x0 << ", " << a.x1 << "] x [" << a.y0 << ", " << a.y1 << "]");
      CHECK(a.x0 >= 0);
      CHECK(a.y0 >= 0);
      CHECK(a.x1 <= w);
      CHECK(a.y1 <= h);
      for (std::size_t j = i + 1; j < boxes.size(); ++j) {
        const plot::TextBox& b = boxes[j];
        INFO("and '" << b.text << "' at [" << b.x0 << ", " << b.x1 << "] x [" << b.y0 << ", " << b.y1 << "]");
        const bool apart = a.x1 <= b.x0 + 0.5 || b.x1 <= a.x0 + 0.5 || a.y1 <= b.y0 + 0.5 || b.y1 <= a.y0 + 0.5;
        CHECK(apart);
      }
    }
    // No ink on the image's outermost rows and columns.
    const plot::Image img = fig.render();
    int ink = 0;
    for (int x = 0; x < w; ++x) ink += (img.at(x, 0) != kWhite) + (img.at(x, h - 1) != kWhite);
    for (int y = 0; y < h; ++y) ink += (img.at(0, y) != kWhite) + (img.at(w - 1, y) != kWhite);
    CHECK(ink == 0);
  }
}

TEST_CASE("A title too wide for the figure is wrapped or shrunk and never cut", "[plot]") {
  const std::string title = "divergence of the gyro-only, paper and error-state filters through a ten second occlusion";
  plot::Figure fig(300, 200);
  fig.title(title);
  fig.axes().line(std::vector<double>{0, 1}, std::vector<double>{0, 1});
  std::string shown;
  for (const plot::TextBox& b : fig.text_layout()) {
    if (b.y0 > 40) continue;  // the title's lines come first, at the top
    CHECK(b.x0 >= 0);
    CHECK(b.x1 <= 300);
    shown += (shown.empty() ? "" : " ") + b.text;
  }
  CHECK(shown == title);
  // One word wider than the figure: shrunk to fit.
  plot::Figure narrow(100, 100);
  narrow.title("Supercalifragilisticexpialidocious");
  const std::vector<plot::TextBox> boxes = narrow.text_layout();
  REQUIRE(!boxes.empty());
  CHECK(boxes.front().text == "Supercalifragilisticexpialidocious");
  CHECK(boxes.front().x0 >= 0);
  CHECK(boxes.front().x1 <= 100);
}

TEST_CASE("The symbols of the labels have glyphs in DejaVu Sans", "[plot]") {
  CHECK(plot::font_family() == "DejaVu Sans");
  const std::string symbols = "°±στωΔ√µ²⁻³×−₀";
  const plot::TextMetrics m = plot::measure_text(symbols, 20);
  CHECK(m.missing_glyphs == 0);
  CHECK(m.width > 20 * 0.3 * 14);
  // A private-use code point has no glyph: the count sees it, and its box differs from σ's.
  const plot::TextMetrics none = plot::measure_text("\uE000", 20);
  CHECK(none.missing_glyphs == 1);
  CHECK(plot::measure_text("σ", 20).width != Approx(none.width));
  CHECK(plot::measure_text("°", 20).width < plot::measure_text("deg", 20).width);
}

TEST_CASE("A PDF figure has selectable text in embedded DejaVu Sans", "[plot]") {
  if (!have("pdftotext") || !have("pdffonts")) {
    WARN("pdftotext / pdffonts (poppler-utils) not installed: not checked");
    return;
  }
  TempDir dir;
  const fs::path pdf = dir.path / "fig.pdf";
  busy_figure(1200, 1000).save(pdf, plot::FigureFormat::kPdf);
  CHECK(slurp(pdf).rfind("%PDF-", 0) == 0);
  const std::string text = run("pdftotext -raw '" + pdf.string() + "' -");
  CHECK_THAT(text, Catch::Contains("Orientation error through the occlusion window"));
  CHECK_THAT(text, Catch::Contains("time since tracking start [s]"));
  // The rotated y label comes out word by word.
  CHECK_THAT(text, Catch::Contains("orientation") && Catch::Contains("[°]"));
  CHECK_THAT(text, Catch::Contains("eskf 3σ"));
  const std::string fonts = run("pdffonts '" + pdf.string() + "'");
  CHECK_THAT(fonts, Catch::Contains("DejaVuSans"));
  CHECK_THAT(fonts, Catch::Contains("yes"));  // embedded
}

TEST_CASE("An SVG figure is well-formed XML with the title", "[plot]") {
  TempDir dir;
  const fs::path svg = dir.path / "fig.svg";
  plot::Figure fig(600, 400);
  fig.title("error & drift <eskf>");
  fig.axes().line(std::vector<double>{0, 1}, std::vector<double>{0, 1}, "eskf");
  fig.save(svg, plot::FigureFormat::kSvg);
  const std::string s = slurp(svg);
  CHECK(s.rfind("<?xml", 0) == 0);
  CHECK_THAT(s, Catch::Contains("<title>error &amp; drift &lt;eskf&gt;</title>"));
  CHECK_THAT(s, Catch::Contains("</svg>"));
  if (have("xmllint")) CHECK(std::system(("xmllint --noout '" + svg.string() + "'").c_str()) == 0);
}

TEST_CASE("A failed write leaves the old file and no temporary one", "[plot]") {
  TempDir dir;
  plot::Figure fig(300, 200);
  fig.axes().line(std::vector<double>{0, 1}, std::vector<double>{0, 1}, "line");
  CHECK_THROWS_WITH(fig.save(dir.path / "no" / "such" / "f.png", plot::FigureFormat::kPng),
                    Catch::Contains("cannot write '") && Catch::Contains("no/such/f.png") && Catch::Contains("No such file"));
  // A file size limit below the figure's size makes the write fail after the temporary file was
  // opened (as root too): the old file keeps its bytes.
  const fs::path old = dir.write("f.pdf", "old figure");
  struct rlimit saved {};
  REQUIRE(::getrlimit(RLIMIT_FSIZE, &saved) == 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = saved;
  small.rlim_cur = 64;
  REQUIRE(::setrlimit(RLIMIT_FSIZE, &small) == 0);
  std::string message;
  try {
    fig.save(old, plot::FigureFormat::kPdf);
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  CHECK_THAT(message, Catch::Contains("cannot write '" + old.string() + "'") && Catch::Contains("large"));
  CHECK(slurp(old) == "old figure");
  CHECK(dir.entries() == std::vector<std::string>{"f.pdf"});
  // A directory in the way: the rename fails and the directory stays as it was.
  fs::create_directories(dir.path / "d.svg" / "inside");
  CHECK_THROWS_WITH(fig.save(dir.path / "d.svg", plot::FigureFormat::kSvg), Catch::Contains("d.svg"));
  CHECK(fs::is_directory(dir.path / "d.svg" / "inside"));
  CHECK(dir.entries() == std::vector<std::string>{"d.svg", "f.pdf"});
}

TEST_CASE("Bad input is rejected with the values in the message", "[plot]") {
  plot::Figure fig(300, 200);
  CHECK_THROWS_WITH(fig.axes().line(std::vector<double>{1, 2}, std::vector<double>{1}),
                    "plot: line xs and ys have different lengths: 2 and 1");
  CHECK_THROWS_AS(fig.axes(1, 0), std::out_of_range);
  CHECK_THROWS_AS(plot::Figure(50, 50), std::invalid_argument);
  CHECK_THROWS_AS(fig.axes().xlim(1, 1), std::invalid_argument);
  CHECK_THROWS_AS(fig.font_size(0, 10), std::invalid_argument);
  CHECK(plot::parse_figure_format("png") == plot::FigureFormat::kPng);
  CHECK(plot::parse_figure_format("pdf") == plot::FigureFormat::kPdf);
  CHECK(plot::parse_figure_format("svg") == plot::FigureFormat::kSvg);
  CHECK(plot::figure_extension(plot::FigureFormat::kSvg) == ".svg");
  CHECK_THROWS_WITH(plot::parse_figure_format("jpg"), "plot: figure format must be png, pdf or svg, got 'jpg'");
}

TEST_CASE("Nice ticks and their labels", "[plot]") {
  // Range 1 with about 5 ticks: step 0.2.
  const auto t = plot::nice_ticks(0, 1, 5);
  REQUIRE(t.size() == 6);
  CHECK(t[3] == Approx(0.6));
  // Range 0.0075 / 6 = 0.00125 -> step 0.002: 0.002, 0.004, 0.006, 0.008.
  const auto u = plot::nice_ticks(0.0012, 0.0087, 6);
  REQUIRE(u.size() == 4);
  CHECK(u.front() == Approx(0.002));
  // Ticks straddling zero contain an exact zero, not 1e-17.
  const auto z = plot::nice_ticks(-0.3, 0.3, 6);
  CHECK(std::find(z.begin(), z.end(), 0.0) != z.end());
  CHECK(plot::tick_label(0.1 + 0.2, 0.1) == "0.3");
  CHECK(plot::tick_label(0.6000000000000001, 0.2) == "0.6");
  CHECK(plot::tick_label(-0.0, 0.5) == "0");
  CHECK(plot::tick_label(2500, 500) == "2500");
  CHECK(plot::tick_label(0.0125, 0.0025) == "0.0125");
  CHECK(plot::tick_label(2e-5, 1e-5) == "2e-5");
  CHECK(plot::tick_label(3e6, 1e6) == "3e6");
}
