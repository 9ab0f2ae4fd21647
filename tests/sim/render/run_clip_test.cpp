// The frames of `otsimu render` come from the very run `otsimu bench` reports for the same seed
// and run index: same metrics, same estimate, the same visibility the filter saw.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "bench/studies/run_clip.hpp"
#include "bench/eval/runner.hpp"
#include "bench/scenario/scenario.hpp"
#include "fusion/so3.hpp"
#include "sim/render/clip.hpp"

using namespace otsimu;

namespace {

struct Table4 {
  bench::Scenario s;
  bench::VariantSetup setup;
  Table4() {
    s = bench::load_scenario(std::string(OTSIMU_SOURCE_DIR) + "/scenarios/paper/table4.yaml").front();
    setup = bench::prepare_variant(s);
  }
};

const Table4& table4() {
  static const Table4 t;
  return t;
}

std::size_t index_of(const bench::Scenario& s, const std::string& name) {
  for (std::size_t i = 0; i < s.filters.size(); ++i)
    if (s.filters[i].name == name) return i;
  FAIL("no filter " << name);
  return 0;
}

}  // namespace

TEST_CASE("A clip's run is the bench's run: same metrics for every filter", "[render][clip]") {
  const Table4& t = table4();
  const std::uint64_t run = 3;
  const std::size_t eskf = index_of(t.s, "eskf");
  const auto times = render::clip_frame_times(0, t.setup.occlusion_end_ns, 10.0, 1.0, t.setup.tracking.dt_ns);
  const bench::RunClip clip = bench::clip_of_run(t.s, t.setup, run, eskf, times);
  const bench::RunMetrics bench_run = bench::run_once(t.s, t.setup, run, nullptr);
  REQUIRE(clip.metrics.filters.size() == bench_run.filters.size());
  for (std::size_t i = 0; i < bench_run.filters.size(); ++i) {
    CHECK(clip.metrics.filters[i].divergence_rate_deg_s == bench_run.filters[i].divergence_rate_deg_s);
    CHECK(clip.metrics.filters[i].tip_error_mm == bench_run.filters[i].tip_error_mm);
    CHECK(clip.metrics.filters[i].nis_count == bench_run.filters[i].nis_count);
  }
  // Another run draws other noise: the figures differ (the clip is not of "a" run but of this one).
  const bench::RunMetrics other = bench::run_once(t.s, t.setup, run + 1, nullptr);
  CHECK(other.filters[eskf].divergence_rate_deg_s != bench_run.filters[eskf].divergence_rate_deg_s);

  REQUIRE(clip.frames.size() == times.size());
  const double length_m = t.s.instrument_length_mm * 1e-3;
  bool saw_no_fix = false, saw_visible = false, saw_occluded = false;
  for (const render::ClipFrame& f : clip.frames) {
    if (!f.has_estimate) {
      // Only before the filter's first OTS fix, which comes after the start-up rest.
      CHECK(f.t_ns <= t.setup.tracking_start_ns + s_to_ns(0.2));
      CHECK(std::isnan(f.error_deg));
      saw_no_fix = true;
      continue;
    }
    // The printed errors are those of the estimate against the frame's own truth.
    CHECK(f.error_deg == Approx(so3::angle_between(f.truth.q_OM, f.q_OM_est) * kDegPerRad).margin(1e-12));
    CHECK(f.tip_error_mm <= 2.0 * std::sin(f.error_deg * kRadPerDeg / 2) * length_m * 1e3 + 1e-9);
    const bool in_window = f.t_ns >= t.setup.occlusion_start_ns + s_to_ns(0.06) && f.t_ns < t.setup.occlusion_end_ns;
    const bool before = f.t_ns > t.setup.tracking_start_ns + s_to_ns(0.2) && f.t_ns < t.setup.occlusion_start_ns;
    if (in_window) {
      CHECK_FALSE(f.visible);
      saw_occluded = true;
    }
    if (before) {
      CHECK(f.visible);
      CHECK(f.error_deg < 1.0);
      saw_visible = true;
    }
  }
  CHECK(saw_no_fix);
  CHECK(saw_visible);
  CHECK(saw_occluded);
  // The last frame shows the last IMU2 step of the window: its error is the metric's end error.
  const render::ClipFrame& last = clip.frames.back();
  CHECK(last.error_deg == Approx(clip.metrics.filters[eskf].end_error_deg).margin(1e-9));
}

TEST_CASE("clip_of_run refuses a filter index or a time outside the run", "[render][clip]") {
  const Table4& t = table4();
  CHECK_THROWS_AS(bench::clip_of_run(t.s, t.setup, 0, t.s.filters.size(), {0}), std::invalid_argument);
  const TimeNs beyond = t.setup.tracking.dt_ns * static_cast<TimeNs>(t.setup.tracking.samples.size());
  CHECK_THROWS_AS(bench::clip_of_run(t.s, t.setup, 0, 0, {beyond}), std::invalid_argument);
}
