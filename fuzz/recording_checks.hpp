#pragma once
// Postconditions of the recording readers (bench/io/recording_io.hpp), checked on what they accept.
#include <cmath>
#include <span>

#include "bench/io/recording_io.hpp"
#include "fuzz/fuzz_common.hpp"

namespace otsimu::fuzz {

inline void check_report(const recording::ReadReport& r, std::size_t samples) {
  if (r.accepted_rows != samples) finding("accepted_rows differs from the samples returned");
  if (r.accepted_rows + r.skipped_rows() != r.data_rows) finding("accepted + skipped != data rows");
  if (r.data_rows > r.lines) finding("more data rows than lines");
  if (r.min_spacing_ns > r.median_spacing_ns || r.median_spacing_ns > r.max_spacing_ns)
    finding("spacings out of order");
  (void)r.summary();
}

template <class Sample>
void check_times(std::span<const Sample> s) {
  for (std::size_t i = 1; i < s.size(); ++i)
    if (!(s[i].t_ns > s[i - 1].t_ns)) finding("timestamps not strictly increasing");
}

inline void check_ots(std::span<const OtsSample> s) {
  check_times(s);
  for (const OtsSample& x : s) {
    if (!x.visible) continue;
    if (!x.p_OM_O.allFinite() || !x.q_OM.coeffs().allFinite()) finding("a visible pose that is not finite");
    if (std::abs(x.q_OM.norm() - 1.0) > 1e-9) finding("a visible pose whose quaternion is not unit");
  }
}

inline void check_imu(std::span<const ImuSample> s) {
  check_times(s);
  for (const ImuSample& x : s)
    if (!x.gyro_rad_s.allFinite() || !x.accel_m_s2.allFinite()) finding("an IMU sample that is not finite");
}

}  // namespace otsimu::fuzz
