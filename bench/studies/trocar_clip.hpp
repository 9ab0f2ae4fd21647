#pragma once
// The frames of a clip of one trocar run (`otsimu trocar --clip`, issue 17): at each frame time
// the truth, the constrained filter's orientation, tip and port (its state at the last IMU2 sample
// at or before the frame), the true port, the OTS visibility the filter saw, and the errors.
#include <vector>

#include "bench/studies/trocar.hpp"
#include "sim/render/scene_renderer.hpp"

namespace otsimu::bench {

// Frame times within the truth; a frame before the filter's first state has no estimate. Throws
// std::invalid_argument for a time outside the truth.
std::vector<render::ClipFrame> trocar_clip_frames(const TrocarScenario& s, const TruthTrajectory& truth,
                                                  const std::vector<TrocarState>& states,
                                                  const std::vector<TimeNs>& frame_times);

}  // namespace otsimu::bench
