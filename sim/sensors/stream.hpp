#pragma once
// The time-ordered sample stream the sensor models produce, its merge into arrival order (what a
// filter consumes), and its CSV form (what `otsimu simulate` writes):
//
//   imu.csv    t_ns,sensor,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z
//              sensor is I1 or I2; gyro [rad/s], accel = specific force [m/s^2], sensor frame
//   ots.csv    t_ns,arrival_ns,visible,spheres_seen,qw,qx,qy,qz,px,py,pz,reason
//              q = R_OM (w first), p = p_OM_O [m]; visible 0/1; reason as occlusion.hpp's
//              to_string (optional column on reading)
//   truth.csv  t_ns,qw,qx,qy,qz,px,py,pz,tip_x,tip_y,tip_z,stage_angle_rad,sphere_mask,
//              q_OI1_w..z,q_OI2_w..z,omega_I1_x..z,omega_I2_x..z,f_I1_x..z,f_I2_x..z
//              (every TruthSample field; SI units; mask as an integer 0..15)
//
// One header line, one row per sample, ',' separated, '\n' line ends (readers accept "\r\n").
// imu.csv and ots.csv numbers are written in the shortest form that reads back to the same double
// (std::to_chars), so their round trip is exact. truth.csv numbers are rounded to 12 decimals
// (trailing zeros dropped; |x| >= 9e6 in the shortest exact form): a round trip is then exact to
// 5e-13 absolute for |x| < 1000 (0.5 pm, 1e-12 rad, 5e-13 m/s^2), which keeps writing 60 000
// rows per simulated minute fast.
// Readers check the header, the field count, every number (finite), and time order, and throw
// CsvError naming file:line:column.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/types.hpp"
#include "sim/sensors/imu_model.hpp"
#include "sim/sensors/occlusion.hpp"
#include "sim/sensors/ots_model.hpp"
#include "sim/sensors/truth.hpp"

namespace otsimu::sensors {

struct SampleStream {
  std::vector<ImuSample> imu;         // both IMUs, by t_ns (I1 before I2 at equal stamps)
  std::vector<OtsSample> ots;         // by exposure time
  std::vector<OtsHidden> ots_reason;  // why each OTS frame was hidden; parallel to `ots`, or empty
};

// Merges two time-ordered IMU streams (stable: at equal t_ns, I1 first, then input order).
std::vector<ImuSample> merge_imu(std::span<const ImuSample> a, std::span<const ImuSample> b);

// One event of the stream in the order a real-time consumer receives it: IMU samples arrive at
// their stamp (no IMU latency is modelled), OTS frames at arrival_ns. Ties: IMU before OTS,
// then by position in the stream. Filters use the event's own t_ns, not its arrival.
struct StreamEvent {
  enum class Kind : std::uint8_t { imu, ots };
  TimeNs arrival_ns = 0;
  Kind kind = Kind::imu;
  std::size_t index = 0;  // into SampleStream::imu or ::ots
};
std::vector<StreamEvent> arrival_order(const SampleStream& stream);

// Calls on_imu(const ImuSample&) and on_ots(const OtsSample&) in arrival order.
template <class OnImu, class OnOts>
void for_each_in_arrival_order(const SampleStream& stream, OnImu&& on_imu, OnOts&& on_ots) {
  for (const StreamEvent& e : arrival_order(stream)) {
    if (e.kind == StreamEvent::Kind::imu)
      on_imu(stream.imu[e.index]);
    else
      on_ots(stream.ots[e.index]);
  }
}

// All sensors of the rig, with one root seed per scenario: the streams are named "imu1", "imu2"
// and "ots" (rng.hpp), so each run's numbers depend only on (seed, run, name).
struct SensorSuiteParams {
  ImuParams imu1;
  ImuParams imu2;
  OtsParams ots;
};

// A simulated run: the stream plus the sensors' true errors (for metrics such as bias NEES).
struct SensorRun {
  SampleStream stream;
  ImuTurnOn imu1_turn_on;
  ImuTurnOn imu2_turn_on;
  std::vector<ImuBiasSample> imu1_bias;  // true total bias at each IMU1 reading
  std::vector<ImuBiasSample> imu2_bias;
};

// Both IMUs' inputs (ImuModel::inputs) for one truth and suite: the part of a run that does not
// depend on the run, made once per variant.
struct SensorInputs {
  ImuInputs imu1, imu2;
};
SensorInputs sensor_inputs(const TruthTrajectory& truth, const SensorSuiteParams& params);

// `inputs`, when given, must be sensor_inputs(truth, params): the same readings, without
// re-reading the truth per run.
SensorRun simulate_sensors(const TruthTrajectory& truth, const SensorSuiteParams& params,
                           std::uint64_t root_seed, std::uint64_t run_index, const SensorInputs* inputs = nullptr);
// Another recording of the same run's power-on session (the calibration poses before tracking):
// the IMUs keep their turn-on draws (biases, scale, misalignment) of simulate_sensors for this
// run, while every noise stream, and the OTS's, is independent of it (keyed by `session`).
SensorRun simulate_sensors_session(const TruthTrajectory& truth, const SensorSuiteParams& params,
                                   std::uint64_t root_seed, std::uint64_t run_index, std::string_view session);
// The same session over static poses (ImuModel/OtsModel::simulate_static): readings and frames
// only inside the poses' intervals, the bias processes running on between them.
SensorRun simulate_sensors_session(const StaticTruth& truth, const SensorSuiteParams& params,
                                   std::uint64_t root_seed, std::uint64_t run_index, std::string_view session);

// ---- CSV --------------------------------------------------------------------------------------

inline constexpr std::string_view kImuCsvHeader = "t_ns,sensor,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z";
inline constexpr std::string_view kOtsCsvHeader = "t_ns,arrival_ns,visible,spheres_seen,qw,qx,qy,qz,px,py,pz";
inline constexpr std::string_view kTruthCsvHeader =
    "t_ns,qw,qx,qy,qz,px,py,pz,tip_x,tip_y,tip_z,stage_angle_rad,sphere_mask,"
    "q_OI1_w,q_OI1_x,q_OI1_y,q_OI1_z,q_OI2_w,q_OI2_x,q_OI2_y,q_OI2_z,"
    "omega_I1_x,omega_I1_y,omega_I1_z,omega_I2_x,omega_I2_y,omega_I2_z,"
    "f_I1_x,f_I1_y,f_I1_z,f_I2_x,f_I2_y,f_I2_z";

// A malformed file or row. what() is "file:line:column: message"; line and column are 1-based
// (column counts characters from the start of the line).
class CsvError : public std::runtime_error {
 public:
  CsvError(std::string file, std::size_t line, std::size_t column, const std::string& message);
  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  std::size_t column() const { return column_; }

 private:
  std::string file_;
  std::size_t line_;
  std::size_t column_;
};

std::string format_imu_csv(std::span<const ImuSample> samples);
// With `reasons` (same length as samples) a trailing `reason` column is written.
std::string format_ots_csv(std::span<const OtsSample> samples, std::span<const OtsHidden> reasons = {});
std::string format_truth_csv(std::span<const TruthSample> samples);

// Write the text in one go; throw std::runtime_error naming the path when that fails.
void write_imu_csv(const std::filesystem::path& path, std::span<const ImuSample> samples);
void write_ots_csv(const std::filesystem::path& path, std::span<const OtsSample> samples,
                   std::span<const OtsHidden> reasons = {});
void write_truth_csv(const std::filesystem::path& path, std::span<const TruthSample> samples);
// The same text, written while the truth is recorded on another thread: each published chunk as
// it comes; returns once the recording has finished. An abandoned (failed) recording throws
// std::runtime_error and leaves a partial file.
void write_truth_csv(const std::filesystem::path& path, const TruthProgress& progress);
// imu.csv and ots.csv (with reasons when the stream has them) into `dir`, which must exist.
void write_stream_csv(const std::filesystem::path& dir, const SampleStream& stream);

// `source` names the text in error messages (normally the file's path).
std::vector<ImuSample> parse_imu_csv(std::string_view text, std::string_view source = "imu.csv");
struct OtsCsv {
  std::vector<OtsSample> samples;
  std::vector<OtsHidden> reasons;  // empty when the file has no reason column
};
OtsCsv parse_ots_csv(std::string_view text, std::string_view source = "ots.csv");
std::vector<TruthSample> parse_truth_csv(std::string_view text, std::string_view source = "truth.csv");

// Read a whole file and parse it; a missing file is a CsvError at line 0.
std::vector<ImuSample> read_imu_csv(const std::filesystem::path& path);
OtsCsv read_ots_csv(const std::filesystem::path& path);
std::vector<TruthSample> read_truth_csv(const std::filesystem::path& path);
// A TruthTrajectory from truth.csv: dt_ns from the first two rows (rows must be evenly spaced
// from t = 0), rig geometry as given (the CSV does not carry it).
TruthTrajectory read_truth_trajectory(const std::filesystem::path& path, const RigGeometry& rig = {});

}  // namespace otsimu::sensors
