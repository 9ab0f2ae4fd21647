#include <catch2/catch.hpp>

#include <png.h>
#include <stdlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "bench/report/font5x7.hpp"
#include "bench/report/plot.hpp"
#include "tests/support/temp_dir.hpp"

using otsimu::testing::TempDir;

using namespace otsimu;
namespace fs = std::filesystem;

namespace {

// Decodes a PNG with libpng's simplified API into 8-bit RGB.
plot::Image read_png(const fs::path& path) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  REQUIRE(png_image_begin_read_from_file(&png, path.c_str()) != 0);
  png.format = PNG_FORMAT_RGB;
  plot::Image img;
  img.width = static_cast<int>(png.width);
  img.height = static_cast<int>(png.height);
  img.rgb.resize(PNG_IMAGE_SIZE(png));
  REQUIRE(png_image_finish_read(&png, nullptr, img.rgb.data(), 0, nullptr) != 0);
  return img;
}

bool near(plot::Color c, plot::Color want, int tol) {
  return std::abs(c.r - want.r) <= tol && std::abs(c.g - want.g) <= tol &&
         std::abs(c.b - want.b) <= tol;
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

}  // namespace

TEST_CASE("A PNG of the requested size is written, with the series where they belong", "[plot]") {
  TempDir dir;
  const int w = 800, h = 500;
  plot::Figure fig(w, h);
  fig.title("Orientation error through occlusion");
  plot::Axes& ax = fig.axes();
  // A horizontal red line at y = 0.75 and a band 0.1..0.3, on fixed limits 0..1.
  const std::vector<double> t = {0, 0.25, 0.5, 0.75, 1.0};
  ax.line(t, std::vector<double>(5, 0.75), "estimate", {.color = kRed, .width_px = 3});
  ax.band(t, std::vector<double>(5, 0.1), std::vector<double>(5, 0.3), "+-3 sigma",
          {.color = kBlue, .opacity = 1.0});
  ax.xlim(0, 1).ylim(0, 1).xlabel("time [s]").ylabel("error [deg]");
  const fs::path png = dir.path / "fig.png";
  fig.save_png(png);

  const plot::Image img = read_png(png);
  REQUIRE(img.width == w);
  REQUIRE(img.height == h);
  // Only the PNG is left in the folder (the temporary file was renamed).
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);

  // The red line spans most of the width (its legend swatch is red too, at the top right).
  const Found red = find(img, kRed, 40);
  REQUIRE(red.count > 0);
  CHECK(red.xmax - red.xmin > w / 2);
  // The opaque band covers 0.2 of the plot height over the full plot width: with a plot area of
  // at least half the figure each way that is > (w/2) * (0.2 * h/2) pixels. It lies lower on the
  // page than the line (y grows downwards in the image, up on the axis).
  const Found blue = find(img, kBlue, 40);
  REQUIRE(blue.count > 0);
  CHECK(blue.count > (w / 2) * static_cast<int>(0.2 * h / 2));
  CHECK(blue.ymax > red.ymax);
  // White background survives in the corners, and something dark (text, frame) was drawn.
  CHECK(img.at(0, 0) == plot::Color{255, 255, 255});
  CHECK(find(img, plot::Color{34, 34, 34}, 10).count > 100);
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
  // On log-log axes a power law is a straight line: the red pixels fall from top left to bottom
  // right across the panel.
  CHECK(red.ymax - red.ymin > 200);
}

TEST_CASE("Dash patterns, equal aspect and legend placement", "[plot]") {
  // A horizontal line of width 2 at three dash styles, each alone on a plot, counted by its
  // fully covered pixels. Dashes are 8 px on and 5 px off for width 2 (on = max(6, 4 w),
  // off = max(4, 2.5 w)) with round caps adding about w: about (8 + 2) / 13 = 0.77 of the solid
  // count; dots (a cap of diameter 2 every max(3, 2 w) = 4 px) leave about half of it or less.
  auto count_red = [](plot::Dash dash) {
    plot::Figure fig(600, 300);
    plot::LineStyle style;
    style.color = kRed;
    style.dash = dash;
    fig.axes().hline(0.5, "", style).ylim(0, 1).xlim(0, 1);
    return find(fig.render(), kRed, 60).count;
  };
  const int solid = count_red(plot::Dash::kSolid);
  const int dashed = count_red(plot::Dash::kDashed);
  const int dotted = count_red(plot::Dash::kDotted);
  REQUIRE(solid > 0);
  CHECK(dashed > 0.6 * solid);
  CHECK(dashed < 0.9 * solid);
  CHECK(dotted > 0);
  CHECK(dotted < 0.6 * solid);

  // Equal aspect: the diagonal from (0, 0) to (1, 1) on a wide figure spans a square.
  plot::Figure fig(900, 400);
  fig.axes().line(std::vector<double>{0, 1}, std::vector<double>{0, 1}, "", {.color = kRed})
      .aspect_equal();
  const Found red = find(fig.render(), kRed, 10);
  REQUIRE(red.count > 0);
  // Both extents are the same data length; allow the round caps and a pixel of rounding.
  CHECK(std::abs((red.xmax - red.xmin) - (red.ymax - red.ymin)) <= 3);
  CHECK(red.xmax - red.xmin < 450);  // narrower than the plot: the x range was widened

  // The best legend corner avoids the data: the diagonal crosses the lower-left and upper-right
  // corners, so the legend (grey edge) goes to the upper left, the first free corner.
  plot::Figure wide(900, 400);
  wide.axes().line(std::vector<double>{0, 1}, std::vector<double>{0, 1}, "diagonal");
  const Found edge = find(wide.render(), plot::Color::rgb(0xaaaaaa), 0);
  REQUIRE(edge.count > 0);
  CHECK(edge.xmax < 450);
  CHECK(edge.ymax < 200);
}

TEST_CASE("Bad input is rejected with the values in the message", "[plot]") {
  plot::Figure fig(300, 200);
  CHECK_THROWS_WITH(fig.axes().line(std::vector<double>{1, 2}, std::vector<double>{1}),
                    "plot: line xs and ys have different lengths: 2 and 1");
  CHECK_THROWS_AS(fig.axes(1, 0), std::out_of_range);
  CHECK_THROWS_AS(plot::Figure(50, 50), std::invalid_argument);
  CHECK_THROWS_AS(fig.axes().xlim(1, 1), std::invalid_argument);
  TempDir dir;
  CHECK_THROWS_WITH(fig.save_png(dir.path / "no" / "such" / "f.png"),
                    Catch::Contains("no/such/f.png") && Catch::Contains("No such file"));
}

TEST_CASE("The font covers printable ASCII with distinct glyphs", "[plot]") {
  namespace f = plot::font5x7;
  const f::Glyph blank{};
  CHECK(f::glyph(U' ') == blank);
  for (char32_t a = 33; a <= 126; ++a) {
    INFO("code point " << static_cast<int>(a));
    CHECK(f::glyph(a) != blank);
    for (const std::uint8_t row : f::glyph(a)) CHECK(row < 32);  // 5 columns
    for (char32_t b = a + 1; b <= 126; ++b) CHECK(f::glyph(a) != f::glyph(b));
  }
  CHECK(f::glyph(U'\u03c3') != f::glyph(U'?'));  // sigma has its own glyph
  CHECK(f::glyph(U'\u4e00') == f::glyph(U'?'));  // unknown: '?'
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
