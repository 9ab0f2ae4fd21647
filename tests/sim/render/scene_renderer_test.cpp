// Offscreen rendering of the testbed: headless context, posing from the truth, overlays, and the
// OTS camera's view of an occluded marker; and of the MIS scene (models/mis.xml), whose marker is
// a mocap body.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <set>

#include "fusion/so3.hpp"
#include "sim/mis_scene.hpp"
#include "sim/render/offscreen_context.hpp"
#include "sim/render/scene_renderer.hpp"
#include "sim/testbed.hpp"
#include "sim/truth_recorder.hpp"
#include "sim/world.hpp"

using namespace otsimu;
using namespace otsimu::render;
using Catch::Matchers::Contains;

namespace {

// Every test renders with no display server at all.
void headless() { ::unsetenv("DISPLAY"); }

// The paper's motion: the platter on a 10 deg, 5 s sine, recorded for `seconds` (1 kHz truth).
TruthTrajectory sine_truth(sim::World& w, double seconds) {
  sim::Testbed tb(w);
  sim::TruthRecordOptions o;
  o.duration_ns = s_to_ns(seconds);
  o.warmup_ns = kNsPerS / 2;
  return sim::record_truth(tb, sim::StageTrajectory::sine(10.0 * kRadPerDeg, 5.0), o);
}

ClipFrame frame_at(const TruthTrajectory& truth, TimeNs t_ns) {
  ClipFrame f;
  f.t_ns = t_ns;
  f.truth = truth.samples.at(static_cast<std::size_t>(t_ns / truth.dt_ns));
  f.q_OM_est = f.truth.q_OM;
  f.error_deg = 0.0;
  f.tip_error_mm = 0.0;
  return f;
}

RenderOptions plain(CameraView camera, int w, int h) {
  RenderOptions o;
  o.camera = camera;
  o.width = w;
  o.height = h;
  o.show_text = false;
  o.show_estimate = false;
  o.show_lines_of_sight = false;
  return o;
}

std::size_t count_if_pixel(const RgbImage& img, bool (*pred)(const std::uint8_t*)) {
  std::size_t n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += pred(img.pixel(x, y)) ? 1 : 0;
  return n;
}

bool is_red(const std::uint8_t* p) { return p[0] > 180 && p[1] < 70 && p[2] < 70; }
bool is_green(const std::uint8_t* p) { return p[1] > 160 && p[0] < 90 && p[2] < 110; }

std::size_t count_ids(const std::vector<int>& ids, const std::set<int>& wanted) {
  return static_cast<std::size_t>(std::count_if(ids.begin(), ids.end(), [&](int g) { return wanted.count(g) > 0; }));
}

}  // namespace

TEST_CASE("An OSMesa context needs no display", "[render]") {
  headless();
  OffscreenContext gl;
  CHECK(gl.is_current());
  CHECK_FALSE(gl.renderer().empty());
  // Any GL 2+ implementation allows framebuffers of at least the 1280 x 720 the model asks for.
  CHECK(gl.max_framebuffer_size() >= 1280);
}

TEST_CASE("Frames render headless at a small size, deterministically", "[render]") {
  headless();
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  const TruthTrajectory truth = sine_truth(w, 0.2);
  SceneRenderer r(w, plain(CameraView::kSide, 160, 120));
  const RgbImage a = r.render(frame_at(truth, 0));
  REQUIRE(a.width == 160);
  REQUIRE(a.height == 120);
  REQUIRE(a.rgb.size() == 3u * 160u * 120u);
  // A real scene, not a cleared buffer: many distinct colours.
  std::set<int> colours;
  for (std::size_t i = 0; i + 2 < a.rgb.size(); i += 3) colours.insert(a.rgb[i] | a.rgb[i + 1] << 8 | a.rgb[i + 2] << 16);
  CHECK(colours.size() > 50);
  // Same state, same pixels: what makes "frames differ" below mean motion.
  const RgbImage b = r.render(frame_at(truth, 0));
  CHECK(count_differing_pixels(a, b) == 0);
}

TEST_CASE("Consecutive frames differ while the stage turns", "[render]") {
  headless();
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  const TruthTrajectory truth = sine_truth(w, 0.2);
  // 30 fps: frames 33 ms apart near t = 0, where the 10 deg / 5 s sine turns fastest,
  // 10 deg * 2 pi / 5 s = 12.6 deg/s, i.e. 0.41 deg per frame; the 300 mm shaft's end moves
  // 2.2 mm. From above at 320 x 240 px (1.5 m away, fovy 45 deg: 2 * 1.5 * tan(22.5 deg) / 240
  // = 5.2 mm per pixel) the shaft's two ~60 px long edges shift by up to 0.4 px, so some tens of
  // pixels change colour.
  SceneRenderer r(w, plain(CameraView::kTop, 320, 240));
  const ClipFrame f0 = frame_at(truth, 0);
  const ClipFrame f1 = frame_at(truth, 33'000'000);
  REQUIRE(std::abs(f1.truth.stage_angle_rad - f0.truth.stage_angle_rad) > 0.3 * kRadPerDeg);
  const RgbImage a = r.render(f0);
  const RgbImage b = r.render(f1);
  CHECK(count_differing_pixels(a, b) > 10);
  // The scene (frame) is posed from the truth: the renderer's marker is the truth's marker.
  const sim::OtsPose ots = r.testbed().ots_pose();
  const Quat q_WM = so3::quat_from_wxyz(r.world().data()->xquat + 4 * r.testbed().ids().marker_body);
  CHECK(so3::angle_between(ots.q_WO * f1.truth.q_OM, q_WM) < 1e-9);
}

TEST_CASE("Joint angles solved from the truth reproduce its pose, cradle tilts included", "[render]") {
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  sim::Testbed tb(w);
  // Static poses with the cradle tilted (as in calibration), 0.3 s each, recorded at 1 kHz.
  const sim::StageTrajectory traj({sim::Segment::hold(0.3, 0.4, 0.0, 0.0), sim::Segment::hold(0.3, -1.0, 0.6, -0.9),
                                   sim::Segment::hold(0.3, 2.5, -1.2, 2.8), sim::Segment::hold(sim::kForever, 0.1, 1.4, 0.3)});
  sim::TruthRecordOptions o;
  o.duration_ns = s_to_ns(1.2);
  const TruthTrajectory truth = sim::record_truth(tb, traj, o);
  sim::World copy = w.clone();
  sim::Testbed tc(copy);
  const sim::OtsPose ots = tc.model_ots_pose();
  int checked = 0;
  for (std::size_t k = 0; k < truth.samples.size(); k += 97) {
    const TruthSample& s = truth.samples[k];
    // The closed form is exact: R_WM = Q_S Rz(s) Rx(r) Ry(p) Q_M has one solution (r, p) for a
    // given s, so forward kinematics must give back the recorded pose to rounding.
    tc.set_joint_state(joint_angles_from_truth(tc, s, ots));
    copy.forward();
    const Quat q_OM = ots.q_WO.conjugate() * so3::quat_from_wxyz(copy.data()->xquat + 4 * tc.ids().marker_body);
    const Vec3 p_OM_O = ots.q_WO.conjugate() * (Eigen::Map<const Vec3>(copy.data()->xpos + 3 * tc.ids().marker_body) - ots.p_WO_W);
    CHECK(so3::angle_between(q_OM, s.q_OM) < 1e-9);
    CHECK((p_OM_O - s.p_OM_O).norm() < 1e-9);
    ++checked;
  }
  CHECK(checked >= 12);

  // At t = 0 the cradle is at zero (platter 0.4 rad). A 0.3 rad turn about y_M, i.e. z_C of the cradle
  // (testbed.xml: y_M = z_C), needs A = Rz(0.3), but every Rx(r) Ry(p) has A(0,1) = 0 while
  // Rz(0.3) has -sin(0.3): only the platter could make it, and its angle comes from the truth.
  TruthSample bad = truth.samples.front();
  bad.q_OM = bad.q_OM * so3::exp_quat(Vec3(0.0, 0.3, 0.0));
  CHECK_THROWS_WITH(joint_angles_from_truth(tc, bad, ots), Contains("cannot be reached") && Contains("residual"));
}

TEST_CASE("A schedule that does not match the truth is an error, not a wrong picture", "[render]") {
  headless();
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  const TruthTrajectory truth = sine_truth(w, 0.1);
  RenderOptions o = plain(CameraView::kSide, 64, 48);
  sim::Testbed tb(w);
  sim::OtsPose moved = tb.model_ots_pose();
  moved.p_WO_W += Vec3(0.0, 0.05, 0.0);
  o.scene.ots = moved;
  SceneRenderer r(w, o);
  CHECK_THROWS_AS(r.render(frame_at(truth, 0)), std::invalid_argument);
  CHECK_THROWS_WITH(r.render(frame_at(truth, 0)), Contains("scene schedule") && Contains("t = 0.000000 s"));

  ClipFrame nan_truth = frame_at(truth, 0);
  nan_truth.truth.q_OM.coeffs().setConstant(std::nan(""));
  CHECK_THROWS_WITH(r.render(nan_truth), Contains("q_OM"));
}

TEST_CASE("The marker vanishes from the OTS camera's view behind the hand, and its rays turn red", "[render][occlusion]") {
  headless();
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  const TruthTrajectory truth = sine_truth(w, 0.1);
  const ClipFrame frame = frame_at(truth, 0);
  sim::Testbed tb(w);
  const auto& ids = tb.ids();
  const std::set<int> marker_geoms{ids.sphere_geom[0], ids.sphere_geom[1], ids.sphere_geom[2], ids.sphere_geom[3],
                                   w.id(mjOBJ_GEOM, "marker_body")};
  const std::set<int> hand_geoms{w.id(mjOBJ_GEOM, "palm"), w.id(mjOBJ_GEOM, "fingers"), w.id(mjOBJ_GEOM, "thumb"),
                                 w.id(mjOBJ_GEOM, "forearm")};

  // Hand parked. From 1 m with fovy 40 deg at 120 px, a pixel spans 2 tan(20 deg) / 120 = 6.1 mm;
  // the 86 x 98 mm marker plate (seen nearly face on) covers ~14 x 16 = ~220 px.
  RenderOptions o = plain(CameraView::kOts, 160, 120);
  SceneRenderer parked(w, o);
  const std::vector<int> seen = parked.render_geom_ids(frame);
  const std::size_t marker_px = count_ids(seen, marker_geoms);
  CHECK(marker_px > 100);
  CHECK(count_ids(seen, hand_geoms) == 0);
  CHECK(parked.line_of_sight().both() == 0xF);

  // Palm halfway between O's origin (the camera) and the marker: at half the distance the
  // 100 x 90 mm palm covers a 200 x 180 mm patch at the marker, twice the marker's size.
  tb.world().forward();
  const Vec3 mid = 0.5 * (tb.ots_pose().p_WO_W + tb.marker_centroid_W());
  o.scene.hand = {{0, mid}};
  SceneRenderer blocked(w, o);
  const std::vector<int> hidden = blocked.render_geom_ids(frame);
  CHECK(count_ids(hidden, marker_geoms) == 0);
  CHECK(count_ids(hidden, hand_geoms) > marker_px);
  // The rays from the lenses (0.1 m either side) pass the palm's edges: some are blocked.
  const LineOfSight los = blocked.line_of_sight();
  CHECK(los.both() != 0xF);
  CHECK(los.both() == blocked.testbed().line_of_sight_mask());
  // The renderer posed its own copy: the caller's hand is still parked.
  CHECK(Eigen::Map<const Vec3>(w.data()->mocap_pos + 3 * ids.hand_mocap).isApprox(tb.hand_park_position_W()));

  // Seen from the side with the rays drawn: red (blocked) only with the hand in the way.
  RenderOptions side = plain(CameraView::kSide, 320, 240);
  side.show_lines_of_sight = true;
  SceneRenderer side_parked(w, side);
  const RgbImage clear = side_parked.render(frame);
  CHECK(count_if_pixel(clear, is_red) == 0);
  CHECK(count_if_pixel(clear, is_green) > 20);
  side.scene.hand = o.scene.hand;
  SceneRenderer side_blocked(w, side);
  CHECK(count_if_pixel(side_blocked.render(frame), is_red) > 5);
}

TEST_CASE("The ghost follows the estimate, and a non-finite estimate is drawn as none", "[render]") {
  headless();
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  const TruthTrajectory truth = sine_truth(w, 0.1);
  RenderOptions o = plain(CameraView::kTop, 320, 240);
  o.show_estimate = true;
  SceneRenderer r(w, o);
  ClipFrame f = frame_at(truth, 0);
  f.has_estimate = false;
  const RgbImage none = r.render(f);
  f.has_estimate = true;
  const RgbImage on_truth = r.render(f);
  // A 5 deg error about z_W swings the ghost tip 300 mm * 0.087 = 26 mm (5 px from above)
  // away from the true tip: the picture changes.
  f.q_OM_est = so3::exp_quat(5.0 * kRadPerDeg * Vec3::UnitZ()) * f.truth.q_OM;
  const RgbImage off = r.render(f);
  CHECK(count_differing_pixels(none, on_truth) > 0);
  CHECK(count_differing_pixels(on_truth, off) > 20);

  f.q_OM_est.coeffs().setConstant(std::nan(""));
  CHECK(count_differing_pixels(r.render(f), none) == 0);
}

TEST_CASE("Text and banner are drawn on every frame", "[render]") {
  headless();
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  const TruthTrajectory truth = sine_truth(w, 0.1);
  RenderOptions o = plain(CameraView::kSide, 320, 240);
  SceneRenderer bare(w, o);
  o.show_text = true;
  o.filter_name = "eskf";
  SceneRenderer text(w, o);
  ClipFrame f = frame_at(truth, 0);
  const RgbImage without = bare.render(f);
  const RgbImage with = text.render(f);
  CHECK(count_differing_pixels(without, with) > 200);
  // OCCLUDED puts a red banner where TRACKING was green.
  CHECK(count_if_pixel(with, is_red) == 0);
  f.visible = false;
  CHECK(count_if_pixel(text.render(f), is_red) > 100);
}

TEST_CASE("Bad render options are refused with their values", "[render]") {
  headless();
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  RenderOptions o;
  o.width = 0;
  o.height = 120;
  CHECK_THROWS_WITH(SceneRenderer(w, o), Contains("0 x 120"));
  o.width = 20000;
  o.height = 2;
  // Beyond any software GL's framebuffer limit (llvmpipe: 16384 px).
  CHECK_THROWS_WITH(SceneRenderer(w, o), Contains("20000 x 2") && Contains("framebuffer limit"));
  o.width = 64;
  o.ghost_error_gain = 0.5;
  CHECK_THROWS_WITH(SceneRenderer(w, o), Contains("ghost_error_gain") && Contains("0.5"));
  CHECK_THROWS_WITH(parse_camera_view("front"), Contains("front") && Contains("side, top, ots"));
  CHECK(parse_camera_view("ots") == CameraView::kOts);
  CHECK(parse_render_quality("full") == RenderQuality::kFull);
}

TEST_CASE("Full quality renders too", "[render]") {
  headless();
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  const TruthTrajectory truth = sine_truth(w, 0.1);
  RenderOptions o = plain(CameraView::kSide, 160, 120);
  SceneRenderer fast(w, o);
  o.quality = RenderQuality::kFull;
  SceneRenderer full(w, o);
  // Shadows, reflection and skybox change the picture.
  CHECK(count_differing_pixels(fast.render(frame_at(truth, 0)), full.render(frame_at(truth, 0))) > 100);
}

TEST_CASE("A clip's scene is the truth's scene: the hand and lines of sight agree sample by sample", "[render][occlusion]") {
  headless();
  sim::World w = sim::World::load(sim::default_testbed_model_path());
  sim::Testbed tb(w);
  // The hand sweeps across the lines of sight during the recording (waypoints interpolated
  // linearly), and the recorder evaluates line of sight every step.
  const Vec3 mid = 0.5 * (tb.model_ots_pose().p_WO_W + tb.marker_centroid_W());
  sim::TruthRecordOptions o;
  o.duration_ns = s_to_ns(0.6);
  o.warmup_ns = 0;
  o.line_of_sight = true;
  o.hand = {{0, mid + Vec3(0.0, -0.25, 0.0)}, {s_to_ns(0.6), mid + Vec3(0.0, 0.25, 0.0)}};
  const TruthTrajectory truth = sim::record_truth(tb, sim::StageTrajectory::sine(10.0 * kRadPerDeg, 5.0), o);

  RenderOptions ro = plain(CameraView::kOts, 64, 48);
  ro.scene = SceneSchedule::from(o);
  SceneRenderer r(w, ro);
  int partly = 0;
  for (TimeNs t = 0; t <= s_to_ns(0.6); t += 20'000'000) {
    const ClipFrame f = frame_at(truth, t);
    r.render(f);
    REQUIRE(int(r.line_of_sight().both()) == int(f.truth.sphere_visible_mask));
    if (f.truth.sphere_visible_mask != 0xF) ++partly;
  }
  // The sweep did hide spheres for part of the time, so the comparison meant something.
  CHECK(partly >= 3);
  CHECK(partly <= 27);
}

TEST_CASE("The MIS scene renders from its mocap marker: hand, tip ghost and port", "[render][mis]") {
  headless();
  sim::World w = sim::World::load(sim::default_mis_model_path());
  const sensors::MisScene sc;
  const TruthTrajectory truth = sensors::make_mis_trajectory(sc, 1.0);
  ClipFrame f = frame_at(truth, 500'000'000);
  f.port_O = sensors::mis_state(sc, 0.5).port_O;
  RenderOptions o = plain(CameraView::kSide, 320, 240);
  o.show_estimate = true;
  {
    SceneRenderer r(w, o);
    const RgbImage on_truth = r.render(f);
    // The marker stands where the truth puts it (the renderer checks p_OM_O to 0.1 mm), seen whole.
    CHECK(r.line_of_sight().both() == 0xF);
    f.tip_O_est = f.truth.p_OT_O + Vec3(0.03, 0, 0);
    CHECK(count_differing_pixels(on_truth, r.render(f)) > 20);
    const auto orange = [](const std::uint8_t* p) { return p[0] > 200 && p[1] > 90 && p[1] < 180 && p[2] < 80; };
    const RgbImage no_port = r.render(f);
    f.port_O_est = *f.port_O + Vec3(0, -0.01, 0);
    f.port_error_mm = 10.0;
    const RgbImage with_port = r.render(f);
    // The estimated port, 9 mm across about 1.3 m away, is a few orange pixels more.
    CHECK(count_if_pixel(with_port, orange) > count_if_pixel(no_port, orange));
    CHECK(count_differing_pixels(no_port, with_port) > 3);
  }
  sim::MisHandPass pass;
  pass.t_in_s = 0.2;
  pass.t_out_s = 0.8;
  const sim::Testbed mis(w);
  o.scene.hand = sim::mis_hand_waypoints(sc, pass, mis.model_ots_pose(), 10'000'000, mis.hand_park_position_W());
  SceneRenderer r(w, o);
  r.render(f);
  CHECK(std::popcount(r.line_of_sight().both()) < 3);
}
