#pragma once
// Reader for IMU + optical recordings stored as HDF5 datasets, one row per sample on a common
// clock, as the BROAD dataset (../shared/data/broad/README.md) delivers them:
//
//   imu_gyr  N x 3  rad/s        imu_acc  N x 3  m/s^2
//   opt_quat N x 4  [w x y z], NaN rows where the optical system lost the markers
//   opt_pos  N x 3  m            movement N      nonzero inside the movement phase
//   attribute sampling_rate [Hz] (in BROAD an attribute of the root group)
//
// Sample i is at t_ns = round(i * 1e9 / rate). The IMU becomes ImuId::I2 (the IMU on the
// marker); the optical stream becomes OtsSamples for the frames in which the marker was seen.
//
// ---------------------------------------------------------------------------------------------
// Layout spec grammar (Hdf5Layout::parse). Either the preset name `broad` alone, or items
// separated by ',':
//
//   spec := 'broad' | item (',' item)*
//   item := key '=' value [':' option]
//
//   key       value     option (default first)   meaning
//   gyro      DATASET   -                        N x 3 angular velocity [rad/s]       (required)
//   accel     DATASET   -                        N x 3 specific force [m/s^2]         (required)
//   quat      DATASET   wxyz | xyzw              N x 4 orientation R_OM               (required)
//   pos       DATASET   -                        N x 3 position p_OM_O [m]; omitted: p_OM_O = 0
//   movement  DATASET   -                        N (or N x 1) movement flags; omitted: none read
//   rate      ATTRIBUTE -                        sampling rate [Hz], looked up on the root group,
//                                                then on the gyro dataset
//   rate_hz   NUMBER    -                        sampling rate given by the caller [Hz]; when set
//                                                (> 0) the rate attribute is not read
//
// DATASET is a path inside the file ("imu_gyr", "/sensors/gyro"). Keys are unique; a spec
// that leaves out rate and rate_hz must have its rate given some other way (Hdf5Layout::rate_hz)
// or the read fails. An unknown key, an option not in the table, a missing required key, an
// empty value or a rate_hz that is not a positive number is a std::invalid_argument naming the
// offending text. Names may not contain ',', '=' or ':'. Surrounding blanks are ignored.
//
// Example: "gyro=imu_gyr,accel=imu_acc,quat=opt_quat,pos=opt_pos,movement=movement,rate=sampling_rate"
//          (= "broad"), "gyro=g,accel=a,quat=q:xyzw,rate_hz=100"
// ---------------------------------------------------------------------------------------------
//
// Row checking (the rules of recording_io.hpp, adapted to arrays):
//  - IMU: a row with a NaN or infinite value in gyro or accel is skipped (non_finite).
//  - Optical: a row whose quaternion holds a NaN is an occlusion, not a bad row: it is counted in
//    Hdf5Recording::ots_lost and left out (its position is not read). Infinite values, or a NaN
//    position beside a valid quaternion, are non_finite. A quaternion whose norm is off by more
//    than ReadOptions::rotation_tolerance is skipped (non_unit_rotation); one within it is
//    normalised, counted in rotations_normalised when above normalise_note_tolerance.
//  - Report fields: lines = N (rows in the datasets); data_rows = the rows that carry data
//    (IMU: N; optical: N - ots_lost); IssueCount::first_lines hold 0-based row indices, as h5dump
//    prints them (not 1-based text lines). Spacings are those of the accepted rows' timestamps
//    (for the optical stream the largest is the longest occlusion).
//  - Rejection, per stream: when skipped rows exceed ReadOptions::max_bad_fraction of its
//    data_rows, or no row is accepted (for the optical stream: the marker was never seen), a
//    RecordingError carrying that stream's report.
//
// File-level errors (RecordingError; message starts with the file name and names the dataset
// and the layout key): not a regular file, larger than kHdf5MaxFileBytes, cannot be opened, not
// HDF5, a dataset missing (the message lists the datasets the file has), a dataset that is not
// numeric or of the wrong shape ("opt_quat: expected N x 4, got 58412 x 3"), datasets of
// different lengths, more than kHdf5MaxRows rows, a missing, non-numeric or non-positive rate.
// Because files may come from anywhere, the reader refuses datasets and links that reach outside
// the file (external links, external raw storage, virtual datasets) and does not load HDF5 filter
// plugins. HDF5's own error printing to stderr is switched off while reading (and restored
// after). Reads are serialised by a mutex: the HDF5 library build is not assumed thread safe.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "bench/io/recording_io.hpp"
#include "fusion/types.hpp"

namespace otsimu::recording {

// Hostile-input bounds: a larger file, or a dataset declaring more rows (compressed data may
// claim far more rows than the file holds), is refused before anything is read.
inline constexpr std::uintmax_t kHdf5MaxFileBytes = std::uintmax_t{2} << 30;  // 2 GiB
inline constexpr std::size_t kHdf5MaxRows = 50'000'000;  // ~48 h at 285.714 Hz

// Which datasets hold what (grammar above). Default-constructed = the BROAD layout.
struct Hdf5Layout {
  std::string gyro = "imu_gyr", accel = "imu_acc", quat = "opt_quat", pos = "opt_pos",
              movement = "movement", rate = "sampling_rate";  // pos, movement, rate: "" = none
  bool quat_wxyz = true;  // false: the quaternion columns are [x y z w] (":xyzw")
  double rate_hz = 0;     // > 0: the sampling rate, and the rate attribute is not read

  // Parses the spec grammar above; throws std::invalid_argument naming the bad item.
  static Hdf5Layout parse(std::string_view spec);
  // The BROAD layout (= Hdf5Layout{}).
  static Hdf5Layout broad();
  // Canonical spec string (every key that is set); parse(to_spec()) == *this.
  std::string to_spec() const;

  bool operator==(const Hdf5Layout&) const = default;
};

struct Hdf5Recording {
  std::vector<ImuSample> imu;  // ImuId::I2, t_ns = round(i * 1e9 / rate), bad rows left out
  // Frames with the marker seen (visible = true), arrival_ns = t_ns, spheres_seen = 0 (unknown),
  // p_OM_O from pos (zero without a pos dataset).
  std::vector<OtsSample> ots;
  std::size_t ots_lost = 0;  // rows with a NaN quaternion: marker not seen (not counted as bad)
  // Every row's movement flag (0 or 1) and time; both empty without a movement dataset.
  std::vector<TimeNs> movement_t_ns;
  std::vector<std::uint8_t> movement;
  double rate_hz = 0;  // the rate used (attribute or caller's)
  // source = "<file>:<gyro>+<accel>" and "<file>:<quat>[+<pos>]".
  ReadReport imu_report, ots_report;
};

Hdf5Recording read_hdf5_recording(const std::filesystem::path& file, const Hdf5Layout& layout = Hdf5Layout::broad(),
                                  const ReadOptions& options = {});

}  // namespace otsimu::recording
