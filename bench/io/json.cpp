#include "bench/io/json.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <unordered_set>
#include <vector>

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

std::string hex_byte(unsigned char b) {
  static constexpr char kHex[] = "0123456789abcdef";
  const char text[] = {'0', 'x', kHex[b >> 4], kHex[b & 15]};
  return std::string(text, sizeof text);
}

// A pointer over the text for nlohmann's input adapter that records the last character the
// lexer read, so that the handler knows where a key it is given began.
class TrackedChar {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  TrackedChar(const char* p, const char** last_read) : p_(p), last_read_(last_read) {}
  const char& operator*() const {
    *last_read_ = p_;
    return *p_;
  }
  TrackedChar& operator++() {
    ++p_;
    return *this;
  }
  TrackedChar operator++(int) {
    TrackedChar old = *this;
    ++p_;
    return old;
  }
  friend bool operator!=(const TrackedChar& a, const TrackedChar& b) { return a.p_ != b.p_; }

 private:
  const char* p_;
  const char** last_read_;
};

// nlohmann's SAX events to a Json, rejecting what RFC 8259 leaves open and otsimu refuses:
// duplicate keys (section 4: "names SHOULD be unique") and nesting deeper than kMaxDepth (the
// writer and operator== recurse).
class StrictBuilder {
 public:
  static constexpr std::size_t kMaxDepth = 256;

  StrictBuilder(std::string_view text, const std::string& source, const char* const* last_read)
      : text_(text), source_(source), last_read_(last_read) {}

  Json take() { return std::move(root_); }

  bool null() { return put(Json()); }
  bool boolean(bool b) { return put(Json(b)); }
  bool number_integer(Json::number_integer_t i) { return put(Json(i)); }
  bool number_unsigned(Json::number_unsigned_t u) { return put(Json(u)); }
  bool number_float(Json::number_float_t d, const Json::string_t&) { return put(Json(d)); }
  bool string(Json::string_t& s) { return put(Json(std::move(s))); }
  bool binary(Json::binary_t&) { return put(Json()); }  // not produced by the JSON lexer
  bool start_object(std::size_t) { return open(Json::object()); }
  bool start_array(std::size_t) { return open(Json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  // An ordered_json object is a vector of members that operator[] and contains() search linearly:
  // a hostile object of 300 000 keys (a 64 MiB baseline holds millions) took minutes. Past
  // kLinearKeys members the open object's keys are also in a hash set, and a new member is
  // appended without a search (it is known to be absent).
  bool key(Json::string_t& k) {
    auto& members = static_cast<Json::object_t::Container&>(stack_.back()->get_ref<Json::object_t&>());
    std::unordered_set<std::string>& seen = seen_.back();
    bool duplicate = false;
    if (members.size() < kLinearKeys) {
      duplicate = std::any_of(members.begin(), members.end(), [&](const auto& m) { return m.first == k; });
    } else {
      for (std::size_t i = seen.size(); i < members.size(); ++i) seen.insert(members[i].first);
      duplicate = seen.contains(k);
    }
    if (duplicate) fail_at(key_start(), "duplicate key \"" + k + "\"");
    members.emplace_back(k, Json());
    member_ = &members.back().second;
    return true;
  }

  bool parse_error(std::size_t position, const std::string&, const Json::exception& ex) {
    // `position` counts the characters read, the offending one included (end of input counts).
    std::size_t at = position > 0 ? position - 1 : 0;
    // "[json.exception.parse_error.101] parse error at line 1, column 2: syntax error ..."
    std::string message = json_error_text(ex);
    if (message.rfind("parse error", 0) == 0) {
      const std::size_t c = message.find(": ");
      if (c != std::string::npos) message.erase(0, c + 2);
    }
    if (!text_.empty() && message.find("ill-formed UTF-8 byte") != std::string::npos) {
      // RFC 8259 section 8.1: JSON text is UTF-8. Name the first byte of the broken sequence.
      const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text_[i]); };
      std::size_t lead = at;
      // (at is the end of the text when it cut a sequence short.)
      for (int k = 0; k < 4 && lead > 0 && (lead >= text_.size() || byte(lead) < 0xC0); ++k) --lead;
      const unsigned char l = byte(lead);
      const std::size_t n = l >= 0xF0 ? 4 : l >= 0xE0 ? 3 : l >= 0xC0 ? 2 : 1;
      if (lead < at && l >= 0xC0 && lead + n > at) at = lead;
      if (at < text_.size()) message = "a string that is not UTF-8 (byte " + hex_byte(byte(at)) + ")";
    }
    fail_at(at, message);
  }

 private:
  bool put(Json v) {
    if (stack_.empty()) {
      root_ = std::move(v);
    } else if (stack_.back()->is_array()) {
      stack_.back()->push_back(std::move(v));
    } else {
      *member_ = std::move(v);
    }
    return true;
  }

  bool open(Json container) {
    if (stack_.size() >= kMaxDepth) fail_at(last_index(), "nesting deeper than " + std::to_string(kMaxDepth));
    put(std::move(container));
    // The open container is the last one put; its parent gets nothing until it is closed.
    Json* slot = stack_.empty() ? &root_ : stack_.back()->is_array() ? &stack_.back()->back() : member_;
    stack_.push_back(slot);
    seen_.emplace_back();
    return true;
  }

  bool close() {
    stack_.pop_back();
    seen_.pop_back();
    return true;
  }

  std::size_t last_index() const {
    return *last_read_ ? static_cast<std::size_t>(*last_read_ - text_.data()) : 0;
  }

  // The opening quote of the key whose closing quote was the last character read: the first '"'
  // before it that no odd run of backslashes escapes.
  std::size_t key_start() const {
    std::size_t q = last_index();
    while (q > 0) {
      --q;
      if (text_[q] != '"') continue;
      std::size_t backslashes = 0;
      while (backslashes < q && text_[q - 1 - backslashes] == '\\') ++backslashes;
      if (backslashes % 2 == 0) return q;
    }
    return q;
  }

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

  std::string_view text_;
  const std::string& source_;
  const char* const* last_read_;
  static constexpr std::size_t kLinearKeys = 32;
  Json root_;
  std::vector<Json*> stack_;
  std::vector<std::unordered_set<std::string>> seen_;  // per open container (objects past kLinearKeys)
  Json* member_ = nullptr;
};

// Bytes that are not UTF-8 (a file name in Latin-1, say) are written as U+FFFD: the document stays
// valid JSON and a finished run's results are never lost over a name.
std::string dump_checked(const Json& j, int indent) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

}  // namespace

JsonParseError::JsonParseError(std::string source, int line, int column, std::string message)
    : std::runtime_error(format_parse_what(source, line, column, message)),
      source_(std::move(source)),
      line_(line),
      column_(column),
      message_(std::move(message)) {}

Json parse_json(std::string_view text, const std::string& source_name) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") {
    // nlohmann skips it; RFC 8259 section 8.1 has writers never add one.
    throw JsonParseError(source_name, 1, 1, "a byte order mark before the JSON value");
  }
  const char* last_read = nullptr;
  StrictBuilder builder(text, source_name, &last_read);
  const TrackedChar first(text.data(), &last_read), last(text.data() + text.size(), &last_read);
  Json::sax_parse(first, last, &builder, Json::input_format_t::json, /*strict=*/true,
                  /*ignore_comments=*/false);
  return builder.take();
}

Json load_json_file(const std::filesystem::path& path) {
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
  return parse_json(ss.str(), path.string());
}

std::string json_error_text(const Json::exception& e) {
  std::string what = e.what();
  if (what.rfind("[json.exception.", 0) == 0) {
    const std::size_t b = what.find("] ");
    if (b != std::string::npos) what.erase(0, b + 2);
  }
  return what;
}

std::string json_pretty(const Json& j) { return dump_checked(j, 2); }

std::string json_compact(const Json& j) { return dump_checked(j, -1); }

const Json* json_find(const Json& j, std::string_view key) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

std::string json_number(double d) {
  if (!std::isfinite(d)) return "null";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, d);
  return std::string(buf, res.ptr);
}

}  // namespace otsimu
