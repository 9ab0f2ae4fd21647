// bench/scenario: load_scenario's defaults (those of scenarios/README.md), includes merged
// underneath (the including file wins, mappings merged key by key, paths relative to the file
// that names them), variants, and errors naming file:line:column and the key. Only the public
// loader and the Scenario struct are used; messages are checked for position and key only.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bench/scenario/scenario.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "tests/support/temp_dir.hpp"

using namespace otsimu;
using namespace otsimu::bench;
using Catch::Matchers::Contains;

namespace {

std::filesystem::path write(const std::filesystem::path& file, const std::string& text) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream(file) << text;
  return file;
}

// The error load_scenario throws for `file` (fails the test if it throws none).
ConfigError error_of(const std::filesystem::path& file) {
  try {
    load_scenario(file);
  } catch (const ConfigError& e) {
    return e;
  }
  FAIL("no ConfigError for " << file);
  throw std::logic_error("unreachable");
}

}  // namespace

TEST_CASE("load_scenario: a file with only a name gets the documented defaults", "[bench][scenario]") {
  otsimu::testing::TempDir dir("scenario");
  const auto v = load_scenario(write(dir.path / "mini.yaml", "name: mini\n"));
  REQUIRE(v.size() == 1);
  const Scenario& s = v.front();
  CHECK(s.name == "mini");
  CHECK(s.label == "mini");  // no variants: the label is the name
  CHECK(s.variant_index == 0);
  CHECK(s.variant_count == 1);
  CHECK(s.file == dir.path / "mini.yaml");
  // scenarios/README.md's table.
  CHECK(s.experiment == Experiment::kTracking);
  CHECK(s.seed == 1);
  CHECK(s.runs == 100);
  CHECK(s.settle_s == 1.0);
  CHECK(s.rest_s == 5.0);
  CHECK(s.motion.type == MotionSpec::Type::kSine);
  CHECK(s.motion.amplitude_deg == 10.0);
  CHECK(s.motion.period_s == 5.0);
  CHECK(s.motion.moving_during_occlusion);
  CHECK(s.ots.model == OtsSpec::Model::kFiducial);
  CHECK(s.ots.rate_hz == 20.0);
  CHECK(s.ots.latency_ms == 0.0);
  CHECK(s.ots.enforce_volume);
  CHECK_FALSE(s.ots.calibration_placement.has_value());
  CHECK(s.occlusion.accumulate_s == 10.0);
  CHECK(s.occlusion.window_s == 10.0);
  CHECK(s.occlusion.schedule_window);
  CHECK_FALSE(s.occlusion.line_of_sight);
  CHECK(s.occlusion.extra_windows_s.empty());
  CHECK(s.calibration.source == CalibrationSpec::Source::kEstimated);
  CHECK(s.calibration.model == CalibrationSpec::AccelModel::kSphere);
  CHECK(s.calibration.poses == 60);
  CHECK(s.instrument_length_mm == 300.0);
  CHECK_FALSE(s.paper.has_value());
  REQUIRE(s.filters.size() == 3);
  CHECK(s.filters[0].name == "paper");
  CHECK(s.filters[1].name == "eskf");
  CHECK(s.filters[2].name == "gyro");
  CHECK_FALSE(s.filters[1].tilt_correction);
  CHECK(s.filters[1].gate_probability == 0.9999);
  CHECK(s.imu2.rate_hz == 100.0);
  CHECK(s.imu2.gyroscope_noise_density == Approx(8.727e-5).epsilon(1e-3));
  CHECK(s.imu1.gyroscope_noise_density == s.imu2.gyroscope_noise_density);
  // The derived timeline.
  CHECK(s.occlusion_start_s() == 15.0);
  CHECK(s.occlusion_end_s() == 25.0);
  CHECK(s.duration_s() == 25.0);
  // The loaded defaults are the structs' own member initialisers (one home for each default).
  const Scenario d;
  CHECK(s.runs == d.runs);
  CHECK(s.ots.rate_hz == d.ots.rate_hz);
  CHECK(s.occlusion.accumulate_s == d.occlusion.accumulate_s);
  CHECK(s.imu2.accelerometer_noise_density == d.imu2.accelerometer_noise_density);
}

TEST_CASE("load_scenario: an include is merged underneath key by key", "[bench][scenario]") {
  otsimu::testing::TempDir dir("scenario");
  // inc/base.yaml includes more.yaml next to itself; the top file names inc/base.yaml.
  write(dir.path / "inc/more.yaml", "seed: 9\nots: {latency_ms: 12}\n");
  write(dir.path / "inc/base.yaml",
        "include: more.yaml\nruns: 7\nots: {rate_hz: 40, latency_ms: 20}\nocclusion: {accumulate_s: 4, window_s: 3}\n");
  const auto file = write(dir.path / "top.yaml",
                          "name: top\ninclude: inc/base.yaml\nruns: 3\nocclusion:\n  window_s: 5\n");
  const auto v = load_scenario(file);
  REQUIRE(v.size() == 1);
  const Scenario& s = v.front();
  CHECK(s.runs == 3);                       // the including file wins
  CHECK(s.ots.rate_hz == 40.0);             // from the include
  CHECK(s.ots.latency_ms == 20.0);          // base.yaml wins over what it includes
  CHECK(s.seed == 9);                       // two levels down
  CHECK(s.occlusion.accumulate_s == 4.0);   // mappings merge: base's key kept ...
  CHECK(s.occlusion.window_s == 5.0);       // ... the top file's key wins
  // A list of includes: later ones win over earlier ones.
  write(dir.path / "a.yaml", "runs: 11\nseed: 4\n");
  write(dir.path / "b.yaml", "runs: 12\n");
  const auto list = load_scenario(write(dir.path / "list.yaml", "name: list\ninclude: [a.yaml, b.yaml]\n"));
  CHECK(list.front().runs == 12);
  CHECK(list.front().seed == 4);
}

TEST_CASE("load_scenario: variants are merged over the file in file order", "[bench][scenario]") {
  otsimu::testing::TempDir dir("scenario");
  const auto file = write(dir.path / "v.yaml",
                          "name: v\nruns: 5\nots: {rate_hz: 10}\nvariants:\n  - label: slow\n"
                          "  - label: fast\n    ots: {rate_hz: 40}\n    runs: 2\n");
  const auto v = load_scenario(file);
  REQUIRE(v.size() == 2);
  CHECK(v[0].label == "slow");
  CHECK(v[1].label == "fast");
  CHECK(v[0].variant_index == 0);
  CHECK(v[1].variant_index == 1);
  CHECK(v[1].variant_count == 2);
  CHECK(v[0].ots.rate_hz == 10.0);
  CHECK(v[0].runs == 5);
  CHECK(v[1].ots.rate_hz == 40.0);
  CHECK(v[1].runs == 2);
  CHECK(v[1].name == "v");
}

TEST_CASE("load_scenario: errors name file line column and key", "[bench][scenario]") {
  otsimu::testing::TempDir dir("scenario");
  SECTION("an unknown key") {
    const auto file = write(dir.path / "typo.yaml", "name: typo\nocclusion:\n  acumulate_s: 5\n");
    const ConfigError e = error_of(file);
    CHECK(e.line() == 3);
    CHECK(e.column() == 3);
    CHECK(e.key_path() == "occlusion.acumulate_s");
    CHECK_THAT(std::string(e.what()), Contains(file.string() + ":3:3:") && Contains("occlusion.acumulate_s"));
  }
  SECTION("a value of the wrong type") {
    const auto file = write(dir.path / "type.yaml", "name: t\nots:\n  rate_hz: fast\n");
    const ConfigError e = error_of(file);
    CHECK(e.line() == 3);
    CHECK(e.column() == 12);
    CHECK_THAT(std::string(e.what()), Contains("type.yaml:3:12:") && Contains("ots.rate_hz"));
  }
  SECTION("an out-of-range value") {
    const auto file = write(dir.path / "range.yaml", "name: r\nmotion: {amplitude_deg: 120}\n");
    const ConfigError e = error_of(file);
    CHECK(e.line() == 2);
    CHECK(e.column() == 25);
    CHECK(e.key_path() == "motion.amplitude_deg");
  }
  SECTION("an error in an included file names that file") {
    write(dir.path / "inc/bad.yaml", "runs: 3\nots:\n  rate_hz: -1\n");
    const auto file = write(dir.path / "top.yaml", "name: top\ninclude: inc/bad.yaml\n");
    const ConfigError e = error_of(file);
    CHECK_THAT(e.file(), Contains("bad.yaml"));
    CHECK(e.line() == 3);
    CHECK(e.column() == 12);
    CHECK(e.key_path() == "ots.rate_hz");
  }
  SECTION("a variant without a label, a missing include") {
    CHECK(error_of(write(dir.path / "nolabel.yaml", "name: n\nvariants:\n  - runs: 3\n")).line() == 3);
    const ConfigError e = error_of(write(dir.path / "missing.yaml", "name: m\ninclude: no_such.yaml\n"));
    CHECK_THAT(std::string(e.what()), Contains("no_such.yaml"));
  }
  SECTION("a missing name") {
    const ConfigError e = error_of(write(dir.path / "anon.yaml", "runs: 3\n"));
    CHECK_THAT(std::string(e.what()), Contains("anon.yaml") && Contains("name"));
  }
}
