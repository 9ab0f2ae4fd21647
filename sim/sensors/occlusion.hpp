#pragma once
// Why the OTS did not report the marker in a frame (docs/DESIGN.md section 4): scheduled windows (from
// the scenario), random drop-outs (independent per frame and/or Markov bursts), the measurement
// volume, and line of sight (TruthSample::sphere_visible_mask, ray casts done by the simulator).
// The marker is reported only while at least 3 of its spheres are both in line of sight and
// inside the measurement volume, as NDI trackers do (spheres outside the characterised volume
// are ignored and the pose is fitted to the rest when >= 3 remain).
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fusion/types.hpp"
#include "sim/sensors/rng.hpp"

namespace otsimu::sensors {

// Bit flags; a frame can be hidden for several reasons at once. `visible` (0) means reported.
enum class OtsHidden : std::uint8_t {
  visible = 0,
  scheduled = 1 << 0,      // inside a scheduled occlusion window
  dropout = 1 << 1,        // random drop-out (per-frame or burst)
  out_of_volume = 1 << 2,  // fewer than 3 spheres inside the measurement volume
  line_of_sight = 1 << 3,  // fewer than 3 spheres in line of sight (or seen ones degenerate)
};

constexpr OtsHidden operator|(OtsHidden a, OtsHidden b) {
  return static_cast<OtsHidden>(static_cast<std::uint8_t>(a) | static_cast<std::uint8_t>(b));
}
constexpr OtsHidden& operator|=(OtsHidden& a, OtsHidden b) { return a = a | b; }
constexpr bool has(OtsHidden set, OtsHidden flag) {
  return (static_cast<std::uint8_t>(set) & static_cast<std::uint8_t>(flag)) != 0;
}

// "visible", or the set flags joined by '|' in the order above, e.g. "scheduled|line_of_sight".
std::string to_string(OtsHidden reason);
// Inverse of to_string; returns false for an unknown word.
bool parse_ots_hidden(std::string_view text, OtsHidden& out);

// A scheduled occlusion over [start_s, end_s) of the exposure time.
struct OcclusionWindow {
  double start_s = 0.0;
  double end_s = 0.0;
};

// Random drop-outs. A frame drops independently with `frame_probability`, and also while a
// Gilbert-Elliott burst is on: each good frame starts a burst with `burst_start_probability`;
// bursts last a geometric number of frames with mean `burst_mean_frames` (>= 1). Long-run burst
// fraction pi = p_start / (p_start + 1 / mean); total drop rate 1 - (1 - p_frame)(1 - pi).
struct DropoutParams {
  double frame_probability = 0.0;
  double burst_start_probability = 0.0;
  double burst_mean_frames = 5.0;

  double expected_drop_fraction() const;
};

// The measurement volume: a rectangular pyramid with its apex at the OTS origin, looking along
// +z_O, cut by near and far planes (depth along z_O). Polaris-Vicra-like defaults: NDI gives the
// Vicra volume as a pyramid from 557 mm to 1336 mm in front of the sensor; its far face is about
// 0.94 m x 1.0 m, i.e. half-angles of about 19.3 deg (x_O) and 20.6 deg (y_O). These lateral
// figures are approximate (read off NDI's volume drawing), not a specification.
struct MeasurementVolume {
  bool enabled = true;
  double near_m = 0.557;
  double far_m = 1.336;
  double half_angle_x_rad = 19.3 * kRadPerDeg;
  double half_angle_y_rad = 20.6 * kRadPerDeg;

  bool contains(const Vec3& p_O) const;
};

// Scheduled windows, drop-outs and the volume: the part of occlusion the sensor model owns.
struct OcclusionParams {
  std::vector<OcclusionWindow> windows;
  DropoutParams dropout;
  MeasurementVolume volume;

  // Throws std::invalid_argument naming the field and value (windows with end < start or
  // non-finite ends, probabilities outside [0, 1], burst_mean_frames < 1, near >= far, ...).
  void validate() const;
};

// The per-frame decision. Stateful only through the burst state; cheap to reset.
class OcclusionModel {
 public:
  // Validates; drop-out draws come from `rng` (two uniforms per frame, always).
  OcclusionModel(const OcclusionParams& params, Rng rng);
  void reset();

  struct Decision {
    OtsHidden reason = OtsHidden::visible;
    std::uint8_t seen_mask = 0;  // spheres usable for the fit: in line of sight and in the volume
  };

  // For one frame exposed at t_ns with sphere centres p_i (in O) and line-of-sight mask
  // (bit i = sphere i seen by both lenses; bits beyond `sphere_count` ignored).
  Decision decide(TimeNs t_ns, const Vec3* sphere_centres_O, int sphere_count, std::uint8_t los_mask);

  bool in_window(TimeNs t_ns) const;
  const OcclusionParams& params() const { return params_; }

 private:
  OcclusionParams params_;
  std::vector<std::pair<TimeNs, TimeNs>> windows_ns_;
  Rng rng_;
  Rng run_rng_;
  bool in_burst_ = false;
};

}  // namespace otsimu::sensors
