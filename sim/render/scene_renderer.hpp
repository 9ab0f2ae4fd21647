#pragma once
// Draws the testbed (models/testbed.xml) offscreen, one frame per ClipFrame: the scene posed from
// the frame's ground truth, the filter's estimate as a translucent ghost instrument, the OTS lines
// of sight coloured by whether they are blocked, and a text panel.
//
// How a frame is posed (no physics is re-run): the platter joint takes truth.stage_angle_rad; the
// two cradle joints are solved in closed form from R_WM = R_WO R_OM (R_WO: the OTS pose of the
// SceneSchedule at the frame's time), which is exact for the testbed's gimbal (stage about z, then
// roll about x, then pitch about y, all through one centre); a model whose marker is a mocap body
// (models/handheld.xml, models/mis.xml) has it placed at the truth's pose instead; the OTS and
// hand mocap bodies are placed from the schedule (and the port of models/mis.xml from the
// frame); then mj_forward. A frame therefore shows exactly the truth the filter
// was scored against, frames can be drawn in any order, and truth recorded elsewhere (or loaded
// from truth.csv) renders the same. On the gimbal the marker position that results is checked
// against truth.p_OM_O, which catches a schedule (OTS pose) different from the one the truth was
// recorded with (a mocap marker is placed from the truth, so there is nothing to catch).
//
// Overlays: the ghost (translucent cyan spheres and shaft at R_OM_est, from the true marker
// origin, its tip marked, a yellow line from the true tip to the ghost's); the eight lens-to-
// sphere rays, recomputed by ray casts on the posed frame (so they agree with a truth recorded
// with line_of_sight, and need none); a text panel at the bottom left (time, OTS visible or
// OCCLUDED as the frame says, spheres in sight, filter, orientation and tip error; three lines on
// frames under 200 px high) and a green TRACKING / red OCCLUDED banner at the top right.
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/types.hpp"
#include "sim/ots_pose.hpp"
#include "sim/render/image.hpp"
#include "sim/sensors/truth.hpp"
#include "sim/testbed.hpp"
#include "sim/trajectory.hpp"
#include "sim/truth_recorder.hpp"
#include "sim/world.hpp"

namespace otsimu::render {

// What one video frame shows.
struct ClipFrame {
  TimeNs t_ns = 0;              // simulated time: shown, and selects the OTS/hand placement
  TruthSample truth;            // the true state at t_ns (e.g. TruthTrajectory::samples[t_ns / dt])
  bool has_estimate = true;     // false before the filter's first fix: no ghost, errors "n/a"
  Quat q_OM_est = Quat::Identity();  // the filter's R_OM
  bool visible = true;          // the OTS reported the marker (its last frame at or before t_ns)
  double error_deg = std::numeric_limits<double>::quiet_NaN();     // shown as given (bench metrics)
  double tip_error_mm = std::numeric_limits<double>::quiet_NaN();  // shown as given
  // A position filter's tip (in O): the ghost is drawn through it instead of from the true
  // marker origin, so its offset is the position error.
  std::optional<Vec3> tip_O_est;
  // The trocar port (models/mis.xml): the true one places the model's mocap body 'port'; the
  // estimated one is drawn as an orange sphere, its error shown as given.
  std::optional<Vec3> port_O;
  std::optional<Vec3> port_O_est;
  double port_error_mm = std::numeric_limits<double>::quiet_NaN();
};

// Where the mocap bodies stand over time: the same fields and meaning as sim::TruthRecordOptions,
// so a clip shows the scene its truth was recorded in.
struct SceneSchedule {
  std::optional<sim::OtsPose> ots;             // from t = -inf; default: the model file's pose
  std::vector<sim::OtsPoseChange> ots_changes;  // later poses, times ascending
  std::vector<sim::HandWaypoint> hand;         // empty: the hand stays parked

  static SceneSchedule from(const sim::TruthRecordOptions& options);
  // Throws std::invalid_argument naming the entry (non-finite or non-unit pose, times descending).
  void validate() const;
};

enum class CameraView : std::uint8_t {
  kSide,  // from beside the OTS-marker line, slightly above: OTS on the left, marker on the right
  kTop,   // from above, OTS on the left
  kOts,   // the tracker's view: from O's origin along +z_O, +y_O image-down (camera "ots_view")
};
std::string_view to_string(CameraView view);
// "side", "top", "ots"; throws std::invalid_argument listing the choices.
CameraView parse_camera_view(std::string_view name);

enum class RenderQuality : std::uint8_t {
  // For clips on software GL: no shadows, no reflections, no skybox, no multisampling; about
  // 4-8x cheaper on llvmpipe than kFull (the shadow pass alone costs ~20 ms at 640 x 480).
  kFast,
  // The model's own settings (shadow map, floor reflection, skybox, its offsamples).
  kFull,
};
std::string_view to_string(RenderQuality quality);
RenderQuality parse_render_quality(std::string_view name);  // "fast", "full"

struct RenderOptions {
  CameraView camera = CameraView::kSide;
  int width = 640;   // [px], > 0 and within the GL's framebuffer limit (llvmpipe: 16384)
  int height = 480;  // [px]
  RenderQuality quality = RenderQuality::kFast;
  bool show_estimate = true;        // the filter's ghost instrument
  bool show_lines_of_sight = true;  // lens-to-sphere rays, green seen / red blocked
  bool show_text = true;            // time, OTS state, filter, errors
  // The ghost is drawn with its orientation error multiplied by this (>= 1; e.g. 100 makes a
  // 0.05 deg error visible); the text always shows the true figures and says when it is not 1.
  double ghost_error_gain = 1.0;
  std::string filter_name;          // shown in the text panel (e.g. "eskf")
  SceneSchedule scene;

  // Throws std::invalid_argument naming the field and value.
  void validate() const;
};

// Which spheres each OTS lens sees (bit i: sphere i), by a ray cast from the lens to the sphere
// centre that meets that sphere first (the OTS body excluded): Testbed::line_of_sight_mask()
// is left & right.
struct LineOfSight {
  std::uint8_t left = 0, right = 0;
  std::uint8_t both() const { return static_cast<std::uint8_t>(left & right); }
};

// The testbed's joint angles that put the marker at the truth's R_OM for an OTS at `ots`
// (platter from truth.stage_angle_rad, cradle solved; rates zero). Throws std::invalid_argument
// when the model is not the testbed's gimbal or the truth's orientation cannot be reached
// (residual > 1e-6 rad: truth from another model or OTS pose), with the values.
sim::StageReference joint_angles_from_truth(const sim::Testbed& testbed, const TruthSample& truth,
                                            const sim::OtsPose& ots);

class SceneRenderer {
 public:
  // Copies `world` (model and data; the caller's World is never touched), creates an
  // OffscreenContext and MuJoCo's GL resources sized to the options. Throws std::invalid_argument
  // for bad options or a model that is not the testbed, RenderError when OpenGL fails or the size
  // exceeds the GL's framebuffer limit.
  SceneRenderer(const sim::World& world, const RenderOptions& options);
  ~SceneRenderer();
  SceneRenderer(SceneRenderer&&) noexcept;
  SceneRenderer& operator=(SceneRenderer&&) noexcept;
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Poses the scene from the frame and draws it with the overlays. The image stays valid until
  // the next call. Throws std::invalid_argument for a non-finite truth or one inconsistent with
  // the schedule (see the file comment), RenderError when OpenGL fails. A non-finite estimate
  // (a diverged filter) is not an error: no ghost, "not finite" in the text.
  const RgbImage& render(const ClipFrame& frame);

  // The model geom drawn at each pixel (row-major, top row first; -1: background or no model
  // geom), from a segmentation pass without overlays. With RenderQuality::kFull multisampling
  // blends ids at edges; such pixels read -1.
  std::vector<int> render_geom_ids(const ClipFrame& frame);

  // Line of sight of the last posed frame.
  LineOfSight line_of_sight() const;
  const RenderOptions& options() const;
  // The renderer's own posed copy of the world and its testbed binding (for tests and tools).
  const sim::World& world() const;
  const sim::Testbed& testbed() const;
  const std::string& gl_renderer() const;  // GL_RENDERER of the context

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace otsimu::render
