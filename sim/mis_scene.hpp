#pragma once
// The MIS scene of models/mis.xml posed along the analytic hand-held motion
// (sim/sensors/mis_motion.hpp), for line of sight and clips (issue 17, docs/trocar.md). The scene
// is in the OTS frame O; the model places it in its world W through the OTS body's pose.
//
// The occluder is the surgeon's other hand passing in front of the marker: parked until
// t_in - slide, it appears beside the marker (side_m along -x_O, where its forearm is), slides in
// front of it over slide_s (standoff_m towards the OTS from the sphere centroid, palm facing the
// OTS), follows the marker until t_out, slides back out to the side over slide_s and is parked.
// The OTS then loses the marker where fewer than three spheres are in line of sight from both
// lenses (Testbed::line_of_sight_mask; the OTS model's occlusion rule), not on a schedule.
#include <string>
#include <vector>

#include "fusion/types.hpp"
#include "sim/sensors/mis_motion.hpp"
#include "sim/sensors/truth.hpp"
#include "sim/testbed.hpp"
#include "sim/truth_recorder.hpp"

namespace otsimu::sim {

// models/mis.xml, found where default_testbed_model_path() finds testbed.xml.
std::string default_mis_model_path();

struct MisHandPass {
  double t_in_s = 10.0;      // in front of the marker from here
  double t_out_s = 15.0;     // until here
  double slide_s = 0.3;      // sliding in (before t_in) and out (after t_out)
  double standoff_m = 0.07;  // from the sphere centroid towards the OTS (-z_O)
  double side_m = 0.25;      // where it slides from and to: -x_O of the front position (the forearm's side)
  void validate() const;     // std::invalid_argument naming the field
};

// The hand's waypoints (palm centre, in W for an OTS at `ots`) every step_ns through the pass,
// with `park_W` before and after it (sim::hand_position_at interpolates them).
std::vector<HandWaypoint> mis_hand_waypoints(const sensors::MisScene& scene, const MisHandPass& pass, const OtsPose& ots,
                                             TimeNs step_ns, const Vec3& park_W);

// Poses models/mis.xml (bound as `testbed`; its World is changed) at the truth's time, the OTS
// put where the model file puts it: the marker at the truth's pose, the port at the scene's, the hand from
// the waypoints (W), then mj_kinematics.
void pose_mis(Testbed& testbed, const sensors::MisScene& scene, const TruthSample& truth,
              const std::vector<HandWaypoint>& hand);

// Sets each truth sample's sphere_visible_mask from the posed model's line of sight, evaluated on
// the first sample and then on the first sample period_ns or more after the last evaluation, and
// held in between.
void mark_mis_line_of_sight(TruthTrajectory& truth, const sensors::MisScene& scene, Testbed& testbed,
                            const std::vector<HandWaypoint>& hand, TimeNs period_ns);

}  // namespace otsimu::sim
