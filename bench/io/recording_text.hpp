#pragma once
// The row machinery the recording readers share (recording_io.cpp, column_mapping.cpp): text
// fields and numbers, rotation checks, and the bookkeeping of accepted and skipped rows with its
// rejection rule. Internal to bench/io; the public interface is recording_io.hpp.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <istream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "bench/io/recording_io.hpp"

namespace otsimu::recording::detail {

std::string_view trim(std::string_view s);
std::string_view unquote(std::string_view s);
// Splits on `delim`; ' ' splits on runs of blanks and ignores leading/trailing ones. Fields are
// trimmed. Double quotes protect delimiters inside a field (no escaped quotes: numeric files).
void split_fields(std::string_view line, char delim, std::vector<std::string_view>& out);

enum class NumberStatus : std::uint8_t { ok, unparsable, non_finite };
NumberStatus parse_double(std::string_view s, double& out);
int unit_exponent(TimeUnit u);
// Rows whose time stamp is a finite number that overflows 64-bit ns in the declared unit (a
// column in ns read as s): counted for the rejection message's hint (thread-local, per read).
extern thread_local std::size_t g_time_overflows;
NumberStatus parse_time(std::string_view s, TimeUnit unit, TimeNs& out);

struct RotationCheck {
  bool ok = false;
  double defect = 0.0;
  Quat q = Quat::Identity();
};
RotationCheck check_matrix(const Mat3& M, double tolerance);
RotationCheck check_quat(const Quat& q, double tolerance);

// ---- the shared row bookkeeping -------------------------------------------------------------

class Bookkeeper {
 public:
  Bookkeeper(std::string_view source, const ReadOptions& options) : options_(options) {
    if (!(options.max_bad_fraction >= 0.0 && options.max_bad_fraction <= 1.0) ||
        !(options.rotation_tolerance > 0.0) || !(options.normalise_note_tolerance >= 0.0)) {
      std::ostringstream msg;
      msg << "recording: ReadOptions out of range: max_bad_fraction = " << options.max_bad_fraction
          << " (needs 0..1), rotation_tolerance = " << options.rotation_tolerance
          << " (needs > 0), normalise_note_tolerance = " << options.normalise_note_tolerance
          << " (needs >= 0)";
      throw std::invalid_argument(msg.str());
    }
    g_time_overflows = 0;
    report_.source = std::string(source);
  }

  // Next physical line; false at end of input. Strips a trailing '\r' (CRLF files) and a UTF-8
  // byte order mark before the first line. A line longer than kMaxLineBytes is an error: a file
  // of one endless line (a sparse file, binary data) is refused after that many bytes.
  bool next_line(std::istream& in, std::string& line) {
    line.clear();
    std::streambuf* sb = in.rdbuf();
    bool any = false;
    for (;;) {
      const int c = sb == nullptr ? std::char_traits<char>::eof() : sb->sbumpc();
      if (c == std::char_traits<char>::eof()) {
        in.setstate(std::ios::eofbit);
        if (!any) return false;
        break;
      }
      any = true;
      if (c == '\n') break;
      if (line.size() >= kMaxLineBytes) {
        std::ostringstream msg;
        msg << report_.source << ": line " << report_.lines + 1 << " is longer than "
            << kMaxLineBytes << " bytes: not a text recording of rows";
        throw RecordingError(msg.str(), report_);
      }
      line.push_back(static_cast<char>(c));
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (report_.lines == 0 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    ++report_.lines;
    return true;
  }
  std::size_t line_no() const { return report_.lines; }

  void data_row() { ++report_.data_rows; }

  void skip(RowIssue kind) {
    IssueCount& ic = report_.issues[static_cast<std::size_t>(kind)];
    ++ic.count;
    if (ic.first_lines.size() < options_.lines_kept) ic.first_lines.push_back(line_no());
  }

  // Time order against the last accepted row; counts and returns false when out of order.
  bool time_in_order(TimeNs t) {
    if (have_last_ && t < last_t_) {
      skip(RowIssue::time_backwards);
      return false;
    }
    if (have_last_ && t == last_t_) {
      skip(RowIssue::duplicate_timestamp);
      return false;
    }
    return true;
  }

  void accept(TimeNs t, double rotation_defect = 0.0) {
    ++report_.accepted_rows;
    if (have_last_) spacings_.push_back(t - last_t_);
    have_last_ = true;
    last_t_ = t;
    report_.max_rotation_defect = std::max(report_.max_rotation_defect, rotation_defect);
    if (rotation_defect > options_.normalise_note_tolerance) {
      ++report_.rotations_normalised.count;
      if (report_.rotations_normalised.first_lines.size() < options_.lines_kept)
        report_.rotations_normalised.first_lines.push_back(line_no());
    }
  }

  const ReadOptions& options() const { return options_; }
  ReadReport& report() { return report_; }

  // Spacing statistics, then the rejection rule.
  ReadReport finish() {
    if (!spacings_.empty()) {
      auto mid = spacings_.begin() + static_cast<std::ptrdiff_t>(spacings_.size() / 2);
      std::nth_element(spacings_.begin(), mid, spacings_.end());
      report_.median_spacing_ns = *mid;
      report_.min_spacing_ns = *std::min_element(spacings_.begin(), spacings_.end());
      report_.max_spacing_ns = *std::max_element(spacings_.begin(), spacings_.end());
    }
    const std::size_t bad = report_.skipped_rows();
    const double fraction =
        report_.data_rows > 0 ? static_cast<double>(bad) / static_cast<double>(report_.data_rows) : 0.0;
    if (report_.accepted_rows == 0 || fraction > options_.max_bad_fraction) {
      std::ostringstream msg;
      if (report_.data_rows == 0) {
        // "0 of 0 data rows are bad" said nothing: say what the file holds.
        msg << report_.source << ": rejected: no data rows in " << report_.lines << " line(s)"
            << (report_.lines == 0 ? " (an empty file)" : " (only a header, comments or rows of another sensor?)");
        throw RecordingError(msg.str(), report_);
      }
      msg << report_.source << ": rejected: " << bad << " of " << report_.data_rows
          << " data rows are bad";
      if (report_.data_rows > 0) {
        msg << " (" << 100.0 * fraction << " %, limit " << 100.0 * options_.max_bad_fraction << " %)";
      }
      if (report_.accepted_rows == 0) msg << ", no row accepted";
      if (g_time_overflows * 2 > bad)
        msg << "; " << g_time_overflows << " time stamps overflow 64-bit nanoseconds in the declared time unit: the "
            << "time column is probably in a finer unit (ms, us or ns; declare it, e.g. time=t_ns:ns)";
      const std::string s = report_.summary();
      if (!s.empty()) msg << "\n" << s;
      throw RecordingError(msg.str(), report_);
    }
    return report_;
  }

 private:
  ReadOptions options_;
  ReadReport report_;
  bool have_last_ = false;
  TimeNs last_t_ = 0;
  std::vector<TimeNs> spacings_;
};

bool is_comment_or_blank(std::string_view line, const std::string& prefix);
// A regular file (after symlinks) of at most kMaxRecordingBytes: not a directory, a device such
// as /dev/zero, a FIFO or a symlink loop.
std::ifstream open_or_throw(const std::filesystem::path& file);
// A header name for a message: non-printable bytes as \xNN, cut after 40 bytes.
std::string shown(std::string_view s);
// Shortest text that reads back as the same double.
std::string shortest(double v);
// A sample rate a recording can have: above 1e9 Hz consecutive samples would share a nanosecond.
constexpr double kMaxRateHz = 1e9;
inline bool valid_rate(double hz) { return hz > 0.0 && hz <= kMaxRateHz; }

inline bool is_set(const ColumnRef& r) { return !r.name.empty() || r.index >= 0; }

}  // namespace otsimu::recording::detail
