#pragma once
// Readers for users' own recordings (real trackers and IMUs) into the project's sample structs
// (fusion/types.hpp: SI units, int64 ns). Three formats:
//
//  1. Pose lines (read_pose_lines), as scikit-surgery / NDI tool exports and
//     ../shared/data/pivot-poses/pivot_poses.txt: one 4x4 homogeneous transform per line,
//       timestamp_ns r00 r01 r02 t0 r10 r11 r12 t1 r20 r21 r22 t2 0 0 0 1
//     whitespace separated, translation in mm, lines starting with '#' are comments.
//     Every accepted line becomes an OtsSample with visible = true.
//
//  2. Generic CSV (read_ots_csv, read_imu_csv) described by a ColumnMapping, usually parsed from
//     a compact spec string (grammar below).
//
//  3. Plain IMU text (read_imu_text): `t x y z` per line, whitespace separated, `#` comments, as
//     ../shared/data/xsens-multipose/*.txt; values are returned as they are (raw ADC counts
//     there), no unit conversion.
//
// Row checking, the same for all formats. A data row is skipped and counted by kind, with the
// first few line numbers (1-based, as an editor shows them), when it has the wrong number of
// fields, a field that is not a number, a NaN or infinite value, a rotation that is not a
// rotation beyond ReadOptions::rotation_tolerance, a homogeneous bottom row other than 0 0 0 1, a
// timestamp below the previous accepted one, or the same timestamp as it. When the skipped rows
// exceed ReadOptions::max_bad_fraction of the data rows (or none is left), the file is rejected:
// RecordingError, whose message lists the counts and line numbers.
//
// What is repaired, and how it is recorded: rotations within the tolerance are projected onto
// SO(3) (quaternion normalised; matrix replaced by its nearest rotation, the polar factor),
// because text files carry a finite number of digits and everything downstream assumes exact
// rotations. Each row whose defect exceeds ReadOptions::normalise_note_tolerance (default 1e-6,
// above what 7+ printed digits produce) is counted in ReadReport::rotations_normalised, and the
// largest defect seen is kept. Nothing else is changed: no reordering, no interpolation, no
// de-duplication other than skipping.
//
// ---------------------------------------------------------------------------------------------
// Column-mapping spec grammar (ColumnMapping::parse). Items are separated by ',', and a token
// without '=' continues the column list of the item before it:
//
//   spec  := item (',' item)*
//   item  := key '=' value (',' value)* [':' option]
//   col   := NAME          a header name (the file must have a header line)
//          | '#' INDEX     a 0-based field index
//
//   key        values                    option (default first)          meaning
//   time       col                       s | ms | us | ns                timestamp column
//   quat       col col col col           wxyz | xyzw                     orientation R_OM as a quaternion
//   rot        9 cols                    -                               R_OM row-major r00 r01 ... r22
//   pos        col col col               m | mm                          p_OM_O
//   gyro       col col col               rad/s | deg/s                   angular velocity
//   accel      col col col               m/s2 | m/s^2 | g0               specific force (g0 = 9.80665)
//   visible    col                       -                               nonzero = marker seen (OTS only)
//   spheres    col                       -                               fiducials seen (OTS only)
//   arrival    col                       s | ms | us | ns                host arrival time (OTS only;
//                                                                        default: the time column)
//   select     col ':' VALUE             -                               keep only rows whose field is
//                                                                        VALUE (e.g. `sensor:I2` of
//                                                                        otsimu's imu.csv); the other
//                                                                        rows are not data rows here
//   delim      comma | semicolon | tab | pipe | space | whitespace       field separator (default comma;
//                                                                        space and whitespace split on
//                                                                        any run of blanks)
//   header     yes | no                  -                               default: yes if any column is
//                                                                        given by NAME, else no
//   comment    PREFIX | none             -                               comment-line prefix (default #)
//   columns    N                         -                               expected field count without
//                                                                        a header (default: the count
//                                                                        of the first data row that
//                                                                        holds every mapped column)
//
// Example: "time=t:s,quat=qw,qx,qy,qz:wxyz,pos=px,py,pz:mm"
//          "time=t_ns:ns,gyro=gyro_x,gyro_y,gyro_z,accel=accel_x,accel_y,accel_z,select=sensor:I2"
//          "delim=whitespace,time=#0:ns,rot=#1,#2,#3,#5,#6,#7,#9,#10,#11,pos=#4,#8,#12:mm"
// Keys are unique; an unknown key, an option not in the table, or the wrong number of columns
// is a std::invalid_argument naming the offending text. Names may not
// contain ',', '=' or ':'; surrounding blanks and double quotes in header names are ignored.
// Defaults are SI (s, m, rad/s, m/s^2): a file in mm must say so.
// ---------------------------------------------------------------------------------------------
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fusion/types.hpp"

namespace otsimu::recording {

enum class TimeUnit : std::uint8_t { s, ms, us, ns };
enum class OrientationFormat : std::uint8_t { none, quat_wxyz, quat_xyzw, matrix_row_major };
enum class LengthUnit : std::uint8_t { m, mm };
enum class GyroUnit : std::uint8_t { rad_s, deg_s };
enum class AccelUnit : std::uint8_t { m_s2, g0 };

// A column by header name, or by 0-based index when name is empty.
struct ColumnRef {
  std::string name;
  int index = -1;
  bool operator==(const ColumnRef&) const = default;
};

struct ColumnMapping {
  char delimiter = ',';  // ' ' means any run of spaces and tabs
  bool has_header = true;
  std::string comment_prefix = "#";  // empty: no comment lines
  int column_count = 0;              // expected fields without a header; 0 = from first data row

  ColumnRef time;  // required
  TimeUnit time_unit = TimeUnit::s;

  OrientationFormat orientation_format = OrientationFormat::none;
  std::vector<ColumnRef> orientation;  // 4 (quaternion) or 9 (row-major matrix)
  std::vector<ColumnRef> position;     // 3
  LengthUnit position_unit = LengthUnit::m;
  ColumnRef visible;                   // optional (unset: every row is visible)
  ColumnRef spheres;                   // optional (unset: spheres_seen = 0, unknown)
  ColumnRef arrival;                   // optional (unset: arrival_ns = t_ns)
  TimeUnit arrival_unit = TimeUnit::s;

  // Optional row selection: only rows whose `select` field equals select_value are read; the
  // others are not data rows (neither counted nor checked), so one file can hold several sensors.
  ColumnRef select;
  std::string select_value;

  std::vector<ColumnRef> gyro;   // 3
  GyroUnit gyro_unit = GyroUnit::rad_s;
  std::vector<ColumnRef> accel;  // 3
  AccelUnit accel_unit = AccelUnit::m_s2;

  // Parses the spec grammar above; throws std::invalid_argument naming the bad item.
  static ColumnMapping parse(std::string_view spec);
  // Canonical spec string; parse(to_spec()) == *this.
  std::string to_spec() const;

  bool has_pose() const { return orientation_format != OrientationFormat::none && !position.empty(); }
  bool has_imu() const { return !gyro.empty() && !accel.empty(); }
  bool operator==(const ColumnMapping&) const = default;
};

// Tolerances and rejection threshold. Defaults documented per field.
// Limits on a recording (README, "Limits and guarantees"): a regular file (after symlinks) of at
// most kMaxRecordingBytes, lines of at most kMaxLineBytes. Lines are read one at a time, so the
// memory a read takes follows the rows kept, not the file's size.
inline constexpr std::uintmax_t kMaxRecordingBytes = std::uintmax_t{1} << 30;
inline constexpr std::size_t kMaxLineBytes = std::size_t{1} << 16;

struct ReadOptions {
  // Reject the file when skipped rows / data rows exceeds this (0.5: bad rows dominate).
  double max_bad_fraction = 0.5;
  // Largest accepted rotation defect: | |q| - 1 | for quaternions, max |R^T R - I| entry for
  // matrices (which must also have det > 0). Beyond it the row is skipped (non_unit_rotation).
  double rotation_tolerance = 1e-3;
  // Projections with a defect above this are counted in ReadReport::rotations_normalised.
  double normalise_note_tolerance = 1e-6;
  // How many line numbers each issue kind keeps.
  std::size_t lines_kept = 8;
};

enum class RowIssue : std::uint8_t {
  wrong_column_count,
  unparsable_number,
  non_finite,
  non_unit_rotation,
  bad_homogeneous_row,  // pose lines: last row of the 4x4 is not 0 0 0 1
  time_backwards,       // below the previous accepted timestamp
  duplicate_timestamp,  // equal to the previous accepted timestamp
};
inline constexpr std::size_t kRowIssueCount = 7;
std::string_view to_string(RowIssue issue);

struct IssueCount {
  std::size_t count = 0;
  std::vector<std::size_t> first_lines;  // 1-based, at most ReadOptions::lines_kept
};

struct ReadReport {
  std::string source;            // file name or the caller's label
  std::size_t lines = 0;         // physical lines read
  std::size_t data_rows = 0;     // lines that are not blank, comments or the header
  std::size_t accepted_rows = 0;
  std::array<IssueCount, kRowIssueCount> issues{};
  IssueCount rotations_normalised;     // accepted rows whose rotation was projected noticeably
  double max_rotation_defect = 0.0;    // over accepted rows
  // Spacing of accepted timestamps [ns] (0 with fewer than two rows): timing jitter at a glance.
  TimeNs median_spacing_ns = 0, min_spacing_ns = 0, max_spacing_ns = 0;

  const IssueCount& issue(RowIssue k) const { return issues[static_cast<std::size_t>(k)]; }
  std::size_t skipped_rows() const;
  // One line per non-zero count, e.g. "non_finite: 3 (lines 7, 9, 12)".
  std::string summary() const;
};

// Everything wrong with a file as a whole: cannot be opened, header lacks a named column, or
// rejected because bad rows dominate. Carries the report so far.
class RecordingError : public std::runtime_error {
 public:
  RecordingError(const std::string& what, ReadReport report)
      : std::runtime_error(what), report_(std::move(report)) {}
  const ReadReport& report() const { return report_; }

 private:
  ReadReport report_;
};

struct OtsRecording {
  std::vector<OtsSample> samples;  // time ordered, strictly increasing t_ns
  ReadReport report;
};

struct ImuRecording {
  std::vector<ImuSample> samples;
  ReadReport report;
};

struct ImuTextSeries {
  std::vector<TimeNs> t_ns;
  std::vector<Vec3> values;  // as in the file (no unit conversion)
  ReadReport report;
};

// Pose lines (format 1). arrival_ns = t_ns and spheres_seen = 0 (the format records neither).
OtsRecording read_pose_lines(const std::filesystem::path& file, const ReadOptions& options = {});
OtsRecording read_pose_lines(std::istream& in, std::string_view source, const ReadOptions& options = {});

// Generic CSV (format 2). The mapping needs time, an orientation and a position; an optional
// visible column marks occluded rows, whose pose fields are then not read (they may be empty or
// NaN). Throws std::invalid_argument when the mapping lacks what the reader needs.
OtsRecording read_ots_csv(const std::filesystem::path& file, const ColumnMapping& mapping,
                          const ReadOptions& options = {});
OtsRecording read_ots_csv(std::istream& in, std::string_view source, const ColumnMapping& mapping,
                          const ReadOptions& options = {});

// Generic CSV of one IMU: the mapping needs time, gyro and accel.
ImuRecording read_imu_csv(const std::filesystem::path& file, const ColumnMapping& mapping, ImuId imu,
                          const ReadOptions& options = {});
ImuRecording read_imu_csv(std::istream& in, std::string_view source, const ColumnMapping& mapping,
                          ImuId imu, const ReadOptions& options = {});

// Plain `t x y z` text (format 3).
ImuTextSeries read_imu_text(const std::filesystem::path& file, TimeUnit time_unit = TimeUnit::s,
                            const ReadOptions& options = {});
ImuTextSeries read_imu_text(std::istream& in, std::string_view source, TimeUnit time_unit = TimeUnit::s,
                            const ReadOptions& options = {});

// Exact decimal timestamp parsing ("1378476416.922755200" s -> 1378476416922755200 ns without
// the ~200 ns a double would lose), rounding half away from zero below 1 ns. Accepts a sign,
// a fraction and an exponent. false when the text is not a number or overflows int64 ns.
bool parse_time_ns(std::string_view text, TimeUnit unit, TimeNs& out);

}  // namespace otsimu::recording
