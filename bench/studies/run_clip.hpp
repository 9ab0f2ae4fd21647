#pragma once
// The frames of a clip of one Monte Carlo run (`otsimu render`): the very run `otsimu bench`
// reports for that seed and run index (run_once with an observer, not a second copy of the loop),
// the chosen filter's estimate at each frame time, the OTS visibility the filter saw, and the
// errors shown in the overlay computed as the metrics compute them.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "bench/eval/runner.hpp"
#include "bench/scenario/scenario.hpp"
#include "sim/render/scene_renderer.hpp"

namespace otsimu::bench {

struct RunClip {
  std::vector<render::ClipFrame> frames;  // one per requested time, in order
  RunMetrics metrics;                     // of every filter, as `otsimu bench` reports the run
};

// Frame times are simulated times (t = 0: the start of the start-up rest) within the tracking
// truth; e.g. render::clip_frame_times(...). A frame before the filter's first fix has no estimate.
// The visibility of a frame is that of the last OTS frame exposed at or before its time (none yet:
// not visible). Throws std::invalid_argument for a filter index out of range or a time outside the
// truth.
RunClip clip_of_run(const Scenario& scenario, const VariantSetup& setup, std::uint64_t run, std::size_t filter_index,
                    const std::vector<TimeNs>& frame_times);

}  // namespace otsimu::bench
