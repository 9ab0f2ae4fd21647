#include "bench/io/json.hpp"

#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace otsimu {

namespace {

std::string format_parse_what(const std::string& source, int line, int column,
                              const std::string& message) {
  std::string out = source;
  if (line > 0) {
    out += ':';
    out += std::to_string(line);
    out += ':';
    out += std::to_string(column);
  }
  return out + ": " + message;
}

[[noreturn]] void wrong_type(const char* wanted, Json::Type actual) {
  throw std::invalid_argument(std::string("Json: expected ") + wanted + ", got " +
                              Json::type_name(actual));
}

}  // namespace

JsonParseError::JsonParseError(std::string source, int line, int column, std::string message)
    : std::runtime_error(format_parse_what(source, line, column, message)),
      source_(std::move(source)),
      line_(line),
      column_(column),
      message_(std::move(message)) {}

// ---------------------------------------------------------------------------------------------
// DOM

void Json::set_uint(std::uint64_t u) {
  // Keep one representation per value: unsigned only when it does not fit int64.
  if (u <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    set_int(static_cast<std::int64_t>(u));
  } else {
    num_kind_ = NumKind::kUInt;
    uint_ = u;
  }
}

Json Json::array() {
  Json j;
  j.type_ = Type::kArray;
  return j;
}

Json Json::object() {
  Json j;
  j.type_ = Type::kObject;
  return j;
}

const char* Json::type_name(Type t) {
  switch (t) {
    case Type::kNull:
      return "null";
    case Type::kBool:
      return "bool";
    case Type::kNumber:
      return "number";
    case Type::kString:
      return "string";
    case Type::kArray:
      return "array";
    case Type::kObject:
      return "object";
  }
  return "?";
}

bool Json::as_bool() const {
  if (type_ != Type::kBool) wrong_type("bool", type_);
  return bool_;
}

double Json::as_double() const {
  if (type_ != Type::kNumber) wrong_type("number", type_);
  switch (num_kind_) {
    case NumKind::kInt:
      return static_cast<double>(int_);
    case NumKind::kUInt:
      return static_cast<double>(uint_);
    case NumKind::kDouble:
      break;
  }
  return double_;
}

std::int64_t Json::as_int() const {
  if (type_ != Type::kNumber) wrong_type("number", type_);
  if (num_kind_ == NumKind::kInt) return int_;
  if (num_kind_ == NumKind::kDouble && std::trunc(double_) == double_ && double_ >= -9.2e18 &&
      double_ <= 9.2e18) {
    return static_cast<std::int64_t>(double_);
  }
  throw std::invalid_argument("Json: number " + dump(0) + " is not an int64 integer");
}

std::uint64_t Json::as_uint() const {
  if (type_ != Type::kNumber) wrong_type("number", type_);
  if (num_kind_ == NumKind::kUInt) return uint_;
  if (num_kind_ == NumKind::kInt && int_ >= 0) return static_cast<std::uint64_t>(int_);
  if (num_kind_ == NumKind::kDouble && std::trunc(double_) == double_ && double_ >= 0 &&
      double_ <= 1.8e19) {
    return static_cast<std::uint64_t>(double_);
  }
  throw std::invalid_argument("Json: number " + dump(0) + " is not a non-negative integer");
}

const std::string& Json::as_string() const {
  if (type_ != Type::kString) wrong_type("string", type_);
  return string_;
}

Json& Json::push_back(Json value) {
  if (type_ == Type::kNull) type_ = Type::kArray;
  if (type_ != Type::kArray) wrong_type("array", type_);
  elements_.push_back(std::move(value));
  return elements_.back();
}

const std::vector<Json>& Json::elements() const {
  if (type_ != Type::kArray) wrong_type("array", type_);
  return elements_;
}

const Json& Json::operator[](std::size_t i) const {
  const std::vector<Json>& e = elements();
  if (i >= e.size()) {
    throw std::out_of_range("Json: index " + std::to_string(i) + " out of range for an array of " +
                            std::to_string(e.size()));
  }
  return e[i];
}

Json& Json::operator[](std::size_t i) {
  return const_cast<Json&>(static_cast<const Json&>(*this)[i]);
}

std::size_t Json::size() const {
  if (type_ == Type::kArray) return elements_.size();
  if (type_ == Type::kObject) return members_.size();
  return 0;
}

Json& Json::operator[](std::string_view key) {
  if (type_ == Type::kNull) type_ = Type::kObject;
  if (type_ != Type::kObject) wrong_type("object", type_);
  for (Member& m : members_) {
    if (m.first == key) return m.second;
  }
  members_.emplace_back(std::string(key), Json());
  return members_.back().second;
}

const Json& Json::at(std::string_view key) const {
  if (type_ != Type::kObject) wrong_type("object", type_);
  if (const Json* j = find(key)) return *j;
  throw std::out_of_range("Json: no key '" + std::string(key) + "'");
}

const Json* Json::find(std::string_view key) const {
  if (type_ != Type::kObject) return nullptr;
  for (const Member& m : members_) {
    if (m.first == key) return &m.second;
  }
  return nullptr;
}

bool Json::erase(std::string_view key) {
  if (type_ != Type::kObject) return false;
  for (auto it = members_.begin(); it != members_.end(); ++it) {
    if (it->first == key) {
      members_.erase(it);
      return true;
    }
  }
  return false;
}

const std::vector<Json::Member>& Json::members() const {
  if (type_ != Type::kObject) wrong_type("object", type_);
  return members_;
}

bool operator==(const Json& a, const Json& b) {
  if (a.type_ != b.type_) return false;
  switch (a.type_) {
    case Json::Type::kNull:
      return true;
    case Json::Type::kBool:
      return a.bool_ == b.bool_;
    case Json::Type::kNumber:
      if (a.num_kind_ != Json::NumKind::kDouble && b.num_kind_ != Json::NumKind::kDouble) {
        return a.num_kind_ == b.num_kind_ &&
               (a.num_kind_ == Json::NumKind::kInt ? a.int_ == b.int_ : a.uint_ == b.uint_);
      }
      return a.as_double() == b.as_double();
    case Json::Type::kString:
      return a.string_ == b.string_;
    case Json::Type::kArray:
      return a.elements_ == b.elements_;
    case Json::Type::kObject:
      return a.members_ == b.members_;
  }
  return false;
}

// ---------------------------------------------------------------------------------------------
// Writer

// Length of the well-formed UTF-8 sequence at s[i] (RFC 3629: no overlongs, no surrogates, at
// most U+10FFFF), or 0 when the bytes there are not one.
static std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k)
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  return n;
}

void append_json_string(std::string& out, std::string_view s) {
  static constexpr char kHex[] = "0123456789abcdef";
  out += '"';
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char ch = s[i];
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x80) {
      // Valid UTF-8 as it is; any other byte as U+FFFD, so the document is always valid UTF-8
      // (a file name or description in Latin-1 must not make summary.json unreadable).
      const std::size_t n = utf8_length(s, i);
      if (n == 0) {
        out += "\\ufffd";
      } else {
        out.append(s.substr(i, n));
        i += n - 1;
      }
      continue;
    }
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          out += "\\u00";
          out += kHex[c >> 4];
          out += kHex[c & 0xf];
        } else {
          out += ch;
        }
    }
  }
  out += '"';
}

std::string json_number(double d) {
  if (!std::isfinite(d)) return "null";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, d);
  return std::string(buf, res.ptr);
}

class JsonWriter {
 public:
  JsonWriter(std::string& out, int indent) : out_(out), indent_(indent) {}

  void write(const Json& j, int depth) {
    switch (j.type_) {
      case Json::Type::kNull:
        out_ += "null";
        break;
      case Json::Type::kBool:
        out_ += j.bool_ ? "true" : "false";
        break;
      case Json::Type::kNumber:
        if (j.num_kind_ == Json::NumKind::kInt) {
          out_ += std::to_string(j.int_);
        } else if (j.num_kind_ == Json::NumKind::kUInt) {
          out_ += std::to_string(j.uint_);
        } else {
          out_ += json_number(j.double_);
        }
        break;
      case Json::Type::kString:
        append_json_string(out_, j.string_);
        break;
      case Json::Type::kArray:
        write_array(j, depth);
        break;
      case Json::Type::kObject:
        write_object(j, depth);
        break;
    }
  }

 private:
  void newline(int depth) {
    if (indent_ <= 0) return;
    out_ += '\n';
    out_.append(static_cast<std::size_t>(depth * indent_), ' ');
  }

  static bool is_scalar(const Json& j) { return !j.is_array() && !j.is_object(); }

  void write_array(const Json& j, int depth) {
    if (j.elements_.empty()) {
      out_ += "[]";
      return;
    }
    // Arrays of scalars (a 3-vector, a list of rates) stay on one line when pretty printing.
    bool inline_it = true;
    for (const Json& e : j.elements_) inline_it = inline_it && is_scalar(e);
    out_ += '[';
    for (std::size_t i = 0; i < j.elements_.size(); ++i) {
      if (i > 0) out_ += inline_it && indent_ > 0 ? ", " : ",";
      if (!inline_it) newline(depth + 1);
      write(j.elements_[i], depth + 1);
    }
    if (!inline_it) newline(depth);
    out_ += ']';
  }

  void write_object(const Json& j, int depth) {
    if (j.members_.empty()) {
      out_ += "{}";
      return;
    }
    out_ += '{';
    for (std::size_t i = 0; i < j.members_.size(); ++i) {
      if (i > 0) out_ += ',';
      newline(depth + 1);
      append_json_string(out_, j.members_[i].first);
      out_ += indent_ > 0 ? ": " : ":";
      write(j.members_[i].second, depth + 1);
    }
    newline(depth);
    out_ += '}';
  }

  std::string& out_;
  int indent_;
};

std::string Json::dump(int indent) const {
  std::string out;
  JsonWriter(out, indent).write(*this, 0);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Reader: recursive descent over RFC 8259, positions tracked for messages.

class JsonParser {
 public:
  JsonParser(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  Json parse_document() {
    skip_ws();
    Json j = parse_value(0);
    skip_ws();
    if (pos_ < text_.size()) fail("unexpected " + describe_here() + " after the JSON value");
    return j;
  }

 private:
  static constexpr int kMaxDepth = 256;

  [[noreturn]] void fail(const std::string& message) const { fail_at(pos_, message); }

  [[noreturn]] void fail_at(std::size_t at, const std::string& message) const {
    int line = 1, column = 1;
    for (std::size_t i = 0; i < at && i < text_.size(); ++i) {
      if (text_[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    throw JsonParseError(source_, line, column, message);
  }

  std::string describe_here() const {
    if (pos_ >= text_.size()) return "end of input";
    const char c = text_[pos_];
    if (static_cast<unsigned char>(c) < 0x20) {
      return "control character " + std::to_string(static_cast<int>(c));
    }
    return std::string("'") + c + "'";
  }

  void skip_ws() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' ||
                                   text_[pos_] == '\n' || text_[pos_] == '\r')) {
      ++pos_;
    }
  }

  bool consume_literal(std::string_view lit) {
    if (text_.substr(pos_, lit.size()) == lit) {
      pos_ += lit.size();
      return true;
    }
    return false;
  }

  Json parse_value(int depth) {
    if (depth > kMaxDepth) fail("nesting deeper than " + std::to_string(kMaxDepth));
    if (pos_ >= text_.size()) fail("expected a value, got end of input");
    const char c = text_[pos_];
    switch (c) {
      case '{':
        return parse_object(depth);
      case '[':
        return parse_array(depth);
      case '"':
        return Json(parse_string());
      case 't':
        if (consume_literal("true")) return Json(true);
        break;
      case 'f':
        if (consume_literal("false")) return Json(false);
        break;
      case 'n':
        if (consume_literal("null")) return Json();
        break;
      default:
        if (c == '-' || (c >= '0' && c <= '9')) return parse_number();
    }
    fail("expected a value, got " + describe_here());
  }

  Json parse_object(int depth) {
    ++pos_;  // '{'
    Json obj = Json::object();
    skip_ws();
    if (pos_ < text_.size() && text_[pos_] == '}') {
      ++pos_;
      return obj;
    }
    for (;;) {
      skip_ws();
      if (pos_ >= text_.size() || text_[pos_] != '"') {
        fail("expected a string key, got " + describe_here());
      }
      const std::size_t key_pos = pos_;
      std::string key = parse_string();
      if (obj.find(key) != nullptr) fail_at(key_pos, "duplicate key \"" + key + "\"");
      skip_ws();
      if (pos_ >= text_.size() || text_[pos_] != ':') {
        fail("expected ':' after key \"" + key + "\", got " + describe_here());
      }
      ++pos_;
      skip_ws();
      Json value = parse_value(depth + 1);
      obj.members_.emplace_back(std::move(key), std::move(value));
      skip_ws();
      if (pos_ < text_.size() && text_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < text_.size() && text_[pos_] == '}') {
        ++pos_;
        return obj;
      }
      fail("expected ',' or '}' in an object, got " + describe_here());
    }
  }

  Json parse_array(int depth) {
    ++pos_;  // '['
    Json arr = Json::array();
    skip_ws();
    if (pos_ < text_.size() && text_[pos_] == ']') {
      ++pos_;
      return arr;
    }
    for (;;) {
      skip_ws();
      arr.elements_.push_back(parse_value(depth + 1));
      skip_ws();
      if (pos_ < text_.size() && text_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < text_.size() && text_[pos_] == ']') {
        ++pos_;
        return arr;
      }
      fail("expected ',' or ']' in an array, got " + describe_here());
    }
  }

  unsigned hex4() {
    if (pos_ + 4 > text_.size()) fail("truncated \\u escape");
    unsigned v = 0;
    for (int i = 0; i < 4; ++i) {
      const char c = text_[pos_++];
      v <<= 4;
      if (c >= '0' && c <= '9') {
        v |= static_cast<unsigned>(c - '0');
      } else if (c >= 'a' && c <= 'f') {
        v |= static_cast<unsigned>(c - 'a' + 10);
      } else if (c >= 'A' && c <= 'F') {
        v |= static_cast<unsigned>(c - 'A' + 10);
      } else {
        --pos_;
        fail("invalid hex digit in \\u escape: " + describe_here());
      }
    }
    return v;
  }

  static void append_utf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  std::string parse_string() {
    const std::size_t start = pos_;
    ++pos_;  // '"'
    std::string out;
    for (;;) {
      if (pos_ >= text_.size()) fail_at(start, "unterminated string");
      const char c = text_[pos_];
      if (c == '"') {
        ++pos_;
        return out;
      }
      if (static_cast<unsigned char>(c) < 0x20) {
        fail("unescaped " + describe_here() + " in a string");
      }
      if (static_cast<unsigned char>(c) >= 0x80) {
        // RFC 8259 section 8.1: JSON text is UTF-8. Ill-formed bytes would be written back as
        // U+FFFD (append_json_string), so the file read would not be the file written.
        const std::size_t n = utf8_length(text_, pos_);
        if (n == 0) {
          static constexpr char kHex[] = "0123456789abcdef";
          const auto b = static_cast<unsigned char>(c);
          fail(std::string("a string that is not UTF-8 (byte 0x") + kHex[b >> 4] + kHex[b & 15] + ")");
        }
        out.append(text_.substr(pos_, n));
        pos_ += n;
        continue;
      }
      if (c != '\\') {
        out += c;
        ++pos_;
        continue;
      }
      ++pos_;
      if (pos_ >= text_.size()) fail_at(start, "unterminated string");
      const char e = text_[pos_++];
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          const std::size_t esc = pos_ - 2;
          unsigned cp = hex4();
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            // A high surrogate must be followed by a low one (UTF-16 pair).
            if (!consume_literal("\\u")) fail_at(esc, "unpaired surrogate in \\u escape");
            const unsigned lo = hex4();
            if (lo < 0xDC00 || lo > 0xDFFF) fail_at(esc, "unpaired surrogate in \\u escape");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            fail_at(esc, "unpaired surrogate in \\u escape");
          }
          append_utf8(out, cp);
          break;
        }
        default:
          --pos_;
          fail("invalid escape '\\" + std::string(1, e) + "' in a string");
      }
    }
  }

  Json parse_number() {
    const std::size_t start = pos_;
    auto digits = [&] {
      const std::size_t d0 = pos_;
      while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
      return pos_ - d0;
    };
    if (text_[pos_] == '-') ++pos_;
    const std::size_t int_start = pos_;
    const std::size_t n_int = digits();
    if (n_int == 0) fail("expected digits in a number, got " + describe_here());
    if (n_int > 1 && text_[int_start] == '0') fail_at(int_start, "leading zero in a number");
    bool integral = true;
    if (pos_ < text_.size() && text_[pos_] == '.') {
      ++pos_;
      integral = false;
      if (digits() == 0) fail("expected digits after '.', got " + describe_here());
    }
    if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      ++pos_;
      integral = false;
      if (pos_ < text_.size() && (text_[pos_] == '+' || text_[pos_] == '-')) ++pos_;
      if (digits() == 0) fail("expected digits in the exponent, got " + describe_here());
    }
    const char* first = text_.data() + start;
    const char* last = text_.data() + pos_;
    Json j;
    j.type_ = Json::Type::kNumber;
    // "-0" is a double so that its sign survives.
    const bool negative_zero = text_[start] == '-' && n_int == 1 && text_[int_start] == '0';
    if (integral && !negative_zero) {
      std::int64_t i = 0;
      if (std::from_chars(first, last, i).ec == std::errc()) {
        j.set_int(i);
        return j;
      }
      std::uint64_t u = 0;
      if (text_[start] != '-' && std::from_chars(first, last, u).ec == std::errc()) {
        j.set_uint(u);
        return j;
      }
    }
    double d = 0;
    const auto res = std::from_chars(first, last, d);
    if (res.ec == std::errc::result_out_of_range) {
      // Underflow reads as (signed) zero; overflow has no double.
      d = std::strtod(std::string(first, last).c_str(), nullptr);
      if (!std::isfinite(d)) {
        fail_at(start, "number " + std::string(first, last) + " is out of the range of a double");
      }
    }
    j.num_kind_ = Json::NumKind::kDouble;
    j.double_ = d;
    return j;
  }

  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
};

Json Json::parse(std::string_view text, const std::string& source_name) {
  return JsonParser(text, source_name).parse_document();
}

Json Json::load_file(const std::filesystem::path& path) {
  // A regular file of at most 64 MiB (a baseline), not a device that never ends.
  namespace fs = std::filesystem;
  constexpr std::uintmax_t kMaxBytes = std::uintmax_t{64} << 20;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  const auto fail = [&](const std::string& why) {
    throw JsonParseError(path.string(), 0, 0, "cannot read file: " + why);
  };
  if (ec) fail(ec.message());
  if (st.type() == fs::file_type::directory) fail("is a directory");
  if (st.type() != fs::file_type::regular) fail("not a regular file");
  if (fs::file_size(path, ec) > kMaxBytes || ec) fail("larger than the 64 MiB limit");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) {
    throw JsonParseError(path.string(), 0, 0,
                         std::string("cannot read file: ") +
                             (errno != 0 ? std::strerror(errno) : "is a directory"));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path.string());
}

}  // namespace otsimu
