#include "bench/studies/run_clip.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "bench/eval/metrics.hpp"
#include "fusion/so3.hpp"

namespace otsimu::bench {
namespace {

struct EstimateAt {
  TimeNs t_ns;
  Quat q_OM;
  Quat q_OM_reference;  // what the metrics compared it with at t_ns
};

}  // namespace

RunClip clip_of_run(const Scenario& s, const VariantSetup& setup, std::uint64_t run, std::size_t filter_index,
                    const std::vector<TimeNs>& frame_times) {
  if (filter_index >= s.filters.size())
    throw std::invalid_argument("clip_of_run: filter index " + std::to_string(filter_index) + " out of range (" +
                                std::to_string(s.filters.size()) + " filters)");
  const TruthTrajectory& truth = setup.tracking;
  const TimeNs truth_end_ns = truth.dt_ns * static_cast<TimeNs>(truth.samples.size() - 1);
  for (TimeNs t : frame_times)
    if (t < 0 || t > truth_end_ns)
      throw std::invalid_argument("clip_of_run: frame time " + std::to_string(ns_to_s(t)) +
                                  " s is outside the recorded truth [0, " + std::to_string(ns_to_s(truth_end_ns)) +
                                  "] s");

  std::vector<EstimateAt> estimates;
  std::vector<std::pair<TimeNs, bool>> ots_visible;  // by exposure time
  RunObserver observer;
  observer.filter_index = filter_index;
  observer.on_streams = [&](const sensors::SensorRun& sr) {
    ots_visible.reserve(sr.stream.ots.size());
    for (const OtsSample& o : sr.stream.ots) ots_visible.emplace_back(o.t_ns, o.visible);
    estimates.reserve(sr.stream.imu.size() / 2 + 1);
  };
  observer.on_estimate = [&](TimeNs t_ns, const FilterEstimate& est, const Quat* reference) {
    // A simulated run always has its truth as the reference.
    estimates.push_back({t_ns, est.q_OM, reference ? *reference : truth_on_grid(setup.tracking, t_ns).q_OM});
  };
  RunClip clip;
  clip.metrics = run_once(s, setup, run, nullptr, &observer);

  const double length_m = s.instrument_length_mm * 1e-3;
  clip.frames.reserve(frame_times.size());
  for (TimeNs t : frame_times) {
    render::ClipFrame f;
    // The frame shows the state at the filter's last IMU2 step at or before t (at most one IMU
    // period earlier), so the ghost and the truth beside it are of the same instant and the
    // error printed is the one the metrics score.
    const auto it = std::upper_bound(estimates.begin(), estimates.end(), t,
                                     [](TimeNs a, const EstimateAt& e) { return a < e.t_ns; });
    const bool has = it != estimates.begin() && t - std::prev(it)->t_ns <= s_to_ns(2.0 / s.imu2.rate_hz);
    f.t_ns = has ? std::prev(it)->t_ns : t;
    f.truth = truth_on_grid(truth, f.t_ns);
    f.has_estimate = has;
    if (has) {
      const EstimateAt& e = *std::prev(it);
      f.q_OM_est = e.q_OM;
      f.error_deg = so3::angle_between(e.q_OM_reference, e.q_OM) * kDegPerRad;
      f.tip_error_mm = metrics::tip_error_m(e.q_OM_reference, e.q_OM, truth.rig.p_MT_M, length_m) * 1e3;
    }
    const auto ot = std::upper_bound(ots_visible.begin(), ots_visible.end(), f.t_ns,
                                     [](TimeNs a, const std::pair<TimeNs, bool>& o) { return a < o.first; });
    f.visible = ot != ots_visible.begin() && std::prev(ot)->second;
    clip.frames.push_back(f);
  }
  return clip;
}

}  // namespace otsimu::bench
