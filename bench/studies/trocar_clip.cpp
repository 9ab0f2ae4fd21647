#include "bench/studies/trocar_clip.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "bench/eval/runner.hpp"
#include "fusion/so3.hpp"

namespace otsimu::bench {

std::vector<render::ClipFrame> trocar_clip_frames(const TrocarScenario& s, const TruthTrajectory& truth,
                                                  const std::vector<TrocarState>& states,
                                                  const std::vector<TimeNs>& frame_times) {
  const sensors::MisScene scene = mis_scene(s);
  const TimeNs truth_end = truth.samples.empty() ? -1 : truth.samples.back().t_ns;
  std::vector<render::ClipFrame> frames;
  frames.reserve(frame_times.size());
  for (const TimeNs t : frame_times) {
    if (t < 0 || t > truth_end) {
      throw std::invalid_argument("trocar clip: frame time " + std::to_string(ns_to_s(t)) +
                                  " s lies outside the truth (0 to " + std::to_string(ns_to_s(truth_end)) + " s)");
    }
    render::ClipFrame f;
    f.t_ns = t;
    f.truth = truth_on_grid(truth, t);
    f.port_O = sensors::mis_state(scene, ns_to_s(t)).port_O;
    const auto after = std::upper_bound(states.begin(), states.end(), t,
                                        [](TimeNs x, const TrocarState& st) { return x < st.t_ns; });
    f.has_estimate = after != states.begin();
    f.visible = f.has_estimate && (after - 1)->visible;
    if (f.has_estimate) {
      const TrocarState& st = *(after - 1);
      f.q_OM_est = st.q_OM;
      f.tip_O_est = st.tip_O;
      f.error_deg = so3::angle_between(st.q_OM, f.truth.q_OM) * kDegPerRad;
      f.tip_error_mm = (st.tip_O - f.truth.p_OT_O).norm() * 1e3;
      if (st.port_set) {
        f.port_O_est = st.port_O;
        f.port_error_mm = (st.port_O - *f.port_O).norm() * 1e3;
      }
    }
    frames.push_back(f);
  }
  return frames;
}

}  // namespace otsimu::bench
