#include <algorithm>
#include <charconv>
#include <optional>
#include <sstream>

#include "bench/io/recording_io.hpp"
#include "bench/io/recording_text.hpp"

namespace otsimu::recording {
namespace {

using detail::is_set;
using detail::trim;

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

struct SpecItem {
  std::string key;
  std::vector<std::string_view> values;
  std::string option;
  bool has_option = false;
};

// The items of a spec: tokens on ','; a token with '=' opens an item, the others extend its column
// list; a ':' after the last column is the item's option.
std::vector<SpecItem> split_items(std::string_view spec) {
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
      if (items.empty()) {
        // Appended rather than "\"" + std::string(tok): the latter trips GCC 12's -Wrestrict (false positive).
        std::string what(1, '"');
        what.append(tok).append("\" comes before any key=");
        spec_error(spec, what);
      }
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

  return items;
}

std::vector<ColumnRef> refs(std::string_view spec, const SpecItem& item, std::size_t n) {
  if (item.values.size() != n) {
    spec_error(spec, item.key + " takes " + std::to_string(n) + " column(s), got " + std::to_string(item.values.size()));
  }
  std::vector<ColumnRef> out;
  for (std::string_view v : item.values) out.push_back(parse_ref(spec, v));
  return out;
}

void no_option(std::string_view spec, const SpecItem& item) {
  if (item.has_option) spec_error(spec, item.key + " takes no ':' option, got \":" + item.option + "\"");
}

[[noreturn]] void bad_option(std::string_view spec, const SpecItem& item, std::string_view allowed) {
  spec_error(spec, "unknown option \":" + item.option + "\" for " + item.key + " (allowed: " + std::string(allowed) + ")");
}

std::string single(std::string_view spec, const SpecItem& item) {
  if (item.values.size() != 1) spec_error(spec, item.key + " takes one value");
  return std::string(item.values.front());
}

TimeUnit time_unit_option(std::string_view spec, const SpecItem& item) {
  if (item.option == "s") return TimeUnit::s;
  if (item.option == "ms") return TimeUnit::ms;
  if (item.option == "us") return TimeUnit::us;
  if (item.option == "ns") return TimeUnit::ns;
  bad_option(spec, item, "s, ms, us, ns");
}

// One item into the mapping (`header`: the header= item, if given).
void apply_item(std::string_view spec, const SpecItem& item, ColumnMapping& m, std::optional<bool>& header) {
  const std::string& k = item.key;
  if (k == "time") {
    m.time = refs(spec, item, 1).front();
    if (item.has_option) m.time_unit = time_unit_option(spec, item);
  } else if (k == "quat") {
    if (m.orientation_format != OrientationFormat::none) spec_error(spec, "give quat or rot, not both");
    m.orientation = refs(spec, item, 4);
    m.orientation_format = OrientationFormat::quat_wxyz;
    if (item.has_option) {
      if (item.option == "wxyz") m.orientation_format = OrientationFormat::quat_wxyz;
      else if (item.option == "xyzw") m.orientation_format = OrientationFormat::quat_xyzw;
      else bad_option(spec, item, "wxyz, xyzw");
    }
  } else if (k == "rot") {
    if (m.orientation_format != OrientationFormat::none) spec_error(spec, "give quat or rot, not both");
    no_option(spec, item);
    m.orientation = refs(spec, item, 9);
    m.orientation_format = OrientationFormat::matrix_row_major;
  } else if (k == "pos") {
    m.position = refs(spec, item, 3);
    if (item.has_option) {
      if (item.option == "m") m.position_unit = LengthUnit::m;
      else if (item.option == "mm") m.position_unit = LengthUnit::mm;
      else bad_option(spec, item, "m, mm");
    }
  } else if (k == "gyro") {
    m.gyro = refs(spec, item, 3);
    if (item.has_option) {
      if (item.option == "rad/s") m.gyro_unit = GyroUnit::rad_s;
      else if (item.option == "deg/s") m.gyro_unit = GyroUnit::deg_s;
      else bad_option(spec, item, "rad/s, deg/s");
    }
  } else if (k == "accel") {
    m.accel = refs(spec, item, 3);
    if (item.has_option) {
      if (item.option == "m/s2" || item.option == "m/s^2") m.accel_unit = AccelUnit::m_s2;
      else if (item.option == "g0") m.accel_unit = AccelUnit::g0;
      else bad_option(spec, item, "m/s2, m/s^2, g0");
    }
  } else if (k == "visible") {
    no_option(spec, item);
    m.visible = refs(spec, item, 1).front();
  } else if (k == "spheres") {
    no_option(spec, item);
    m.spheres = refs(spec, item, 1).front();
  } else if (k == "arrival") {
    m.arrival = refs(spec, item, 1).front();
    if (item.has_option) m.arrival_unit = time_unit_option(spec, item);
  } else if (k == "select") {
    m.select = refs(spec, item, 1).front();
    if (!item.has_option || item.option.empty()) spec_error(spec, "select needs COLUMN:VALUE");
    m.select_value = item.option;
  } else if (k == "delim") {
    no_option(spec, item);
    const std::string v = single(spec, item);
    if (v == "comma") m.delimiter = ',';
    else if (v == "semicolon" || v == ";") m.delimiter = ';';
    else if (v == "tab") m.delimiter = '\t';
    else if (v == "pipe" || v == "|") m.delimiter = '|';
    else if (v == "space" || v == "whitespace") m.delimiter = ' ';
    else spec_error(spec, "unknown delim \"" + v + "\" (allowed: comma, semicolon, tab, pipe, space, whitespace)");
  } else if (k == "header") {
    no_option(spec, item);
    const std::string v = single(spec, item);
    if (v == "yes" || v == "true" || v == "1") header = true;
    else if (v == "no" || v == "false" || v == "0") header = false;
    else spec_error(spec, "header must be yes or no, got \"" + v + "\"");
  } else if (k == "comment") {
    no_option(spec, item);
    const std::string v = single(spec, item);
    m.comment_prefix = v == "none" ? std::string() : v;
  } else if (k == "columns") {
    no_option(spec, item);
    const std::string v = single(spec, item);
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

}  // namespace

// ---- public: ColumnMapping ------------------------------------------------------------------

ColumnMapping ColumnMapping::parse(std::string_view spec) {
  ColumnMapping m;
  std::vector<std::string> seen;
  std::optional<bool> header;
  for (const SpecItem& item : split_items(spec)) {
    if (std::find(seen.begin(), seen.end(), item.key) != seen.end()) spec_error(spec, "key \"" + item.key + "\" given twice");
    seen.push_back(item.key);
    apply_item(spec, item, m, header);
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

}  // namespace otsimu::recording
