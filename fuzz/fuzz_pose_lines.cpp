// The whitespace text recordings (bench/io/recording_io.hpp): 4x4 pose lines (read_pose_lines, as
// `otsimu pivot` and `replay --ots-format poses` read them) and plain `t x y z` IMU text
// (read_imu_text), the same input through both; its first byte picks read_imu_text's time unit.
// Documented errors: recording::RecordingError only.
#include <sstream>

#include "bench/io/recording_io.hpp"
#include "fuzz/recording_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  if (size == 0) return 0;
  const auto unit = static_cast<recording::TimeUnit>(data[0] % 4);
  const std::string body(fuzz::as_text(data + 1, size - 1));
  try {
    std::istringstream in(body);
    const recording::OtsRecording r = recording::read_pose_lines(in, "poses.txt");
    fuzz::check_ots(r.samples);
    fuzz::check_report(r.report, r.samples.size());
  } catch (const recording::RecordingError&) {
  }
  try {
    std::istringstream in(body);
    const recording::ImuTextSeries r = recording::read_imu_text(in, "imu.txt", unit);
    if (r.t_ns.size() != r.values.size()) fuzz::finding("t_ns and values of different lengths");
    for (std::size_t i = 1; i < r.t_ns.size(); ++i)
      if (!(r.t_ns[i] > r.t_ns[i - 1])) fuzz::finding("timestamps not strictly increasing");
    for (const Vec3& v : r.values)
      if (!v.allFinite()) fuzz::finding("a value that is not finite");
    fuzz::check_report(r.report, r.t_ns.size());
  } catch (const recording::RecordingError&) {
  }
  return 0;
}
