// sim/sensors/occlusion: the per-frame decision of the OTS occlusion model on its own (the OTS
// model's tests see it through OtsModel::measure): scheduled windows are half-open in exposure
// time, the measurement volume's faces, line of sight and volume masks combined, the reasons'
// blame, the drop-out draws' alignment, and validation.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "sim/sensors/occlusion.hpp"

using namespace otsimu;
using namespace otsimu::sensors;

namespace {

constexpr TimeNs kMs = 1'000'000;

// Four spheres 1 m in front of the camera, well inside the default volume.
std::array<Vec3, 4> centred_spheres() {
  return {Vec3(0.03, 0.0, 1.0), Vec3(-0.03, 0.0, 1.0), Vec3(0.0, 0.03, 1.0), Vec3(0.0, -0.03, 1.0)};
}

OcclusionParams no_dropouts() {
  OcclusionParams p;
  p.windows = {{1.0, 2.0}, {5.0, 5.5}};
  return p;
}

}  // namespace

TEST_CASE("Occlusion windows hide from their start to just before their end and nothing else", "[occlusion]") {
  OcclusionModel m(no_dropouts(), Rng(1));
  const auto s = centred_spheres();
  struct Probe {
    TimeNs t;
    bool hidden;
  };
  for (const Probe p : {Probe{999 * kMs, false}, Probe{1000 * kMs, true}, Probe{1999 * kMs, true},
                        Probe{2000 * kMs - 1, true}, Probe{2000 * kMs, false}, Probe{4999 * kMs, false},
                        Probe{5000 * kMs, true}, Probe{5499 * kMs, true}, Probe{5500 * kMs, false}}) {
    INFO("t = " << p.t << " ns");
    CHECK(m.in_window(p.t) == p.hidden);
    const OcclusionModel::Decision d = m.decide(p.t, s.data(), 4, 0xF);
    CHECK(d.reason == (p.hidden ? OtsHidden::scheduled : OtsHidden::visible));
    CHECK(d.seen_mask == 0xF);  // a schedule hides the marker, not its spheres
  }
  // An empty window hides nothing.
  OcclusionParams empty;
  empty.windows = {{3.0, 3.0}};
  CHECK_FALSE(OcclusionModel(empty, Rng(1)).in_window(3000 * kMs));
}

TEST_CASE("The measurement volume is the pyramid between its near and far planes", "[occlusion]") {
  const MeasurementVolume v;
  CHECK(v.contains(Vec3(0, 0, 1.0)));
  CHECK(v.contains(Vec3(0, 0, v.near_m)));  // the faces belong to the volume
  CHECK(v.contains(Vec3(0, 0, v.far_m)));
  CHECK_FALSE(v.contains(Vec3(0, 0, v.near_m - 1e-6)));
  CHECK_FALSE(v.contains(Vec3(0, 0, v.far_m + 1e-6)));
  CHECK_FALSE(v.contains(Vec3(0, 0, -1.0)));  // behind the camera
  // Lateral faces at |x| = z tan(half_angle_x), |y| = z tan(half_angle_y).
  const double z = 1.0, ex = z * std::tan(v.half_angle_x_rad), ey = z * std::tan(v.half_angle_y_rad);
  CHECK(v.contains(Vec3(0.999 * ex, 0, z)));
  CHECK(v.contains(Vec3(-0.999 * ex, 0.999 * ey, z)));
  CHECK_FALSE(v.contains(Vec3(1.001 * ex, 0, z)));
  CHECK_FALSE(v.contains(Vec3(0, -1.001 * ey, z)));
  // Its x and y half-angles differ: a point inside in y may be outside in x.
  CHECK(ex < ey);
  CHECK(v.contains(Vec3(0, 1.001 * ex, z)));
  MeasurementVolume off = v;
  off.enabled = false;
  CHECK(off.contains(Vec3(10, 10, -10)));
}

TEST_CASE("Line of sight and volume masks: the marker needs 3 spheres in both", "[occlusion]") {
  OcclusionParams p;
  OcclusionModel m(p, Rng(2));
  auto s = centred_spheres();
  using D = OcclusionModel::Decision;
  D d = m.decide(0, s.data(), 4, 0b1011);  // one sphere blocked: still reported
  CHECK(d.reason == OtsHidden::visible);
  CHECK(d.seen_mask == 0b1011);
  d = m.decide(0, s.data(), 4, 0b0011);  // two blocked
  CHECK(d.reason == OtsHidden::line_of_sight);
  CHECK(d.seen_mask == 0b0011);
  // Bits beyond the sphere count are ignored.
  d = m.decide(0, s.data(), 4, 0xF3);
  CHECK(d.reason == OtsHidden::line_of_sight);
  CHECK(d.seen_mask == 0b0011);
  // Two spheres out of the volume (too near), all in line of sight.
  s[0].z() = s[1].z() = 0.3;
  d = m.decide(0, s.data(), 4, 0xF);
  CHECK(d.reason == OtsHidden::out_of_volume);
  CHECK(d.seen_mask == 0b1100);
  // One out of the volume and another one blocked: each alone leaves 3, together 2; both share
  // the blame.
  s = centred_spheres();
  s[0].z() = 0.3;
  d = m.decide(0, s.data(), 4, 0b1101);
  CHECK(d.seen_mask == 0b1100);
  CHECK(d.reason == (OtsHidden::line_of_sight | OtsHidden::out_of_volume));
  // Inside a window too: every reason is reported.
  OcclusionModel w(no_dropouts(), Rng(2));
  d = w.decide(1500 * kMs, s.data(), 4, 0b0001);
  CHECK(has(d.reason, OtsHidden::scheduled));
  CHECK(has(d.reason, OtsHidden::line_of_sight));
  CHECK(to_string(d.reason) == "scheduled|line_of_sight");  // 3 spheres are in the volume: not its fault
}

TEST_CASE("Drop-out draws stay aligned: two per frame whatever hides it and reset replays them", "[occlusion]") {
  OcclusionParams p;
  p.dropout.frame_probability = 0.3;
  OcclusionParams p_windows = p;
  p_windows.windows = {{0.0, 10.0}};  // every frame also scheduled
  OcclusionModel a(p, Rng(7)), b(p_windows, Rng(7));
  const auto s = centred_spheres();
  std::vector<bool> first;
  int dropped = 0;
  for (int k = 0; k < 200; ++k) {
    const TimeNs t = k * 50 * kMs;
    const bool da = has(a.decide(t, s.data(), 4, 0xF).reason, OtsHidden::dropout);
    // Hidden by schedule and line of sight, b still draws the same drop-outs.
    const bool db = has(b.decide(t, s.data(), 4, k % 2 ? 0x1 : 0xF).reason, OtsHidden::dropout);
    CHECK(da == db);
    first.push_back(da);
    dropped += da;
  }
  CHECK(dropped > 30);
  CHECK(dropped < 90);
  a.reset();
  for (int k = 0; k < 200; ++k) CHECK(has(a.decide(k * 50 * kMs, s.data(), 4, 0xF).reason, OtsHidden::dropout) == first[static_cast<std::size_t>(k)]);
  // The expected fraction: 1 - (1 - p_frame)(1 - pi), pi = p_start / (p_start + 1 / mean).
  DropoutParams dp;
  dp.frame_probability = 0.1;
  dp.burst_start_probability = 0.05;
  dp.burst_mean_frames = 4.0;
  CHECK(dp.expected_drop_fraction() == Approx(1.0 - 0.9 * (1.0 - 0.05 / (0.05 + 0.25))));
  CHECK(DropoutParams{}.expected_drop_fraction() == 0.0);
}

TEST_CASE("Occlusion parameters are validated naming the field and value", "[occlusion]") {
  using Catch::Matchers::Contains;
  OcclusionParams p;
  p.windows = {{0.0, 1.0}, {3.0, 2.0}};
  CHECK_THROWS_WITH(OcclusionModel(p, Rng(1)), Contains("windows[1]") && Contains("[3, 2)"));
  p = OcclusionParams{};
  p.windows = {{0.0, std::nan("")}};
  CHECK_THROWS_AS(p.validate(), std::invalid_argument);
  p = OcclusionParams{};
  p.dropout.frame_probability = 1.5;
  CHECK_THROWS_WITH(p.validate(), Contains("dropout.frame_probability") && Contains("1.5"));
  p = OcclusionParams{};
  p.dropout.burst_mean_frames = 0.5;
  CHECK_THROWS_WITH(p.validate(), Contains("burst_mean_frames"));
  p = OcclusionParams{};
  p.volume.near_m = 2.0;
  CHECK_THROWS_WITH(p.validate(), Contains("near_m"));
  p.volume.enabled = false;  // a disabled volume is not checked
  CHECK_NOTHROW(p.validate());
  p = OcclusionParams{};
  p.volume.half_angle_y_rad = kPi / 2;
  CHECK_THROWS_WITH(p.validate(), Contains("half_angle_y_rad"));
}
