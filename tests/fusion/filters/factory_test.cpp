#include <catch2/catch.hpp>

#include <cmath>

#include "fusion/filters/eskf.hpp"
#include "fusion/filters/filters.hpp"
#include "fusion/filters/gyro_filter.hpp"
#include "fusion/filters/paper_filter.hpp"

using namespace otsimu;
using Catch::Matchers::Contains;

TEST_CASE("make_filter builds each known filter and rejects unknown names", "[filters][factory]") {
  const FilterConfig cfg;
  const FusionCalibration cal;
  for (std::string_view n : kFilterNames) {
    const auto f = make_filter(n, cfg, cal);
    REQUIRE(f);
    CHECK(f->name() == n);
    CHECK_FALSE(f->estimate().initialised);
    CHECK(f->diagnostics().healthy);
  }
  CHECK(dynamic_cast<EskfFilter*>(make_filter("eskf", cfg, cal).get()) != nullptr);
  CHECK(dynamic_cast<PaperFilter*>(make_filter("paper", cfg, cal).get()) != nullptr);
  CHECK(dynamic_cast<GyroFilter*>(make_filter("gyro", cfg, cal).get()) != nullptr);
  FilterConfig scale = cfg;
  scale.eskf.estimate_gyro_scale = true;
  CHECK(dynamic_cast<EskfScaleFilter*>(make_filter("eskf", scale, cal).get()) != nullptr);
  CHECK_THROWS_WITH(make_filter("ukf", cfg, cal),
                    Contains("\"ukf\"") && Contains("\"paper\"") && Contains("\"eskf\"") && Contains("\"gyro\""));
}

TEST_CASE("FilterConfig validation names the field and the value", "[filters][factory]") {
  const FusionCalibration cal;
  FilterConfig c;
  c.eskf.gate_probability = 1.5;
  CHECK_THROWS_WITH(make_filter("eskf", c, cal), Contains("eskf.gate_probability") && Contains("1.5"));
  c = FilterConfig{};
  c.eskf.history_capacity = 1;
  CHECK_THROWS_WITH(make_filter("eskf", c, cal), Contains("eskf.history_capacity") && Contains("1"));
  c = FilterConfig{};
  c.initial_gyro_bias_sigma_rad_s = 0.0;
  CHECK_THROWS_WITH(make_filter("gyro", c, cal), Contains("initial_gyro_bias_sigma_rad_s"));
  c = FilterConfig{};
  c.paper.pitch_limit_deg = 90.0;
  CHECK_THROWS_WITH(make_filter("paper", c, cal), Contains("paper.pitch_limit_deg") && Contains("90"));
  c = FilterConfig{};
  c.noise.gyroscope_random_walk = -2.0;
  CHECK_THROWS_WITH(make_filter("paper", c, cal), Contains("gyroscope_random_walk") && Contains("-2"));
  c = FilterConfig{};
  c.eskf.tilt.max_rate_rad_s = std::nan("");
  CHECK_THROWS_WITH(make_filter("eskf", c, cal), Contains("eskf.tilt.max_rate_rad_s"));
}
