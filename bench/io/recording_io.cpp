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

namespace otsimu::recording {
namespace {

// ---- text helpers ---------------------------------------------------------------------------

std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

std::string_view unquote(std::string_view s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = trim(s.substr(1, s.size() - 2));
  return s;
}

// Splits on `delim`; ' ' splits on runs of blanks and ignores leading/trailing ones. Fields are
// trimmed. Double quotes protect delimiters inside a field (no escaped quotes: numeric files).
void split_fields(std::string_view line, char delim, std::vector<std::string_view>& out) {
  out.clear();
  if (delim == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      if (i >= line.size()) break;
      const std::size_t start = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
      out.push_back(line.substr(start, i - start));
    }
    return;
  }
  std::size_t start = 0;
  bool quoted = false;
  for (std::size_t i = 0; i <= line.size(); ++i) {
    if (i < line.size() && line[i] == '"') quoted = !quoted;
    if (i == line.size() || (line[i] == delim && !quoted)) {
      out.push_back(unquote(line.substr(start, i - start)));
      start = i + 1;
    }
  }
}

enum class NumberStatus : std::uint8_t { ok, unparsable, non_finite };

NumberStatus parse_double(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return NumberStatus::unparsable;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), out);
  if (res.ec == std::errc::result_out_of_range) return NumberStatus::non_finite;
  if (res.ec != std::errc() || res.ptr != s.data() + s.size()) return NumberStatus::unparsable;
  return std::isfinite(out) ? NumberStatus::ok : NumberStatus::non_finite;
}

int unit_exponent(TimeUnit u) {
  switch (u) {
    case TimeUnit::s: return 9;
    case TimeUnit::ms: return 6;
    case TimeUnit::us: return 3;
    case TimeUnit::ns: return 0;
  }
  return 0;
}

// Rows whose time stamp is a finite number that overflows 64-bit ns in the declared unit (a
// column in ns read as s): counted for the rejection message's hint (thread-local, per read).
thread_local std::size_t g_time_overflows = 0;

NumberStatus parse_time(std::string_view s, TimeUnit unit, TimeNs& out) {
  if (parse_time_ns(s, unit, out)) return NumberStatus::ok;
  double d = 0;
  const NumberStatus st = parse_double(s, d);
  if (st == NumberStatus::ok) ++g_time_overflows;
  return st == NumberStatus::unparsable ? NumberStatus::unparsable : NumberStatus::non_finite;
}

// ---- rotation checks ------------------------------------------------------------------------

struct RotationCheck {
  bool ok = false;
  double defect = 0.0;
  Quat q = Quat::Identity();
};

RotationCheck check_matrix(const Mat3& M, double tolerance) {
  RotationCheck c;
  c.defect = (M.transpose() * M - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (!(c.defect <= tolerance) || !(M.determinant() > 0.0)) return c;
  // Nearest rotation (polar factor U V^T); det > 0 and a small defect keep it proper.
  const Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  c.q = Quat(Mat3(svd.matrixU() * svd.matrixV().transpose())).normalized();
  c.ok = true;
  return c;
}

RotationCheck check_quat(const Quat& q, double tolerance) {
  RotationCheck c;
  const double n = q.norm();
  c.defect = std::abs(n - 1.0);
  if (!(c.defect <= tolerance)) return c;
  c.q = Quat(q.w() / n, q.x() / n, q.y() / n, q.z() / n);
  c.ok = true;
  return c;
}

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

bool is_comment_or_blank(std::string_view line, const std::string& prefix) {
  const std::string_view t = trim(line);
  if (t.empty()) return true;
  return !prefix.empty() && t.substr(0, prefix.size()) == prefix;
}

// A regular file (after symlinks) of at most kMaxRecordingBytes: not a directory, a device such
// as /dev/zero, a FIFO or a symlink loop.
std::ifstream open_or_throw(const std::filesystem::path& file) {
  namespace fs = std::filesystem;
  ReadReport r;
  r.source = file.string();
  const auto fail = [&](const std::string& why) {
    throw RecordingError(file.string() + ": cannot open for reading: " + why, r);
  };
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (ec) fail(ec.message());
  if (st.type() == fs::file_type::directory) fail("is a directory");
  if (st.type() != fs::file_type::regular) fail("not a regular file");
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) fail(ec.message());
  if (size > kMaxRecordingBytes) {
    fail(std::to_string(size) + " bytes, larger than the " + std::to_string(kMaxRecordingBytes >> 20) +
         " MiB limit");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) fail("cannot open");
  return in;
}

// A header name for a message: non-printable bytes as \xNN, cut after 40 bytes.
std::string shown(std::string_view s) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < 40; ++i) {
    const auto u = static_cast<unsigned char>(s[i]);
    if (u < 0x20 || u >= 0x7f) {
      static const char* const kHex = "0123456789ABCDEF";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else {
      out += s[i];
    }
  }
  if (s.size() > 40) out += "...";
  return out;
}

// ---- column-mapping spec --------------------------------------------------------------------

constexpr std::string_view kKeys =
    "time, quat, rot, pos, gyro, accel, visible, spheres, arrival, select, delim, header, comment, columns";

[[noreturn]] void spec_error(std::string_view spec, const std::string& what) {
  throw std::invalid_argument("ColumnMapping spec \"" + std::string(spec) + "\": " + what);
}

ColumnRef parse_ref(std::string_view spec, std::string_view text) {
  text = trim(text);
  if (text.empty()) spec_error(spec, "empty column name");
  ColumnRef ref;
  if (text.front() == '#') {
    const std::string_view digits = text.substr(1);
    int idx = -1;
    const auto res = std::from_chars(digits.data(), digits.data() + digits.size(), idx);
    if (digits.empty() || res.ec != std::errc() || res.ptr != digits.data() + digits.size() || idx < 0) {
      spec_error(spec, "column index \"" + std::string(text) + "\" is not '#' followed by a 0-based index");
    }
    ref.index = idx;
  } else {
    ref.name = std::string(text);
  }
  return ref;
}

std::string ref_to_string(const ColumnRef& r) {
  if (!r.name.empty()) return r.name;
  // Appended rather than "#" + to_string(): the latter trips a GCC 12 -Wrestrict false positive.
  std::string s(1, '#');
  s.append(std::to_string(r.index));
  return s;
}

bool is_set(const ColumnRef& r) { return !r.name.empty() || r.index >= 0; }

struct SpecItem {
  std::string key;
  std::vector<std::string_view> values;
  std::string option;
  bool has_option = false;
};

}  // namespace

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

// ---- public: ColumnMapping ------------------------------------------------------------------

ColumnMapping ColumnMapping::parse(std::string_view spec) {
  // Tokens on ','; a token with '=' opens an item, the others extend its column list.
  std::vector<SpecItem> items;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= spec.size(); ++i) {
    if (i < spec.size() && spec[i] != ',') continue;
    const std::string_view tok = trim(spec.substr(start, i - start));
    start = i + 1;
    if (tok.empty()) spec_error(spec, "empty item (two commas in a row, or a trailing comma)");
    const std::size_t eq = tok.find('=');
    if (eq != std::string_view::npos) {
      SpecItem item;
      item.key = std::string(trim(tok.substr(0, eq)));
      item.values.push_back(trim(tok.substr(eq + 1)));
      items.push_back(std::move(item));
    } else {
      if (items.empty()) spec_error(spec, "\"" + std::string(tok) + "\" comes before any key=");
      items.back().values.push_back(tok);
    }
  }
  for (SpecItem& item : items) {
    std::string_view& last = item.values.back();
    const std::size_t colon = last.rfind(':');
    if (colon != std::string_view::npos) {
      item.option = std::string(trim(last.substr(colon + 1)));
      item.has_option = true;
      last = trim(last.substr(0, colon));
    }
  }

  ColumnMapping m;
  std::vector<std::string> seen;
  std::optional<bool> header;
  const auto refs = [&](const SpecItem& item, std::size_t n) {
    if (item.values.size() != n) {
      spec_error(spec, item.key + " takes " + std::to_string(n) + " column(s), got " +
                           std::to_string(item.values.size()));
    }
    std::vector<ColumnRef> out;
    for (std::string_view v : item.values) out.push_back(parse_ref(spec, v));
    return out;
  };
  const auto no_option = [&](const SpecItem& item) {
    if (item.has_option) spec_error(spec, item.key + " takes no ':' option, got \":" + item.option + "\"");
  };
  const auto bad_option = [&](const SpecItem& item, std::string_view allowed) {
    spec_error(spec, "unknown option \":" + item.option + "\" for " + item.key + " (allowed: " +
                         std::string(allowed) + ")");
  };
  const auto single = [&](const SpecItem& item) {
    if (item.values.size() != 1) spec_error(spec, item.key + " takes one value");
    return std::string(item.values.front());
  };

  for (const SpecItem& item : items) {
    const std::string& k = item.key;
    if (std::find(seen.begin(), seen.end(), k) != seen.end()) spec_error(spec, "key \"" + k + "\" given twice");
    seen.push_back(k);
    if (k == "time") {
      m.time = refs(item, 1).front();
      if (item.has_option) {
        if (item.option == "s") m.time_unit = TimeUnit::s;
        else if (item.option == "ms") m.time_unit = TimeUnit::ms;
        else if (item.option == "us") m.time_unit = TimeUnit::us;
        else if (item.option == "ns") m.time_unit = TimeUnit::ns;
        else bad_option(item, "s, ms, us, ns");
      }
    } else if (k == "quat") {
      if (m.orientation_format != OrientationFormat::none) spec_error(spec, "give quat or rot, not both");
      m.orientation = refs(item, 4);
      m.orientation_format = OrientationFormat::quat_wxyz;
      if (item.has_option) {
        if (item.option == "wxyz") m.orientation_format = OrientationFormat::quat_wxyz;
        else if (item.option == "xyzw") m.orientation_format = OrientationFormat::quat_xyzw;
        else bad_option(item, "wxyz, xyzw");
      }
    } else if (k == "rot") {
      if (m.orientation_format != OrientationFormat::none) spec_error(spec, "give quat or rot, not both");
      no_option(item);
      m.orientation = refs(item, 9);
      m.orientation_format = OrientationFormat::matrix_row_major;
    } else if (k == "pos") {
      m.position = refs(item, 3);
      if (item.has_option) {
        if (item.option == "m") m.position_unit = LengthUnit::m;
        else if (item.option == "mm") m.position_unit = LengthUnit::mm;
        else bad_option(item, "m, mm");
      }
    } else if (k == "gyro") {
      m.gyro = refs(item, 3);
      if (item.has_option) {
        if (item.option == "rad/s") m.gyro_unit = GyroUnit::rad_s;
        else if (item.option == "deg/s") m.gyro_unit = GyroUnit::deg_s;
        else bad_option(item, "rad/s, deg/s");
      }
    } else if (k == "accel") {
      m.accel = refs(item, 3);
      if (item.has_option) {
        if (item.option == "m/s2" || item.option == "m/s^2") m.accel_unit = AccelUnit::m_s2;
        else if (item.option == "g0") m.accel_unit = AccelUnit::g0;
        else bad_option(item, "m/s2, m/s^2, g0");
      }
    } else if (k == "visible") {
      no_option(item);
      m.visible = refs(item, 1).front();
    } else if (k == "spheres") {
      no_option(item);
      m.spheres = refs(item, 1).front();
    } else if (k == "arrival") {
      m.arrival = refs(item, 1).front();
      if (item.has_option) {
        if (item.option == "s") m.arrival_unit = TimeUnit::s;
        else if (item.option == "ms") m.arrival_unit = TimeUnit::ms;
        else if (item.option == "us") m.arrival_unit = TimeUnit::us;
        else if (item.option == "ns") m.arrival_unit = TimeUnit::ns;
        else bad_option(item, "s, ms, us, ns");
      }
    } else if (k == "select") {
      m.select = refs(item, 1).front();
      if (!item.has_option || item.option.empty()) spec_error(spec, "select needs COLUMN:VALUE");
      m.select_value = item.option;
    } else if (k == "delim") {
      no_option(item);
      const std::string v = single(item);
      if (v == "comma") m.delimiter = ',';
      else if (v == "semicolon" || v == ";") m.delimiter = ';';
      else if (v == "tab") m.delimiter = '\t';
      else if (v == "pipe" || v == "|") m.delimiter = '|';
      else if (v == "space" || v == "whitespace") m.delimiter = ' ';
      else spec_error(spec, "unknown delim \"" + v + "\" (allowed: comma, semicolon, tab, pipe, space, whitespace)");
    } else if (k == "header") {
      no_option(item);
      const std::string v = single(item);
      if (v == "yes" || v == "true" || v == "1") header = true;
      else if (v == "no" || v == "false" || v == "0") header = false;
      else spec_error(spec, "header must be yes or no, got \"" + v + "\"");
    } else if (k == "comment") {
      no_option(item);
      const std::string v = single(item);
      m.comment_prefix = v == "none" ? std::string() : v;
    } else if (k == "columns") {
      no_option(item);
      const std::string v = single(item);
      int n = 0;
      const auto res = std::from_chars(v.data(), v.data() + v.size(), n);
      if (v.empty() || res.ec != std::errc() || res.ptr != v.data() + v.size() || n <= 0) {
        spec_error(spec, "columns must be a positive integer, got \"" + v + "\"");
      }
      m.column_count = n;
    } else {
      spec_error(spec, "unknown key \"" + k + "\" (known: " + std::string(kKeys) + ")");
    }
  }

  if (!is_set(m.time)) spec_error(spec, "no time=COLUMN given");
  std::vector<const ColumnRef*> all{&m.time, &m.visible, &m.spheres, &m.arrival, &m.select};
  for (const auto* list : {&m.orientation, &m.position, &m.gyro, &m.accel})
    for (const ColumnRef& r : *list) all.push_back(&r);
  const bool any_name = std::any_of(all.begin(), all.end(), [](const ColumnRef* r) { return !r->name.empty(); });
  m.has_header = header.value_or(any_name);
  if (any_name && !m.has_header) spec_error(spec, "columns are given by name but header=no");
  if (m.has_header && m.column_count > 0) spec_error(spec, "columns=N is for files without a header");
  return m;
}

std::string ColumnMapping::to_spec() const {
  std::ostringstream out;
  switch (delimiter) {
    case ',': out << "delim=comma"; break;
    case ';': out << "delim=semicolon"; break;
    case '\t': out << "delim=tab"; break;
    case '|': out << "delim=pipe"; break;
    case ' ': out << "delim=whitespace"; break;
    default: out << "delim=?"; break;
  }
  out << ",header=" << (has_header ? "yes" : "no");
  out << ",comment=" << (comment_prefix.empty() ? std::string("none") : comment_prefix);
  if (column_count > 0) out << ",columns=" << column_count;
  const auto list = [&](std::string_view key, const std::vector<ColumnRef>& refs, std::string_view opt) {
    if (refs.empty()) return;
    out << "," << key << "=";
    for (std::size_t i = 0; i < refs.size(); ++i) out << (i ? "," : "") << ref_to_string(refs[i]);
    if (!opt.empty()) out << ":" << opt;
  };
  constexpr std::string_view kTime[] = {"s", "ms", "us", "ns"};
  list("time", {time}, kTime[static_cast<std::size_t>(time_unit)]);
  if (orientation_format == OrientationFormat::quat_wxyz) list("quat", orientation, "wxyz");
  if (orientation_format == OrientationFormat::quat_xyzw) list("quat", orientation, "xyzw");
  if (orientation_format == OrientationFormat::matrix_row_major) list("rot", orientation, "");
  list("pos", position, position_unit == LengthUnit::mm ? "mm" : "m");
  if (is_set(visible)) list("visible", {visible}, "");
  if (is_set(spheres)) list("spheres", {spheres}, "");
  if (is_set(arrival)) list("arrival", {arrival}, kTime[static_cast<std::size_t>(arrival_unit)]);
  if (is_set(select)) list("select", {select}, select_value);
  list("gyro", gyro, gyro_unit == GyroUnit::deg_s ? "deg/s" : "rad/s");
  list("accel", accel, accel_unit == AccelUnit::g0 ? "g0" : "m/s2");
  return out.str();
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
