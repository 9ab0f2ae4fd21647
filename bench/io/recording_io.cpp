#include "bench/io/recording_io.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <limits>
#include <optional>
#include <sstream>

#include <Eigen/SVD>

#include "bench/io/recording_text.hpp"

namespace otsimu::recording {

using namespace detail;

// ---- public: small pieces -------------------------------------------------------------------

std::string_view to_string(RowIssue issue) {
  switch (issue) {
    case RowIssue::wrong_column_count: return "wrong_column_count";
    case RowIssue::unparsable_number: return "unparsable_number";
    case RowIssue::non_finite: return "non_finite";
    case RowIssue::non_unit_rotation: return "non_unit_rotation";
    case RowIssue::bad_homogeneous_row: return "bad_homogeneous_row";
    case RowIssue::time_backwards: return "time_backwards";
    case RowIssue::duplicate_timestamp: return "duplicate_timestamp";
  }
  return "unknown";
}

std::size_t ReadReport::skipped_rows() const {
  std::size_t n = 0;
  for (const IssueCount& ic : issues) n += ic.count;
  return n;
}

std::string ReadReport::summary() const {
  std::ostringstream out;
  bool first = true;
  const auto line = [&](std::string_view name, const IssueCount& ic) {
    if (ic.count == 0) return;
    if (!first) out << "\n";
    first = false;
    out << name << ": " << ic.count << " (line" << (ic.first_lines.size() > 1 ? "s " : " ");
    for (std::size_t i = 0; i < ic.first_lines.size(); ++i) out << (i ? ", " : "") << ic.first_lines[i];
    if (ic.count > ic.first_lines.size()) out << ", ...";
    out << ")";
  };
  for (std::size_t k = 0; k < kRowIssueCount; ++k) line(to_string(static_cast<RowIssue>(k)), issues[k]);
  line("rotations_normalised", rotations_normalised);
  return out.str();
}

bool parse_time_ns(std::string_view text, TimeUnit unit, TimeNs& out) {
  std::string_view s = trim(text);
  bool negative = false;
  if (!s.empty() && (s.front() == '+' || s.front() == '-')) {
    negative = s.front() == '-';
    s.remove_prefix(1);
  }
  // Mantissa digits (integer and fraction, leading zeros dropped) and the decimal exponent.
  std::string digits;
  int exp10 = unit_exponent(unit);
  bool any_digit = false;
  bool in_fraction = false;
  std::size_t i = 0;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (c >= '0' && c <= '9') {
      any_digit = true;
      if (!(digits.empty() && c == '0')) digits.push_back(c);
      if (in_fraction) --exp10;
    } else if (c == '.' && !in_fraction) {
      in_fraction = true;
    } else {
      break;
    }
  }
  if (!any_digit) return false;
  if (i < s.size()) {
    if (s[i] != 'e' && s[i] != 'E') return false;
    int e = 0;
    std::string_view es = s.substr(i + 1);
    if (!es.empty() && es.front() == '+') es.remove_prefix(1);
    const auto res = std::from_chars(es.data(), es.data() + es.size(), e);
    if (es.empty() || res.ec != std::errc() || res.ptr != es.data() + es.size()) return false;
    // Beyond +-100 the value is 0 or certainly overflows; clamping keeps the loops short.
    exp10 += std::clamp(e, -100, 100);
  }
  // Drop digits below 1 ns, rounding half away from zero on the first dropped digit.
  bool round_up = false;
  if (exp10 < 0) {
    const auto drop = static_cast<std::size_t>(-exp10);
    if (drop > digits.size()) {
      digits.clear();
    } else {
      round_up = digits[digits.size() - drop] >= '5';
      digits.resize(digits.size() - drop);
    }
    exp10 = 0;
  }
  constexpr std::uint64_t kMax = static_cast<std::uint64_t>(std::numeric_limits<TimeNs>::max());
  std::uint64_t acc = 0;
  const auto push = [&](unsigned d) {
    if (acc > (kMax - d) / 10) return false;
    acc = acc * 10 + d;
    return true;
  };
  for (const char c : digits)
    if (!push(static_cast<unsigned>(c - '0'))) return false;
  for (int k = 0; k < exp10; ++k)
    if (acc != 0 && !push(0)) return false;
  if (round_up) {
    if (acc == kMax) return false;
    ++acc;
  }
  out = negative ? -static_cast<TimeNs>(acc) : static_cast<TimeNs>(acc);
  return true;
}
// ---- readers --------------------------------------------------------------------------------

OtsRecording read_pose_lines(std::istream& in, std::string_view source, const ReadOptions& options) {
  Bookkeeper book(source, options);
  OtsRecording rec;
  std::string line;
  std::vector<std::string_view> f;
  const std::string comment = "#";
  while (book.next_line(in, line)) {
    if (is_comment_or_blank(line, comment)) continue;
    book.data_row();
    split_fields(line, ' ', f);
    if (f.size() != 17) {
      book.skip(RowIssue::wrong_column_count);
      continue;
    }
    TimeNs t = 0;
    NumberStatus st = parse_time(f[0], TimeUnit::ns, t);
    std::array<double, 16> v{};
    for (std::size_t k = 0; k < 16 && st != NumberStatus::unparsable; ++k) {
      const NumberStatus sk = parse_double(f[k + 1], v[k]);
      if (sk != NumberStatus::ok) st = sk;
    }
    if (st != NumberStatus::ok) {
      book.skip(st == NumberStatus::unparsable ? RowIssue::unparsable_number : RowIssue::non_finite);
      continue;
    }
    // Bottom row exactly 0 0 0 1 up to print rounding: anything else is not a rigid transform.
    if (std::abs(v[12]) > 1e-9 || std::abs(v[13]) > 1e-9 || std::abs(v[14]) > 1e-9 ||
        std::abs(v[15] - 1.0) > 1e-9) {
      book.skip(RowIssue::bad_homogeneous_row);
      continue;
    }
    Mat3 R;
    R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    const RotationCheck rc = check_matrix(R, options.rotation_tolerance);
    if (!rc.ok) {
      book.skip(RowIssue::non_unit_rotation);
      continue;
    }
    if (!book.time_in_order(t)) continue;
    OtsSample s;
    s.t_ns = t;
    s.arrival_ns = t;
    s.visible = true;
    s.spheres_seen = 0;
    s.q_OM = rc.q;
    s.p_OM_O = Vec3(v[3], v[7], v[11]) * 1e-3;  // mm -> m
    rec.samples.push_back(s);
    book.accept(t, rc.defect);
  }
  rec.report = book.finish();
  return rec;
}

OtsRecording read_pose_lines(const std::filesystem::path& file, const ReadOptions& options) {
  std::ifstream in = open_or_throw(file);
  return read_pose_lines(in, file.string(), options);
}

namespace {

// Column indices resolved against the header (or taken as given), and the row loop shared by
// the two CSV readers. `row` gets the fields of each data row of the expected width and returns
// the row's time and rotation defect, or the issue that skips it; `commit` keeps the sample
// `row` built once the time order is known to be fine.
struct RowOutcome {
  std::optional<RowIssue> issue;
  TimeNs t_ns = 0;
  double rotation_defect = 0.0;
};

std::size_t resolve(const ColumnRef& ref, const std::vector<std::string>& header, bool has_header,
                    std::string_view source) {
  if (ref.name.empty()) {
    if (has_header && static_cast<std::size_t>(ref.index) >= header.size()) {
      std::ostringstream msg;
      msg << source << ": column #" << ref.index << " is beyond the header's " << header.size() << " columns";
      ReadReport r;
      r.source = std::string(source);
      throw RecordingError(msg.str(), r);
    }
    return static_cast<std::size_t>(ref.index);
  }
  const auto it = std::find(header.begin(), header.end(), ref.name);
  if (it == header.end()) {
    std::ostringstream msg;
    msg << source << ": no column named \"" << shown(ref.name) << "\" in the header of " << header.size()
        << " columns (";
    for (std::size_t i = 0; i < header.size() && i < 20; ++i) msg << (i ? ", " : "") << '"' << shown(header[i]) << '"';
    if (header.size() > 20) msg << ", ...";
    msg << ")";
    ReadReport r;
    r.source = std::string(source);
    throw RecordingError(msg.str(), r);
  }
  return static_cast<std::size_t>(it - header.begin());
}

template <typename RowFn, typename CommitFn>
ReadReport csv_loop(std::istream& in, std::string_view source, const ColumnMapping& mapping,
                    const ReadOptions& options, const std::vector<const ColumnRef*>& used,
                    std::vector<std::size_t>& index, RowFn&& row, CommitFn&& commit) {
  Bookkeeper book(source, options);
  std::string line;
  std::vector<std::string_view> f;
  std::vector<std::string> header;
  bool header_done = !mapping.has_header;
  std::size_t expected = mapping.has_header ? 0 : static_cast<std::size_t>(std::max(0, mapping.column_count));
  const bool selecting = is_set(mapping.select);
  std::size_t select_index = 0;
  const auto resolve_all = [&] {
    index.clear();
    for (const ColumnRef* r : used) index.push_back(resolve(*r, header, mapping.has_header, source));
    if (selecting) select_index = resolve(mapping.select, header, mapping.has_header, source);
  };
  if (header_done) resolve_all();
  const auto max_index = [&] { return *std::max_element(index.begin(), index.end()); };
  if (header_done && expected > 0 && max_index() >= expected) {
    throw std::invalid_argument(std::string(source) + ": mapping uses column #" +
                                std::to_string(max_index()) + " but columns=" + std::to_string(expected));
  }
  while (book.next_line(in, line)) {
    if (is_comment_or_blank(line, mapping.comment_prefix)) continue;
    split_fields(line, mapping.delimiter, f);
    if (!header_done) {
      for (std::string_view h : f) header.emplace_back(unquote(h));
      expected = header.size();
      resolve_all();
      header_done = true;
      continue;
    }
    // Rows of another sensor (select=COLUMN:VALUE) are not this reader's data rows.
    if (selecting && select_index < f.size() && unquote(f[select_index]) != mapping.select_value) continue;
    book.data_row();
    // Header-less without columns=N: the first data row wide enough for the mapped columns sets
    // the width.
    if (expected == 0) {
      if (f.size() <= max_index()) {
        book.skip(RowIssue::wrong_column_count);
        continue;
      }
      expected = f.size();
    }
    if (f.size() != expected) {
      book.skip(RowIssue::wrong_column_count);
      continue;
    }
    const RowOutcome out = row(f);
    if (out.issue) {
      book.skip(*out.issue);
      continue;
    }
    if (!book.time_in_order(out.t_ns)) continue;
    commit();
    book.accept(out.t_ns, out.rotation_defect);
  }
  return book.finish();
}

RowIssue issue_of(NumberStatus st) {
  return st == NumberStatus::unparsable ? RowIssue::unparsable_number : RowIssue::non_finite;
}

}  // namespace

OtsRecording read_ots_csv(std::istream& in, std::string_view source, const ColumnMapping& mapping,
                          const ReadOptions& options) {
  const std::size_t n_rot = mapping.orientation_format == OrientationFormat::matrix_row_major ? 9u : 4u;
  if (!is_set(mapping.time) || !mapping.has_pose() || mapping.orientation.size() != n_rot ||
      mapping.position.size() != 3) {
    throw std::invalid_argument("read_ots_csv(" + std::string(source) +
                                "): the mapping needs time, quat (4) or rot (9) and pos (3) columns; got \"" +
                                mapping.to_spec() + "\"");
  }
  // used: time, orientation..., position..., [visible], [spheres]
  std::vector<const ColumnRef*> used{&mapping.time};
  for (const ColumnRef& r : mapping.orientation) used.push_back(&r);
  for (const ColumnRef& r : mapping.position) used.push_back(&r);
  const bool has_visible = is_set(mapping.visible);
  const bool has_spheres = is_set(mapping.spheres);
  const bool has_arrival = is_set(mapping.arrival);
  if (has_visible) used.push_back(&mapping.visible);
  if (has_spheres) used.push_back(&mapping.spheres);
  if (has_arrival) used.push_back(&mapping.arrival);
  const double pos_scale = mapping.position_unit == LengthUnit::mm ? 1e-3 : 1.0;

  OtsRecording rec;
  std::vector<std::size_t> index;
  OtsSample pending;
  const auto row = [&](const std::vector<std::string_view>& f) -> RowOutcome {
    RowOutcome out;
    NumberStatus st = parse_time(f[index[0]], mapping.time_unit, out.t_ns);
    if (st != NumberStatus::ok) return {issue_of(st), 0, 0.0};
    std::size_t k = 1 + n_rot + 3;
    OtsSample s;
    s.t_ns = out.t_ns;
    s.arrival_ns = out.t_ns;
    s.visible = true;
    if (has_visible) {
      double v = 0;
      st = parse_double(f[index[k++]], v);
      if (st != NumberStatus::ok) return {issue_of(st), 0, 0.0};
      s.visible = v != 0.0;
    }
    if (has_spheres) {
      double v = 0;
      st = parse_double(f[index[k++]], v);
      if (st != NumberStatus::ok) return {issue_of(st), 0, 0.0};
      if (v < 0 || v > 255 || v != std::floor(v)) return {RowIssue::unparsable_number, 0, 0.0};
      s.spheres_seen = static_cast<std::uint8_t>(v);
    }
    if (has_arrival) {
      st = parse_time(f[index[k++]], mapping.arrival_unit, s.arrival_ns);
      if (st != NumberStatus::ok) return {issue_of(st), 0, 0.0};
    }
    // Occluded rows: the pose fields are not read (trackers write blanks or NaN there).
    if (s.visible) {
      std::array<double, 12> v{};
      for (std::size_t j = 0; j < n_rot + 3; ++j) {
        st = parse_double(f[index[1 + j]], v[j]);
        if (st != NumberStatus::ok) return {issue_of(st), 0, 0.0};
      }
      RotationCheck rc;
      if (mapping.orientation_format == OrientationFormat::matrix_row_major) {
        Mat3 R;
        R << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
        rc = check_matrix(R, options.rotation_tolerance);
      } else if (mapping.orientation_format == OrientationFormat::quat_wxyz) {
        rc = check_quat(Quat(v[0], v[1], v[2], v[3]), options.rotation_tolerance);
      } else {
        rc = check_quat(Quat(v[3], v[0], v[1], v[2]), options.rotation_tolerance);
      }
      if (!rc.ok) return {RowIssue::non_unit_rotation, 0, 0.0};
      s.q_OM = rc.q;
      s.p_OM_O = Vec3(v[n_rot], v[n_rot + 1], v[n_rot + 2]) * pos_scale;
      out.rotation_defect = rc.defect;
    }
    pending = s;
    return out;
  };
  rec.report = csv_loop(in, source, mapping, options, used, index, row,
                        [&] { rec.samples.push_back(pending); });
  return rec;
}

OtsRecording read_ots_csv(const std::filesystem::path& file, const ColumnMapping& mapping,
                          const ReadOptions& options) {
  std::ifstream in = open_or_throw(file);
  return read_ots_csv(in, file.string(), mapping, options);
}

ImuRecording read_imu_csv(std::istream& in, std::string_view source, const ColumnMapping& mapping,
                          ImuId imu, const ReadOptions& options) {
  if (!is_set(mapping.time) || mapping.gyro.size() != 3 || mapping.accel.size() != 3) {
    throw std::invalid_argument("read_imu_csv(" + std::string(source) +
                                "): the mapping needs time, gyro (3) and accel (3) columns; got \"" +
                                mapping.to_spec() + "\"");
  }
  std::vector<const ColumnRef*> used{&mapping.time};
  for (const ColumnRef& r : mapping.gyro) used.push_back(&r);
  for (const ColumnRef& r : mapping.accel) used.push_back(&r);
  const double gyro_scale = mapping.gyro_unit == GyroUnit::deg_s ? kRadPerDeg : 1.0;
  const double accel_scale = mapping.accel_unit == AccelUnit::g0 ? kStandardGravity : 1.0;

  ImuRecording rec;
  std::vector<std::size_t> index;
  ImuSample pending;
  const auto row = [&](const std::vector<std::string_view>& f) -> RowOutcome {
    RowOutcome out;
    NumberStatus st = parse_time(f[index[0]], mapping.time_unit, out.t_ns);
    if (st != NumberStatus::ok) return {issue_of(st), 0, 0.0};
    std::array<double, 6> v{};
    for (std::size_t j = 0; j < 6; ++j) {
      st = parse_double(f[index[1 + j]], v[j]);
      if (st != NumberStatus::ok) return {issue_of(st), 0, 0.0};
    }
    pending.t_ns = out.t_ns;
    pending.imu = imu;
    pending.gyro_rad_s = Vec3(v[0], v[1], v[2]) * gyro_scale;
    pending.accel_m_s2 = Vec3(v[3], v[4], v[5]) * accel_scale;
    return out;
  };
  rec.report = csv_loop(in, source, mapping, options, used, index, row,
                        [&] { rec.samples.push_back(pending); });
  return rec;
}

ImuRecording read_imu_csv(const std::filesystem::path& file, const ColumnMapping& mapping, ImuId imu,
                          const ReadOptions& options) {
  std::ifstream in = open_or_throw(file);
  return read_imu_csv(in, file.string(), mapping, imu, options);
}

ImuTextSeries read_imu_text(std::istream& in, std::string_view source, TimeUnit time_unit,
                            const ReadOptions& options) {
  Bookkeeper book(source, options);
  ImuTextSeries out;
  std::string line;
  std::vector<std::string_view> f;
  const std::string comment = "#";
  while (book.next_line(in, line)) {
    if (is_comment_or_blank(line, comment)) continue;
    book.data_row();
    split_fields(line, ' ', f);
    if (f.size() != 4) {
      book.skip(RowIssue::wrong_column_count);
      continue;
    }
    TimeNs t = 0;
    NumberStatus st = parse_time(f[0], time_unit, t);
    Vec3 v = Vec3::Zero();
    for (int k = 0; k < 3 && st == NumberStatus::ok; ++k) st = parse_double(f[static_cast<std::size_t>(k) + 1], v(k));
    if (st != NumberStatus::ok) {
      book.skip(issue_of(st));
      continue;
    }
    if (!book.time_in_order(t)) continue;
    out.t_ns.push_back(t);
    out.values.push_back(v);
    book.accept(t);
  }
  out.report = book.finish();
  return out;
}

ImuTextSeries read_imu_text(const std::filesystem::path& file, TimeUnit time_unit, const ReadOptions& options) {
  std::ifstream in = open_or_throw(file);
  return read_imu_text(in, file.string(), time_unit, options);
}

}  // namespace otsimu::recording
