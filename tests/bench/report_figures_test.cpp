// The figures of report.cpp: the error figure's zoom panel and the file format.
#include <catch2/catch.hpp>

#include <cairo.h>

#include <cmath>
#include <filesystem>

#include "bench/report/report.hpp"
#include "tests/support/temp_dir.hpp"

using namespace otsimu;
namespace fs = std::filesystem;

namespace {

// A variant of tests/cli/data/sweep_small.yaml (filters eskf, gyro) with one traced run: eskf's
// error 0.1° throughout, the gyro's growing to `gyro_end_deg`, both with a 3σ of twice that.
bench::TrackingVariantResult variant(double gyro_end_deg) {
  bench::TrackingVariantResult v;
  v.scenario = bench::load_scenario(fs::path(OTSIMU_SOURCE_DIR) / "tests/cli/data/sweep_small.yaml").front();
  REQUIRE(v.scenario.filters.size() == 2);
  bench::RunTraces tr;
  tr.error_deg.resize(2);
  tr.sigma_deg.resize(2);
  for (int k = 0; k <= 90; ++k) {
    const double t = 0.1 * k;
    tr.t_s.push_back(t);
    tr.error_deg[0].push_back(0.1f);
    tr.error_deg[1].push_back(static_cast<float>(0.1 + (gyro_end_deg - 0.1) * t / 9.0));
    for (int f = 0; f < 2; ++f) tr.sigma_deg[static_cast<std::size_t>(f)].push_back(2.0f * tr.error_deg[static_cast<std::size_t>(f)].back() / 3.0f);
  }
  v.mc.traces.push_back(tr);
  return v;
}

int png_height(const fs::path& p) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(p.c_str());
  REQUIRE(cairo_surface_status(s) == CAIRO_STATUS_SUCCESS);
  const int h = cairo_image_surface_get_height(s);
  cairo_surface_destroy(s);
  return h;
}

}  // namespace

TEST_CASE("The error figure gets a zoom panel when one filter dwarfs the others", "[report]") {
  otsimu::testing::TempDir dir;
  std::vector<fs::path> written;
  // The gyro at 5° beside the eskf's 0.1°: a second panel on the eskf's scale (a taller figure).
  bench::plot_tracking({variant(5.0)}, dir.path, &written, plot::FigureFormat::kPng);
  REQUIRE(written == std::vector<fs::path>{dir.path / "error_sweep_small_0.png"});
  CHECK(png_height(written.front()) == 1100);
  // Alike: one panel.
  written.clear();
  bench::plot_tracking({variant(0.15)}, dir.path, &written, plot::FigureFormat::kPng);
  CHECK(png_height(written.front()) == 700);
  // The format names the file and sets its content.
  written.clear();
  bench::plot_tracking({variant(5.0)}, dir.path, &written, plot::FigureFormat::kPdf);
  REQUIRE(written == std::vector<fs::path>{dir.path / "error_sweep_small_0.pdf"});
  CHECK(fs::file_size(written.front()) > 1000);
}
